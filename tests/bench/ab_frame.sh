#!/usr/bin/env bash
# A/B of builds by bench_frame (one frame's render() time, repeated in one process): the builds'
# bench_frame binaries are run alternately, ROUNDS processes each, and each process's fastest
# frame is kept (the machine is shared: what else runs slows a frame, never speeds it up); prints
# each binary's median over its processes and every run and, for two binaries, the median of the
# rounds' ratios (second / first), in which the drift between rounds cancels. Finer than
# ab_render.sh: microseconds, and no load or start-up in the figure. Default ground: VTK's camera
# and ramp.
#   tests/bench/ab_frame.sh SHADING ROUNDS BENCH_FRAME...
#   (EXSHADE_THREADS: default 2; EXSHADE_FRAMES: frames a process, default 15;
#    EXSHADE_GROUND: vtk (default) or default, which is exshade's camera and the mri-brain preset;
#    EXSHADE_STACKS: one stack a binary, in their order, for builds that each render the stack
#    their own exshade-prep wrote; default out/bench/ch2bet.vdb for every binary)
# Needs out/bench/ch2bet.vdb and out/bench/vtk-ramp.json, which bench_peers.py writes.
set -euo pipefail
shading=${1:?shading}; rounds=${2:?rounds}; shift 2
bins=()
for b in "$@"; do bins+=("$(realpath "$b")"); done # before the cd: paths from the caller's folder
stacks=()
if [[ -n ${EXSHADE_STACKS:-} ]]; then
  for s in $EXSHADE_STACKS; do stacks+=("$(realpath "$s")"); done
  ((${#stacks[@]} == ${#bins[@]})) || { echo "ab_frame.sh: EXSHADE_STACKS names ${#stacks[@]} stacks for ${#bins[@]} binaries" >&2; exit 2; }
fi
cd "$(dirname "$0")/../.."
for j in "${!bins[@]}"; do [[ -n ${stacks[j]:-} ]] || stacks[j]=out/bench/ch2bet.vdb; done
ground=${EXSHADE_GROUND:-vtk}
tf=out/bench/vtk-ramp.json
[[ $ground == vtk ]] || tf=mri-brain
declare -a times # by argument position: the same binary twice is an A/A run
for ((i = 0; i < rounds; i++)); do
  for j in "${!bins[@]}"; do
    b=${bins[j]}
    t=$("$b" "${stacks[j]}" "$tf" "$shading" "${EXSHADE_THREADS:-2}" "${EXSHADE_FRAMES:-15}" "$ground" |
        sed -n "s/.*fastest \([0-9]*\) us.*/\1/p")
    [[ -n $t ]] || { echo "ab_frame.sh: no time from $b" >&2; exit 1; }
    times[j]+="$t "
  done
done
if (($# == 2)); then
  read -ra a <<<"${times[0]}"; read -ra c <<<"${times[1]}"
  ratios=$(for ((i = 0; i < rounds; i++)); do awk -v x="${c[i]}" -v y="${a[i]}" 'BEGIN {printf "%.3f\n", x / y}'; done)
  echo "second / first, round by round: median $(sort -g <<<"$ratios" | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}') ($(tr '\n' ' ' <<<"$ratios"))"
fi
for j in "${!bins[@]}"; do # the median (the lower middle one for an even count)
  m=$(tr ' ' '\n' <<<"${times[j]}" | grep . | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')
  echo "${bins[j]} $shading: median $m us (runs: ${times[j]})"
done
