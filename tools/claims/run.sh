#!/usr/bin/env bash
# The README's findings come from docs/results/summary.json (a test checks the words); this
# reruns the full experiment and checks that the committed summary is what this code finds, so
# a figure in the README cannot outlive the code that made it. After a change that moves the
# figures: `bfuse reproduce -o report/`, copy report/summary.json to docs/results/, and paste
# the findings the failing test prints into the README.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --locked -p bfuse
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
./target/release/bfuse reproduce -o "$out/report"
if cmp -s "$out/report/summary.json" docs/results/summary.json; then
    echo "the committed summary is what this code finds"
else
    echo "docs/results/summary.json is stale: this code finds" >&2
    diff -u docs/results/summary.json "$out/report/summary.json" >&2 || true
    exit 1
fi
