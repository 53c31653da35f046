#!/usr/bin/env bash
# The renderer against Blender Cycles at equal noise (issue 16).
#
#   bench/cycles_compare.sh OUT_DIR [SPP=256] [REF_SPP=4096] [THREADS=2]
#
# Writes the two scenes (bench/cycles_scenes: the two-region ball, one HG lobe; the synthetic
# incisor), exports each to Cycles (ivory_export --format=blender), renders each with Debian's
# `blender -b` and with ivory_render at SPP and at REF_SPP (another seed) on THREADS threads,
# and reports per renderer the render time (Cycles: the script's own timing of the render, net
# of Blender's start-up and scene building; ivory: ivory_render's, net of loading), the RMSE
# against that renderer's own REF_SPP reference, and the time to equal RMSE relative to Cycles,
# (t RMSE²)_ivory / (t RMSE²)_Cycles (below 1: ivory is faster). The references' ratio of
# means says whether both render the same model (the incisor's sigmoid blend is not carried
# into Cycles: data/blender_export.h). A table goes to OUT_DIR/results.md.
set -euo pipefail
OUT=${1:?usage: bench/cycles_compare.sh OUT_DIR [SPP] [REF_SPP] [THREADS]}
SPP=${2:-256}
REF=${3:-4096}
THREADS=${4:-2}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${IVORY_BUILD:-$ROOT/build}
if ! command -v blender > /dev/null; then
  echo "cycles_compare: blender is not installed (scripts/install-deps.sh installs it)" >&2
  exit 2
fi
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
"$B/bench/cycles_scenes" --out="$OUT"

render_ivory() {  # scene_dir tag spp seed -> prints seconds
  local d=$1 tag=$2 spp=$3 seed=$4
  "$B/render/ivory_render" --scene="$d/scene.json" --out="$d/ivory_$tag" --spp="$spp" \
    --seed="$seed" --threads="$THREADS" > "$d/ivory_$tag.log" 2>&1
  sed -n 's/.*\.exr: [0-9]*x[0-9]*, \([0-9.e+-]*\) s,.*/\1/p' "$d/ivory_$tag.log" | head -1
}
render_cycles() {
  local d=$1 tag=$2 spp=$3 seed=$4
  (cd "$d/cycles" && blender -b --factory-startup --python scene_cycles.py -- --spp="$spp" \
    --seed="$seed" --threads="$THREADS" --out="$d/cycles_$tag") > "$d/cycles_$tag.log" 2>&1
  sed -n 's/^ivory export script: rendered .* in \([0-9.]*\) s .*/\1/p' "$d/cycles_$tag.log" | head -1
}
field() { echo "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }

{
  echo "| scene | renderer | ${SPP} spp time, s | RMSE vs own ${REF}-spp reference | relative RMSE | time to equal RMSE, relative to Cycles |"
  echo "|---|---|---|---|---|---|"
} > "$OUT/results.md"
NOTES=""
for scene in ball incisor; do
  d=$OUT/$scene
  "$B/data/ivory_export" --scene="$d/scene.json" --out="$d/cycles" --threads="$THREADS" \
    > "$d/export.log" 2>&1
  t_iv=$(render_ivory "$d" test "$SPP" 11)
  t_cy=$(render_cycles "$d" test "$SPP" 11)
  render_ivory "$d" ref "$REF" 7 > /dev/null
  render_cycles "$d" ref "$REF" 7 > /dev/null
  name=$(basename "$(ls "$d"/ivory_test/*.exr | head -1)" .exr)
  c_iv=$("$B/bench/image_compare" "$d/ivory_test/$name.exr" "$d/ivory_ref/$name.exr")
  c_cy=$("$B/bench/image_compare" "$d/cycles_test/$name.exr" "$d/cycles_ref/$name.exr")
  c_ref=$("$B/bench/image_compare" "$d/ivory_ref/$name.exr" "$d/cycles_ref/$name.exr")
  r_iv=$(field "$c_iv" rmse)
  r_cy=$(field "$c_cy" rmse)
  ratio=$(awk -v a="$t_iv" -v b="$r_iv" -v c="$t_cy" -v e="$r_cy" 'BEGIN { printf "%.3f", (a*b*b)/(c*e*e) }')
  echo "| $scene | ivory_render | $t_iv | $r_iv | $(field "$c_iv" relative_rmse) | **$ratio** |" >> "$OUT/results.md"
  echo "| $scene | Cycles | $t_cy | $r_cy | $(field "$c_cy" relative_rmse) | 1 |" >> "$OUT/results.md"
  NOTES="$NOTES
$scene ($name): references' mean ivory / Cycles $(field "$c_ref" ratio) (R $(field "$c_ref" ratio_r), G $(field "$c_ref" ratio_g), B $(field "$c_ref" ratio_b)); export: $(grep -c approximation "$d/export.log" || true) approximation(s)"
done
{
  echo
  echo "Command: bench/cycles_compare.sh $OUT $SPP $REF $THREADS ($(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, $(blender --version 2>/dev/null | head -1))"
  echo "$NOTES"
} >> "$OUT/results.md"
cat "$OUT/results.md"
