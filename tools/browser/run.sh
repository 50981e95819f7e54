#!/usr/bin/env bash
# The browser end-to-end test of `bfuse serve`: installs Debian's chromium and npm's
# playwright-core when missing, starts the server on a free loopback port, runs e2e.mjs and
# stops the server whatever happens.
set -euo pipefail
cd "$(dirname "$0")"
root="$(cd ../.. && pwd)"

if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ]; then apt-get update -q && apt-get install -y -q chromium; else sudo apt-get update -q && sudo apt-get install -y -q chromium; fi
fi
[ -d node_modules/playwright-core ] || npm install --no-audit --no-fund --silent

cargo build -q --release -p bfuse --manifest-path "$root/Cargo.toml"
work="$(mktemp -d)"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$root/target/release/bfuse" serve --bind "127.0.0.1:$port" --dir "$work/recordings" > "$work/serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; wait $server 2>/dev/null || true' EXIT
# Ready when it says where to go (bounded: 60 s).
for _ in $(seq 600); do grep -q "open http" "$work/serve.log" && break; sleep 0.1; done
grep -q "open http" "$work/serve.log" || { cat "$work/serve.log"; exit 1; }

# The first world's cells, the truth the drawn pixels are checked against.
"$root/target/release/bfuse" world export office -o "$work/maps" > /dev/null
mkdir -p "$root/target/e2e"
node e2e.mjs "http://127.0.0.1:$port/" "$work/recordings" "$root/target/e2e/screenshot.png" "$work/maps/office.pgm"
