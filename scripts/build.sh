#!/usr/bin/env bash
# Configures and builds exshade (Release) into build/: every target, or only the targets named
# (bash scripts/build.sh exshade-prep exshade-render). Used by run.sh and test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [[ ! -f build/build.ninja ]]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
# 2 cores, heavy OpenVDB templates: -j2 keeps memory and time in check
if (($#)); then
  cmake --build build -j "${EXSHADE_JOBS:-2}" --target "$@"
else
  cmake --build build -j "${EXSHADE_JOBS:-2}"
fi
