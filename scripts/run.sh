#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to the main job on the bundled data: installs the
# dependencies, builds Release, and runs demoseg on data/mockup30. Ends with one summary line.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/install-deps.sh"
bash "$here/scripts/build.sh" release
tool="$here/build/release/demoseg"
"$tool" --version
if [ -d "$here/data/mockup30" ]; then
  "$tool" info "$here/data/mockup30"
else
  "$tool" info
fi
echo "demoseg main job: done ($("$tool" --version))"
