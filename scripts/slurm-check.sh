#!/usr/bin/env bash
# A real Slurm check of the README's job array, merge and recovery lines: installs
# Debian's slurmctld, slurmd, slurm-client and munge if needed, starts a single-node cluster
# whose every file (config, key, sockets, state, logs) lives in a temporary folder (nothing under
# /etc is changed), runs the README's blocks as they are written on a small synthetic TransCG
# set (only the dataset root and the weights file are substituted), kills one task with SIGKILL
# mid-run and follows the README's recovery lines, then checks the merged OUTDIR against a
# single run byte for byte, and stops the daemons it started.
# Usage: scripts/slurm-check.sh [BUILD_DIR]   (default build; needs BUILD_DIR/cli/hdc-eval)
# Needs root (daemons run as root with --force/SlurmUser=root) or an existing install plus
# permission to run them; exits 0 with "skipped" where neither is possible.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
build=$(realpath "${1:-build}")
exe=$build/cli/hdc-eval
[ -x "$exe" ] || { echo "slurm-check: $exe not built" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
  if [ "$(id -u)" -ne 0 ]; then echo "slurm-check: skipped (Slurm not installed, not root)"; exit 0; fi
  echo "slurm-check: installing slurmctld slurmd slurm-client munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    slurmctld slurmd slurm-client munge >/dev/null
fi
if [ "$(id -u)" -ne 0 ]; then echo "slurm-check: skipped (the daemons need root)"; exit 0; fi

T=$(mktemp -d /tmp/hdc-slurm-check.XXXXXX)
chmod 700 "$T"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  [ -n "${KEEP:-}" ] || rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "slurm-check: FAIL: $*" >&2; for f in "$T"/log/*.log; do echo "== $f" >&2; tail -20 "$f" >&2; done; exit 1; }

# Free TCP ports for slurmctld and slurmd.
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
ctld_port=$(free_port); slurmd_port=$(free_port)
host=$(hostname -s)
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log" "$T/work"

# munge with its own key, socket, pid and seed files.
head -c 1024 /dev/urandom > "$T/munge/munge.key"; chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.socket" \
  --pid-file="$T/munge/munged.pid" --seed-file="$T/munge/munge.seed" \
  --log-file="$T/log/munged.log" --num-threads=2 || fail "munged did not start"
for _ in $(seq 50); do [ -s "$T/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$T/munge/munged.pid")")

# The node claims 32 CPUs whatever the machine has (config_overrides), so the README's
# --cpus-per-task=4 array of 8 fits at once.
cat > "$T/slurm.conf" <<CONF
ClusterName=hdccheck
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool/%n
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
KillWait=2
MinJobAge=300
PlugStackConfig=$T/plugstack.conf
NodeName=$host NodeAddr=127.0.0.1 CPUs=32 RealMemory=1000 State=UNKNOWN
PartitionName=check Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
: > "$T/plugstack.conf"
export SLURM_CONF=$T/slurm.conf
slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
for _ in $(seq 50); do [ -s "$T/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$T/slurmctld.pid")")
slurmd -f "$SLURM_CONF" -N "$host" || fail "slurmd did not start"
for _ in $(seq 50); do [ -s "$T/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$T/slurmd.pid")")
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -qx idle && break; sleep 0.2
done
sinfo -h -o %t | grep -qx idle || fail "the node did not come up idle: $(sinfo 2>&1)"
echo "slurm-check: single-node cluster up ($(sinfo -h -o '%P %D %c %t'))"

# A small synthetic set and the committed reduced-width weights.
export PATH=$build/cli:$PATH
cd "$T/work"
hdc-eval synth --layout transcg --out "$T/data" --scenes 12 --perspectives 2 --width 160 --height 90 >/dev/null
cp "$repo/tests/model/golden/hdcnet-smfm0-btmfm0-240x320.h5" hdcnet.h5

# The README's blocks, with /data/transcg -> the synthetic set.
block() {  # prints the sh block between <!-- NAME: begin --> and <!-- NAME: end -->
  awk -v n="$1" '$0 ~ "<!-- "n": begin -->" {on=1; next} $0 ~ "<!-- "n": end -->" {on=0}
                 on && !/^```/' "$repo/README.md"
}
block slurm-array | sed "s|/data/transcg|$T/data|" > shards.sh
block slurm-submit > submit.sh
block slurm-recover > recover.sh
[ -s shards.sh ] && [ -s submit.sh ] && [ -s recover.sh ] || fail "README blocks not found"
grep -q '^#SBATCH --array=1-8' shards.sh || fail "unexpected job script: $(cat shards.sh)"

# Reference: one single run of the same command (no --shard).
sed -n '/^hdc-eval/,$p' shards.sh | sed 's/ --shard "[^"]*"//; s| --out "[^"]*"| --out single|' \
  | sed 's/\${SLURM_CPUS_PER_TASK:-1}/2/' > single.sh
bash single.sh > single.log 2>&1 || fail "the single run failed: $(tail -5 single.log)"

start=$(date +%s)
# The README's submission, run by sh as a user would paste it into their shell.
sh -e submit.sh > submit.log 2>&1 || fail "submission failed: $(cat submit.log)"
jid=$(squeue -h -o '%F' -n hdc-eval | head -1)
[ -n "$jid" ] || jid=$(sacct -n 2>/dev/null | head -1 | cut -d_ -f1)

# Kill task 3 with SIGKILL once it runs (mid-run if it has not finished yet).
killed=no
for _ in $(seq 300); do
  state=$(squeue -h -j "${jid}_3" -o %T 2>/dev/null || true)
  if [ "$state" = RUNNING ]; then
    scancel --signal=KILL --full "${jid}_3" && killed=yes; break
  fi
  [ -z "$state" ] && break
  sleep 0.05
done
[ "$killed" = yes ] || fail "task 3 was never seen running (state '$state')"
# The array ends; the merge must be left pending, its dependency never satisfied.
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$jid" -o %i 2>/dev/null)" ] && break; sleep 0.2
done
# Slurm reports `Dependency` until its next scheduling cycle notices the failed task.
for _ in $(seq 450); do
  reason=$(squeue -h -n wrap -o %r)
  [ "$reason" = DependencyNeverSatisfied ] && break; sleep 0.2
done
echo "slurm-check: task 3 killed; array ended; merge pending: $reason"
[ "$reason" = DependencyNeverSatisfied ] || fail "merge not waiting on a never-satisfied dependency ('$reason')"
[ ! -e runs/all/summary.json ] || fail "merge ran although task 3 failed"
[ ! -e runs/shard3/summary.json ] || echo "slurm-check: note: task 3 had already finished its shard"

# The README's recovery lines.
sh -e recover.sh > recover.log 2>&1 || fail "recovery failed: $(cat recover.log)"
for _ in $(seq 900); do
  [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2
done
[ -z "$(squeue -h -o %i)" ] || fail "jobs still queued: $(squeue)"
[ -s runs/all/summary.json ] || fail "no merged result; merge log: $(cat slurm-*.out 2>/dev/null | tail -5)"

# Byte for byte against the single run (summary.json without the provenance block: its date,
# command line and shard list differ by nature).
same=0
for f in per_frame.csv summary.csv frames.csv frame_scores.jsonl; do
  cmp -s "single/$f" "runs/all/$f" || fail "$f differs between the merged and the single run"
  same=$((same + 1))
done
for d in tables error_maps; do
  [ -d "single/$d" ] || continue
  diff -r "single/$d" "runs/all/$d" >/dev/null || fail "$d/ differs"
  same=$((same + $(find "single/$d" -type f | wc -l)))
done
python3 - single/summary.json runs/all/summary.json <<'PY' || fail "summary.json differs"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for j in (a, b):
    j.pop("provenance", None)
sys.exit(0 if a == b else 1)
PY
echo "slurm-check: OK: 8 shards (task 3 killed and resubmitted) merged equal the single run" \
     "($same files byte for byte, summary.json without provenance) in $(( $(date +%s) - start )) s"

# The README's align array and its merge, against one unsharded align run.
block slurm-align | sed "s|/data/transcg|$T/data|" > align-shards.sh
block slurm-align-submit > align-submit.sh
[ -s align-shards.sh ] && [ -s align-submit.sh ] || fail "README align blocks not found"
sed -n '/^hdc-eval/,$p' align-shards.sh | sed 's/ --shard "[^"]*"//; s| --out "[^"]*"| --out align-single|' \
  | sed 's/\${SLURM_CPUS_PER_TASK:-1}/2/' > align-single.sh
bash align-single.sh > align-single.log 2>&1 || fail "the single align run failed: $(tail -5 align-single.log)"
start=$(date +%s)
sh -e align-submit.sh > align-submit.log 2>&1 || fail "align submission failed: $(cat align-submit.log)"
for _ in $(seq 900); do
  [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2
done
[ -z "$(squeue -h -o %i)" ] || fail "align jobs still queued: $(squeue)"
[ -s align/all/complete.json ] || fail "no merged align result: $(cat slurm-*.out 2>/dev/null | tail -5)"
for f in alignment.csv alignment.json flagged.txt alignment.html alignment_frames.jsonl; do
  cmp -s "align-single/$f" "align/all/$f" || fail "$f differs between the merged and the single align run"
done
if [ -d align-single/overlays ]; then
  diff -r align-single/overlays align/all/overlays >/dev/null || fail "align overlays differ"
fi
echo "slurm-check: OK: 4 align shards merged equal the single align run in $(( $(date +%s) - start )) s"
