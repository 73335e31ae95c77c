#!/usr/bin/env bash
# A split run on a real Slurm: a single-node cluster on this machine.
#
#   scripts/slurm-test.sh [ADAPTONE]      (as root; tests/slurm.rs runs it)
#
# Installs Slurm and MUNGE if missing (scripts/setup.sh --slurm), starts
# munged, slurmctld and slurmd by hand (no systemd) with a minimal
# slurm.conf, private ports and state/spool folders in a temporary folder,
# then:
#   1. plans a small pipeline with --emit slurm, submits render.sbatch (an
#      array job) and join.sbatch (--dependency=afterok:) with submit.sh,
#      waits (bounded) and checks the output and trace are byte-identical to
#      a single run's;
#   2. plans again, kills one array task while it renders (scancel -s KILL),
#      checks join refuses, re-submits only that task (sbatch --array=K),
#      joins, and checks the output is again identical.
# Stops every daemon it started (by pid) and removes the folder on exit.
# Where it cannot run (not root, no apt-get and no Slurm), it prints one
# line starting with "slurm-test: skipped" and exits 77.
set -euo pipefail
cd "$(dirname "$0")/.."
ADAPTONE=${1:-${ADAPTONE:-$PWD/target/release/adaptone}}
[ -x "$ADAPTONE" ] || { echo "slurm-test: no adaptone binary at $ADAPTONE" >&2; exit 1; }
ADAPTONE=$(realpath "$ADAPTONE")
export ADAPTONE

have_slurm() { command -v slurmctld && command -v slurmd && command -v sbatch && command -v munged; } >/dev/null 2>&1
if [ "$(id -u)" != 0 ]; then
  echo "slurm-test: skipped (needs root to start munged, slurmctld and slurmd)"
  exit 77
fi
if ! have_slurm; then
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "slurm-test: skipped (Slurm and MUNGE are not installed and there is no apt-get)"
    exit 77
  fi
  scripts/setup.sh --slurm >/dev/null || { echo "slurm-test: skipped (installing slurm-wlm and munge failed)"; exit 77; }
fi

T=$(mktemp -d /tmp/adaptone-slurm.XXXXXX)
chmod 700 "$T"
pids=()
cleanup() {
  local f pid
  for f in "$T"/slurmd.pid "$T"/slurmctld.pid "$T"/munged.pid; do
    [ -s "$f" ] || continue
    pid=$(cat "$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "${KEEP:-0}" = 1 ]; then echo "slurm-test: kept $T"; else rm -rf "$T"; fi
}
trap cleanup EXIT
fail() {
  echo "slurm-test: FAILED: $*" >&2
  for l in "$T"/slurmctld.log "$T"/slurmd.log "$T"/munged.log; do
    [ -f "$l" ] && { echo "--- $l (tail)" >&2; tail -n 15 "$l" >&2; }
  done
  for l in "$T"/*/logs/*.out; do
    [ -f "$l" ] && { echo "--- $l" >&2; tail -n 15 "$l" >&2; }
  done
  exit 1
}

# --- MUNGE
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged --force --key-file="$T/munge.key" --socket="$T/munge.sock" \
  --pid-file="$T/munged.pid" --log-file="$T/munged.log" --seed-file="$T/munged.seed" \
  || fail "munged did not start"
for _ in $(seq 50); do [ -S "$T/munge.sock" ] && break; sleep 0.1; done
[ -S "$T/munge.sock" ] || fail "munged made no socket"

# --- Slurm: one node, this machine, private ports.
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))
mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
mkdir -p "$T/state" "$T/spool"
cat > "$T/slurm.conf" <<EOF
ClusterName=adaptonetest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge.sock
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
state=""
for _ in $(seq 100); do
  state=$(sinfo -h -o %T 2>/dev/null | head -1 || true)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || fail "the node is not idle after 20 s (state '$state')"
echo "slurm-test: single-node cluster up ($host, port $port, $(nproc) CPUs)"

# Waits (at most $2 s) until job $1 (and its array tasks) has left the queue.
wait_job() {
  local t0=$SECONDS
  while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
    [ $((SECONDS - t0)) -lt "$2" ] || fail "job $1 still queued after $2 s"
    sleep 0.5
  done
}
# The state of job (or array task) $1, from the controller's memory.
job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1; }

# --- The pipeline: the tunnel, to PNG frames, one worker a task.
W="$T/work"
mkdir -p "$W"
cat > "$W/p.yaml" <<'EOF'
input:
  kind: synthetic
  scene: tunnel
  width: 256
  height: 144
  fps: 30
  duration_s: 4
model:
  init: dark
output:
  kind: png-sequence
  path: single/f_%04d.png
trace: single.csv
workers: 1
EOF
cd "$W"
"$ADAPTONE" -q run p.yaml
same() { # $1 = output folder, $2 = trace
  cmp -s single.csv "$2" || fail "$2 differs from the single run's trace"
  diff -rq single "$1" >/dev/null || fail "$1 differs from the single run's frames"
}

# 1. Plan, submit the pair, wait, compare.
"$ADAPTONE" plan p.yaml --set output.path=a/f_%04d.png --set trace=a.csv --chunks 3 -o plan-a --emit slurm >/dev/null
grep -q '^#SBATCH --array=0-2$' plan-a/render.sbatch || fail "render.sbatch has no --array=0-2"
out=$(plan-a/submit.sh) || fail "submit.sh: $out"
rj=$(echo "$out" | sed -n 's/^render array job \([0-9]*\).*/\1/p')
jj=$(echo "$out" | sed -n 's/.*join job \([0-9]*\).*/\1/p')
[ -n "$rj" ] && [ -n "$jj" ] || fail "submit.sh said: $out"
wait_job "$rj" 240
wait_job "$jj" 60
for k in 0 1 2; do
  s=$(job_state "${rj}_$k"); [ "$s" = COMPLETED ] || fail "render task $k: $s"
done
s=$(job_state "$jj"); [ "$s" = COMPLETED ] || fail "join job: $s"
same a a.csv
echo "slurm-test: array job $rj (3 tasks) and join $jj completed; output and trace identical to a single run"

# 2. Kill task 1 while it renders, re-run only it.
"$ADAPTONE" plan p.yaml --set output.path=b/f_%04d.png --set trace=b.csv --chunks 2 -o plan-b --emit slurm >/dev/null
rj=$(sbatch --parsable plan-b/render.sbatch)
rj=${rj%%;*}
t0=$SECONDS
# Chunk 1 starts at frame 60: kill once it has written a few frames.
until [ -e b/f_0063.png ] || [ -e plan-b/chunks/chunk-00001.json ]; do
  [ $((SECONDS - t0)) -lt 240 ] || fail "chunk 1 wrote nothing in 240 s"
  sleep 0.05
done
scancel --signal=KILL --full "${rj}_1"
wait_job "$rj" 240
killed=no
[ -e plan-b/chunks/chunk-00001.json ] || killed=yes
s=$(job_state "${rj}_0"); [ "$s" = COMPLETED ] || fail "render task 0: $s"
if [ $killed = yes ]; then
  s=$(job_state "${rj}_1")
  echo "slurm-test: task 1 killed mid-chunk (state $s), no manifest"
  if "$ADAPTONE" join plan-b >/dev/null 2>"$T/join.err"; then fail "join accepted a killed chunk"; fi
  grep -q "chunk 1: not rendered" "$T/join.err" || fail "join did not name chunk 1: $(cat "$T/join.err")"
else
  echo "slurm-test: task 1 finished before the kill reached it (nothing to redo; re-running it must skip it)"
fi
rj2=$(sbatch --parsable --array=1 plan-b/render.sbatch)
rj2=${rj2%%;*}
jj=$(sbatch --parsable --dependency=afterok:"$rj2" plan-b/join.sbatch)
jj=${jj%%;*}
wait_job "$rj2" 240
wait_job "$jj" 60
s=$(job_state "${rj2}_1"); [ "$s" = COMPLETED ] || fail "re-run of task 1: $s"
s=$(job_state "$jj"); [ "$s" = COMPLETED ] || fail "join job: $s"
same b b.csv
echo "slurm-test: ok (re-running only task 1 gave the same output)"
