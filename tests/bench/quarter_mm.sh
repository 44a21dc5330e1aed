#!/usr/bin/env bash
# The large case: Colin27 at 0.25 mm (ch2better, 0.5 mm, upsampled 2x along each axis by
# build/tests/upsample: Catmull-Rom, 601 x 739 x 631 = 280 M voxels, 1.1 GB as float32 NIfTI),
# made once into out/bench/colin27-0.25mm.nii; then exshade-prep with default options (whole, or
# a partitioned stack in parts of SIZE voxels with PARTS=SIZE) and one 512x512 default image of
# the stack, each as a whole process: time, and peak resident memory (GNU time's maximum RSS).
#   tests/bench/quarter_mm.sh [PREFIX]   (PREFIX: a build folder, default build)
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=${1:-build}
in=out/bench/colin27-0.25mm.nii
stack=out/bench/colin27-0.25mm.vdb
mkdir -p out/bench
if [[ ! -f $in ]]; then
  "$prefix/tests/upsample" /usr/share/mricron/templates/ch2better.nii.gz "$in"
fi
peak() { awk -F: '/Maximum resident set size/ {printf "%.0f MiB", $2 / 1024}' "$1"; }
secs() { awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; printf "%.1f s", s}' "$1"; }
log=$(mktemp); trap 'rm -f "$log" "$log.p" "$log.r"' EXIT
extra=()
[[ -n ${PARTS:-} ]] && extra=(--part-size "$PARTS")
/usr/bin/time -v -o "$log.p" "$prefix/bin/exshade-prep" "$in" -o "$stack" --verbose "${extra[@]}" >"$log"
grep -E '^  (visible|stored|levels|file|in memory)' "$log" || true
printf 'prep   %s, peak %s%s\n' "$(secs "$log.p")" "$(peak "$log.p")" "${PARTS:+ (in parts of $PARTS)}"
/usr/bin/time -v -o "$log.r" "$prefix/bin/exshade-render" "$stack" -o out/bench/colin27-0.25mm.exr \
  --preview out/bench/colin27-0.25mm.png --verbose >"$log"
grep -E '^  (load|build|render|write)' "$log" || true
printf 'render %s, peak %s (one 512x512 default image, the whole process)\n' "$(secs "$log.r")" "$(peak "$log.r")"
