#!/usr/bin/env bash
# A synthetic capture prepared as a real one (issue 18): ivory_synth renders a capture with
# known truth; ivory_real_capture writes it out as a rig would give it (8-bit sRGB JPEG photos
# with an exposure and white-balance error, a constant black level, a black frame, a colour-chart
# CSV, one OpenCV calibration YAML per camera, the lights, the user's masks, the tooth as the
# tooth import writes it); ivory_prepare imports the cameras, prepares the photos (black frame,
# colour chart, saturation) and assembles scene.json; ivory_real_capture compares the prepared
# linear photos with the synth's own; ivory_solve fits from the literature start and prints
# its errors against the truth (truth.json beside the assembled scene). The light intensities
# are the synth's (the sphere-photo light calibration is tested on its own in
# light_calibration_test); the tooth entry is the synth's (its meshes and start parameters), so
# the fit's errors are those of the photos' preparation, not of a tooth import.
# Output in ${REAL_DIR:-real-capture-out}.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
synth_bin=${IVORY_SYNTH:-$build_dir/data/ivory_synth}
solve_bin=${IVORY_SOLVE:-$build_dir/solver/ivory_solve}
prepare_bin=$build_dir/prepare/ivory_prepare
real_bin=$build_dir/prepare/ivory_real_capture
out=${REAL_DIR:-real-capture-out}
iterations=${REAL_ITERATIONS:-4}
# The camera's errors: exposure, white-balance gains, dark level (8-bit code).
camera_errors="--exposure=0.8 --white_balance=1.12,1,0.86 --black_level=3"
rm -rf "$out/synth" "$out/real" "$out/fit" "$out/fit_synth"  # a fresh run, nothing else removed
mkdir -p "$out"
start_time=$(date +%s)

# ---- 1. The synthetic capture.
"$synth_bin" --out="$out/synth" --teeth=1 --cameras=3 --lights=8 --width=128 --height=96 \
  --spp=32 --seed=7 2> "$out/synth.log"

# ---- 2. Written out as a real rig gives it.
"$real_bin" --synth="$out/synth/scene.json" --out="$out/real" $camera_errors --format=jpg

# ---- 3. Cameras from the OpenCV calibrations.
calibrations=$(ls "$out"/real/calibration/*.yml | paste -sd, -)
"$prepare_bin" --opencv_calibration="$calibrations" --out="$out/real/prepared"

# ---- 4. Photos: black frame, colour chart, saturation -> CAMERA_LIGHT_linear.exr, _valid.png.
photos=$(ls "$out"/real/photos/*.jpg | paste -sd, -)
"$prepare_bin" --photos="$photos" --black_frame="$out/real/black_frame.jpg" \
  --color_chart="$out/real/color_chart.csv" --out="$out/real/prepared/photos" 2>&1 |
  grep -v "saturated pixels" || true
test -f "$out/real/prepared/photos/center_L00_linear.exr"

# ---- 5. The scene: cameras, lights, the tooth and backdrop, photos matched by name, each
# photo's mask the AND of its camera's mask and its valid (unsaturated) pixels.
"$prepare_bin" --assemble --cameras="$out/real/prepared/cameras.json" \
  --lights="$out/real/lights.json" --teeth="$out/real/tooth.json" \
  --diffuse="$out/real/backdrop.json" --photos="$out/real/prepared/photos/*_linear.exr" \
  --masks="$out/real/masks/*.png,$out/real/prepared/photos/*_valid.png" --out="$out/real"

# ---- 6. How close the prepared photos are to the synth's own.
"$real_bin" --compare_synth="$out/synth/scene.json" --compare_prepared="$out/real/scene.json" \
  $camera_errors |
  tee "$out/agreement.txt" | tail -1

# ---- 7. The fit (truth.json beside the scene: the per-group table against the truth).
"$solve_bin" --scene="$out/real/scene.json" --out="$out/fit" --iterations="$iterations" \
  --downsample=2 --fit=enamel,dentin,surface --hessian_spp=16 | tee "$out/fit.txt"
# ---- 8. Optional (REAL_BASELINE=1): the same fit on the synth's own linear photos, to tell the
# preparation's share of the errors from the fit's own.
if [ "${REAL_BASELINE:-0}" = 1 ]; then
  "$solve_bin" --scene="$out/synth/scene.json" --out="$out/fit_synth" \
    --iterations="$iterations" --downsample=2 --fit=enamel,dentin,surface --hessian_spp=16 |
    tee "$out/fit_synth.txt"
fi
echo "real_capture_demo: done in $(( $(date +%s) - start_time )) s"
