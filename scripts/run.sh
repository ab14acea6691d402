#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to the main job on the bundled data: installs the
# dependencies, builds Release, and reproduces the paper's Table 1 and Fig. 9 on data/mockup30, then the same
# run on a simulated excavated wall (where the paper's RANSAC ground truth fails). Reports land in
# build/report/. Ends with one summary line.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
bash "$here/scripts/install-deps.sh"
bash "$here/scripts/build.sh" release
tool="$here/build/release/demoseg"
out="$here/build/report"
"$tool" --version
"$tool" bench "$here/data/mockup30" --report "$out/mockup30"
"$tool" simulate --scenario excavation --frames 12 --seed 1 --out "$out/excavation-data" --overwrite --quiet
"$tool" bench "$out/excavation-data" --variant odom-refined --variant odom-naive-nofeedback --report "$out/excavation"
echo "demoseg main job: Table 1 + Fig. 9 on mockup30 and excavation in $(( $(date +%s) - start )) s; reports in $out"
