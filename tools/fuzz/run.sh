#!/usr/bin/env bash
# Runs every cargo-fuzz target for a fixed budget from the committed seeds (fuzz/seeds/<target>),
# two at a time (one per core). Installs what it needs: a nightly toolchain (rustup) and
# cargo-fuzz. A crash fails the step and leaves its input in fuzz/artifacts/<target>/.
#
#   bash tools/fuzz/run.sh                 # 30 s a target (CI)
#   FUZZ_SECONDS=600 bash tools/fuzz/run.sh  # a campaign: 10 minutes a target
#   FUZZ_TARGETS="trace ws_message" bash tools/fuzz/run.sh  # some targets only
#
# libFuzzer is seeded (-seed=1), so a CI run is the same search each time as far as the time
# budget allows. The corpus grown by a run goes to a scratch folder, not into the repository:
# the seeds stay small. Each target's last line (runs, coverage, corpus) is printed.
set -euo pipefail
cd "$(dirname "$0")/../../fuzz"
seconds="${FUZZ_SECONDS:-30}"
jobs="${FUZZ_JOBS:-2}"

if ! rustup run nightly rustc --version >/dev/null 2>&1; then
  rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  # Plain install: `--locked` can fail on this kind of machine's crates.io mirror (NOTES.md).
  cargo install cargo-fuzz
fi
cargo +nightly fuzz build -O
targets="${FUZZ_TARGETS:-$(cargo +nightly fuzz list)}"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

run_one() {
  local target=$1
  mkdir -p "$scratch/$target" "artifacts/$target"
  cp seeds/"$target"/* "$scratch/$target"/
  # -rss_limit_mb: a parser asked to allocate past 2 GB is a finding, not a machine to fill.
  if cargo +nightly fuzz run -O "$target" "$scratch/$target" -- \
      -max_total_time="$seconds" -seed=1 -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
      >"$scratch/$target.log" 2>&1; then
    echo "   $target: $(grep -E '^#[0-9]+' "$scratch/$target.log" | tail -1)"
    echo "   $target: $(grep -E 'stat::number_of_executed_units' "$scratch/$target.log")"
  else
    echo "   $target: FAILED (input in fuzz/artifacts/$target/)"
    tail -40 "$scratch/$target.log"
    return 1
  fi
}
export -f run_one
export seconds scratch

echo "   fuzzing $(echo "$targets" | wc -w) targets for $seconds s each, $jobs at a time ($(date -u +%FT%TZ))"
# shellcheck disable=SC2086
printf '%s\n' $targets | xargs -P "$jobs" -I{} bash -c 'run_one {}'
echo "   fuzzing done ($(date -u +%FT%TZ))"
