#!/usr/bin/env bash
# The main job, end to end: build, synthesise a capture with known ground truth (one incisor,
# 3 cameras x 14 lights), fit it with ivory_solve from the literature start, holding out five
# lights, and print recovered vs true parameters and the held-out error. About 5 minutes on
# 2 cores after the build. Output in ${DEMO_DIR:-demo-out}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build_dir=${BUILD_DIR:-build}
out=${DEMO_DIR:-demo-out}
mkdir -p "$out"

if [ ! -f "$out/capture/truth.json" ]; then
  "$build_dir/data/ivory_synth" --out="$out/capture" --teeth=1 --cameras=3 --lights=14 \
    --width=64 --height=48 --spp=64 --seed=3
fi
# Fit enamel, dentin and the surface layer at half resolution; lights L09..L13 of every camera
# are never seen by the fit (held-out error every 10 iterations).
"$build_dir/solver/ivory_solve" --scene="$out/capture/scene.json" --out="$out/fit" \
  --optimizer=adam --iterations=${DEMO_ITERATIONS:-150} --spp=8 --downsample=2 \
  --fit=enamel,dentin,surface --holdout=light:L09,light:L10,light:L11,light:L12,light:L13 \
  --holdout_every=10 --learning_rate=0.03 --lr_decay=0.985
# Render the fit from the centre camera under a held-out light, with highlights.
"$build_dir/render/ivory_render" --scene="$out/fit/fit.json" --out="$out/renders" \
  --images=center:L11 --spp=64 --beauty
echo "demo: see $out/fit/convergence.png, $out/fit/compare/*.png and $out/renders/"
