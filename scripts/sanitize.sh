#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer: builds everything but bench/ into
# ${SANITIZE_BUILD_DIR:-build-sanitize} with IVORY_SANITIZE=ON and runs the unit tests there,
# less the statistical tests whose thousands of renders would take most of an hour under the
# sanitizers (their code paths run in the other tests at lower spp): GradientStatisticsTest,
# RecoveryTest and StratifiedSamplingTest (192 renders, 2.3 min here; the stratified sampler
# itself runs in every render test, and PathSamplerTest checks it unit by unit). Any report
# fails the test that triggers it.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${SANITIZE_BUILD_DIR:-build-sanitize}
jobs=${JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DIVORY_SANITIZE=ON
cmake --build "$build_dir" -j "$jobs"
# Embree and TBB are not instrumented; their worker threads' thread-local caches outlive main,
# which LeakSanitizer reports as leaks of the library, not of ivory: suppressed by name.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" \
  -E "GradientStatisticsTest|RecoveryTest|StratifiedSamplingTest"
