#!/usr/bin/env bash
# The README's test command: install dependencies, build (Release), run every test; then the
# unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer (scripts/sanitize.sh) and
# each libFuzzer target for ${FUZZ_SECONDS:-60} s (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build_dir=${BUILD_DIR:-build}
ctest --test-dir "$build_dir" --output-on-failure -j "${JOBS:-$(nproc)}"
scripts/sanitize.sh
scripts/fuzz.sh
