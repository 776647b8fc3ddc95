#!/usr/bin/env bash
# `gist sweep` on a real single-node Slurm: munged with its own key, slurmctld
# and slurmd from Debian's packages on localhost, a minimal slurm.conf, all in
# a temporary folder, started and stopped here (about a minute in all). The
# ci-small sweep of cli.sweep (SHARED) is planned again with a copy of its
# store and capture (the maps are rebuilt), submitted with submit-slurm.sh
# (prepare array, then the job array with --dependency=afterok), merged, and
# its CSV must equal the GNU parallel one byte for byte. Then one task is
# rerun alone with sbatch --array=K.
set -uo pipefail
gist=$1
shared=$2
work=$(mktemp -d)
chmod 755 "$work"  # munged wants its socket's folders searchable by all
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null ||
    { echo "FAIL: $tool is not installed (Debian packages slurm-wlm, munge: scripts/install-deps.sh)"; exit 1; }
done
par="$shared/par"
[ -s "$par/merge/results.csv" ] || { echo "FAIL: $par/merge/results.csv missing (cli.sweep runs first)"; exit 1; }

export SLURM_CONF="$work/slurm.conf"
cleanup() {
  scontrol shutdown >/dev/null 2>&1
  for f in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null
  done
  sleep 1
  for f in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -s "$f" ] && kill -9 "$(cat "$f")" 2>/dev/null
  done
  [ -S "$work/munge/munge.socket" ] && munged --stop --socket="$work/munge/munge.socket" >/dev/null 2>&1
  rm -rf "$work"
}
trap cleanup EXIT
logs() { for f in "$work"/log/*.log "$work/munge/munged.log"; do echo "--- $f"; tail -n 15 "$f"; done; }

# munge: its own key and socket.
mkdir -p "$work/munge" "$work/key" "$work/state" "$work/spool" "$work/log"
chmod 755 "$work/munge"
chmod 700 "$work/key"
head -c 1024 /dev/urandom >"$work/key/munge.key"
chmod 400 "$work/key/munge.key"
munged --force --key-file="$work/key/munge.key" --socket="$work/munge/munge.socket" \
  --log-file="$work/munge/munged.log" --pid-file="$work/munge/munged.pid" \
  --seed-file="$work/munge/munged.seed" ||
  { echo "FAIL: munged did not start: $(tail -3 "$work/munge/munged.log")"; exit 1; }

port=$((20000 + (RANDOM % 4000) * 2))
cat >"$SLURM_CONF" <<CONF
ClusterName=gisttest
SlurmctldHost=localhost
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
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
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -i >"$work/log/slurmctld.out" 2>&1 || { echo "FAIL: slurmctld did not start"; logs; exit 1; }
slurmd -N localhost >"$work/log/slurmd.out" 2>&1 || { echo "FAIL: slurmd did not start"; logs; exit 1; }
up=0
for _ in $(seq 1 30); do
  if sinfo -h -o '%t' 2>/dev/null | grep -qx 'idle'; then up=1; break; fi
  sleep 0.5
done
[ "$up" -eq 1 ] || { echo "FAIL: the node did not come up: $(sinfo 2>&1)"; logs; exit 1; }

# The same sweep, with the parallel run's store and capture (not its maps).
mkdir -p "$work/cache"
cp -a "$par"/cache/generate-*/ "$par"/cache/render-*/ "$work/cache/"
dir="$work/sl"
"$gist" -q sweep plan ci-small --out "$dir" --cache "$work/cache" || fail "plan"
start=$(date +%s)
bash "$dir/submit-slurm.sh" >"$work/submit.txt" 2>&1 || { fail "submit: $(cat "$work/submit.txt")"; logs; }
# Wait (time-boxed) until no job of ours is queued or running.
done_=0
for _ in $(seq 1 600); do
  if [ -z "$(squeue -h 2>/dev/null)" ]; then done_=1; break; fi
  sleep 0.5
done
[ "$done_" -eq 1 ] || { fail "the arrays did not finish in 300 s: $(squeue 2>&1)"; logs; }
echo "slurm: prepare + 4-task array in $(( $(date +%s) - start )) s"
for k in 0 1 2 3; do
  [ -s "$dir/jobs/000$k/results.json" ] ||
    fail "task $k: no results.json ($(tail -n 3 "$dir/logs/slurm-job-$k.log" 2>&1))"
  grep -q 'map: [0-9.]* s' "$dir/logs/slurm-job-$k.log" || fail "task $k did not map"
done
"$gist" -q sweep merge "$dir" || fail "merge"
cmp "$par/merge/results.csv" "$dir/merge/results.csv" || fail "the Slurm CSV differs from the GNU parallel one"

# A failed task reruns alone.
rm "$dir/jobs/0001/results.json"
timeout 300 sbatch --wait --array=1 "$dir/sweep.sbatch" >/dev/null 2>"$work/rerun.txt" ||
  fail "sbatch --array=1: $(cat "$work/rerun.txt")"
[ -s "$dir/jobs/0001/results.json" ] || fail "task 1 after its rerun"
"$gist" -q sweep merge "$dir" || fail "merge after the rerun"
cmp "$par/merge/results.csv" "$dir/merge/results.csv" || fail "CSV after the rerun"

if [ "$failures" -eq 0 ]; then echo "sweep_slurm_test: all passed"; else logs; exit 1; fi
