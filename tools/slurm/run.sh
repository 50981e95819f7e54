#!/usr/bin/env bash
# The sweep on a real Slurm: installs Debian's slurm-wlm and munge, starts munged, slurmctld
# and slurmd on this machine (one node, localhost), submits the job script of
# docs/experiment.md (the block after its `slurm-job` marker, not a copy) as an array of 4
# shards of `bfuse sweep --quick`, merges them with `bfuse merge`, and checks the result
# against a single-process sweep: the same controllers' lines, and a byte-identical
# results.csv from `bfuse reproduce --quick`. Every daemon it starts is stopped on exit.
# The daemons live in a network namespace of their own with only loopback, so nothing they
# send can leave the machine.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$PWD"

if [ -z "${BFUSE_SLURM_INSIDE:-}" ]; then
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge (Debian)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
  fi
  # Debian's packages start their services where systemd runs; this test runs its own.
  for unit in slurmctld slurmd munge; do
    systemctl stop "$unit" 2>/dev/null || true
  done
  cargo build --release --locked -p bfuse
  exec unshare --net env BFUSE_SLURM_INSIDE=1 bash "$0" "$@"
fi

ip link set lo up
# Slurm asks getaddrinfo for configured addresses (AI_ADDRCONFIG), which ignores 127.0.0.1:
# one more address on the loopback device, still inside this namespace.
ip addr add 10.254.0.1/32 dev lo
work="$(mktemp -d /tmp/bfuse-slurm.XXXXXX)"
chmod 700 "$work"
pids=()
stop() {
  local status=$?
  for pid in "${pids[@]}"; do
    kill "$pid" 2>/dev/null || true
  done
  for pid in "${pids[@]}"; do
    wait "$pid" 2>/dev/null || true
  done
  if [ "$status" -ne 0 ]; then
    tail -n 20 "$work"/*.log 2>/dev/null || true
  fi
  rm -rf "$work"
  exit "$status"
}
trap stop EXIT

# munge: a key of its own, its socket in the work folder.
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
munged --foreground --force --key-file="$work/munge.key" --socket="$work/munge.sock" \
  --pid-file="$work/munged.pid" --seed-file="$work/munge.seed" --log-file="$work/munged.log" \
  2>>"$work/munged.log" &
pids+=($!)
for _ in $(seq 50); do [ -S "$work/munge.sock" ] && break; sleep 0.1; done

node="$(hostname -s)"
cpus="$(nproc)"
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=bfuse
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.sock
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=main Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF

echo "== starting slurmctld and slurmd ($node, $cpus CPUs, loopback only)"
slurmctld -D -i >>"$work/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -N "$node" >>"$work/slurmd.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -N -o '%T' 2>/dev/null | grep -q -E '^(idle|mixed|allocated)' && break
  sleep 0.2
done
sinfo -N

# The job script is the documentation's own block.
job="$work/sweep.sbatch"
awk '/<!-- slurm-job/ {take = 1; next} take && /^```sh/ {inside = 1; next}
     inside && /^```/ {exit} inside {print}' docs/experiment.md >"$job"
grep -q 'bfuse sweep' "$job" || { echo "no Slurm job script found in docs/experiment.md"; exit 1; }

run="$work/run"
mkdir -p "$run"
cd "$run"
export PATH="$root/target/release:$PATH"
echo "== submitting the documented job script: 4 shards of bfuse sweep --quick"
sbatch --wait --array=1-4 --export=ALL,BFUSE_SWEEP_FLAGS=--quick "$job"
cat shard-*.log
bfuse merge shards/1 shards/2 shards/3 shards/4 -o merged
echo "== the same sweep in one process"
bfuse sweep --quick -o single >/dev/null
if ! cmp <(sort merged/results.jsonl) <(sort single/results.jsonl); then
  echo "FAIL: the merged shards differ from the single-process sweep"
  exit 1
fi
for sweep in merged single; do
  mkdir -p "report-$sweep"
  cp -r "$sweep" "report-$sweep/results"
  bfuse reproduce --quick -o "report-$sweep" >/dev/null
done
cmp report-merged/results.csv report-single/results.csv
echo "slurm: $(wc -l <merged/results.jsonl) controllers from 4 array tasks; merged results and results.csv byte-identical to one process"
