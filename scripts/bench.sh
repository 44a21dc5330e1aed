#!/usr/bin/env bash
# Runs the benchmarks (prep and render, with the peers) and writes their reports into docs/bench/.
# Takes a few minutes on 2 cores. EXSHADE_BENCH_REPEATS sets the runs per figure.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --bench
bash scripts/build.sh
mkdir -p docs/bench
/usr/bin/python3 tests/bench/bench_render.py | tee docs/bench/render.md
/usr/bin/python3 tests/bench/bench_prep.py | tee docs/bench/prep.md
# VTK on its own ground and on exshade's, both on every core, interleaved (issue 9)
/usr/bin/python3 tests/bench/bench_peers.py | tee docs/bench/peers.md
# skipping: exshade's occupancy tree against OpenVDB's VolumeRayIntersector (stacks made above)
{
  echo "# Empty-space skipping: occupancy tree against VolumeRayIntersector"
  echo
  echo "Command: \`build/tests/bench_skipping out/ch2bet.vdb out/bench/sparse512.stack.vdb out/bench/unc.stack.vdb\`;"
  echo "512x512, step 0.5, unshaded, the same lattice, table and compositing; medians of 5."
  echo
  build/bin/exshade-prep /usr/share/mricron/templates/ch2bet.nii.gz -o out/ch2bet.vdb --quiet
  build/tests/bench_skipping out/ch2bet.vdb out/bench/sparse512.stack.vdb out/bench/unc.stack.vdb
} | tee docs/bench/skipping.md
# NanoVDB trial (issue 9): the same marcher with its samples fetched from NanoVDB grids
{
  echo "# NanoVDB trial: the same marcher, three fetches"
  echo
  echo "Commands: \`build/tests/bench_nanovdb out/bench/ch2bet.vdb out/bench/vtk-ramp.json vtk 9\` and"
  echo "\`build/tests/bench_nanovdb out/bench/ch2bet.vdb mri-brain default 9\` (out/bench/ch2bet.vdb and"
  echo "vtk-ramp.json are written by bench_peers.py). tests/bench/bench_nanovdb.cpp says what each row does."
  echo
  build/tests/bench_nanovdb out/bench/ch2bet.vdb out/bench/vtk-ramp.json vtk 9
  echo
  build/tests/bench_nanovdb out/bench/ch2bet.vdb mri-brain default 9
} | tee docs/bench/nanovdb.md
