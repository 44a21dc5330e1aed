#!/usr/bin/env bash
# The main job on the built-in default: the Colin27 brain (Debian's mricron-data), preprocessed
# into a stack and rendered with exaggerated shading (and lit, for comparison) into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh exshade-prep exshade-render # the tools it runs (and their launchers)
mkdir -p out
INPUT=${1:-/usr/share/mricron/templates/ch2bet.nii.gz}
build/bin/exshade-prep "$INPUT" -o out/ch2bet.vdb --verbose
if [[ -x build/bin/exshade-render ]]; then
  build/bin/exshade-render out/ch2bet.vdb -o out/ch2bet-exaggerated.exr --shading exaggerated \
    --preview out/ch2bet-exaggerated.png --verbose
  build/bin/exshade-render out/ch2bet.vdb -o out/ch2bet-lit.exr --shading lit --preview out/ch2bet-lit.png
  echo "wrote out/ch2bet-exaggerated.exr (.png) and out/ch2bet-lit.exr (.png)"
fi
