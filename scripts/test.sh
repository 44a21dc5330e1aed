#!/usr/bin/env bash
# Sets up, builds and runs every test (each GoogleTest case is its own ctest entry).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure -j 2 "$@"
