#!/usr/bin/env bash
# A one-node Slurm cluster on the loopback (munged, slurmctld, slurmd from Debian's packages, with
# a throwaway slurm.conf, munge key, state and spool in a temporary folder, on unusual ports) runs
# the default scene as a four-task job array with scripts/slurm/submit.sh (tasks: `run --shard`,
# gather: `export`); the gathered .glb, top .usda and clip manifest must be byte-identical to a
# single-process `blobflow run` of the same frames, each task's meshes, USD clips and the manifest
# too (the clips the tasks' own, not written again by the gather), the .vdb grids voxel for voxel;
# each task leaves its frames' glTF parts (NAME_glb.####.part), recorded, for the gather. Then a
# task that fails for good: the gather is cancelled and no shot is written, `export` names the
# missing frames (exit 2), and the resubmission completes with the same shot; and a task requeued
# while it runs (`scontrol requeue`): the gather waits for it, and the shot is the same.
#
#   job_array_test.sh BLOBFLOW VDB_EQUAL SOURCE_DIR
#
# Environment: BLOBFLOW_SLURM_FRAMES (default 1-8: ~2 s a frame at preview quality),
# BLOBFLOW_SLURM_TASKS (default 4), BLOBFLOW_SLURM_KEEP=1 keeps the temporary folder.
# Exit 0 passed, 1 failed, 77 skipped (no root, or the Slurm or munge packages missing).
# Every daemon it starts is stopped on exit, whatever the outcome.
set -euo pipefail

blobflow=$(realpath "$1") vdb_equal=$(realpath "$2") src=$(realpath "$3")
frames=${BLOBFLOW_SLURM_FRAMES:-1-8}
tasks=${BLOBFLOW_SLURM_TASKS:-4}
scene=$src/configs/stomphia_escape.json
name=stomphia_escape

skip() { echo "SKIPPED: $*" >&2; exit 77; }
fail() { echo "FAILED: $*" >&2; exit 1; }
say() { echo "[$(date +%T)] $*" >&2; }

# ---- preconditions: what the machine must offer, else skip ------------------------------------
[ "$(id -u)" -eq 0 ] ||
  skip "the Slurm daemons run as root here (slurmd starts jobs, SlurmUser=root); run as root"
for tool in munged munge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
  command -v "$tool" >/dev/null || PATH=$PATH:/usr/sbin:/sbin command -v "$tool" >/dev/null ||
    skip "$tool not found: install slurmctld slurmd slurm-client munge (scripts/setup.sh --test does)"
done
export PATH=$PATH:/usr/sbin:/sbin
command -v ss >/dev/null || skip "ss (iproute2) not found: needed to pick free ports"

# ---- a private cluster in a temporary folder ---------------------------------------------------
tmp=$(mktemp -d /tmp/blobflow_slurm.XXXXXX)
chmod 711 "$tmp"  # munged wants every folder above its socket searchable
conf=$tmp/slurm.conf
pids=()  # daemons, in start order
one_pid=""  # the single-process run while it runs
ctld_pid=""

# Every process of this cluster carries SLURM_CONF=$conf in its environment (the daemons, the
# slurmstepd they start, the jobs); the test script itself does not (it never exports it).
cluster_pids() {
  grep -lsxzF "SLURM_CONF=$conf" /proc/[0-9]*/environ | sed -E 's|^/proc/([0-9]+)/environ$|\1|' |
    grep -vx "$$" || true
}
# A daemon still running: alive and not a zombie waiting for this script to reap it.
running() { [ -r "/proc/$1/stat" ] && ! grep -q '^[0-9]* ([^)]*) Z' "/proc/$1/stat"; }

cleanup() {
  local rc=$?
  set +e
  # Cancel the jobs while the controller still runs, waiting at most 15 s (blobflow finishes its
  # frame on SIGTERM); a signal to the whole process group may be stopping it already, so every
  # client call is bounded.
  if [ -n "$ctld_pid" ] && running "$ctld_pid"; then
    SLURM_CONF=$conf timeout 5 scancel --quiet --user=root 2>/dev/null
    local until=$((SECONDS + 15))
    while [ $SECONDS -lt $until ] &&
          [ -n "$(SLURM_CONF=$conf timeout 3 squeue -h 2>/dev/null)" ]; do
      sleep 0.5
    done
  fi
  local p
  [ -n "$one_pid" ] && kill "$one_pid" 2>/dev/null && wait "$one_pid" 2>/dev/null
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  # Anything of this cluster still alive (a job step left behind by a killed slurmd): by its id.
  for p in $(cluster_pids); do kill -KILL "$p" 2>/dev/null; done
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
    for log in "$tmp"/munged.log "$tmp"/slurmctld.log "$tmp"/slurmd.log "$tmp"/array/slurm/*.log; do
      [ -f "$log" ] && { echo "---- $log (last 20 lines)" >&2; tail -n 20 "$log" >&2; }
    done
  fi
  if [ "${BLOBFLOW_SLURM_KEEP:-}" = 1 ]; then echo "kept $tmp" >&2; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Two free TCP ports in 20000-29999, one for slurmctld and one for slurmd.
port_free() { [ -z "$(ss -Htan "( sport = :$1 )")" ]; }
ctld_port="" slurmd_port=""
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 10000))
  if port_free "$p" && port_free $((p + 1)); then ctld_port=$p slurmd_port=$((p + 1)); break; fi
done
[ -n "$ctld_port" ] || fail "no two free ports found in 20000-29999"

# munge: a fresh key, the socket in the temporary folder.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge/munge.socket
SLURM_CONF=$conf munged --foreground --force --socket="$socket" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" \
  --log-file="$tmp/munged.log" >>"$tmp/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
echo probe | munge --socket="$socket" | unmunge --socket="$socket" >/dev/null ||
  fail "munged did not start (see $tmp/munged.log)"

# The node as slurmd sees this machine (CPUs, sockets, cores, threads, RealMemory).
hardware=$(slurmd -C | head -n 1 | sed 's/^NodeName=[^ ]* //')
[[ $hardware == *CPUs=* ]] || fail "slurmd -C gave no hardware line: $hardware"
cat >"$conf" <<CONF
# Throwaway one-node cluster of tests/end_to_end/slurm/job_array_test.sh.
ClusterName=blobflowtest
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
ReturnToService=2
SchedulerParameters=sched_min_interval=200000
NodeName=localhost NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=blobflow Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

say "starting slurmctld (port $ctld_port) and slurmd (port $slurmd_port) in $tmp"
SLURM_CONF=$conf slurmctld -D -i -f "$conf" >>"$tmp/slurmctld.out" 2>&1 &
ctld_pid=$!
pids+=($!)
SLURM_CONF=$conf slurmd -D -f "$conf" -N localhost >>"$tmp/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 60); do
  state=$(SLURM_CONF=$conf sinfo -h -n localhost -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  for p in "${pids[@]}"; do running "$p" || fail "a daemon exited (pid $p): see the logs below"; done
  sleep 0.5
done
[ "$state" = idle ] || fail "the node did not become idle in 30 s (state: '${state:-none}')"
say "node idle"

# ---- the job array, through the repository's script --------------------------------------------
array_dir=$tmp/array
submitted=$(SLURM_CONF=$conf BLOBFLOW=$blobflow \
            "$src/scripts/slurm/submit.sh" "$scene" "$array_dir" "$tasks" --frames "$frames")
echo "$submitted" >&2
array_job=$(awk '$1 == "frames" {print $2}' <<<"$submitted")
gather_job=$(awk '$1 == "gather" {print $2}' <<<"$submitted")
[[ $array_job =~ ^[0-9]+$ && $gather_job =~ ^[0-9]+$ ]] || fail "submit.sh printed no job ids"

# The same frames in one process, meanwhile (the cluster's scheduling leaves cores idle).
one_dir=$tmp/one
"$blobflow" run "$scene" --out "$one_dir" --frames "$frames" --quiet 2>"$tmp/one.log" &
one_pid=$!

# Waits for jobs (a comma-separated list) to leave the queue, at most 240 s: the machine may be
# busy.
wait_for_jobs() {
  for _ in $(seq 480); do
    [ -z "$(SLURM_CONF=$conf squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "the jobs did not finish in 240 s: $(SLURM_CONF=$conf squeue)"
}
# Wait for both jobs, then check how each task ended.
wait_for_jobs "$array_job,$gather_job"
job_states() {  # JOBID: "JOBID[_TASK] STATE EXITCODE", a line per array task
  SLURM_CONF=$conf scontrol -o show job "$1" |
    sed -E -e 's/^JobId=([0-9]+) (.* )?ArrayTaskId=([0-9]+)/JobId=\1_\3 \2/' \
           -e 's/^JobId=([0-9_]+) .*JobState=([A-Z_]+) .*ExitCode=([0-9:]+).*/\1 \2 \3/'
}
states=$(job_states "$array_job")
echo "$states" >&2
[ "$(grep -c ' COMPLETED 0:0$' <<<"$states")" -eq "$tasks" ] ||
  fail "not every one of the $tasks array tasks completed"
[ "$(job_states "$gather_job")" = "$gather_job COMPLETED 0:0" ] ||
  fail "the gather job did not complete: $(job_states "$gather_job")"
say "array and gather jobs completed"

# ---- the comparison with the single process ----------------------------------------------------
one_rc=0
wait "$one_pid" || one_rc=$?
one_pid=""
[ "$one_rc" -eq 0 ] || fail "the single-process run failed ($one_rc): $(cat "$tmp/one.log")"
say "single-process run done"

first=${frames%-*} last=${frames#*-}
checked=0
for ((f = first; f <= last; f++)); do
  n=$(printf %04d "$f")
  for file in "$name.$n.vdb" "${name}_mesh.$n.ply" "${name}_state.$n.json" "${name}_clip.$n.usda"; do
    [ -f "$array_dir/$file" ] || fail "the array wrote no $file"
    [ -f "$one_dir/$file" ] || fail "the single run wrote no $file"
  done
  "$vdb_equal" "$array_dir/$name.$n.vdb" "$one_dir/$name.$n.vdb" || fail "frame $f: grids differ"
  cmp "$array_dir/${name}_mesh.$n.ply" "$one_dir/${name}_mesh.$n.ply" || fail "frame $f: meshes differ"
  cmp "$array_dir/${name}_state.$n.json" "$one_dir/${name}_state.$n.json" ||
    fail "frame $f: creature states differ"
  cmp "$array_dir/${name}_clip.$n.usda" "$one_dir/${name}_clip.$n.usda" || fail "frame $f: USD clips differ"
  # The task's clip, not one the gather wrote again: older than the top stage, and recorded.
  [ "$array_dir/${name}_clip.$n.usda" -ot "$array_dir/$name.usda" ] ||
    fail "frame $f: the gather wrote the clip again"
  grep -qF "\"${name}_clip.$n.usda\"" "$array_dir/$name.$n.record.json" ||
    fail "frame $f: the task's record does not list its clip"
  # The task's glTF part, recorded: what the gather appended instead of encoding the frame.
  [ -f "$array_dir/${name}_glb.$n.part" ] || fail "frame $f: the task wrote no glTF part"
  grep -qF "\"${name}_glb.$n.part\"" "$array_dir/$name.$n.record.json" ||
    fail "frame $f: the task's record does not list its glTF part"
  checked=$((checked + 1))
done
for file in "$name.glb" "$name.usda" "${name}_clip_manifest.usda" blobflow.json; do
  cmp "$array_dir/$file" "$one_dir/$file" || fail "$file differs between the array and one process"
done
# No leftover temporary files, and no frame outside the requested ones.
leftovers=$(cd "$array_dir" && ls | grep -F .tmp. || true)
[ -z "$leftovers" ] || fail "temporary files left in the array's folder: $leftovers"
for file in "$array_dir/$name".[0-9][0-9][0-9][0-9].vdb; do
  f=$((10#$(basename "$file" .vdb | sed 's/.*\.//')))
  [ "$f" -ge "$first" ] && [ "$f" -le "$last" ] || fail "the array wrote frame $f, outside $frames"
done
say "$tasks tasks, $checked frames ($frames): .glb, .usda, clips, manifests and meshes" \
    "byte-identical, grids equal voxel for voxel"

# ---- a task that fails for good: never a shot with a hole ---------------------------------------
# A directory where task 2's first mesh cache goes makes that task fail (exit 3). The gather,
# which waits for every task to succeed, is cancelled and writes nothing; `export` by hand
# refuses the folder (exit 2) naming the frames the failed task did not make. Once the cause is
# gone, the same submission completes, with the single process's shot.
failing_dir=$tmp/failing
second=$(printf %04d $((first + 1)))
mkdir -p "$failing_dir/${name}_mesh.$second.ply"
submitted=$(SLURM_CONF=$conf BLOBFLOW=$blobflow \
            "$src/scripts/slurm/submit.sh" "$scene" "$failing_dir" "$tasks" --frames "$frames")
array_job=$(awk '$1 == "frames" {print $2}' <<<"$submitted")
gather_job=$(awk '$1 == "gather" {print $2}' <<<"$submitted")
wait_for_jobs "$array_job,$gather_job"
states=$(job_states "$array_job")
grep -qE "^[0-9]+_2 FAILED 3:0$" <<<"$states" || fail "task 2 did not fail with exit 3: $states"
[[ $(job_states "$gather_job") == "$gather_job CANCELLED "* ]] ||
  fail "the gather of a failed array was not cancelled: $(job_states "$gather_job")"
for file in "$name.glb" "$name.usda"; do
  [ ! -e "$failing_dir/$file" ] || fail "a shot with a hole: $file written"
done
export_rc=0
"$blobflow" export "$failing_dir" --frames "$frames" 2>"$tmp/export.err" || export_rc=$?
[ "$export_rc" -eq 2 ] || fail "export of the incomplete folder: exit $export_rc, not 2"
grep -qE "^blobflow: error: $failing_dir: frames? $((first + 1))(, [0-9]+)* of [0-9]+-[0-9]+ ha(s|ve) no mesh" \
  "$tmp/export.err" || fail "export did not name the missing frames: $(cat "$tmp/export.err")"
rmdir "$failing_dir/${name}_mesh.$second.ply"
submitted=$(SLURM_CONF=$conf BLOBFLOW=$blobflow \
            "$src/scripts/slurm/submit.sh" "$scene" "$failing_dir" "$tasks" --frames "$frames")
array_job=$(awk '$1 == "frames" {print $2}' <<<"$submitted")
gather_job=$(awk '$1 == "gather" {print $2}' <<<"$submitted")
wait_for_jobs "$array_job,$gather_job"
[ "$(job_states "$gather_job")" = "$gather_job COMPLETED 0:0" ] ||
  fail "the resubmitted gather did not complete: $(job_states "$gather_job")"
for file in "$name.glb" "$name.usda" "${name}_clip_manifest.usda"; do
  cmp "$failing_dir/$file" "$one_dir/$file" || fail "$file differs after the resubmission"
done
say "a failed task left no shot, export named its frames, the resubmission completed"

# ---- a task requeued while it runs (a pre-empted farm task): the gather waits for it ----------
requeue_dir=$tmp/requeued
submitted=$(SLURM_CONF=$conf BLOBFLOW=$blobflow \
            "$src/scripts/slurm/submit.sh" "$scene" "$requeue_dir" "$tasks" --frames "$frames")
array_job=$(awk '$1 == "frames" {print $2}' <<<"$submitted")
gather_job=$(awk '$1 == "gather" {print $2}' <<<"$submitted")
for _ in $(seq 2400); do  # task 2's first frame complete: it is inside its second
  [ -f "$requeue_dir/$name.$second.record.json" ] && break
  sleep 0.05
done
SLURM_CONF=$conf scontrol requeue "${array_job}_2" || fail "scontrol requeue ${array_job}_2 failed"
say "task 2 requeued"
# Slurm holds a requeued job back (Reason=BeginTime, a minute or two): made eligible now.
for _ in $(seq 100); do
  SLURM_CONF=$conf scontrol -o show job "${array_job}_2" | grep -q 'JobState=PENDING' && break
  sleep 0.1
done
SLURM_CONF=$conf scontrol update JobId="${array_job}_2" StartTime=now >&2 ||
  say "task 2 not made eligible at once: the test waits for Slurm's delay"
wait_for_jobs "$array_job,$gather_job"
SLURM_CONF=$conf scontrol -o show job "${array_job}_2" | grep -q 'Restarts=1' ||
  fail "task 2 was not restarted: $(SLURM_CONF=$conf scontrol -o show job "${array_job}_2")"
[ "$(job_states "$gather_job")" = "$gather_job COMPLETED 0:0" ] ||
  fail "the gather after a requeue did not complete: $(job_states "$gather_job")"
for file in "$name.glb" "$name.usda" "${name}_clip_manifest.usda"; do
  cmp "$requeue_dir/$file" "$one_dir/$file" || fail "$file differs after the requeue"
done
leftovers=$(cd "$requeue_dir" && ls | grep -F .tmp. || true)
[ -z "$leftovers" ] || fail "temporary files left after the requeue: $leftovers"
say "passed; and a requeued task was waited for, the shot the same"
