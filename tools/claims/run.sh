#!/usr/bin/env bash
# The README's findings come from docs/results/summary.json (the paper's protocol) and
# docs/results/summary-bfuse.json (`--method bfuse`, the recommended setting); a test checks
# the words. This reruns both full experiments and checks that the committed summaries are
# what this code finds, so a figure in the README cannot outlive the code that made it.
# After a change that moves the figures: `bfuse reproduce -o report/` (and
# `--method bfuse -o report-bfuse/`), copy each summary.json to docs/results/ (the second as
# summary-bfuse.json), and paste the findings the failing test prints into the README.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --locked -p bfuse
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
status=0
for method in paper bfuse; do
    committed=docs/results/summary.json
    [ "$method" = paper ] || committed="docs/results/summary-$method.json"
    ./target/release/bfuse reproduce --method "$method" -o "$out/$method"
    if cmp -s "$out/$method/summary.json" "$committed"; then
        echo "--method $method: the committed summary is what this code finds"
    else
        echo "$committed is stale: this code finds" >&2
        diff -u "$committed" "$out/$method/summary.json" >&2 || true
        status=1
    fi
done
exit "$status"
