#!/usr/bin/env bash
# Configures and builds demoseg (Release by default) into build/<preset>. Used by run.sh and test.sh.
# Usage: scripts/build.sh [release|asan|debug]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-release}
case "$preset" in
  release) args=(-DCMAKE_BUILD_TYPE=Release) ;;
  debug) args=(-DCMAKE_BUILD_TYPE=Debug) ;;
  asan) args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMOSEG_SANITIZE=ON) ;;
  *) echo "build.sh: unknown preset '$preset' (release, debug, asan)" >&2; exit 2 ;;
esac
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
jobs=${DEMOSEG_JOBS:-$(nproc)}
cmake -S "$here" -B "$here/build/$preset" "${gen[@]}" "${args[@]}" -Wno-dev >/dev/null
cmake --build "$here/build/$preset" --parallel "$jobs"
