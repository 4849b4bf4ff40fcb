#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, running a 4-task job array over a batch
# manifest: the array must write exactly the outputs of one `metarender batch` run, byte for
# byte. Then docs/batch.md's requeue recipe: a render longer than its job's time limit is
# signalled, checkpoints, is requeued, and must finish with the bytes of an uninterrupted render.
# Then one frame as a 4-task array of shares (`render --passes I/4`), merged: the shares and the
# merged pair must be those of the same shares rendered outside Slurm. Needs root (CI is a fresh Debian 12 as root); installs slurm-wlm and munge if missing.
# Everything (key, config, state, logs, pid files) lives in a temporary directory; the daemons
# this script started are stopped by their pid files on exit. Fails loudly if Slurm cannot start.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
repo=$PWD

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
# The binary the tests use (the test profile: no rebuild after `cargo test`).
cargo build --locked --profile test --bin metarender -q
bin=$repo/target/debug/metarender

tmp=$(mktemp -d /tmp/metarender-slurm.XXXXXX)
chmod 755 "$tmp"
stop() {
    for pid in "$tmp/slurmd.pid" "$tmp/slurmctld.pid" "$tmp/munge/munged.pid"; do
        if [[ -s $pid ]]; then kill "$(cat "$pid")" 2>/dev/null || true; fi
    done
    sleep 1
    rm -rf "$tmp"
}
trap stop EXIT
fail() {
    echo "slurm-test: FAILED: $*" >&2
    for log in "$tmp"/*.log "$tmp"/munge/munged.log; do
        [[ -f $log ]] && { echo "--- $log" >&2; tail -n 20 "$log" >&2; }
    done
    exit 1
}

# munge, as the munge user, with its own key and socket.
mkdir -p "$tmp/munge"
dd if=/dev/urandom bs=1 count=1024 of="$tmp/munge/munge.key" status=none
chown -R munge:munge "$tmp/munge"
chmod 700 "$tmp/munge"
chmod 400 "$tmp/munge/munge.key"
runuser -u munge -- munged --force \
    --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
    --seed-file="$tmp/munge/munged.seed" || fail "munged did not start"

# Slurm: one node with this machine's real CPUs and memory (slurmd -C).
host=$(hostname -s)
node=$(slurmd -C | head -n 1 | sed 's/ UpTime=.*//')
[[ $node == NodeName=$host* ]] || fail "slurmd -C says '$node', hostname -s says '$host'"
mkdir -p "$tmp/state" "$tmp/spool"
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=metarender-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
$node State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
for _ in $(seq 60); do
    state=$(sinfo -h -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    sleep 0.5
done
[[ ${state:-} == idle ]] || fail "the node is '${state:-unknown}', not idle, after 30 s"

# A tiny manifest: 2 sweep values × 5 frames = 10 jobs.
work=$tmp/work
mkdir -p "$work/single" "$work/array"
cp "$repo/tests/data/quad-sphere.toml" "$work/s.toml"
for d in single array; do
    cat >"$work/$d/m.toml" <<'TOML'
[[job]]
name = "orbit"
scene = "../s.toml"
output = "out/{job}/r{objects.ball.radius}-{frame:02}.exr"
[job.frames]
end = 4
interpolation = "catmull-rom"
keys = [{ frame = 0, "camera.eye" = [-3.0, 1.0, 3.0] }, { frame = 4, "camera.eye" = [3.0, 2.0, 3.0] }]
[job.sweep]
"objects.ball.radius" = [0.4, 0.7]
TOML
done

start=$(date +%s)
(cd "$work/single" && "$bin" batch m.toml --threads 1 2>/dev/null) || fail "the single batch failed"
# IDs 1-4: the shard index comes from SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN.
sbatch --wait --array=1-4 --chdir="$work/array" --output="$tmp/task-%a.out" \
    --wrap="'$bin' batch m.toml --threads 1 --log log-\$SLURM_ARRAY_TASK_ID.jsonl" >/dev/null \
    || fail "the job array failed: $(cat "$tmp"/task-*.out 2>/dev/null)"
(cd "$work/single/out" && find . -type f | sort) >"$tmp/single.list"
(cd "$work/array/out" && find . -type f | sort) >"$tmp/array.list"
[[ $(wc -l <"$tmp/single.list") -eq 20 ]] || fail "the single run wrote $(wc -l <"$tmp/single.list") files, not 20"
diff "$tmp/single.list" "$tmp/array.list" >&2 || fail "the array wrote other files"
diff -r "$work/single/out" "$work/array/out" >&2 || fail "the array's outputs differ"
tasks=$(cat "$work"/array/log-*.jsonl | wc -l)
[[ $tasks -eq 10 ]] || fail "the 4 tasks logged $tasks jobs, not 10 (each exactly once)"
echo "slurm-test: ok: a 4-task array wrote the 20 files of one batch run, byte for byte ($(($(date +%s) - start)) s)"

# docs/batch.md's recipe: a one-minute job whose render needs about 50 s of one core is signalled
# (Slurm's TERM, 50 s before the limit, comes 10 to 40 s after the start: its checks run every
# 30 s or so), checkpoints, exits 75, requeues itself, and the run that finishes writes the bytes
# of an uninterrupted render, rendered meanwhile on the other core. The spp is calibrated on a
# probe render, so the test holds on a fast or a slow machine.
long=$work/long
mkdir -p "$long"
sed -e 's/^spp = 1$/spp = 4000/' "$work/s.toml" >"$long/probe.toml"
t0=$(date +%s.%N)
(cd "$long" && "$bin" render probe.toml -o probe.exr --threads 1 2>/dev/null) || fail "the probe render failed"
t1=$(date +%s.%N)
spp=$(awk -v a="$t0" -v b="$t1" 'BEGIN { t = b - a; if (t < 0.01) t = 0.01; n = int(4000 * 50 / t); print (n < 4000 ? 4000 : n) }')
sed -e "s/^spp = 1\$/spp = $spp/" "$work/s.toml" >"$long/s.toml"
start=$(date +%s)
(cd "$long" && "$bin" render s.toml -o ref.exr --threads 1 2>/dev/null) &
ref_pid=$!
cat >"$long/job.sh" <<SH
#!/bin/bash
#SBATCH --time=1 --signal=B:TERM@50 --requeue --open-mode=append
echo "run \${SLURM_RESTART_COUNT:-0}"
'$bin' render s.toml -o frame.exr --threads 1 --checkpoint 10m --resume &
pid=\$!
trap 'kill -TERM \$pid' TERM
wait \$pid; rc=\$?
[ \$rc -gt 128 ] && { wait \$pid; rc=\$?; }
echo "exit \$rc"
[ \$rc -eq 75 ] && scontrol requeue "\$SLURM_JOB_ID"
exit \$rc
SH
job=$(cd "$long" && sbatch --parsable --chdir="$long" --output="$long/job.out" job.sh) \
    || fail "sbatch of the requeue job failed"
for _ in $(seq 900); do
    [[ -f $long/frame.exr ]] && ! squeue -h -j "$job" 2>/dev/null | grep -q . && break
    sleep 1
done
wait "$ref_pid" || fail "the reference render failed"
took=$(($(date +%s) - start))
[[ -f $long/frame.exr ]] || fail "the requeued job did not finish: $(cat "$long/job.out")"
grep -q "exit 75" "$long/job.out" || fail "the job was never checkpointed by its signal: $(cat "$long/job.out")"
cmp "$long/ref.exr" "$long/frame.exr" || fail "the requeued render's EXR differs"
cmp "$long/ref.png" "$long/frame.png" || fail "the requeued render's PNG differs"
[[ ! -e $long/frame.exr.checkpoint ]] || fail "the checkpoint was left behind"
runs=$(grep -c '^run ' "$long/job.out")
echo "slurm-test: ok: a render of $spp spp (about 50 s of a core) in one-minute jobs was checkpointed, requeued $((runs - 1)) times, and finished byte for byte (${took} s)"

# docs/batch.md's shares: one frame as a 4-task array, `--passes $SLURM_ARRAY_TASK_ID/4`, then
# `merge`. The tasks' shares and the merged pair must be byte for byte those of the same four
# shares rendered outside Slurm and merged (that the merge equals the one-node render to float
# rounding is tests/it/checkpoint.rs's). A missing or doubled share would fail the merge.
shares=$work/shares
mkdir -p "$shares/array" "$shares/local"
sed -e 's/^spp = 1$/spp = 64/' "$work/s.toml" >"$shares/s.toml"
start=$(date +%s)
sbatch --wait --array=0-3 --chdir="$shares/array" --output="$tmp/share-%a.out" \
    --wrap="'$bin' render ../s.toml -o frame.exr --threads 1 --passes \$SLURM_ARRAY_TASK_ID/4" >/dev/null \
    || fail "the share array failed: $(cat "$tmp"/share-*.out 2>/dev/null)"
for i in 0 1 2 3; do
    (cd "$shares/local" && "$bin" render ../s.toml -o frame.exr --threads 1 --passes "$i/4" 2>/dev/null) \
        || fail "the local share $i failed"
    cmp "$shares/local/frame.exr.share-$i-of-4" "$shares/array/frame.exr.share-$i-of-4" \
        || fail "the array's share $i differs"
done
for d in array local; do
    (cd "$shares/$d" && "$bin" merge frame.exr.share-*-of-4 -o frame.exr 2>/dev/null) || fail "the $d merge failed"
done
cmp "$shares/local/frame.exr" "$shares/array/frame.exr" || fail "the merged EXRs differ"
cmp "$shares/local/frame.png" "$shares/array/frame.png" || fail "the merged PNGs differ"
echo "slurm-test: ok: one frame as a 4-task array of shares merged to the bytes of the shares rendered outside Slurm ($(($(date +%s) - start)) s)"
