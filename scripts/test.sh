#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a tested build: installs the dependencies, builds Release
# and runs the whole CTest/Catch2 suite. Ends with one summary line. DEMOSEG_PRESET=asan runs it under
# AddressSanitizer + UBSan instead.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
preset=${DEMOSEG_PRESET:-release}
start=$(date +%s)
bash "$here/scripts/install-deps.sh"
bash "$here/scripts/build.sh" "$preset"
cd "$here/build/$preset"
set +e
ctest --output-on-failure --parallel "${DEMOSEG_JOBS:-$(nproc)}" ${DEMOSEG_CTEST_ARGS:-} 2>&1 | tee ctest.log
rc=${PIPESTATUS[0]}
set -e
summary=$(grep -E "tests passed" ctest.log | tail -n 1)
echo "demoseg tests ($preset): ${summary:-no tests ran}, $(( $(date +%s) - start )) s in all"
exit "$rc"
