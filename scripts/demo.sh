#!/usr/bin/env bash
# The main job, end to end, in under 10 minutes on 2 cores after the build (598 s measured):
# synthesise a capture with known ground truth (one incisor, 3 cameras x 8 lights, 128x96), fit it
# with ivory_solve's default optimiser (Gauss–Newton) from a start with half the extinction and
# half 1 - albedo, holding out two lights, check that the extinctions and albedos ended closer to
# the truth than they started (and say so), write report.html, and render the fit with ivory and,
# when Blender is installed, with Cycles. Output in ${DEMO_DIR:-demo-out}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh > /dev/null
build_dir=${BUILD_DIR:-build}
out=${DEMO_DIR:-demo-out}
iterations=${DEMO_ITERATIONS:-18}
mkdir -p "$out"
start_time=$(date +%s)

# ---- 1. The capture. seed 3 is the demo's since it used Adam; it was not chosen by the fit (the
# fit's settings were chosen on it, 2026-12-17; seed 5 was the check they were not tuned to it).
if [ ! -f "$out/capture/truth.json" ]; then
  echo "demo: synthesising the capture (24 photos, 128x96, 64 spp) ..."
  "$build_dir/data/ivory_synth" --out="$out/capture" --teeth=1 --cameras=3 --lights=8 \
    --width=128 --height=96 --spp=64 --seed="${DEMO_SEED:-3}" \
    --start_offset="${DEMO_START_OFFSET:--0.5}"
fi

# ---- 2. The fit: enamel and dentin extinction and albedo and the surface absorption (the truth
# has a stain layer the start lacks), at half resolution; lights L06 and L07 of every camera are
# never seen by the fit (held-out loss every 4 iterations). The comparison images are 64x48
# fits shown 4x (256 px per panel). The Gauss–Newton matrix at the solver's default 64 spp (at 16
# its σt entries are noise and σt stays far off) and the step test without the render's own
# variance (which is larger at the truth than at a too-absorbing fit): README, "demo".
echo "demo: fitting ($iterations Gauss-Newton iterations) ..."
"$build_dir/solver/ivory_solve" --scene="$out/capture/scene.json" --out="$out/fit" \
  --iterations="$iterations" --downsample=2 --fit=enamel,dentin,surface \
  --holdout=light:L06,light:L07 --holdout_every=4 --gn_step_test_variance_free \
  --report_standard_errors |
  tee "$out/fit.txt"

# ---- 3. Did the fit move towards the truth? The per-group table on stdout has each group's
# median error at the start and at the end.
verdict=0
echo
echo "demo: median error per group against the truth (relative; start -> end):"
for group in enamel.sigma_t enamel.albedo dentin.sigma_t dentin.albedo; do
  line=$(awk -v g="$group" '$1 == g && NF == 5 {print $3, $4}' "$out/fit.txt")
  if [ -z "$line" ]; then
    echo "  $group: not in the fit report" >&2
    verdict=1
    continue
  fi
  read -r start end <<< "$line"
  if awk -v s="$start" -v e="$end" 'BEGIN {exit !(e < s)}'; then
    echo "  $group: $start -> $end  closer to the truth"
  else
    echo "  $group: $start -> $end  NOT closer to the truth"
    verdict=1
  fi
done
# How well the photos determine each group at the fitted values (solver/parameter_covariance.h,
# written by --report_standard_errors): an error smaller than a few standard errors is as close
# as this capture can tell, and a group the photos do not identify can only move by chance (the
# identified groups' errors hold the unidentified ones at their values, so they are a floor).
if command -v python3 > /dev/null && [ -f "$out/fit/standard_errors.json" ]; then
  echo "demo: what the photos determine at the fitted values (fit/standard_errors.json):"
  python3 - "$out/fit/standard_errors.json" <<'PY'
import json, statistics, sys
groups = {}
for p in json.load(open(sys.argv[1]))["parameters"]:
    name = p["parameter"].split("].", 1)[1].split("[")[0]  # e.g. enamel.albedo
    groups.setdefault(name, []).append(p)
for name, ps in groups.items():
    known = [p["relative_error"] for p in ps if p["identified"]]
    unknown = len(ps) - len(known)
    line = f"  {name}: "
    if known:
        line += f"median relative standard error {statistics.median(known):.4f}"
        line += f" over {len(known)} identified scalar(s)"
    if unknown:
        line += ("; " if known else "") + f"{unknown} scalar(s) not identified by these photos"
    top = max(ps, key=lambda p: abs(p["correlation"]))
    line += f"; strongest correlation {top['correlation']:+.2f} with"
    line += f" {top['most_correlated'].split('].', 1)[1]}"
    print(line)
PY
fi
if [ "$verdict" -eq 0 ]; then
  echo "demo: every extinction and albedo group ended closer to the truth than it started"
else
  echo "demo: some groups did not end closer to the truth (see above and $out/fit/report.html)"
fi

# ---- 4. The fit re-rendered under a held-out light, with highlights, by ivory and by Cycles.
"$build_dir/render/ivory_render" --scene="$out/fit/fit.json" --out="$out/renders" \
  --images=center:L07 --spp=256 --beauty 2> /dev/null
echo "demo: ivory's render of the fit: $out/renders/center_L07.png"
if command -v blender > /dev/null; then
  "$build_dir/data/ivory_export" --scene="$out/fit/fit.json" --format=blender \
    --out="$out/blender" > /dev/null
  (cd "$out/blender" && blender -b --factory-startup --python scene_cycles.py -- --spp=256 \
    --images=center:L07 --out=renders --save_blend=fit.blend > cycles.log 2>&1) &&
    echo "demo: Cycles' render of the fit: $out/blender/renders/center_L07.exr (scene:" \
      "$out/blender/fit.blend)" ||
    echo "demo: the Blender render failed, see $out/blender/cycles.log"
else
  echo "demo: Blender is not installed (scripts/install-deps.sh installs it): no Cycles render"
fi
echo "demo: done in $(( $(date +%s) - start_time )) s; open $out/fit/report.html"
exit "$verdict"
