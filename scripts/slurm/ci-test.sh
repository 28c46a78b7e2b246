#!/usr/bin/env bash
# CI test of the Slurm scale-out (tests/slurm.rs runs it): a real single-node Slurm on loopback
# (munge, slurmctld, slurmd, the recipe of docs/SCALE-OUT.md), the smoke sweep as a job array of
# 3 shards and a dependent merge, the merged data byte-identical to the unsharded run; then a shard
# task killed mid-way (SIGKILL) and the array resubmitted: it completes and merges identical again.
# The daemons are stopped by their PIDs on exit, also when a step fails.
#   ROTORSWEEP=path/to/rotorsweep scripts/slurm/ci-test.sh
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"
# The daemons and munge's key ownership need root: re-run under sudo when there is one.
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "needs root (or sudo) to start munged, slurmctld and slurmd" >&2; exit 77; }
  exec sudo -E env "PATH=$PATH" bash "$0" "$@"
fi
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${ROTORSWEEP:?set ROTORSWEEP to the rotorsweep binary}
export ROTORSWEEP=$bin ROTORSWEEP_BACKEND=cpu
sweep="$root/sweeps/smoke.json"
for t in slurmctld slurmd munged sbatch; do
  command -v "$t" >/dev/null || { echo "missing $t (apt-get install slurmctld slurmd slurm-client munge)" >&2; exit 77; }
done
S=$(mktemp -d /tmp/rotorsweep-slurm.XXXXXX); chmod 755 "$S"
# The smoke sweep with every point held for 120 revolutions (about 0.8 s each on one core): since
# the reduced model's periodic restarts a smoke point takes a few revolutions, and a shard of two
# would finish before the test could kill it after its first chunk.
sed 's/"min_revs": 4,/"min_revs": 120,/' "$sweep" > "$S/smoke-slow.json"
grep -q '"min_revs": 120,' "$S/smoke-slow.json" || { echo "could not slow down $sweep" >&2; exit 1; }
sweep="$S/smoke-slow.json"
cleanup() {
  local rc=$?
  for p in "$S/slurmd.pid" "$S/slurmctld.pid" "$S/munge-run/munged.pid"; do
    [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null || true
  done
  sleep 1
  for p in "$S/slurmd.pid" "$S/slurmctld.pid" "$S/munge-run/munged.pid"; do
    [ -f "$p" ] && kill -9 "$(cat "$p")" 2>/dev/null || true
  done
  if [ $rc -ne 0 ]; then
    echo "--- slurmctld.log (tail)" >&2; tail -20 "$S/log/slurmctld.log" 2>/dev/null >&2 || true
    for f in "$S"/out*/slurm-*.log; do [ -f "$f" ] && { echo "--- $f" >&2; cat "$f" >&2; }; done
  fi
  rm -rf "$S"
  exit $rc
}
trap cleanup EXIT
mkdir -p "$S"/munge-key "$S"/munge-run "$S"/state "$S"/spool "$S"/log
chown munge:munge "$S"/munge-key "$S"/munge-run; chmod 700 "$S"/munge-key; chmod 755 "$S"/munge-run
dd if=/dev/urandom bs=1 count=1024 of="$S"/munge-key/munge.key status=none
chown munge:munge "$S"/munge-key/munge.key; chmod 400 "$S"/munge-key/munge.key
runuser -u munge -- munged --socket="$S"/munge-run/munge.socket --key-file="$S"/munge-key/munge.key \
  --pid-file="$S"/munge-run/munged.pid --seed-file="$S"/munge-key/munged.seed --log-file="$S"/munge-key/munged.log
H=$(hostname -s); NCPU=$(nproc)
cat > "$S"/slurm.conf <<CONF
ClusterName=ci
SlurmctldHost=${H}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/munge-run/munge.socket
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
SchedulerType=sched/builtin
ReturnToService=2
KillWait=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MaxArraySize=100001
NodeName=${H} NodeAddr=127.0.0.1 CPUs=${NCPU} State=UNKNOWN
PartitionName=debug Nodes=${H} Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$S"/slurm.conf
slurmctld
slurmd
for i in $(seq 60); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o %t | grep -q idle || { echo "the Slurm node never became idle" >&2; exit 1; }

# The unsharded run, the reference.
"$bin" run "$sweep" --backend cpu --out "$S/whole.jsonl" --quiet

# 1. Array of 3 shards, at most 2 at once, and the dependent merge.
t0=$(date +%s)
"$here/submit.sh" --wait "$sweep" "$S/out1" 3 2 -- --cpus-per-task=1
cmp "$S/out1.jsonl" "$S/whole.jsonl"
ls "$S"/out1/train-0000[0-2]-of-00003.jsonl >/dev/null
echo "array of 3 shards + merge: identical to the unsharded run ($(( $(date +%s) - t0 )) s)"

# 2. Shard 2 (two points, one per chunk) killed after its first chunk, then the array resubmitted.
mkdir -p "$S/out2"
jid=$(sbatch --parsable --array=2 --cpus-per-task=1 --output="$S/out2/slurm-%A_%a.log" \
  "$here/shard.sbatch" "$sweep" "$S/out2" 3 --chunk-points 1)
jid=${jid%%;*}
journal="$S/out2/.train-00002-of-00003.jsonl.partial.json"
for i in $(seq 600); do
  if [ -f "$journal" ] && grep -q '"done":[1-9]' "$journal"; then break; fi
  sleep 0.2
done
grep -q '"done":1' "$journal" || { echo "shard 2 did not stop after one chunk: $(cat "$journal" 2>/dev/null)" >&2; exit 1; }
scancel --full --signal=KILL "$jid"
for i in $(seq 100); do [ -z "$(squeue -h -j "$jid" 2>/dev/null)" ] && break; sleep 0.2; done
[ ! -e "$S/out2/train-00002-of-00003.jsonl" ] || { echo "a killed shard left a finished-looking file" >&2; exit 1; }
"$here/submit.sh" --wait "$sweep" "$S/out2" 3 -- --cpus-per-task=1
cmp "$S/out2.jsonl" "$S/whole.jsonl"
echo "killed shard resubmitted and resumed: merged data identical to the unsharded run"
