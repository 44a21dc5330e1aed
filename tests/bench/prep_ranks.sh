#!/usr/bin/env bash
# exshade-prep over MPI ranks on this machine: the one-process prep (default options, and at
# --coarse-bound 0, the layout a partitioned stack has) against mpirun -n R for each R of RANKS,
# interleaved, ROUNDS times; the median total time (the tool's --verbose "time total") and the
# largest peak resident memory of a rank (a distributed prep prints it: the maximum over ranks).
# mpirun's own start (about 0.3 s) is not in "time total"; the wall time of each command is
# printed beside it. Ranks beyond the 2 cores are oversubscribed: time then measures overhead.
# --bind-to none: each rank's threads may use every core (bound, a rank gets one core and TBB one
# thread).
#   tests/bench/prep_ranks.sh [INPUT [ROUNDS [RANKS...]]]   (default ch2better.nii.gz, 3, 1 2 4)
set -euo pipefail
cd "$(dirname "$0")/../.."
in=${1:-/usr/share/mricron/templates/ch2better.nii.gz}; rounds=${2:-3}; shift $(($# > 2 ? 2 : $#)) || true
ranks=("$@"); ((${#ranks[@]})) || ranks=(1 2 4)
bin=build/bin/exshade-prep
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
mib() { awk '{m = $1; if ($2 == "GiB") m *= 1024; if ($2 == "KiB") m /= 1024; print m}'; }
now() { date +%s.%N; }
declare -A time peak wall
run() { # NAME COMMAND...
  local name=$1; shift
  local s log e
  s=$(now); log=$("$@" --verbose 2>&1); e=$(now)
  time[$name]+="$(awk '/time total/ {print $3}' <<<"$log") "
  peak[$name]+="$(grep -E 'peak memory' <<<"$log" | tail -1 | sed -E 's/.* ([0-9.]+) (KiB|MiB|GiB)\)?$/\1 \2/' | mib) "
  wall[$name]+="$(echo "$e - $s" | bc -l) "
}
mpi=(mpirun --allow-run-as-root --oversubscribe --bind-to none --mca btl self,vader)
names=(whole whole-cb0)
for r in "${ranks[@]}"; do names+=("ranks-$r"); done
for ((k = 0; k < rounds; k++)); do
  run whole "$bin" "$in" -o "$out/w.vdb"
  run whole-cb0 "$bin" "$in" -o "$out/w0.vdb" --coarse-bound 0
  for r in "${ranks[@]}"; do run "ranks-$r" "${mpi[@]}" -n "$r" "$bin" "$in" -o "$out/r$r.vdb"; done
done
echo "$in, $(nproc) cores, medians of $rounds"
for n in "${names[@]}"; do
  printf '%-10s total %7.2f s (wall %7.2f s), peak of a process %6.0f MiB\n' "$n" \
    "$(tr ' ' '\n' <<<"${time[$n]}" | grep . | median)" "$(tr ' ' '\n' <<<"${wall[$n]}" | grep . | median)" \
    "$(tr ' ' '\n' <<<"${peak[$n]}" | grep . | median)"
done
