# Sourced by the end-to-end checks that start peers (tools/ros, tools/ros2): a scratch folder
# `$out` for their logs, `pids` killed and the folder removed on exit, and `fail`, which
# prints every log's tail before it exits.
out="$(mktemp -d)"
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$out"
}
trap cleanup EXIT
fail() { echo "FAILED: $*"; for f in "$out"/*.log; do echo "== $f"; tail -n 20 "$f"; done; exit 1; }
