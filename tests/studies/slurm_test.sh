#!/usr/bin/env bash
# A real single-node Slurm on this machine: munged, slurmctld and slurmd with
# their state, spool, sockets and logs in a fresh temporary folder and free
# ports; a small study submitted as a job array of 3 shards with
#   labctl study submit --slurm, followed with labctl study status,
# merged with labctl study gather, and compared with the same study run
# locally: the exports must be identical. Exits 77 (CTest: skipped) with the
# reason when Slurm cannot start here.
#   tests/studies/slurm_test.sh LABCTL SCENARIO_DIR
set -uo pipefail
LABCTL=$(readlink -f "$1")
export ROBUSTLAB_SCENARIOS=$(readlink -f "$2")

skip() { echo "skipped: $*"; exit 77; }
for b in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$b" >/dev/null || skip "'$b' is not installed (Debian packages slurm-wlm and munge: scripts/bootstrap.sh --with-browser)"
done
[[ $(id -u) -eq 0 ]] || skip "slurmd must run as root to start jobs"

T=$(mktemp -d /tmp/rl-slurm-XXXXXX)
chmod 755 "$T"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  [[ -f $T/munged.pid ]] && kill "$(cat "$T/munged.pid")" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
fail() {
  echo "FAILED: $*"
  for f in "$T"/*.log "$T"/job/logs/*; do [[ -f $f ]] && { echo "--- $f"; tail -20 "$f"; }; done
  exit 1
}

# Two free TCP ports for slurmctld and slurmd.
free_port() {
  local p
  for _ in $(seq 200); do
    p=$((20000 + RANDOM % 20000))
    ss -Htln "sport = :$p" 2>/dev/null | grep -q . || { echo "$p"; return; }
  done
  echo 0
}
P1=$(free_port); P2=$(free_port)
while [[ $P2 == "$P1" ]]; do P2=$(free_port); done

# MUNGE with its own key and socket.
mkdir -p "$T/munge" && chmod 755 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none && chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munge/seed" >"$T/munged.out" 2>&1 ||
  skip "munged did not start: $(tail -3 "$T/munged.out" "$T/munged.log" 2>/dev/null | tr '\n' ' ')"

HOST=$(hostname -s)
NODE=$(slurmd -C 2>/dev/null | head -1 | sed -E 's/^NodeName=[^ ]+ //; s/ *UpTime=.*//')
[[ -n $NODE ]] || skip "slurmd -C could not describe this machine"
mkdir -p "$T/state" "$T/spool"
export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=robustlab-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$P1
SlurmdPort=$P2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
NodeName=$HOST NodeAddr=127.0.0.1 $NODE State=UNKNOWN
PartitionName=rltest Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$HOST" >"$T/slurmd.out" 2>&1 &
pids+=($!)
up=""
for _ in $(seq 60); do
  state=$(sinfo -h -o %T 2>/dev/null | head -1)
  if [[ $state == idle* || $state == mixed* ]]; then up=1; break; fi
  kill -0 "${pids[0]}" 2>/dev/null || break
  kill -0 "${pids[1]}" 2>/dev/null || break
  sleep 0.5
done
[[ -n $up ]] || skip "Slurm did not come up (node state '${state:-none}'): $(tail -3 "$T/slurmctld.log" "$T/slurmd.log" "$T/slurmctld.out" "$T/slurmd.out" 2>/dev/null | tr '\n' ' ')"
echo "single-node Slurm up: $(sinfo -h -o '%P %D %T %C')"

cat >"$T/study.json" <<'JSON'
{"id": "slurm-check", "scenario": "ch2-regulation", "controller": "smc", "duration": 1,
 "design": {"sampling": "lhs", "samples": 6, "seed": 4,
            "gains": {"k": {"min": 2, "max": 20}, "W": {"min": 20, "max": 300, "log": true}},
            "plants": {"count": 2, "seed": 5, "vary": {"m2": {"scale": {"uniform": [0.8, 1.2]}}}}},
 "objectives": [{"metric": "settling_time", "joint": "max"}]}
JSON
cd "$T" || fail "cd"
out=$("$LABCTL" study submit study.json --slurm --array-size 3 --partition rltest --dir "$T/job" 2>&1) || fail "submit: $out"
echo "$out"
done_=""
for _ in $(seq 240); do
  st=$("$LABCTL" study status "$T/job" 2>&1) || fail "status: $st"
  if grep -q "3/3 tasks finished" <<<"$st"; then done_=1; break; fi
  sleep 0.5
done
echo "$st"
[[ -n $done_ ]] || fail "the array did not finish in 120 s"
out=$("$LABCTL" study gather "$T/job" --db "$T/gathered.db" 2>&1) || fail "gather: $out"
echo "$out"
grep -q "12/12 stored" <<<"$out" || fail "gather did not store the 12 runs"
out=$("$LABCTL" study gather "$T/job" --db "$T/gathered.db" 2>&1) || fail "second gather: $out"
grep -q "12/12 stored" <<<"$out" || fail "a second gather changed the count: $out"
"$LABCTL" study run study.json --db "$T/local.db" --jobs 2 --no-progress >"$T/local.out" 2>&1 || fail "local run: $(cat "$T/local.out")"
"$LABCTL" study export slurm-check --db "$T/gathered.db" --out "$T/gathered.csv" || fail "export gathered"
"$LABCTL" study export slurm-check --db "$T/local.db" --out "$T/local.csv" || fail "export local"
if ! cmp -s "$T/gathered.csv" "$T/local.csv"; then
  diff "$T/gathered.csv" "$T/local.csv" | head -10
  fail "the gathered results differ from the local run"
fi
echo "passed: 12 runs from 3 Slurm array tasks, identical to the same study run locally ($(($(wc -l <"$T/local.csv") - 1)) CSV rows compared)"
