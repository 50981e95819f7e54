#!/usr/bin/env bash
# bfuse against the real ROS 1 (Debian's packages), as CI runs it:
#   1. `bfuse sim --ros1` publishes what stage_ros would, well-formed, at 10 Hz of ROS time
#      (checked by rospy and by `rostopic hz`);
#   2. a rospy script stands in for a person at the joystick while the real `rosbag record`
#      and `bfuse record` record;
#   3. `bfuse learn` learns from the .bag (and from bfuse's own recording);
#   4. `bfuse drive` drives the simulated robot with the learned controller: ≥ 20 m without a
#      stall; then the scan publisher is killed and drive must command zero within 0.5 s.
# Every process started here is stopped on exit.
set -euo pipefail
cd "$(dirname "$0")/../.."

if ! command -v roscore >/dev/null || ! /usr/bin/python3 -c 'import rospy, nav_msgs.msg, tf2_msgs.msg' 2>/dev/null; then
    echo "-- installing Debian's ROS 1"
    sudo=""; [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q ros-core python3-rospy python3-rosbag \
        ros-sensor-msgs ros-geometry-msgs python3-sensor-msgs python3-geometry-msgs \
        python3-nav-msgs python3-tf2-msgs >/dev/null
fi

cargo build --release --locked -p bfuse
bfuse="$PWD/target/release/bfuse"
here="$PWD/tools/ros"
# shellcheck source=tools/processes.sh
source "$PWD/tools/processes.sh"
# Waits up to $1 seconds for a command to succeed.
await() {
    local t="$1"; shift
    for _ in $(seq $((t * 10))); do "$@" >/dev/null 2>&1 && return 0; sleep 0.1; done
    fail "timed out waiting for: $*"
}

port="$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:$port/" ROS_HOSTNAME=127.0.0.1
export ROS_HOME="$out/ros" ROS_LOG_DIR="$out/ros/log"
roscore -p "$port" >"$out/roscore.log" 2>&1 & pids+=($!)
await 30 rosparam get /rosdistro
has_topic() { rostopic list 2>/dev/null | grep -qx "$1"; }

echo "-- 1. bfuse sim --ros1 stands in for Stage"
"$bfuse" sim --ros1 --world office --start south --rate 4 >"$out/sim-teach.log" 2>&1 & sim=$!; pids+=($sim)
await 20 has_topic /scan
/usr/bin/python3 "$here/monitor.py" topics 5 || fail "the simulator's topics"
hz="$(timeout 8 rostopic hz /scan 2>&1 | grep -m1 'average rate' | awk '{print $3}')" || true
/usr/bin/python3 -c "import sys; r=float('${hz:-0}'); sys.exit(0 if abs(r-10) < 1 else 1)" \
    || fail "rostopic hz /scan: ${hz:-nothing}"
echo "rostopic hz /scan: $hz Hz of ROS time"

echo "-- 2. a person (a rospy script) teaches; rosbag record and bfuse record listen"
rosbag record -O "$out/demo.bag" /scan /cmd_vel /odom /tf /tf_static /sonar >"$out/rosbag.log" 2>&1 & rosbag=$!; pids+=($rosbag)
"$bfuse" record -o "$out/demo.mcap" >"$out/record.log" 2>&1 & record=$!; pids+=($record)
await 20 has_topic /cmd_vel
/usr/bin/python3 "$here/teleop.py" 150 || fail "the teleop stand-in"
kill -INT "$rosbag" "$record"
wait "$record" || fail "bfuse record did not stop cleanly"
# rosbag's wrapper passes SIGINT on to its recorder, which closes the bag as demo.bag.
await 30 test -f "$out/demo.bag"
wait "$rosbag" 2>/dev/null || true
kill -TERM "$sim"; wait "$sim" || fail "bfuse sim --ros1 did not stop cleanly on SIGTERM"
tail -n 1 "$out/sim-teach.log"
tail -n 1 "$out/record.log"

echo "-- 3. bfuse learns from the .bag rosbag wrote, and from its own recording"
"$bfuse" trace info "$out/demo.bag" >"$out/bag-info.txt"; sed -n 1,4p "$out/bag-info.txt"
"$bfuse" learn "$out/demo.bag" -o "$out/learned.json" >"$out/learn.txt"; tail -n 2 "$out/learn.txt"
"$bfuse" trace info "$out/demo.mcap" >"$out/mcap-info.txt"
steps="$(grep -o '[0-9]* steps' "$out/mcap-info.txt" | sed -n 1p | awk '{print $1}')"
[ "${steps:-0}" -ge 1200 ] || fail "bfuse record kept ${steps:-no} steps of a 150 s demonstration"
echo "bfuse record: $steps steps"
"$bfuse" learn "$out/demo.mcap" -o "$out/learned-live.json" >/dev/null

echo "-- 4. bfuse drive drives the simulated robot with what was learned"
"$bfuse" sim --ros1 --world office --start south --rate 4 >"$out/sim-drive.log" 2>&1 & sim=$!; pids+=($sim)
await 20 has_topic /scan
/usr/bin/python3 "$here/monitor.py" commands "$out/commands.txt" >"$out/monitor.log" 2>&1 & pids+=($!)
"$bfuse" drive --controller "$out/learned.json" >"$out/drive.log" 2>&1 & drive=$!; pids+=($drive)
sleep 30  # 120 s of simulated time at 4× real time
kill -TERM "$sim"; wait "$sim" || fail "bfuse sim --ros1 did not stop cleanly"
sleep 1.5
kill -TERM "$drive"; wait "$drive" || fail "bfuse drive did not stop cleanly"
line="$(tail -n 1 "$out/sim-drive.log")"
echo "simulator: $line"
/usr/bin/python3 - "$line" <<'PY' || fail "the learned controller's drive"
import re, sys
m = re.search(r"([0-9.]+) m in ([0-9.]+) simulated s, ([0-9]+) stalls", sys.argv[1])
distance, stalls = float(m.group(1)), int(m.group(3))
assert distance >= 20 and stalls == 0, (distance, stalls)
PY
grep -q "no scan on /scan for 0.5 s: commanding zero" "$out/drive.log" || fail "no watchdog warning"
grep -q "laser mounted at (0.000, 0.000) m, yaw 0.0° (from /tf_static)" "$out/drive.log" || fail "the mounting was not read from /tf_static"
/usr/bin/python3 - "$out/commands.txt" <<'PY' || fail "the watchdog"
import sys
scans, commands = [], []
for line in open(sys.argv[1]):
    f = line.split()
    (scans if f[0] == "scan" else commands).append([float(x) for x in f[1:]])
last_scan = scans[-1][0]
zero = next(t for t, v, w in commands if t > last_scan and v == 0 and w == 0)
moving = [c for c in commands if c[0] < last_scan and c[1] > 0.05]
delay = zero - last_scan
print("watchdog: %d commands while driving; zero %.3f s after the last scan" % (len(moving), delay))
assert moving and delay <= 0.55, delay
PY
tail -n 1 "$out/drive.log"
echo "ros1: passed"
