#!/usr/bin/env bash
# The fuzz build (docs/fuzzing.md): configures build/fuzz with clang and -DDEMOSEG_BUILD_FUZZERS=ON (a tree of
# only the libFuzzer targets and the reader sources they compile), builds it and runs `ctest -L fuzz`: each
# target for a fixed number of inputs from seed 1 and the committed seeds, the same run on every machine
# (DEMOSEG_FUZZ_RUNS=0: DEMOSEG_FUZZ_SECONDS (60) seconds each instead). The same clang tree holds the
# ThreadSanitizer tests of the OpenMP stages (tests/tsan, label tsan), which run with them. Ends with one
# summary line. Needs clang and libomp-dev (Debian's 14); scripts/install-deps.sh installs them.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
seconds=${DEMOSEG_FUZZ_SECONDS:-60}
runs=${DEMOSEG_FUZZ_RUNS:-1}
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang)" >&2; exit 2; }
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
CC=clang CXX=clang++ cmake -S "$here" -B "$here/build/fuzz" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DDEMOSEG_BUILD_FUZZERS=ON -DDEMOSEG_FUZZ_SECONDS="$seconds" -DDEMOSEG_FUZZ_RUNS="$runs" -Wno-dev >/dev/null
cmake --build "$here/build/fuzz" --parallel "${DEMOSEG_JOBS:-$(nproc)}"
built=$(date +%s)
cd "$here/build/fuzz"
set +e
ctest -L '^(fuzz|tsan)$' --output-on-failure --parallel "${DEMOSEG_FUZZ_JOBS:-2}" 2>&1 | tee ctest-fuzz.log
rc=${PIPESTATUS[0]}
set -e
summary=$(grep -E "tests passed" ctest-fuzz.log | tail -n 1)
budget=$([ "$runs" = 0 ] && echo "${seconds} s a target" || echo "fixed inputs from seed 1")
echo "demoseg fuzz: ${summary:-no tests ran}, ${budget}; build $(( built - start )) s, $(( $(date +%s) - start )) s in all"
exit "$rc"
