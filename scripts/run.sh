#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to the main job: installs the dependencies, builds Release, runs
# the closed-loop demolition on the simulated mock-up (docs/autonomy.md), then reproduces the paper's Table 1
# and Fig. 9 on data/mockup30 and the same run on a simulated excavated wall (where the paper's RANSAC ground
# truth fails). Reports land in build/report/. Each part ends with a one-line summary.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
bash "$here/scripts/install-deps.sh"
bash "$here/scripts/build.sh" release
tool="$here/build/release/demoseg"
out="$here/build/report"
"$tool" --version
# The closed loop exits 4 when it stops before the task is done (status "lost"); that is a result to report,
# not a failure of this script.
demolish_rc=0
"$tool" demolish --scenario mockup --seed 1 --out "$out/demolish" || demolish_rc=$?
if [ "$demolish_rc" -ne 0 ] && [ "$demolish_rc" -ne 4 ]; then exit "$demolish_rc"; fi
"$tool" bench "$here/data/mockup30" --report "$out/mockup30"
"$tool" simulate --scenario excavation --frames 12 --seed 1 --out "$out/excavation-data" --overwrite --quiet
"$tool" bench "$out/excavation-data" --variant odom-refined --variant odom-naive-nofeedback --report "$out/excavation"
echo "demoseg main job: closed loop (exit $demolish_rc, $out/demolish/report.md), Table 1 + Fig. 9 on mockup30 and excavation in $(( $(date +%s) - start )) s; reports in $out"
