#!/usr/bin/env bash
# Times bfuse beside the peers a user would pick instead, in the same run, on one core:
#   ray casting  — range_libc (PyPI binding pyrangelibc-danieldugas: ray marching, CDDT, pruned CDDT)
#   simulator    — irsim-x (C++-accelerated IR-SIM) and ir-sim (pure Python), 180-beam lidar, office
#   filter       — the paper's particle filter in numpy, vectorised over particles
# Usage: bash tools/peers/run.sh [--rounds N] [--only raycast,step,filter]
# Environment: PEERS_CPU (default 1) the core everything is pinned to; PEERS_DIR (default
# target/peers) where the virtual environments live. See docs/bench.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
dir="${PEERS_DIR:-$PWD/target/peers}"
cpu="${PEERS_CPU:-1}"
mkdir -p "$dir"

venv() { # venv NAME PACKAGES… — a virtual environment with these packages, made once
  local name="$1"; shift
  if [ ! -x "$dir/$name/bin/python" ] || [ ! -e "$dir/$name/.ready" ]; then
    echo "== installing $* into $dir/$name" >&2
    python3 -m venv "$dir/$name"
    "$dir/$name/bin/pip" install -q --disable-pip-version-check "$@" >&2
    touch "$dir/$name/.ready"
  fi
}
# range_libc's Cython wrapper predates Cython 3: build it against Cython 0.29, without
# build isolation so that pip uses that one.
if [ ! -e "$dir/numpy/.ready" ]; then
  venv numpy numpy pillow "cython<3" setuptools wheel
  rm "$dir/numpy/.ready"
  "$dir/numpy/bin/pip" install -q --disable-pip-version-check --no-build-isolation \
    pyrangelibc-danieldugas >&2
  touch "$dir/numpy/.ready"
fi
# Both IR-SIMs install the module `irsim`: one environment each.
venv irsim ir-sim
venv irsim-x irsim-x

echo "== building bfuse (release)" >&2
cargo build --release --locked -p bfuse >&2
office="$dir/office"
target/release/bfuse world export office -o "$office" >/dev/null

export MPLBACKEND=Agg
exec taskset -c "$cpu" "$dir/numpy/bin/python" tools/peers/compare.py \
  target/release/bfuse "$office/office.pgm" \
  --python "$dir/numpy/bin/python" --irsim "$dir/irsim/bin/python" --irsim-x "$dir/irsim-x/bin/python" "$@"
