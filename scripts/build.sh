#!/usr/bin/env bash
# Configures and builds demoseg (Release by default) into build/<preset>. Used by run.sh and test.sh.
# Usage: scripts/build.sh [release|asan|debug]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-release}
case "$preset" in
  release) args=(-DCMAKE_BUILD_TYPE=Release) ;;
  debug) args=(-DCMAKE_BUILD_TYPE=Debug) ;;
  # -O1 -g1: a third of -O2 -g's compile time under ASan (70 -> 25 s for the heaviest file), line tables are
  # enough for the reports, and assertions stay on (no NDEBUG).
  asan) args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMOSEG_SANITIZE=ON "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1"
              "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1") ;;
  *) echo "build.sh: unknown preset '$preset' (release, debug, asan)" >&2; exit 2 ;;
esac
# The Kinect adapter is built (and its fakenect replay tests run) whenever libfreenect is installed, which
# install-deps.sh does; DEMOSEG_WITH_KINECT=OFF in the environment leaves it out.
kinect=${DEMOSEG_WITH_KINECT:-}
if [ -z "$kinect" ]; then pkg-config --exists libfreenect 2>/dev/null && kinect=ON || kinect=OFF; fi
args+=(-DDEMOSEG_WITH_KINECT="$kinect")
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
jobs=${DEMOSEG_JOBS:-$(nproc)}
cmake -S "$here" -B "$here/build/$preset" "${gen[@]}" "${args[@]}" -Wno-dev >/dev/null
cmake --build "$here/build/$preset" --parallel "$jobs"
