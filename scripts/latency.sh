#!/usr/bin/env bash
# One image's latency, the whole process: Colin27 (ch2bet) from its stack to an EXR at 512x512 with
# the default (exaggerated) shading, camera and transfer function. Prints the median of REPEATS
# runs (default 7) of each phase exshade-render --verbose reports, of the process's wall time, and
# of the start-up alone (exshade-render --help), with the number of shared libraries it loads.
# docs/BENCHMARKS.md quotes its output.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEATS=${EXSHADE_BENCH_REPEATS:-7}
bash scripts/build.sh >/dev/null
mkdir -p out/bench
stack=out/bench/ch2bet.vdb
[[ -f "$stack" ]] || build/bin/exshade-prep /usr/share/mricron/templates/ch2bet.nii.gz -o "$stack" --quiet
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2)}'; }
declare -A col
for ((i = 0; i < REPEATS; i++)); do
  start=$(date +%s.%N)
  out=$(build/bin/exshade-render "$stack" -o out/bench/latency.exr --verbose 2>&1)
  end=$(date +%s.%N)
  for phase in load build render write; do
    col[$phase]+="$(awk -v p="$phase" '$1 == p {print $2}' <<<"$out") "
  done
  col[wall]+="$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}') "
  start=$(date +%s.%N)
  build/bin/exshade-render --help >/dev/null
  end=$(date +%s.%N)
  col[startup]+="$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}') "
done
echo "exshade-render, Colin27 stack -> 512x512 EXR, defaults; medians of $REPEATS runs (s); $(nproc) cores"
echo "| phase | median (s) |"
echo "|---|---|"
for phase in startup load build render write wall; do
  echo "| $phase | $(tr ' ' '\n' <<<"${col[$phase]}" | grep . | median) |"
done
echo "shared libraries loaded: $(ldd build/libexec/exshade/exshade-render | wc -l) (its launcher, bin/exshade-render: $(ldd build/bin/exshade-render | wc -l))"
# what linking OpenImageIO alone costs a process (why exshade writes EXR and PNG without it)
tmp=$(mktemp -d)
echo 'int main() { return 0; }' >"$tmp/empty.cpp"
g++ "$tmp/empty.cpp" -o "$tmp/with-oiio" -Wl,--no-as-needed -lOpenImageIO
g++ "$tmp/empty.cpp" -o "$tmp/with-exr-png" -Wl,--no-as-needed -lOpenEXR-3_1 -lpng16
for exe in with-oiio with-exr-png; do
  t=""
  for ((i = 0; i < REPEATS; i++)); do
    start=$(date +%s.%N); "$tmp/$exe"; end=$(date +%s.%N)
    t+="$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}') "
  done
  echo "an empty main() linked $exe: $(ldd "$tmp/$exe" | wc -l) shared libraries, start-up median $(tr ' ' '\n' <<<"$t" | grep . | median) s"
done
rm -rf "$tmp"
