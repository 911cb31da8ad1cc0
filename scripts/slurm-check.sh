#!/usr/bin/env bash
# The guide's Slurm job-array recipe (docs/guide.md) on a real one-node Slurm cluster: installs Debian's
# slurm-wlm and munge when they are missing (root, apt), starts munged, slurmctld and slurmd
# with a throw-away configuration, submits a small sharded map as an array job, merges the
# shards and compares the merged map.csv byte for byte with an unsharded run.
#
#   scripts/slurm-check.sh [path/to/poppet]     (default: target/release/poppet)
#
# Everything it creates lives under a temporary folder; the daemons are stopped on exit.
set -euo pipefail

[ "$(id -u)" -eq 0 ] || { echo "slurm-check: run as root (slurmd and munged need it; CI is root)" >&2; exit 2; }
POPPET=$(realpath "${1:-target/release/poppet}")
[ -x "$POPPET" ] || { echo "slurm-check: no poppet binary at $POPPET (cargo build --release first)" >&2; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "slurm-check: installing slurm-wlm and munge" >&2
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO=sudo
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq slurm-wlm munge >/dev/null
fi

W=$(mktemp -d /tmp/poppet-slurm.XXXXXX)
chmod 755 "$W"
HOST=$(hostname -s)
CPUS=$(nproc)
mkdir -p "$W/state" "$W/spool" "$W/munge/run" "$W/munge/log" "$W/maps"

# munge with its own key, socket and logs.
dd if=/dev/urandom of="$W/munge/munge.key" bs=1 count=1024 status=none
chmod 400 "$W/munge/munge.key"
SOCK="$W/munge/run/munge.socket"
munged --force --key-file="$W/munge/munge.key" --socket="$SOCK" \
    --pid-file="$W/munge/run/munged.pid" --log-file="$W/munge/log/munged.log" \
    --seed-file="$W/munge/seed"

cat > "$W/slurm.conf" <<EOF
ClusterName=poppet-check
SlurmctldHost=$HOST
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
NodeName=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=check Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$W/slurm.conf"

cleanup() {
    for p in slurmd slurmctld; do
        [ -f "$W/$p.pid" ] && kill "$(cat "$W/$p.pid")" 2>/dev/null || true
    done
    [ -f "$W/munge/run/munged.pid" ] && kill "$(cat "$W/munge/run/munged.pid")" 2>/dev/null || true
    sleep 1
    rm -rf "$W"
}
trap cleanup EXIT

slurmctld -i
slurmd
# Wait for the node to come up.
for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mixed'; then break; fi
    sleep 1
done
sinfo -h -o "%P %D %T" >&2

# The guide's array job, at a size that runs in seconds: 4 shards of a 16 × 12 map.
AXES=(--q 0.5:6:16 --delta 5:15:12 --probe)
cat > "$W/map.sbatch" <<EOF
#!/bin/bash
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=$W/slurm-%A_%a.out
"$POPPET" map ${AXES[*]} \\
  --shard \${SLURM_ARRAY_TASK_ID}/4 --out $W/maps/shard-\${SLURM_ARRAY_TASK_ID} --quiet --no-figures
EOF
sbatch --wait "$W/map.sbatch" >&2
for i in 0 1 2 3; do
    [ -f "$W/maps/shard-$i/study.json" ] || { echo "slurm-check: shard $i did not run" >&2; cat "$W"/slurm-*.out >&2 || true; exit 1; }
done
"$POPPET" merge "$W"/maps/shard-* --out "$W/maps/full" --no-figures >&2
"$POPPET" map "${AXES[@]}" --out "$W/maps/direct" --quiet --no-figures >&2
if cmp -s "$W/maps/full/map.csv" "$W/maps/direct/map.csv"; then
    echo "slurm-check: 4 array tasks on Slurm $(sinfo -V | cut -d' ' -f2), merged map.csv identical to the unsharded run ($(wc -l < "$W/maps/full/map.csv") lines)"
else
    echo "slurm-check: merged map differs from the unsharded run" >&2
    diff <(head -5 "$W/maps/full/map.csv") <(head -5 "$W/maps/direct/map.csv") >&2 || true
    exit 1
fi
