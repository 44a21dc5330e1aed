#!/usr/bin/env bash
# exshade-render over MPI ranks on this machine: INPUT is prepared once as a whole stack and once in
# K k-d parts (K the largest of RANKS, --parts K); then, interleaved, ROUNDS times: the one-process
# render of the whole stack and of the partitioned one (merged as it is read), and mpirun -n R
# exshade-render of the partitioned stack for each R of RANKS. Printed: the medians of the tool's
# own time (load + build + render or frame + write from --verbose; mpirun's start, about 0.3 s, is
# not in it, the wall time is printed beside it), of the frame (one process: the render; ranks:
# the render of the parts and their compositing), of the bytes a rank sends while compositing, and
# of the largest peak resident memory of a rank (one process: GNU time's maximum RSS). Ranks
# beyond the 2 cores are oversubscribed: time then measures overhead, not speed-up.
#   tests/bench/render_ranks.sh [INPUT [ROUNDS [RANKS...]]]   (default ch2better.nii.gz, 3, 1 2 4)
set -euo pipefail
cd "$(dirname "$0")/../.."
in=${1:-/usr/share/mricron/templates/ch2better.nii.gz}; rounds=${2:-3}; shift $(($# > 2 ? 2 : $#)) || true
ranks=("$@"); ((${#ranks[@]})) || ranks=(1 2 4)
k=$(printf '%s\n' "${ranks[@]}" | sort -n | tail -1)
prep=build/bin/exshade-prep render=build/bin/exshade-render
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
"$prep" "$in" -o "$out/whole.vdb" --quiet
"$prep" "$in" -o "$out/parts.vdb" --parts "$k" --quiet
median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
now() { date +%s.%N; }
stage() { awk -v s="$1" '$1 == s && $2 ~ /^[0-9.]+$/ {print $2; exit}' <<<"$2"; }
declare -A total frame peak wall sent
run() { # NAME STACK COMMAND... (the command renders STACK)
  local name=$1; shift
  local s log e t
  s=$(now); log=$(/usr/bin/time -f 'maxrss %M' "$@" -o "$out/$name.exr" --verbose 2>&1); e=$(now)
  wall[$name]+="$(echo "$e - $s" | bc -l) "
  local f; f=$(stage frame "$log"); [[ -n $f ]] || f=$(stage render "$log")
  frame[$name]+="$f "
  total[$name]+="$(echo "$(stage load "$log") + $(stage build "$log") + $f + $(stage write "$log")" | bc -l) "
  if grep -q "the largest rank's" <<<"$log"; then
    peak[$name]+="$(awk '$1 == "peak" {print $2}' <<<"$log") "
    sent[$name]+="$(sed -nE 's/.*sent ([0-9.]+) MiB the most of a rank.*/\1/p' <<<"$log") "
  else
    peak[$name]+="$(awk '/maxrss/ {print $2 / 1024}' <<<"$log") "
    sent[$name]+="0 "
  fi
}
mpi=(mpirun --allow-run-as-root --oversubscribe --bind-to none --mca btl self,vader)
names=(whole parts)
for r in "${ranks[@]}"; do names+=("ranks-$r"); done
for ((j = 0; j < rounds; j++)); do
  run whole "$render" "$out/whole.vdb"
  run parts "$render" "$out/parts.vdb"
  for r in "${ranks[@]}"; do run "ranks-$r" "${mpi[@]}" -n "$r" "$render" "$out/parts.vdb"; done
done
echo "$in in $k parts, 512x512 default render, $(nproc) cores, medians of $rounds"
for n in "${names[@]}"; do
  m() { tr ' ' '\n' <<<"$1" | grep . | median; }
  printf '%-8s total %6.3f s (wall %6.3f s), frame %6.4f s, sent %6.2f MiB a rank, peak of a process %6.0f MiB\n' "$n" \
    "$(m "${total[$n]}")" "$(m "${wall[$n]}")" "$(m "${frame[$n]}")" "$(m "${sent[$n]}")" "$(m "${peak[$n]}")"
done
