#!/usr/bin/env bash
# A turntable frame's cost against its render alone: one process writes --turntable N frames (EXR
# and PNG preview) of out/ch2bet.vdb, one process writes one frame; (T_N - T_1) / (N - 1) is what a
# further frame costs, printed beside the mean render and write times exshade-render --verbose
# reports for the same azimuths rendered one a process. Median of ROUNDS (default 3).
#   tests/bench/turntable.sh [N [ROUNDS [PREFIX [GROUND]]]]   (PREFIX: a build folder, default build)
# GROUND: default (exshade's framing and mri-brain) or vtk (bench_peers.py's VTK ground as an orbit:
# its ramp, its eye's side and distance, 396 mm on +x, its 44.8 degrees, no elevation).
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:-9}; rounds=${2:-3}; bin=${3:-build}/bin/exshade-render
ground=${4:-default}
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
view=()
if [[ $ground == vtk ]]; then
  echo '{"space": "value", "points": [[40, 0.55, 0.55, 0.55, 0.0], [120, 1.0, 1.0, 1.0, 0.6]]}' > "$out/ramp.json"
  view=(--tf "$out/ramp.json" --view right --elevation 0 --distance 396 --fov 44.8)
fi
now() { date +%s.%N; }
per=()
for ((r = 0; r < rounds; r++)); do
  s=$(now); "$bin" out/ch2bet.vdb -o "$out/t.exr" --preview "$out/t.png" --turntable "$n" "${view[@]}" --quiet; e=$(now)
  s1=$(now); "$bin" out/ch2bet.vdb -o "$out/o.exr" --preview "$out/o.png" "${view[@]}" --quiet; e1=$(now)
  per+=("$(echo "($e - $s - ($e1 - $s1)) / ($n - 1)" | bc -l)")
done
median=$(printf '%s\n' "${per[@]}" | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')
render=0; write=0
for ((f = 1; f < n; f++)); do
  v=$("$bin" out/ch2bet.vdb -o "$out/a.exr" --preview "$out/a.png" "${view[@]}" --azimuth "$(echo "360 * $f / $n" | bc -l)" --verbose)
  render=$(echo "$render + $(awk '/^  render/ {print $2}' <<<"$v")" | bc -l)
  write=$(echo "$write + $(awk '/^  write/ {print $2}' <<<"$v")" | bc -l)
done
printf 'turntable %d (%s ground): a further frame %.4f s (median of %d); alone, the same views render in %.4f s and write in %.4f s (means)\n' \
  "$n" "$ground" "$median" "$rounds" "$(echo "$render / ($n - 1)" | bc -l)" "$(echo "$write / ($n - 1)" | bc -l)"
