#!/usr/bin/env bash
# A/B of exshade-render binaries on VTK's ground (the camera and ramp of bench_peers.py), one
# frame per run, the binaries interleaved round by round; prints each binary's median render
# time (the --verbose "render" phase) and every run. Build the binaries from the commits to
# compare and copy each build's bin/ and libexec/ aside together (cp -r build/bin build/libexec
# DIR/): bin/exshade-render is a launcher that runs ../libexec/exshade/exshade-render from its own
# directory, so a copy of it alone runs whatever tool sits there (or none).
#   tests/bench/ab_render.sh SHADING ROUNDS BINARY...    (EXSHADE_THREADS: default 2)
# Needs out/bench/ch2bet.vdb and out/bench/vtk-ramp.json, which bench_peers.py writes.
set -euo pipefail
cd "$(dirname "$0")/../.."
shading=${1:?shading}; rounds=${2:?rounds}; shift 2
cam=(--eye 395.5,-16.5,8.5 --lookat -0.5,-16.5,8.5 --up 0,0,1 --fov 44.8)
declare -A times
for ((i = 0; i < rounds; i++)); do
  for b in "$@"; do
    t=$("$b" out/bench/ch2bet.vdb -o "out/bench/ab-$i.exr" --res 512,512 --step 0.5 --verbose \
        --threads "${EXSHADE_THREADS:-2}" "${cam[@]}" --tf out/bench/vtk-ramp.json --shading "$shading" 2>&1 |
        sed -n 's/^ *render *\([0-9.]*\) s.*/\1/p')
    times[$b]+="$t "
  done
done
for b in "$@"; do
  m=$(tr ' ' '\n' <<<"${times[$b]}" | grep . | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')
  echo "$b $shading: median $m s (runs: ${times[$b]})"
done
rm -f out/bench/ab-*.exr
