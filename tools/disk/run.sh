#!/usr/bin/env bash
# A full disk (issue 34): `demo` (the recorder), `sweep` and `teach` write into a small tmpfs
# that fills. Each must stop with one error line naming the file, leave what it wrote readable
# (never a part of a file taken for the whole), and, once there is space, finish with the bytes
# of a run on a roomy disk.
#
# The tmpfs is mounted in a mount namespace of this script's own (`unshare -m` as root, else
# `unshare -rm`, a user namespace where mounting a tmpfs needs no root), so nothing outside
# sees it and it goes when the script ends. Needs target/release/bfuse (the tests build it).
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${1:-}" != inside ]; then
  # Where neither may mount a tmpfs (a container without the privilege, user namespaces
  # turned off), the check says so and is skipped: it cannot fail for the machine's sake.
  probe='d=$(mktemp -d) && mount -t tmpfs -o size=64k tmpfs "$d" && umount "$d"; r=$?; rmdir "$d"; exit $r'
  for how in -m -rm; do
    if unshare "$how" bash -c "$probe" 2>/dev/null; then
      exec unshare "$how" bash "$0" inside
    fi
  done
  echo "   SKIPPED: no mount namespace here may mount a tmpfs (unshare -m and unshare -rm both refused); the full-disk check did not run"
  exit 0
fi
bfuse="$PWD/target/release/bfuse"
roomy=$(mktemp -d)
full=$(mktemp -d)
trap 'umount "$full" 2>/dev/null || true; rm -rf "$roomy" "$full"' EXIT

fail() { echo "   FAILED: $*"; exit 1; }

# Runs bfuse into the full disk: it must exit 2 with one error line naming $1; the rest are
# bfuse's arguments.
stops_on_full_disk() {
  local file=$1; shift
  set +e
  "$bfuse" "$@" >"$roomy/out" 2>"$roomy/err"
  local code=$?
  set -e
  [ "$code" = 2 ] || fail "bfuse $* exited $code on a full disk: $(cat "$roomy/err")"
  grep -q panicked "$roomy/err" && fail "bfuse $* panicked: $(cat "$roomy/err")"
  [ "$(grep -c '^error:' "$roomy/err")" = 1 ] || fail "not one error line: $(cat "$roomy/err")"
  grep '^error:' "$roomy/err" | grep -qF "$file" || fail "the error does not name $file: $(cat "$roomy/err")"
  grep '^error:' "$roomy/err" | grep -q 'No space left on device' || fail "the error does not say the disk is full: $(cat "$roomy/err")"
  echo "   full disk: $(grep '^error:' "$roomy/err")"
}

space() { mount -o remount,size="$1" "$full"; }

mount -t tmpfs -o size=256k tmpfs "$full"

echo "   recording ($(date -u +%T))"
"$bfuse" demo --duration 300 -o "$roomy/demo.mcap" >/dev/null 2>&1
stops_on_full_disk "$full/demo.mcap" demo --duration 300 -o "$full/demo.mcap"
# What was written is read back, and said to end early: never taken for a whole recording.
"$bfuse" trace info "$full/demo.mcap" >"$roomy/info" 2>"$roomy/info-err" \
  || fail "the recording cut short is unreadable: $(cat "$roomy/info-err")"
grep -q 'ends early' "$roomy/info-err" || fail "the recording cut short is not said to end early"
head -c "$(stat -c %s "$full/demo.mcap")" "$roomy/demo.mcap" | cmp -s - "$full/demo.mcap" \
  || fail "the recording cut short is not the start of the whole"
echo "   cut short at $(stat -c %s "$full/demo.mcap") bytes, read back: $(grep -m1 -o '[0-9]* steps' "$roomy/info" || true)"
space 16m
"$bfuse" demo --duration 300 -o "$full/demo.mcap" >/dev/null 2>&1
cmp "$roomy/demo.mcap" "$full/demo.mcap" || fail "the recording made once there was space differs"
rm -f "$full/demo.mcap"

echo "   sweep ($(date -u +%T))"
sweep=(sweep --quick --shard 1/31 --threads 1)
"$bfuse" "${sweep[@]}" -o "$roomy/results" >/dev/null 2>&1
# Two pages: the description, and 4 kB of the 8 kB of results.
space 8k
stops_on_full_disk "$full/results/results.jsonl" "${sweep[@]}" -o "$full/results"
cmp -s "$roomy/results/sweep.json" "$full/results/sweep.json" || fail "sweep.json cut short"
head -c "$(stat -c %s "$full/results/results.jsonl")" "$roomy/results/results.jsonl" \
  | cmp -s - "$full/results/results.jsonl" || fail "results.jsonl is not the start of the whole"
echo "   $(grep -c '' "$full/results/results.jsonl") of 6 lines on the full disk (the last may be cut short)"
space 1m
"$bfuse" "${sweep[@]}" -o "$full/results" >"$roomy/out" 2>&1 || fail "the sweep did not resume: $(cat "$roomy/out")"
grep -o '[0-9]* controllers run now' "$roomy/out" | sed 's/^/   resumed: /'
cmp "$roomy/results/results.jsonl" "$full/results/results.jsonl" || fail "the resumed results differ"
rm -rf "$full/results"

echo "   teach ($(date -u +%T))"
teach=(teach --style left --direction cw --rounds 1)
"$bfuse" "${teach[@]}" -o "$roomy/taught" >/dev/null 2>&1
space 256k
stops_on_full_disk "$full/taught/demonstration.mcap" "${teach[@]}" -o "$full/taught"
# Every file left under its own name is whole: files are written beside and renamed.
for f in "$full"/taught/*; do
  [ -e "$f" ] || continue
  cmp -s "$f" "$roomy/taught/$(basename "$f")" || fail "$f is not whole"
done
echo "   left whole: $(ls "$full/taught" | tr '\n' ' ')"
space 64m
"$bfuse" "${teach[@]}" -o "$full/taught" >/dev/null 2>&1 || fail "teach did not run once there was space"
for f in "$roomy"/taught/*; do
  cmp "$f" "$full/taught/$(basename "$f")" || fail "$(basename "$f") differs once there was space"
done
echo "   full disk: all three stopped in one line, left readable files, and finished once there was space"
