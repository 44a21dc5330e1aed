#!/usr/bin/env bash
# Image identity of two builds: renders a fixed set of images (EXRs and a few PNG previews) with
# each build's exshade-render and compares them pixel for pixel with `oiiotool --diff` (thresholds
# 0: any difference fails). The set
# covers every shading model, term layers, the depth and normal planes, a point of interest, the
# combinations, skipping off, density bricks over their budget (the walk gathers blocks), a
# turntable, one thread, an orthographic view and a plain .vdb input. A change that is meant not
# to move a pixel (a restructuring, a speed step) is checked by it.
#   tests/bench/identity.sh render PREFIX OUT_DIR  renders the set with PREFIX/bin/exshade-render
#   tests/bench/identity.sh compare DIR_A DIR_B    compares two sets; exit 1 on any difference
#   tests/bench/identity.sh PREFIX_A PREFIX_B      both renders into out/identity/{a,b}, then compare
# PREFIX is a build folder (build/) or a copy of its bin/ and libexec/. Inputs: out/ch2bet.vdb
# (./scripts/run.sh writes it) and a sphere from the build's exshade-scenes, made on first use.
set -euo pipefail
cd "$(dirname "$0")/../.."

inputs() {
  local scenes=$1/grids/exshade-scenes
  [[ -x $scenes ]] || scenes=build/grids/exshade-scenes
  [[ -f out/ch2bet.vdb ]] || { echo "identity.sh: out/ch2bet.vdb missing: run ./scripts/run.sh" >&2; exit 2; }
  mkdir -p out/identity
  if [[ ! -f out/identity/sphere.vdb ]]; then "$scenes" sphere -o out/identity/sphere.vdb --size 48,48,48; fi
}

render_set() {
  local prefix=$1 out=$2 r="$1/bin/exshade-render"
  local gather=()
  # density bricks over their budget: a developer option of the builds that have it (the images are
  # the bricks' own, tested, so a build without it renders the same set with bricks)
  if "$r" --help | grep -q -- --brick-budget; then gather=(--brick-budget 0); fi
  mkdir -p "$out"
  local c=out/ch2bet.vdb s=out/identity/sphere.vdb
  local base=(--res 192,160 --quiet --float)
  run() { local name=$1; shift; "$r" "$@" -o "$out/$name.exr" "${base[@]}"; }
  run none "$c" --shading none --depth --normals
  run lit "$c" --shading lit --depth --normals --preview "$out/lit.png"
  run lit-level2 "$c" --shading lit --level 2
  run toon "$c" --shading toon --view superior
  run exaggerated "$c" --preview "$out/exaggerated.png"
  run exaggerated-planes "$c" --depth --normals --layers
  run exaggerated-focus "$c" --focus 10,-20,30 --focus-radius 25 --layers
  run exaggerated-clamp "$c" --combine clamp --weights 1,2,3 --view posterior
  run exaggerated-normalize "$c" --combine normalize --light-projection unit --levels 3 --ortho
  run exaggerated-noskip "$c" --no-skip --depth --normals
  run lit-noskip "$c" --shading lit --no-skip
  run exaggerated-gather "$c" --depth --normals --layers "${gather[@]}"
  run none-gather "$c" --shading none "${gather[@]}"
  run exaggerated-1thread "$c" --threads 1 --step 1 --termination 1 --tf mri-brain
  run turntable "$c" --turntable 3 --azimuth 20 --elevation 15 --preview "$out/turntable.png"
  run sphere "$s" --shading exaggerated --normals --layers
}

compare_sets() {
  local a=$1 b=$2 n=0 bad=0
  for f in "$a"/*.exr "$a"/*.png; do
    local g="$b/$(basename "$f")"
    n=$((n + 1))
    if [[ ! -f $g ]]; then echo "missing: $g"; bad=$((bad + 1)); continue; fi
    # every subimage's channels, thresholds 0
    if ! oiiotool --fail 0 --warn 0 --hardfail 0 "$f" "$g" --diff >/tmp/identity-diff.$$ 2>&1; then
      echo "DIFFERENT: $(basename "$f")"; grep -iE "mean|max|fail" /tmp/identity-diff.$$ | head -4
      bad=$((bad + 1))
    fi
  done
  rm -f /tmp/identity-diff.$$
  [[ $n -gt 0 ]] || { echo "identity.sh: no images in $a" >&2; exit 2; }
  echo "identity: $((n - bad)) of $n images bit-identical"
  [[ $bad -eq 0 ]]
}

case "${1:-}" in
  render) inputs "$2"; render_set "$2" "$3" ;;
  compare) compare_sets "$2" "$3" ;;
  "") echo "usage: tests/bench/identity.sh render PREFIX OUT | compare A B | PREFIX_A PREFIX_B" >&2; exit 2 ;;
  *)
    inputs "$1"
    rm -rf out/identity/a out/identity/b
    render_set "$1" out/identity/a
    render_set "$2" out/identity/b
    compare_sets out/identity/a out/identity/b ;;
esac
