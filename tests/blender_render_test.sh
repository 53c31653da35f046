#!/bin/bash
# ivory_export's Cycles scene renders the image ivory_render renders: the check scene of
# bench/cycles_scenes (the two-region ball, one HG lobe, shared albedo: exact in Cycles; a
# Lambertian backdrop; an off-centre principal point; two chromatic lights), 8 independent
# renders by each renderer, compared by ivory_image_agreement (sums within 2 % and 4 standard
# errors, pixel-channels within 3 standard errors but for 3 %). Blender: scripts/install-deps.sh.
set -euo pipefail
build="$1"
if ! command -v blender > /dev/null; then
  echo "blender is not installed: scripts/install-deps.sh installs it" >&2
  exit 1
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$build/bench/cycles_scenes" --out="$out" --width=40 > /dev/null
d="$out/check"
"$build/data/ivory_export" --scene="$d/scene.json" --out="$d/cycles" --threads=2 2> "$d/export.log"
if grep -q approximation "$d/export.log"; then
  cat "$d/export.log" >&2
  echo "the check scene must export exactly" >&2
  exit 1
fi
for seed in 1 2 3 4 5 6 7 8; do
  "$build/render/ivory_render" --scene="$d/scene.json" --out="$d/ivory_$seed" --spp=32 \
    --seed="$seed" --threads=2 2> /dev/null > /dev/null
  (cd "$d/cycles" && blender -b --factory-startup --python scene_cycles.py -- --spp=32 \
    --seed="$((seed + 100))" --threads=2 --out="$d/cycles_$seed" > "$d/cycles_$seed.log" 2>&1) ||
    { cat "$d/cycles_$seed.log" >&2; exit 1; }
done
status=0
for image in front_key front_back; do
  a=$(ls "$d"/ivory_*/"$image".exr | paste -sd,)
  b=$(ls "$d"/cycles_*/"$image".exr | paste -sd,)
  echo "$image:"
  "$build/data/ivory_image_agreement" --a="$a" --b="$b" || status=1
done
exit $status
