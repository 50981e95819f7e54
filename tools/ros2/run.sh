#!/usr/bin/env bash
# bfuse against an independent ROS 2 middleware, Cyclone DDS (PyPI cyclonedds: the DDS of
# rmw_cyclonedds_cpp), as CI runs it:
#   1. `bfuse sim --ros2` publishes what a ROS 2 robot would: a late-joining Cyclone reader
#      checks rates by stamps, frames, sizes, QoS, and gets the latched /tf_static and /map;
#   2. a Cyclone robot and person (peer.py robot) publish scans (best effort, then reliable),
#      odometry, tf and commands while `bfuse record --ros2` records; then `bfuse learn`;
#   3. `bfuse drive --ros2` drives `bfuse sim --ros2` and the peer sees the robot move; the
#      e-stop holds it at zero; SIGTERM ends with a zero;
#   4. the scan publisher is killed: drive commands zero within the watchdog (0.5 s).
# DDS discovery multicasts, so everything DDS runs inside a network namespace of its own
# with only loopback: no packet leaves this machine. Every process started is stopped.
set -euo pipefail
cd "$(dirname "$0")/../.."

if [ "${BFUSE_ROS2_NETNS:-}" != 1 ]; then
    # Outside the namespace: build and install first (the namespace has no network).
    cargo build --release --locked -p bfuse
    venv="$PWD/target/ros2-venv"
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    "$venv/bin/pip" install -q --disable-pip-version-check cyclonedds==11.0.1
    if [ "$(id -u)" = 0 ]; then ns=(unshare --net); else ns=(unshare --user --map-root-user --net); fi
    exec "${ns[@]}" env BFUSE_ROS2_NETNS=1 BFUSE_ROS2_PYTHON="$venv/bin/python" bash "$0" "$@"
fi

# Inside: loopback only, with a multicast route so discovery works on it.
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
if ip -o link show | grep -v ': lo:' | grep -q .; then
    echo "FAILED: the network namespace has an interface besides loopback"; exit 1
fi
export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo" multicast="true"/></Interfaces></General></Domain></CycloneDDS>'
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=0
unset ROS_MASTER_URI ROS_LOCALHOST_ONLY
python="$BFUSE_ROS2_PYTHON"
bfuse="$PWD/target/release/bfuse"
peer="$PWD/tools/ros2/peer.py"
# shellcheck source=tools/processes.sh
source "$PWD/tools/processes.sh"

echo "-- 1. bfuse sim --ros2: its topics, seen by a Cyclone DDS reader that joins late"
"$bfuse" sim --ros2 --world office --start south >"$out/sim-check.log" 2>&1 & sim=$!; pids+=($sim)
sleep 3
"$python" "$peer" check-sim || fail "the simulator's topics"
kill -TERM "$sim"; wait "$sim" || fail "bfuse sim --ros2 did not stop cleanly on SIGTERM"
tail -n 1 "$out/sim-check.log"

echo "-- 2. a Cyclone DDS robot and person teach; bfuse record --ros2 records; bfuse learn"
"$bfuse" record --ros2 -o "$out/demo.mcap" >"$out/record.log" 2>&1 & record=$!; pids+=($record)
"$python" "$peer" robot 60 | tee "$out/robot.txt" || fail "the robot and person"
sleep 0.5
kill -INT "$record"; wait "$record" || fail "bfuse record did not stop cleanly"
tail -n 2 "$out/record.log"
published="$(grep -o 'published [0-9]*' "$out/robot.txt" | awk '{print $2}')"
"$bfuse" trace info "$out/demo.mcap" >"$out/info.txt"
steps="$(grep -o '[0-9]* steps' "$out/info.txt" | sed -n 1p | awk '{print $1}')"
echo "bfuse record: $steps steps of $published scans published (half best effort, half reliable)"
[ "${steps:-0}" -ge $((published * 9 / 10)) ] || fail "bfuse record kept ${steps:-no} steps of $published scans"
"$bfuse" learn "$out/demo.mcap" -o "$out/learned.json" >"$out/learn.txt" || fail "bfuse learn"
tail -n 2 "$out/learn.txt"

echo "-- 3. bfuse drive --ros2 drives bfuse sim --ros2; e-stop; SIGTERM while moving"
"$bfuse" sim --ros2 --world office --start south --rate 2 >"$out/sim-drive.log" 2>&1 & sim=$!; pids+=($sim)
"$python" "$peer" watch "$out/watch-estop.txt" 8 3 & watch=$!; pids+=($watch)
"$bfuse" drive --ros2 --controller examples/left-wall.json >"$out/drive.log" 2>&1 & drive=$!; pids+=($drive)
sleep 18
kill -TERM "$drive"; wait "$drive" || fail "bfuse drive did not stop cleanly on SIGTERM"
sleep 0.5
kill -TERM "$watch"; wait "$watch" || true
grep -q "e-stop on: commanding zero" "$out/drive.log" || fail "drive did not report the e-stop"
grep -q "laser mounted at (0.000, 0.000) m, yaw 0.0° (from /tf_static)" "$out/drive.log" \
    || fail "the mounting was not read from /tf_static"
"$python" - "$out/watch-estop.txt" <<'PY' || fail "driving, the e-stop and SIGTERM"
import math, sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
cmds = [(float(r[1]), float(r[2]), float(r[3])) for r in rows if r[0] == "cmd"]
odom = [(float(r[2]), float(r[3])) for r in rows if r[0] == "odom"]
estop = [(float(r[1]), int(r[2])) for r in rows if r[0] == "estop"]
on = next(t for t, s in estop if s == 1)
off = next(t for t, s in estop if s == 0 and t > on)
moved = sum(math.dist(a, b) for a, b in zip(odom, odom[1:]))
print("robot moved %.1f m (odometry seen by the peer); %d commands" % (moved, len(cmds)))
assert moved > 5, moved
before = [c for c in cmds if c[0] < on and c[1] > 0.05]
held = [c for c in cmds if on + 0.25 < c[0] < off]
after = [c for c in cmds if c[0] > off + 1.5 and c[1] > 0.05]
print("e-stop: %d commands while held, all zero: %s; driving again after release: %d" %
      (len(held), all(c[1] == 0 and c[2] == 0 for c in held), len(after)))
assert before and held and all(c[1] == 0 and c[2] == 0 for c in held) and after
moving = [c for c in cmds[-10:-1] if c[1] > 0.05]
print("SIGTERM while moving (%d of the 9 commands before the last moved): last command %s" %
      (len(moving), cmds[-1][1:]))
assert moving and cmds[-1][1:] == (0.0, 0.0)
PY

echo "-- 4. the scans stop: drive commands zero within the watchdog"
"$python" "$peer" watch "$out/watch-kill.txt" 1e9 0 & watch=$!; pids+=($watch)
"$bfuse" drive --ros2 --controller examples/left-wall.json >"$out/drive-kill.log" 2>&1 & drive=$!; pids+=($drive)
sleep 8
kill -TERM "$sim"; wait "$sim" || fail "bfuse sim --ros2 did not stop cleanly"
tail -n 1 "$out/sim-drive.log"
sleep 1.5
kill -TERM "$drive"; wait "$drive" || fail "bfuse drive did not stop cleanly"
sleep 0.5
kill -TERM "$watch"; wait "$watch" || true
grep -q "no scan on /scan for 0.5 s: commanding zero" "$out/drive-kill.log" || fail "no watchdog warning"
"$python" - "$out/watch-kill.txt" <<'PY' || fail "the watchdog"
import sys
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
scans = [float(r[1]) for r in rows if r[0] == "scan"]
cmds = [(float(r[1]), float(r[2]), float(r[3])) for r in rows if r[0] == "cmd"]
last = scans[-1]
moving = [c for c in cmds if c[0] < last and c[1] > 0.05]
zero = next(t for t, v, w in cmds if t > last and v == 0 and w == 0)
print("watchdog: %d commands while driving; zero %.3f s after the last scan" % (len(moving), zero - last))
assert moving and zero - last <= 0.55, zero - last
PY
tail -n 1 "$out/drive-kill.log"
echo "ros2: passed"
