#!/usr/bin/env bash
# libFuzzer (Debian's clang-14): builds fuzz/*_fuzzer.cc into ${FUZZ_BUILD_DIR:-build-fuzz} with
# the project compiled -fsanitize=fuzzer-no-link,address,undefined, seeds each target from a tiny
# ivory_synth capture and a two-iteration solve (needs the Release build of scripts/build.sh) plus
# fuzz/corpus/ (inputs that once failed among them), and runs each (or those named in
# $FUZZ_TARGETS) for ${FUZZ_SECONDS:-60} s. A crash, sanitizer report, leak or timeout fails the
# script; the input is kept in ${FUZZ_BUILD_DIR}/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${FUZZ_BUILD_DIR:-build-fuzz}
release_dir=${BUILD_DIR:-build}
seconds=${FUZZ_SECONDS:-60}
jobs=${JOBS:-$(nproc)}
read -r -a targets <<< "${FUZZ_TARGETS:-scene_fuzzer mesh_fuzzer solver_files_fuzzer}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DIVORY_FUZZ=ON \
  -DCMAKE_CXX_COMPILER=clang++-14 > /dev/null
cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"

# ---- Seed corpora.
seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
"$release_dir/data/ivory_synth" --out="$seeds/capture" --cameras=1 --lights=2 --width=16 \
  --height=12 --spp=2 --tooth_rings=12 --tooth_segments=12 > /dev/null 2>&1
"$release_dir/solver/ivory_solve" --scene="$seeds/capture/scene.json" --out="$seeds/fit" \
  --iterations=2 --spp=2 --hessian_spp=2 --compare=false --progress=false > /dev/null 2>&1
corpus="$build_dir/corpus"
rm -rf "$corpus"
mkdir -p "$corpus/scene_fuzzer" "$corpus/mesh_fuzzer" "$corpus/solver_files_fuzzer" \
  "$build_dir/artifacts"
cp "$seeds/capture/scene.json" "$seeds/capture/truth.json" "$seeds/fit/fit.json" \
  "$corpus/scene_fuzzer/"
cp fuzz/corpus/mesh/* "$corpus/mesh_fuzzer/"
cp fuzz/corpus/solver_files/* "$corpus/solver_files_fuzzer/"
for m in "$seeds"/capture/meshes/*.obj; do
  { printf '\x00'; cat "$m"; } > "$corpus/mesh_fuzzer/$(basename "$m" .obj)_obj"
done
{ printf '\x00'; cat "$seeds/fit/solver_state.json"; } > "$corpus/solver_files_fuzzer/state"
{ printf '\x01'; cat "$seeds/fit/convergence.csv"; } > "$corpus/solver_files_fuzzer/csv"

# ---- Runs.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan.supp:print_suppressions=0}
status=0
for t in "${targets[@]}"; do
  log="$build_dir/$t.log"
  if "$build_dir/fuzz/$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 \
      -print_final_stats=1 -artifact_prefix="$build_dir/artifacts/$t-" "$corpus/$t" \
      > "$log" 2>&1; then
    runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || true)
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 || true)
    echo "fuzz: $t: ${runs:-?} inputs in ${seconds} s, ${cov:-cov ?}, no crash"
  else
    echo "fuzz: $t FAILED (see $log; input in $build_dir/artifacts/):"
    tail -30 "$log"
    status=1
  fi
done
exit $status
