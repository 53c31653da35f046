#!/usr/bin/env bash
# A tooth imported by ivory_prepare, fitted end to end (issue 17): ivory_synth makes a capture
# with known truth; the tooth's outer surface alone (its dentin thrown away) goes through
# `ivory_prepare --outer_scan` — a closed whole-tooth surface, as a micro-CT outer surface gives
# it — which aligns the incisor template, carries its dentin in with the clearance, builds the
# three modes and starts the media at the literature values of the type (--into replaces the
# capture's tooth); ivory_solve then fits the media with the default optimiser, two lights held
# out, and reports against the truth (the capture's media; the imported meshes and weights 0,
# since the synth's weights belong to the synth's modes). Output in ${IMPORT_DIR:-import-out}.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
out=${IMPORT_DIR:-import-out}
iterations=${IMPORT_ITERATIONS:-20}
mkdir -p "$out"
start_time=$(date +%s)

# ---- 1. The capture (the demo's rig, seed 5: not the demo's seed 3, nothing tuned on it).
if [ ! -f "$out/capture/truth.json" ]; then
  "$build_dir/data/ivory_synth" --out="$out/capture" --teeth=1 --cameras=3 --lights=8 \
    --width=128 --height=96 --spp=64 --seed=5 2> /dev/null
fi

# ---- 2. The import: the outer surface only.
"$build_dir/prepare/ivory_prepare" --outer_scan="$out/capture/meshes/11_enamel.obj" \
  --tooth_type=incisor --name=11 --out="$out/imported" --into="$out/capture/scene.json"

# ---- 3. The truth beside the imported scene: the capture's media on the imported meshes.
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
truth = json.load(open(f"{out}/capture/truth.json"))
scene = json.load(open(f"{out}/imported/scene.json"))
tooth = dict(truth["teeth"][0])
for key in ("enamel_mesh", "dentin_mesh", "dentin_modes"):
    tooth[key] = scene["teeth"][0][key]
tooth["dentin_weights"] = [0.0, 0.0, 0.0]
scene["teeth"] = [tooth]
json.dump(scene, open(f"{out}/imported/truth.json", "w"), indent=1)
PY

# ---- 4. The fit (the demo's settings), from the literature media of the type.
"$build_dir/solver/ivory_solve" --scene="$out/imported/scene.json" --out="$out/fit" \
  --iterations="$iterations" --downsample=2 --fit=enamel,dentin,surface \
  --holdout=light:L06,light:L07 --holdout_every=4 --hessian_spp=16 | tee "$out/fit.txt"
echo "import_fit: done in $(( $(date +%s) - start_time )) s; open $out/fit/report.html"
