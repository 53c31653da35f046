#!/usr/bin/env bash
# Installs every Debian 12 package that ivory's build, tests and benchmarks need.
# Idempotent and non-interactive: only missing packages are installed.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libgoogle-glog-dev libgflags-dev
  libembree-dev libtbb-dev
  libopenimageio-dev
  libassimp-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  clang-14 libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer and clang's sanitizer runtimes
  blender  # Cycles: tests/blender_render_test.sh (the export) and bench/cycles_compare.sh
  libcairo2-dev  # solver/convergence_plot: PNG and SVG plots with real fonts
  libopencv-core-dev  # prepare/camera_import: cv::FileStorage reads OpenCV calibration files
  fonts-dejavu-core  # the fonts Cairo and OpenImageIO's render_text draw with
  chromium  # tests/report_browser_test.sh: report.html loaded in a real browser
  libopenmpi-dev openmpi-bin  # solver/distributed: mpirun -np N ivory_solve (tests/mpi_solve_test.sh)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
