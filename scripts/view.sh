#!/usr/bin/env bash
# Builds the viewer, preps the Colin27 brain into out/ch2bet.vdb when it is not there yet (as
# scripts/run.sh does) and starts exshade-view on it, or on the stacks given as arguments. Open the
# URL it prints; Ctrl-C stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh exshade-prep exshade-view
if (($# == 0)); then
  if [[ ! -f out/ch2bet.vdb ]]; then
    mkdir -p out
    build/bin/exshade-prep /usr/share/mricron/templates/ch2bet.nii.gz -o out/ch2bet.vdb
  fi
  set -- out/ch2bet.vdb
fi
exec build/bin/exshade-view "$@"
