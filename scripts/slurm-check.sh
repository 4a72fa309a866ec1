#!/usr/bin/env bash
# A study sharded over a real Slurm job array, checked against a
# one-machine run byte for byte, including a killed array task.
#
# Installs slurm-wlm's daemons and munge from the distribution (as root),
# writes a one-node slurm.conf for this machine (no systemd, no cgroup
# plugins: proctrack/linuxproc, task/none), starts munged, slurmctld and
# slurmd, then:
#   1. runs scripts/slurm-check.toml on one machine (the reference);
#   2. `driveby slurm --shards 4 --submit`: a 4-task array plus an afterok
#      merge job;
#   3. cancels task 1 mid-run (after it saved some runs), checks that the
#      merge never starts and no merged output appears;
#   4. `driveby slurm --resubmit-missing --submit`: only task 1 again, plus
#      a new merge job; checks that the finished shards were not rerun and
#      that the killed shard resumed from its saved runs;
#   5. compares the merged outputs with the reference byte for byte (the
#      manifest's timing and host fields excepted);
# and stops the daemons it started. Under CI=true (any value but false/0)
# a Slurm that cannot be installed or started fails the check; elsewhere
# the check skips with a loud message.
#
# Usage: scripts/slurm-check.sh   (DRIVEBY=path/to/driveby to skip the build)
set -euo pipefail
cd "$(dirname "$0")/.."

is_ci() { [[ -n "${CI:-}" && "${CI}" != "false" && "${CI}" != "0" ]]; }
skip_or_fail() {
    if is_ci; then
        echo "slurm-check: FAILED: $*" >&2
        exit 1
    fi
    echo "slurm-check: SKIPPED: $* (set CI=true to make this a failure)" >&2
    exit 0
}
say() { echo "slurm-check: $*" >&2; }
T0=$(date +%s)

# --- install -----------------------------------------------------------------
need=()
for c in munged slurmctld slurmd sbatch squeue scancel; do
    command -v "$c" >/dev/null 2>&1 || need+=("$c")
done
if ((${#need[@]})); then
    [[ "$(id -u)" == 0 ]] || skip_or_fail "Slurm is not installed (${need[*]}) and this is not root"
    say "installing slurmctld slurmd slurm-client munge"
    export DEBIAN_FRONTEND=noninteractive
    { apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null ||
        { apt-get update -qq && apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null; }; } ||
        skip_or_fail "apt-get could not install Slurm"
fi
[[ "$(id -u)" == 0 ]] || skip_or_fail "slurmd must run as root"
say "$(slurmctld -V)"

DRIVEBY=${DRIVEBY:-}
if [[ -z "$DRIVEBY" ]]; then
    cargo build --locked --quiet --bin driveby
    DRIVEBY=$PWD/target/debug/driveby
fi
DRIVEBY=$(readlink -f "$DRIVEBY")
STUDY=$PWD/scripts/slurm-check.toml

# --- a one-node cluster --------------------------------------------------------
WORK=$(mktemp -d /tmp/driveby-slurm.XXXXXX)
H=$(hostname -s)
CPUS=$(nproc)
export SLURM_CONF=$WORK/etc/slurm.conf
mkdir -p "$WORK/etc" "$WORK/state" "$WORK/spool"
cat >"$SLURM_CONF" <<CONF
ClusterName=drivebycheck
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
KillWait=2
MinJobAge=600
InactiveLimit=0
NodeName=$H CPUs=$CPUS RealMemory=1000 State=UNKNOWN
PartitionName=check Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF

started_munge=""
cleanup() {
    local rc=$?
    local pids=()
    for p in "$WORK/slurmd.pid" "$WORK/slurmctld.pid"; do
        if [[ -f "$p" ]]; then
            pids+=("$(cat "$p")")
            kill "${pids[-1]}" 2>/dev/null || true
        fi
    done
    # Wait (up to 10 s) for the daemons to exit: a slurmctld still saving its
    # state would make the folder's removal fail ("Directory not empty").
    for _ in $(seq 100); do
        local alive=0
        for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
        ((alive)) || break
        sleep 0.1
    done
    [[ -n "$started_munge" ]] && kill "$started_munge" 2>/dev/null || true
    if ((rc != 0)); then
        say "logs kept in $WORK"
        tail -n 20 "$WORK"/slurmctld.log "$WORK"/slurmd.log "$WORK"/out/sharded/slurm/*.err 2>/dev/null >&2 || true
    else
        rm -rf "$WORK" 2>/dev/null || { sleep 1; rm -rf "$WORK"; } || say "could not remove $WORK"
    fi
    exit $rc
}
trap cleanup EXIT

if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    [[ -s /etc/munge/munge.key ]] || { mungekey --create >/dev/null 2>&1 || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null; }
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 0400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    runuser -u munge -- /usr/sbin/munged --force || /usr/sbin/munged --force || skip_or_fail "munged did not start"
    sleep 1
    started_munge=$(cat /run/munge/munged.pid 2>/dev/null || true)
    munge -n | unmunge >/dev/null || skip_or_fail "munge does not authenticate"
fi
slurmctld -f "$SLURM_CONF" || skip_or_fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || skip_or_fail "slurmd did not start"
for _ in $(seq 60); do
    [[ "$(sinfo -h -n "$H" -o %T 2>/dev/null)" == idle ]] && break
    sleep 1
done
[[ "$(sinfo -h -n "$H" -o %T 2>/dev/null)" == idle ]] || skip_or_fail "the node did not come up idle ($(sinfo -h -o %T 2>&1))"
say "one-node Slurm up on $H ($CPUS CPUs) after $(($(date +%s) - T0)) s"

wait_gone() { # job id, timeout (s): waits until squeue no longer lists the job
    local t0=$SECONDS
    while [[ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]]; do
        ((SECONDS - t0 < $2)) || { say "job $1 still queued after $2 s: $(squeue -h -j "$1" 2>&1)"; return 1; }
        sleep 0.5
    done
}

# --- 1. the reference: one machine ---------------------------------------------
"$DRIVEBY" run "$STUDY" --out "$WORK/out/single" --backend cpu --jobs "$CPUS"

# --- 2. the array and its merge ------------------------------------------------
OUT=$WORK/out/sharded
line=$("$DRIVEBY" slurm "$STUDY" --shards 4 --out "$OUT" --cpus-per-task 1 --time 10 --submit)
say "$line"
ARRAY=$(sed -E 's/^array job ([0-9]+).*/\1/' <<<"$line")
MERGE=$(sed -E 's/.*merge job ([0-9]+).*/\1/' <<<"$line")

# --- 3. kill task 1 once it has saved some runs, before it finishes ------------
S1=$OUT/shards/1-of-4
t0=$SECONDS
# (a shard stages its work in .driveby-partial/ until it commits)
until compgen -G "$S1/.driveby-partial/scenarios/*/partial.json" >/dev/null || compgen -G "$S1/.driveby-partial/scenarios/*/part.json" >/dev/null; do
    ((SECONDS - t0 < 120)) || { say "task 1 saved nothing in 120 s"; exit 1; }
    sleep 0.1
done
scancel "${ARRAY}_1"
say "cancelled task ${ARRAY}_1 mid-run"
wait_gone "$ARRAY" 240
[[ -e "$S1/shard.json" ]] && { say "task 1 finished before it could be killed: make scripts/slurm-check.toml bigger"; exit 1; }
for k in 0 2 3; do
    grep -q '"finished": true' "$OUT/shards/$k-of-4/shard.json" || { say "shard $k did not finish"; exit 1; }
done
reason=$(squeue -h -j "$MERGE" -o %r 2>/dev/null || true)
say "merge job $MERGE after the kill: ${reason:-gone}"
[[ ! -e "$OUT/summary.csv" ]] || { say "the merge ran although a task was killed"; exit 1; }
sha256sum "$OUT"/shards/{0,2,3}-of-4/shard.json >"$WORK/finished-records.sha256"

# --- 4. resubmit what is missing ------------------------------------------------
line=$("$DRIVEBY" slurm "$STUDY" --shards 4 --out "$OUT" --cpus-per-task 1 --time 10 --resubmit-missing --submit)
say "$line"
grep -q "(tasks 1)" <<<"$line" || { say "resubmitted more than task 1: $line"; exit 1; }
MERGE2=$(sed -E 's/.*merge job ([0-9]+).*/\1/' <<<"$line")
wait_gone "$MERGE2" 240
[[ -z "$(squeue -h -j "$MERGE" -o %i 2>/dev/null)" ]] || { say "the first merge job is still queued"; exit 1; }
sha256sum --quiet -c "$WORK/finished-records.sha256" || { say "a finished shard was run again"; exit 1; }
[[ -f "$OUT/summary.csv" ]] || { say "no merged outputs; merge log:"; cat "$OUT"/slurm/merge.err >&2; exit 1; }

# --- 5. byte for byte -------------------------------------------------------------
python3 - "$WORK/out/single" "$OUT" <<'PY'
import json, os, sys
single, merged = sys.argv[1], sys.argv[2]
def files(root, skip):
    out = {}
    for d, dirs, names in os.walk(root):
        rel = os.path.relpath(d, root)
        if rel == ".":
            dirs[:] = [x for x in dirs if x not in skip]
        for n in names:
            p = os.path.relpath(os.path.join(d, n), root)
            if p not in skip:
                out[p] = open(os.path.join(d, n), "rb").read()
    return out
a = files(single, {"manifest.json"})
b = files(merged, {"manifest.json", "shards", "slurm", "merge.json"})
assert sorted(a) == sorted(b), f"different file sets: {sorted(set(a) ^ set(b))}"
bad = [k for k in a if a[k] != b[k]]
assert not bad, f"files differ: {bad}"
def results(p):
    m = json.load(open(os.path.join(p, "manifest.json")))
    for k in ("timings_s", "crossings_per_s", "threads", "device"):  # output::INVOCATION_FIELDS
        m.pop(k, None)
    m["files"] = [f for f in m["files"] if f != "merge.json"]  # the merge's own record
    return m
assert results(single) == results(merged), "manifests differ beyond timing and host fields"
rec = json.load(open(os.path.join(merged, "shards", "1-of-4", "shard.json")))["content"]  # sealed
share = 2 * 1200 * 4 // 4  # 4 crossings per Monte-Carlo run (K = 1)
assert rec["invocations"] == 2 and 0 < rec["crossings"] < share, \
    f"the killed shard did not resume from its saved runs: {rec['crossings']} of {share} crossings"
print(f"slurm-check: {len(a)} files identical to the one-machine run; the killed shard resumed "
      f"and computed {rec['crossings']} of its {share} crossings", file=sys.stderr)
PY
say "passed in $(($(date +%s) - T0)) s"
