#!/usr/bin/env bash
# Load on `bfuse serve` (issue 34), shortened for CI: `bfuse bench serve` starts the server on
# a loopback port of its own and teleoperates every session at 10 Hz. A session refused or
# dropped under the limit fails the step; so does memory growing by more than 32 MB over the
# soak (sessions coming and going). The full figures (60 s a level, 1 to 100 sessions, a
# 10-minute soak) and their commands are in docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
bfuse=target/release/bfuse
# Each run stops by itself; `timeout` bounds it should a server or a client hang (exit 124).
timeout 180 "$bfuse" bench serve --sessions 1,10,50 --seconds 10 | sed 's/^/   /'
timeout 180 "$bfuse" bench serve --sessions 20 --churn --seconds 40 --sample 5 --rss-growth-limit 32 | sed 's/^/   /'
