#!/usr/bin/env bash
# Faults on the live link (issue 34, item 2; docs/reliability.md, "Faults on the live link"),
# for ROS 2 (Cyclone DDS peers, UDP) and ROS 1 (Debian's roscore, TCP), as CI runs it. In a
# network namespace of its own with only loopback (no packet leaves this machine), with
# faults on every packet of the middleware:
#   - 10% loss (nftables, input hook: a packet dropped on its way in, so the sender sees no
#     error, as on a radio link),
#   - 5% duplication (nftables `dup to 127.0.0.1`, output hook),
#   - 100 ± 30 ms delay, uniform and independent per packet, hence reordering (an iptables
#     NFQUEUE rule and tools/faults/delay.py: this kernel has no sch_netem, so `tc qdisc ...
#     netem` cannot be used),
# it checks, for each middleware:
#   1. `bfuse record` while a robot publishes: steps ≤ scans published, the gap report there
#      and in line with the loss;
#   2. `bfuse drive` against `bfuse sim`: it drives; the e-stop gets through (every command
#      while held is zero); the scan source killed: zero within 0.5 s of the last scan;
#   3. a new `bfuse sim` (the robot driver back): the same drive is matched and drives again.
# Every process started is stopped (tools/processes.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."

if [ "${BFUSE_FAULTS_NETNS:-}" != 1 ]; then
    # Outside the namespace: install and build first (the namespace has no network).
    sudo=""; [ "$(id -u)" = 0 ] || sudo=sudo
    if ! command -v nft >/dev/null || ! command -v iptables >/dev/null; then
        echo "-- installing nftables and iptables"
        $sudo apt-get update -q >/dev/null
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q nftables iptables >/dev/null
    fi
    if ! command -v roscore >/dev/null || ! /usr/bin/python3 -c 'import rospy, nav_msgs.msg, tf2_msgs.msg, std_msgs.msg' 2>/dev/null; then
        echo "-- installing Debian's ROS 1"
        $sudo apt-get update -q >/dev/null
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q ros-core python3-rospy python3-rosbag \
            ros-sensor-msgs ros-geometry-msgs python3-sensor-msgs python3-geometry-msgs \
            python3-nav-msgs python3-tf2-msgs python3-std-msgs >/dev/null
    fi
    cargo build --release --locked -p bfuse
    venv="$PWD/target/ros2-venv"
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    "$venv/bin/pip" install -q --disable-pip-version-check cyclonedds==11.0.1 mcap==1.6.0
    if [ "$(id -u)" = 0 ]; then ns=(unshare --net); else ns=(unshare --user --map-root-user --net); fi
    exec "${ns[@]}" env BFUSE_FAULTS_NETNS=1 BFUSE_ROS2_PYTHON="$venv/bin/python" bash "$0" "$@"
fi

# Inside: loopback only, with a multicast route so DDS discovery works on it.
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
if ip -o link show | grep -v ': lo:' | grep -q .; then
    echo "FAILED: the network namespace has an interface besides loopback"; exit 1
fi
python="$BFUSE_ROS2_PYTHON"
bfuse="$PWD/target/release/bfuse"
here="$PWD/tools/faults"
peer="$PWD/tools/ros2/peer.py"
monitor="$PWD/tools/ros/monitor.py"
# shellcheck source=tools/processes.sh
source "$PWD/tools/processes.sh"
now() { date +%s.%N; }

# Faults on every packet of protocol $1 (udp, tcp) on lo, until faults_off.
faults_on() {
    nft add table ip faults
    nft add chain ip faults out '{ type filter hook output priority -10; }'
    nft add chain ip faults in '{ type filter hook input priority 0; }'
    nft add rule ip faults in meta l4proto "$1" numgen random mod 100 \< 10 counter drop
    nft add rule ip faults out meta l4proto "$1" numgen random mod 100 \< 5 counter dup to 127.0.0.1
    iptables -A OUTPUT -o lo -p "$1" -j NFQUEUE --queue-num 0
    "$python" "$here/delay.py" 0 100 30 34 "$out/delay-$1.txt" >"$out/delay-$1.log" 2>&1 & delayer=$!; pids+=($delayer)
    sleep 0.3
    kill -0 "$delayer" || fail "the delayer did not start"
    echo "faults on $1: 10% loss, 5% duplication, 100 ± 30 ms delay (reordering)"
}
faults_off() {
    # The rule first: a queue without its reader drops what comes to it.
    iptables -D OUTPUT -o lo -p "$1" -j NFQUEUE --queue-num 0
    kill -TERM "$delayer"; wait "$delayer" || fail "the delayer"
    local dropped duplicated
    dropped="$(nft list chain ip faults in | grep -o 'packets [0-9]*' | awk '{print $2}')"
    duplicated="$(nft list chain ip faults out | grep -o 'packets [0-9]*' | awk '{print $2}')"
    nft delete table ip faults
    echo "faults on $1, injected: $dropped packets dropped, $duplicated duplicated; delayed: $(cat "$out/delay-$1.txt")"
}

# Drives `bfuse sim` ($1: --ros1 | --ros2) with `bfuse drive` under the faults, the e-stop held
# for 3 s by the watcher ($2...: its command, which takes OUT ESTOP_AT ESTOP_FOR): ROS 2's from
# 8 s after its start, ROS 1's from 4 s after it hears the robot driven (over TCP under these
# faults, ROS 1's nodes take 10 s and more to connect: every XML-RPC call is a new connection,
# and a lost SYN is sent again a second later). The scan source is killed 4 s after the
# release and started again 3 s later, and drive given up to 30 s to say the scans are
# back, then 5 s to drive; check.py checks.
drive_through_faults() {
    local flag="$1" v="${1#--}"; shift
    "$bfuse" sim "$flag" --world office --start south >"$out/sim1-$v.log" 2>&1 & sim=$!; pids+=($sim)
    sleep 2
    if [ "$flag" = --ros1 ]; then
        # The simulator sets /use_sim_time; drive's recording goes on the wall clock so that its
        # commands after the last scan land at the time they were sent (/clock stops with the
        # simulator). The watchdog runs on the wall clock either way.
        rosparam set /use_sim_time false
    fi
    local estop_at=8; [ "$flag" = --ros2 ] || estop_at=4
    "$@" "$out/watch-$v.txt" "$estop_at" 3 >"$out/watch-$v.log" 2>&1 & watch=$!; pids+=($watch)
    "$bfuse" drive "$flag" --controller examples/left-wall.json --record "$out/drive-$v.mcap" \
        >"$out/drive-$v.log" 2>&1 & drive=$!; pids+=($drive)
    if [ "$flag" = --ros2 ]; then
        sleep 15
    else
        # The monitor writes as it goes: wait for the e-stop's release.
        released() { awk '$1 == "estop" && $3 == 1 {on = 1} $1 == "estop" && $3 == 0 && on {r = 1} END {exit !r}' "$out/watch-$v.txt" 2>/dev/null; }
        for _ in $(seq 600); do released && break; sleep 0.1; done
        released || fail "the e-stop was not released within 60 s"
        sleep 4
    fi
    killed_at="$(now)"
    kill -KILL "$sim"; wait "$sim" 2>/dev/null || true
    sleep 3
    kill -0 "$drive" || fail "bfuse drive ended when the robot driver died"
    back() { grep -c "scans on /scan again: driving" "$out/drive-$v.log" || true; }
    local before; before="$(back)"
    returned_at="$(now)"
    "$bfuse" sim "$flag" --world office --start south >"$out/sim2-$v.log" 2>&1 & sim=$!; pids+=($sim)
    # Matched again: drive says the scans are back (ROS 1 under these faults can take 10 s).
    for _ in $(seq 300); do [ "$(back)" -gt "$before" ] && break; sleep 0.1; done
    echo "the robot driver back: drive said scans were back $(/usr/bin/python3 -c "import time; print('%.1f' % (time.time() - $returned_at))") s after its start"
    sleep 5
    kill -TERM "$drive"; wait "$drive" || fail "bfuse drive did not stop cleanly on SIGTERM"
    sleep 0.5
    kill -TERM "$watch"; wait "$watch" || true
    kill -TERM "$sim"; wait "$sim" || true
    "$python" "$here/check.py" drive "$out/watch-$v.txt" "$out/drive-$v.mcap" "$killed_at" "$returned_at" \
        "$out/drive-$v.log" || fail "drive under faults"
}

echo "== ROS 2: Cyclone DDS peers and bfuse over UDP"
export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo" multicast="true"/></Interfaces></General></Domain></CycloneDDS>'
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=0
unset ROS_MASTER_URI ROS_LOCALHOST_ONLY
faults_on udp

echo "-- 1. a Cyclone DDS robot publishes 30 s of scans; bfuse record --ros2 records"
"$bfuse" record --ros2 -o "$out/demo2.mcap" >"$out/record.log" 2>&1 & record=$!; pids+=($record)
"$python" "$peer" robot 30 >"$out/robot.txt" || fail "the robot"
sleep 1
kill -INT "$record"; wait "$record" || fail "bfuse record did not stop cleanly"
"$bfuse" trace info "$out/demo2.mcap" >"$out/info2.txt" || fail "trace info"
published="$(grep -o 'published [0-9]*' "$out/robot.txt" | awk '{print $2}')"
grep "^scans:" "$out/record.log"
"$python" "$here/check.py" record "$published" "$out/record.log" "$out/info2.txt" "$out/demo2.mcap" 1 || fail "record under faults"

echo "-- 2, 3. bfuse drive --ros2 drives bfuse sim --ros2: e-stop, watchdog, the driver back"
drive_through_faults --ros2 "$python" "$peer" watch
faults_off udp

echo "== ROS 1: Debian's roscore, rospy and bfuse over TCP"
unset CYCLONEDDS_URI ROS_AUTOMATIC_DISCOVERY_RANGE ROS_DOMAIN_ID
await() {
    local t="$1"; shift
    for _ in $(seq $((t * 10))); do "$@" >/dev/null 2>&1 && return 0; sleep 0.1; done
    fail "timed out waiting for: $*"
}
port=11411
export ROS_MASTER_URI="http://127.0.0.1:$port/" ROS_HOSTNAME=127.0.0.1
export ROS_HOME="$out/ros" ROS_LOG_DIR="$out/ros/log"
roscore -p "$port" >"$out/roscore.log" 2>&1 & pids+=($!)
await 30 rosparam get /rosdistro
faults_on tcp

echo "-- 1. bfuse sim --ros1 publishes 30 s of scans; a person (rospy) drives; bfuse record records"
"$bfuse" sim --ros1 --world office --start south --duration 30 >"$out/sim-record.log" 2>&1 & sim=$!; pids+=($sim)
has_topic() { rostopic list 2>/dev/null | grep -qx "$1"; }
await 30 has_topic /scan
# Started once the simulator has set /use_sim_time, as a recorder is started on a robot.
"$bfuse" record -o "$out/demo1.mcap" >"$out/record.log" 2>&1 & record=$!; pids+=($record)
/usr/bin/python3 "$PWD/tools/ros/teleop.py" 40 >"$out/teleop.log" 2>&1 & teleop=$!; pids+=($teleop)
wait "$sim" || fail "bfuse sim --ros1 --duration 30"
sleep 1
kill -TERM "$teleop"; wait "$teleop" 2>/dev/null || true
kill -INT "$record"; wait "$record" || fail "bfuse record did not stop cleanly"
"$bfuse" trace info "$out/demo1.mcap" >"$out/info1.txt" || fail "trace info"
grep "^scans:" "$out/record.log"
# 30 simulated seconds in steps of 0.1 s: a scan each.
"$python" "$here/check.py" record 300 "$out/record.log" "$out/info1.txt" "$out/demo1.mcap" 0 || fail "record under faults"

echo "-- 2, 3. bfuse drive drives bfuse sim --ros1: e-stop, watchdog, the driver back"
drive_through_faults --ros1 /usr/bin/python3 "$monitor" commands
faults_off tcp
echo "faults: passed"
