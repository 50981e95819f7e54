#!/usr/bin/env bash
# Cross-checks bfuse's traces against implementations independent of bfuse (CI runs this):
#   1. traces bfuse writes (a demonstration, a recorded run) are decoded channel by channel
#      by mcap + mcap-ros2-support and by rosbags (decode_trace.py);
#   2. bags those tools write (MCAP zstd / lz4 / plain, a Humble .db3, ROS 1 .bag plain /
#      bz2 / lz4) are read by bfuse,
#      freshly generated (write_fixtures.py), not only the committed copies.
set -euo pipefail
cd "$(dirname "$0")/../.."

venv="${BFUSE_CROSSCHECK_VENV:-${TMPDIR:-/tmp}/bfuse-crosscheck-venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check \
    mcap==1.6.0 mcap-ros2-support==0.6.0 rosbags==0.11.9 numpy
py="$venv/bin/python"

cargo build --release --locked -p bfuse
bfuse=target/release/bfuse
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "-- bfuse writes, Python reads"
"$bfuse" demo --style left --direction cw --duration 60 --seed 1 -o "$out/left-cw.mcap" >/dev/null
"$py" tools/crosscheck/decode_trace.py "$out/left-cw.mcap" 600
"$bfuse" run --controller examples/left-then-right.json --start south --duration 30 --record "$out/run.mcap" >/dev/null
"$py" tools/crosscheck/decode_trace.py "$out/run.mcap" 300 1 >/dev/null
echo "run.mcap (a two-node controller): every channel decoded, one goal event"

echo "-- Python writes, bfuse reads"
"$py" tools/crosscheck/write_fixtures.py "$out/fixtures" >/dev/null
check() {
    local file="$1"; shift
    local info
    info="$("$bfuse" trace info "$out/fixtures/$file" "$@")"
    grep -q "duration: 5.9 s, 60 steps" <<<"$info" || { echo "$file: $info"; exit 1; }
    grep -q "mounted at (0.200, 0.000)" <<<"$info" || { echo "$file: $info"; exit 1; }
    echo "$file: 60 steps, mounting from /tf_static"
}
check corridor-zstd.mcap
check upside-down-lz4.mcap
check rosbags.mcap
check corridor.db3 --scan-topic /base_scan --cmd-topic /teleop/cmd_vel
check corridor.bag
check corridor-lz4.bag
check corridor-bz2.bag --scan-topic /base_scan --cmd-topic /teleop/cmd_vel
echo "-- cross-check passed"
