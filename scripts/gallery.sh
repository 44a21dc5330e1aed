#!/usr/bin/env bash
# The paper's figures, reproduced from the project's own data (docs/GALLERY.md is written by this
# script, with every figure's caption and the commands that made it). Uses the stacks of
# scripts/look.sh (out/look/) and makes the few it lacks (other estimators and filters).
# Takes a few minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out/look out/gallery docs/gallery
T=/usr/share/mricron/templates
B=build/bin
RES=384,384
MD=docs/GALLERY.md
CMDS=()
run() { CMDS+=("$*"); "$@"; }
prep() { # NAME INPUT [options]
  local name=$1 input=$2; shift 2
  if [[ ! -f out/look/$name.vdb || $B/exshade-prep -nt out/look/$name.vdb || $input -nt out/look/$name.vdb ]]; then
    run $B/exshade-prep --quiet "$input" -o "out/look/$name.vdb" "$@"
  else
    CMDS+=("$B/exshade-prep $input -o out/look/$name.vdb $*")
  fi
}
render() { # STACK OUT.png [options]
  local stack=$1 png=$2; shift 2
  run $B/exshade-render --quiet "out/look/$stack.vdb" -o "out/gallery/$(basename "$png" .png).exr" --preview "out/gallery/$png" --res $RES "$@"
}
mosaic() { # OUT.png N IN.png...
  local out=$1 n=$2; shift 2
  local ins=()
  for f in "$@"; do ins+=("out/gallery/$f"); done
  oiiotool "${ins[@]}" --mosaic "${n}x1" -o "docs/gallery/$out"
}
figure() { # OUT.png "caption"
  {
    echo "### $2"
    echo
    echo "![$1](gallery/$1)"
    echo
    echo '```sh'
    printf '%s\n' "${CMDS[@]}" | sed -E \
      -e 's#^build/bin/exshade-render --quiet out/look/([^ ]+)\.vdb -o out/gallery/[^ ]+\.exr --preview out/gallery/([^ ]+) --res 384,384#render \1 \2#' \
      -e 's#^build/bin/exshade-prep (--quiet )?([^ ]+) -o out/look/([^ ]+)\.vdb ?#prep \3 \2 #' -e 's# +$##'
    echo "oiiotool ... --mosaic ... -o docs/gallery/$1"
    echo '```'
    echo
  } >> "$MD.tmp"
  CMDS=()
}

cat > "$MD.tmp" <<'HEAD'
# Gallery: the papers' figures, reproduced

Every figure below is made by `scripts/gallery.sh` from the project's own data: the Colin27
brain and head and the INIA19 macaque brain (Debian's `mricron-data`), the UNC head MRI
(`libvolpack1-dev`), the InVesalius head CT (`invesalius-examples`), the ITK T1 head MRI, its
skull-stripped brain and label volume (`insighttoolkit5-examples`) and the analytic sphere
(`exshade-scenes`). Each is rendered at
384x384 with the default camera, transfer function and light (upper left) unless its caption says
otherwise, and the panels are joined with OpenImageIO's `oiiotool`. Below each figure, the
commands that made it (the stacks come from `scripts/look.sh` where they exist), where
`prep NAME INPUT OPTS` stands for `build/bin/exshade-prep INPUT -o out/look/NAME.vdb OPTS` and
`render NAME P.png OPTS` for `build/bin/exshade-render out/look/NAME.vdb -o out/gallery/P.exr
--preview out/gallery/P.png --res 384,384 OPTS`. Judge for yourself: the look is the product.

HEAD

# 1. the sphere: lit, then toon at a = 1, 2, 4, 8 (Joshi & Rheingans, figure 2)
if [[ ! -f out/look/sphere-src.vdb ]]; then run build/grids/exshade-scenes sphere -o out/look/sphere-src.vdb --size 64,64,64; fi
prep sphere out/look/sphere-src.vdb
render sphere sphere-lit.png --shading lit
for a in 1 2 4 8; do render sphere sphere-toon-$a.png --shading toon --exaggeration $a; done
render sphere sphere-exaggerated.png
mosaic sphere-toon.png 6 sphere-lit.png sphere-toon-1.png sphere-toon-2.png sphere-toon-4.png sphere-toon-8.png sphere-exaggerated.png
figure sphere-toon.png "The 64³ sphere: lit, toon at a = 1, 2, 4, 8, and exaggerated (default)"

# 2. the smoothed levels, one by one (lit with each level's normals)
prep ch2bet $T/ch2bet.nii.gz
for l in 0 1 2 3; do render ch2bet levels-$l.png --shading lit --level $l; done
render ch2bet levels-exaggerated.png
mosaic levels.png 5 levels-0.png levels-1.png levels-2.png levels-3.png levels-exaggerated.png
figure levels.png "Colin27: lit with normal levels 0, 1, 2, 3 (bilateral), and the exaggerated shading that combines them"

# 3. Gaussian against bilateral levels (Joshi & Rheingans, figures 3 and 4)
prep ch2bet-gaussian $T/ch2bet.nii.gz --filter gaussian
render ch2bet-gaussian filter-gaussian-l2.png --shading lit --level 2
render ch2bet-gaussian filter-gaussian-l3.png --shading lit --level 3
render ch2bet filter-bilateral-l2.png --shading lit --level 2
render ch2bet filter-bilateral-l3.png --shading lit --level 3
mosaic filter-levels.png 4 filter-gaussian-l2.png filter-gaussian-l3.png filter-bilateral-l2.png filter-bilateral-l3.png
figure filter-levels.png "Colin27 levels 2 and 3: Gaussian (left pair) against bilateral (right pair) smoothing"
render ch2bet-gaussian filter-gaussian-ex.png
render ch2bet filter-bilateral-ex.png
mosaic filter-exaggerated.png 2 filter-gaussian-ex.png filter-bilateral-ex.png
figure filter-exaggerated.png "Exaggerated shading from Gaussian (left) and bilateral (right) levels"

# 4. central differences against 4D linear regression (Joshi & Rheingans, figure 5)
prep ch2bet-cd $T/ch2bet.nii.gz --estimator cd
prep ch2bet-lr4d $T/ch2bet.nii.gz --estimator lr4d
render ch2bet-cd estimator-cd.png
render ch2bet-lr4d estimator-lr4d.png
render ch2bet estimator-bspline.png
mosaic estimators.png 3 estimator-cd.png estimator-lr4d.png estimator-bspline.png
figure estimators.png "Exaggerated shading with gradients from central differences, 4D linear regression and the cubic B-spline (the default)"

# 5. a = 2 against a = 8 (the papers' pair): with the papers' combination (the equal-weight mean
# of a toon base coat and the three scale terms: --combine normalize --detail 3, a_b = a) and with
# the default combination (a cosine base coat, the detail bent into its range; the default is a = 4)
for a in 2 8; do
  render ch2bet exaggeration-paper-$a.png --exaggeration $a --base-exaggeration $a --combine normalize --detail 3
  render ch2bet exaggeration-$a.png --exaggeration $a
done
mosaic exaggeration.png 4 exaggeration-paper-2.png exaggeration-paper-8.png exaggeration-2.png exaggeration-8.png
figure exaggeration.png "a = 2 and a = 8, the papers' pair: with the papers' combination (the equal-weight mean of a toon base coat and the scale terms; left pair) and with the default combination (right pair; the default is a = 4). docs/METHOD.md gives each term's effective gain in both"

# 6. lit against exaggerated on each real volume
prep ch2-head $T/ch2.nii.gz
prep inia19 $T/inia19-t1-brain.nii.gz
prep unc-head /usr/share/doc/libvolpack1-dev/examples/brainsmall.den --dims 128,128,84 --type u8 --offset 62 --spacing 2,2,2
prep ch2better $T/ch2better.nii.gz
ITK=/usr/share/doc/insighttoolkit5-examples/examples/Data
prep itk-t1 $ITK/KmeansTest_T1UCharRaw.nii.gz
prep itk-skullstrip $ITK/KmeansTest_T1RawSkullStrip.nii.gz
prep itk-labels $ITK/KmeansTest_T1KmeansPrelimSegmentation.nii.gz
# the InVesalius head CT: the project file is a gzipped tar; matrix.dat is raw int16 (HU), z up
INV=/usr/share/doc/invesalius-examples/examples/Cranium.inv3
CMDS+=("tar xzf $INV -O tmpocjcea/matrix.dat > out/look/ct-head.raw")
if [[ ! -f out/look/ct-head.raw || $INV -nt out/look/ct-head.raw ]]; then
  tar xzf $INV -O tmpocjcea/matrix.dat > out/look/ct-head.raw.tmp && mv out/look/ct-head.raw.tmp out/look/ct-head.raw
fi
prep ct-head out/look/ct-head.raw --dims 256,256,108 --type i16 --spacing 0.9570312,0.9570312,1.5 --up 0,0,1
for v in ch2bet ch2better ch2-head inia19 unc-head itk-t1 itk-skullstrip itk-labels ct-head; do
  render $v real-$v-lit.png --shading lit
  render $v real-$v-toon.png --shading toon --exaggeration 4
  render $v real-$v-exaggerated.png
  mosaic real-$v.png 3 real-$v-lit.png real-$v-toon.png real-$v-exaggerated.png
  note=""; [[ $v == ct-head ]] && note="; auto picks the ct-bone transfer function for Hounsfield units"
  [[ $v == itk-skullstrip ]] && note="; 2 x 2 x 3 mm voxels, the brain cut out by a binary mask: its slice steps"
  [[ $v == itk-labels ]] && note="; a label volume of four classes, not a scan: its surfaces are voxel steps"
  figure real-$v.png "$v: lit, toon (a = 4) and exaggerated (defaults$note)"
done
# the CT from the front left, where its headrest hides less of the skull, and with ct-soft
render ct-head real-ct-head-oblique-lit.png --shading lit --azimuth -45
render ct-head real-ct-head-oblique-toon.png --shading toon --exaggeration 4 --azimuth -45
render ct-head real-ct-head-oblique-exaggerated.png --azimuth -45
mosaic real-ct-head-oblique.png 3 real-ct-head-oblique-lit.png real-ct-head-oblique-toon.png real-ct-head-oblique-exaggerated.png
figure real-ct-head-oblique.png "ct-head at --azimuth -45: lit, toon (a = 4) and exaggerated (defaults otherwise)"
render ct-head real-ct-head-soft-lit.png --shading lit --tf ct-soft
render ct-head real-ct-head-soft-toon.png --shading toon --exaggeration 4 --tf ct-soft
render ct-head real-ct-head-soft-exaggerated.png --tf ct-soft
mosaic real-ct-head-soft.png 3 real-ct-head-soft-lit.png real-ct-head-soft-toon.png real-ct-head-soft-exaggerated.png
figure real-ct-head-soft.png "ct-head with --tf ct-soft: lit, toon (a = 4) and exaggerated (defaults otherwise)"
# 7. clipping: the earlier default (the terms' sum times 3, clamped) against the default, from
# the left and from above
render ch2bet clip-lit-left.png --shading lit
render ch2bet clip-earlier-left.png --combine clamp --exaggeration 10 --detail 3 --weight-scheme sigma
render ch2bet clip-default-left.png
render ch2bet clip-lit-superior.png --shading lit --view superior
render ch2bet clip-earlier-superior.png --combine clamp --exaggeration 10 --detail 3 --weight-scheme sigma --view superior
render ch2bet clip-default-superior.png --view superior
mosaic clip.png 6 clip-lit-left.png clip-earlier-left.png clip-default-left.png clip-lit-superior.png \
  clip-earlier-superior.png clip-default-superior.png
figure clip.png "ch2bet from the left and from above: lit, the earlier default (a = 10, the terms' sum times g = 3 with k_i ~ sigma, clamped: 0.14 to 0.17 of the brain clipped to black and a third to white, a cow-hide of blotches whose large-scale tone runs against the light) and the default (a = 4, g = 3, constant weights, the detail bent softly into the base coat's range; docs/LOOK.md)"
# 8. the sphere's mottling: the cascade's sparse taps against its dense taps (the default), for
# the bilateral and the Gaussian filter
prep sphere-sparse out/look/sphere-src.vdb --sparse-taps
prep sphere-gaussian-sparse out/look/sphere-src.vdb --filter gaussian --sparse-taps
prep sphere-gaussian out/look/sphere-src.vdb --filter gaussian
render sphere mottling-lit.png --shading lit
render sphere-sparse mottling-bilateral-sparse.png
render sphere mottling-bilateral.png
render sphere-gaussian-sparse mottling-gaussian-sparse.png
render sphere-gaussian mottling-gaussian.png
mosaic mottling.png 5 mottling-lit.png mottling-bilateral-sparse.png mottling-bilateral.png mottling-gaussian-sparse.png mottling-gaussian.png
figure mottling.png "The 64³ sphere: lit, then exaggerated (default) from bilateral levels with sparse taps (--sparse-taps) and dense taps (the default), and from Gaussian levels with sparse and dense taps: the grid-aligned mottling is the cascade's sparse taps"
mv "$MD.tmp" "$MD"
echo "wrote $MD and docs/gallery/"
