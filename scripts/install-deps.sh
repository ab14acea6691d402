#!/usr/bin/env bash
# Installs demoseg's build and test dependencies from Debian 12 packages. Idempotent: packages already
# present are not touched and apt is not even updated. Works as root or through sudo.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libpcl-dev libflann-dev liboctomap-dev libcgal-dev libgmp-dev libmpfr-dev
  libopenmpi-dev            # PCL 1.13's config pulls VTK, whose VTK::mpi target needs MPI::MPI_C
  libpng-dev nlohmann-json3-dev libcli11-dev catch2
  libsndfile1-dev           # demoseg::hri: the acknowledgement tone as WAV (pkg-config sndfile)
  libompl-dev libode-dev    # demoseg::planning (OMPL 1.5; its CMake config links ODE by name)
  libfreenect-dev           # the optional Kinect adapter (DEMOSEG_WITH_KINECT); brings fakenect for its tests
  clang                     # the libFuzzer targets of the readers (scripts/fuzz.sh, docs/fuzzing.md)
  libomp-dev                # LLVM's OpenMP runtime and its TSan tool Archer: the ThreadSanitizer tests (tests/tsan)
  # --- ROS 1 (issue 10, docs/ros.md): demoseg::ros, demoseg_node, `demoseg export-rosbag` and their tests.
  # Debian 12's Noetic-era packages (roscpp 1.15), found through pkg-config (cmake/DemosegRos.cmake);
  # python3-rosmaster is the loopback master the node tests start, python3-roslaunch runs the launch file's
  # test. About 30 s to install here.
  libroscpp-dev libstd-msgs-dev libgeometry-msgs-dev libsensor-msgs-dev libnav-msgs-dev libvisualization-msgs-dev
  libtf2-ros-dev libtf2-msgs-dev librosbag-dev libpcl-conversions-dev python3-rosmaster
  python3-roslaunch
  python3-genmsg python3-gencpp  # demoseg::youbot generates brics_actuator's messages (not in Debian) with gencpp
  # --- `demoseg serve` (issue 8, docs/serve.md): the embedded HTTP server, npm for three.js, and the headless
  # browser its test renders the page in.
  libcpp-httplib-dev chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# three.js for the page of `demoseg serve`, and ws for its headless-browser test (tests/serve), from npm at the
# versions web/package-lock.json pins (npm is the only other registry we have); never fetched at build or run
# time.
web_deps() {
  local here; here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  if [ -f "$here/web/node_modules/three/build/three.module.js" ] && [ -f "$here/web/node_modules/ws/package.json" ] &&
     grep -q "\"version\": \"$(sed -n 's/.*"three": "\(.*\)".*/\1/p' "$here/web/package.json")\"" \
       "$here/web/node_modules/three/package.json"; then
    echo "install-deps: web/node_modules/three is installed"
    return 0
  fi
  if ! command -v npm >/dev/null 2>&1; then
    # Not fatal: everything else builds and tests; the serve test then skips and says why.
    echo "install-deps: warning: no npm here: web/node_modules/three not installed, \`demoseg serve\` has no page" >&2
    return 0
  fi
  echo "install-deps: npm ci in web/ (three.js)"
  (cd "$here/web" && npm ci --no-audit --no-fund --loglevel=error)
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  web_deps
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then sudo_cmd=(sudo); else
    echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
web_deps
echo "install-deps: done"
