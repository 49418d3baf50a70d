#!/bin/bash
# Stands up a one-node Slurm cluster on this Debian machine (slurm-wlm and munge from apt;
# slurmctld and slurmd on the loopback address only), runs a sharded granular run through it
# end to end (submit.sh: a job array of shards and a dependent merge), checks the merged file
# against the same run done without Slurm (inspect --json points, bit for bit), and stops the
# daemons it started.
#
#   scripts/slurm/local_cluster.sh [SHARDS]      (default 3; needs root for apt and munge)
#
# Everything the cluster writes (config, state, logs, the run) goes to a temporary directory,
# printed at the start; the daemons are stopped by their pid files on exit.
set -euo pipefail
shards="${1:-3}"
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
bin="${GRANULAR_BIN:-$repo/target/release}"
for b in granular granular-worker; do
    [ -x "$bin/$b" ] || { echo "build first: cargo build --release --workspace --bins" >&2; exit 1; }
done
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge (apt)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null
fi
work="$(mktemp -d /tmp/granular-slurm.XXXXXX)"
chmod 755 "$work"
echo "== cluster directory $work"
host="$(hostname -s)"
cpus="$(nproc)"
mkdir -p "$work/state" "$work/spool" "$work/log" "$work/munge" "$work/run"

# munge: a key of our own, its socket in our directory (loopback only: a Unix socket)
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$work/munge/munge.key"
munge_socket="$work/munge/munge.socket"
munged --force --key-file="$work/munge/munge.key" --socket="$munge_socket" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" \
    --seed-file="$work/munge/munge.seed"

cleanup() {
    for p in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
        [ -f "$p" ] || continue
        pid="$(cat "$p")"
        kill "$pid" 2>/dev/null || continue
        for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    done
}
trap cleanup EXIT

cat > "$work/slurm.conf" <<CONF
ClusterName=granular-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$munge_socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
echo "== waiting for the node"
for _ in $(seq 1 60); do
    state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
    [ "$state" = "idle" ] && break
    sleep 1
done
sinfo
[ "$state" = "idle" ] || { echo "node not idle: $state" >&2; tail -n 20 "$work"/log/*.log >&2; exit 1; }

args=(fractional --gamma 2/3,3/2 --realizations 3000 --bins 60 --t-max 1e6 --seed 42)
echo "== submitting $shards shards and the merge: granular run ${args[*]}"
GRANULAR_BIN="$bin" "$here/submit.sh" "$shards" "$work/run" -- "${args[@]}" | tee "$work/jobs"
merge_job="$(sed -n 's/.*merge: job \([0-9]*\).*/\1/p' "$work/jobs")"
for _ in $(seq 1 600); do
    squeue -h -j "$merge_job" 2>/dev/null | grep -q . || break
    sleep 1
done
echo "== queue drained; job log of the merge:"
cat "$work/run/granular-merge-$merge_job.out"
ls -l "$work/run"
echo "== the same run without Slurm, compared bit for bit"
"$bin/granular" run "${args[@]}" --workers 1 --quiet --out "$work/direct.mcap" >/dev/null
"$bin/granular" inspect "$work/run/run.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))' > "$work/merged.json"
"$bin/granular" inspect "$work/direct.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))' > "$work/direct.json"
if cmp -s "$work/merged.json" "$work/direct.json"; then
    echo "OK: the Slurm-merged run equals the direct run (inspect --json points identical)"
else
    echo "MISMATCH between $work/run/run.mcap and $work/direct.mcap" >&2
    exit 1
fi
