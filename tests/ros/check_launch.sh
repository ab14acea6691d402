#!/usr/bin/env bash
# launch/demoseg_node.launch as a user runs it (issue 10, item 5): a package folder made of launch/package.xml
# and demoseg_node, a private rosmaster on 127.0.0.1 and a free port, then `roslaunch` with an argument
# override. Checks, through the master, that the node itself came up with the launch file's parameters (it
# writes every value it uses back, so ~keep_frame_buffers, which the launch file does not set, is there only
# if the node read its parameters) and advertises its topics; then Ctrl-C stops roslaunch and the node.
# The camera mount publisher (tf2_ros static_transform_publisher) is not packaged by Debian: publish_mount:=false.
# Usage: check_launch.sh DEMOSEG_NODE LAUNCH_DIR SCRATCH_DIR      exit 77: roslaunch or rosmaster missing
set -u
node=$1 launch_dir=$2 scratch=$3
for tool in roslaunch rosmaster python3; do
  command -v "$tool" >/dev/null || { echo "SKIPPED: $tool not found (apt-get install python3-roslaunch python3-rosmaster)"; exit 77; }
done
rm -rf "$scratch" && mkdir -p "$scratch/pkg/demoseg" "$scratch/log"
cp "$launch_dir/package.xml" "$scratch/pkg/demoseg/"
ln -s "$node" "$scratch/pkg/demoseg/demoseg_node"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port ROS_IP=127.0.0.1 ROS_LOG_DIR=$scratch/log ROS_HOME=$scratch/log
export ROS_PACKAGE_PATH=$scratch/pkg
unset ROS_HOSTNAME
master_pid= launch_pid=
# Nothing outlives the test (ctest's time limit included: it kills this script, the trap still runs on TERM).
cleanup() {
  [ -n "$launch_pid" ] && kill -KILL "$launch_pid" 2>/dev/null
  pkill -KILL -f "$scratch/pkg/demoseg/demoseg_node" 2>/dev/null
  [ -n "$master_pid" ] && kill -KILL "$master_pid" 2>/dev/null
}
trap cleanup EXIT
trap "exit 1" TERM INT
fail() { echo "check_launch: FAILED: $*"; echo "--- roslaunch output:"; cat "$scratch/roslaunch.log" 2>/dev/null; exit 1; }

rosmaster --core -p "$port" >"$scratch/log/rosmaster.log" 2>&1 &
master_pid=$!
roslaunch "$launch_dir/demoseg_node.launch" publish_mount:=false variant:=odom-naive >"$scratch/roslaunch.log" 2>&1 &
launch_pid=$!

# Up to 30 s for the node: its parameters written back and its topics advertised.
python3 - "$port" <<'PY' || fail "the node did not come up with the launch file's parameters"
import sys, time, xmlrpc.client
m = xmlrpc.client.ServerProxy("http://127.0.0.1:%s" % sys.argv[1])
want = {"/demoseg_node/variant": "odom-naive",            # the argument override
        "/demoseg_node/seed": 42,
        "/demoseg_node/min_overlap_fraction": 0.25,       # a PropagatorParams field the launch file sets
        "/demoseg_node/designation/enabled": True,
        "/demoseg_node/keep_frame_buffers": True}         # written back by the node only
topics = ["/demoseg/labels", "/demoseg/markers", "/demoseg/status", "/demoseg/progress", "/demoseg/designation"]
deadline, got, missing = time.time() + 30, {}, topics
while time.time() < deadline:
    try:
        got = {k: m.getParam("/check_launch", k)[2] for k in want}
        state = m.getSystemState("/check_launch")[2]
        published = {t for t, nodes in state[0] if "/demoseg_node" in nodes}
        missing = [t for t in topics if t not in published]
        if all(got[k] == v for k, v in want.items()) and not missing:
            print("check_launch: node up: %s; topics %s" % (got, topics))
            sys.exit(0)
    except (ConnectionError, OSError):
        pass
    time.sleep(0.5)
print("check_launch: parameters %s (want %s), topics missing %s" % (got, want, missing))
sys.exit(1)
PY

# Ctrl-C: roslaunch stops the node and exits.
kill -INT "$launch_pid"
for _ in $(seq 1 40); do kill -0 "$launch_pid" 2>/dev/null || break; sleep 0.25; done
kill -0 "$launch_pid" 2>/dev/null && fail "roslaunch still runs 10 s after SIGINT"
launch_pid=
pgrep -f "$scratch/pkg/demoseg/demoseg_node" >/dev/null && fail "demoseg_node outlived roslaunch"
echo "check_launch: ok"
