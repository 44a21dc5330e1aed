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
