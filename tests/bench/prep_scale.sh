#!/usr/bin/env bash
# exshade-prep at two resolutions of one brain, interleaved in one run: Colin27 at 1 mm
# (ch2bet) and 0.5 mm (ch2better), default options; the median total time and peak memory of
# ROUNDS (default 3) each, and the time ratio.
#   tests/bench/prep_scale.sh [ROUNDS [PREFIX]]   (PREFIX: a build folder, default build)
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-3}; bin=${2:-build}/bin/exshade-prep
t=/usr/share/mricron/templates
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
declare -A time peak
for ((r = 0; r < rounds; r++)); do
  for v in ch2bet ch2better; do
    log=$("$bin" "$t/$v.nii.gz" -o "$out/$v.vdb" --verbose)
    time[$v]+="$(awk '/time total/ {print $3}' <<<"$log") "
    peak[$v]+="$(awk '/^  peak memory/ {m = $3; if ($4 == "GiB") m *= 1024; if ($4 == "KiB") m /= 1024; print m}' <<<"$log") "
  done
done
for v in ch2bet ch2better; do
  printf '%-10s total %.3f s, peak %.0f MiB (medians of %d)\n' "$v" \
    "$(tr ' ' '\n' <<<"${time[$v]}" | grep . | median)" "$(tr ' ' '\n' <<<"${peak[$v]}" | grep . | median)" "$rounds"
done
a=$(tr ' ' '\n' <<<"${time[ch2bet]}" | grep . | median); b=$(tr ' ' '\n' <<<"${time[ch2better]}" | grep . | median)
printf 'ratio      %.1fx the 1 mm time\n' "$(echo "$b / $a" | bc -l)"
