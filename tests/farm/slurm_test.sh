#!/usr/bin/env bash
# End-to-end farm test on a real one-node SLURM cluster (started here, stopped on exit):
#   1. slurm_submit.sh: sim (frames 1-5) -> mesh array (frames 1-6) -> check job
#   2. frames 1-5 meshed, frame 6 (never simulated) fails with exit code 3, the check job
#      fails and names frame 6; per-task logs; no temporary files left
#   3. a mesh task cancelled while it runs, then re-run alone: byte-identical outputs
#   4. requeue: a task whose mesher fails with exit 4 once is requeued by itself and succeeds
#      (its log keeps both runs); one that always fails with 4 gives up after MESH_MAX_RETRIES;
#      exit 3 (frame 6 above) and a cancelled task are never requeued
# Exit 77 (ctest SKIP) when SLURM cannot be installed or started here.
#   slurm_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=$(cd "$here/../../tools/farm" && pwd)
check_py=$(cd "$here/../../tools" && pwd)/h5part_check.py
# shellcheck source=farm_args.sh
. "$here/farm_args.sh"
parse_farm_args "$@"

t0=$SECONDS
phase() { echo "--- [$(( SECONDS - t0 )) s] $*"; }

# shellcheck source=slurm_cluster.sh
source "$here/slurm_cluster.sh"
mkdir -p "$work"
trap 'slurm_stop' EXIT
rc=0; slurm_start "$work/slurm" || rc=$?
[ $rc -eq 0 ] || exit $rc

# shellcheck source=slurm_jobs.sh
source "$here/slurm_jobs.sh"   # state ID, wait_jobs SECONDS ID...
# restarts ID -> how many times the job or array task was requeued.
restarts() { scontrol show job -o "$1" 2> /dev/null | head -1 | sed -E 's/.* Restarts=([0-9]+).*/\1/'; }
# wait_requeued SECONDS ID: until the task ends. A requeued task waits out the begin time SLURM
# gives it (2 minutes); the test lets it start 2 s after its requeue instead (slurmd refuses to
# launch a job again within the second its earlier run was killed: "Job credential revoked").
wait_requeued() {
  local limit=$((SECONDS + $1)) since=""
  while [ -n "$(squeue -h -j "$2" 2> /dev/null)" ]; do
    [ $SECONDS -lt $limit ] || { fail "job $2 still queued after the time limit"; squeue; return 1; }
    if [ "$(squeue -h -j "$2" -o %r 2> /dev/null)" = "BeginTime" ]; then
      [ -n "$since" ] || since=$SECONDS
      [ $(( SECONDS - since )) -lt 2 ] || scontrol update JobId="$2" StartTime=now 2> /dev/null || true
    else
      since=""
    fi
    sleep 0.2
  done
}

shot=$work/shot
rm -rf "$shot" && mkdir -p "$shot" && cd "$shot"
export ANISO_SPH=$sim VDB_ANISO_MESH=$mesher
mesh_opts=(--vdb 'mesh/tiny.$F4.vdb' --obj 'mesh/tiny.$F4.obj')

phase "submit: sim 1-5, mesh 1-6 (frame 6 is not simulated), check"
out=$("$farm/slurm_submit.sh" --scene "$here/tiny_scene.json" --cache 'cache/tiny.$F4.h5part' \
        --frames 1-6 --sim-frames 1-5 --sim-cpus 1 --mesh-cpus 1 -- "${mesh_opts[@]}")
read -r _ sim_id mesh_id check_id <<< "$(grep '^jobs:' <<< "$out")"
echo "jobs: sim $sim_id mesh $mesh_id check $check_id"
wait_jobs 90 "$sim_id" "$mesh_id" "$check_id" || exit 1
phase "all jobs finished"

[ "$(state "$sim_id")" = "COMPLETED 0:0" ] && ok "sim job completed" || { fail "sim job: $(state "$sim_id")"; show logs/sim_*.log; }
for f in 1 2 3 4 5; do
  s=$(state "${mesh_id}_$f")
  [ "$s" != "COMPLETED 0:0" ] || echo "ok: mesh task $f completed"
  [ "$s" = "COMPLETED 0:0" ] || { fail "mesh task $f: $s"; show "logs/mesh_${mesh_id}_$f.log"; continue; }
  for p in cache/tiny.000$f.h5part mesh/tiny.000$f.vdb mesh/tiny.000$f.obj; do
    [ -s "$p" ] || fail "frame $f: $p missing or empty"
  done
done
python3 "$check_py" cache/tiny.000[1-5].h5part > /dev/null && ok "caches pass h5part_check" || fail "h5part_check"
[ "$(state "${mesh_id}_6")" = "FAILED 3:0" ] && ok "frame 6 task failed with exit code 3" \
  || fail "frame 6 task: '$(state "${mesh_id}_6")', expected FAILED 3:0"
grep -q "frame 6 exit 3 (input missing or invalid)" "logs/mesh_${mesh_id}_6.log" && ok "frame 6 log names the failure" \
  || { fail "frame 6 log"; show "logs/mesh_${mesh_id}_6.log"; }
[ "$(restarts "${mesh_id}_6")" = 0 ] && grep -q "frame 6: not retried (exit 3" "logs/mesh_${mesh_id}_6.log" \
  && ok "frame 6 (exit 3) not requeued" || fail "frame 6: $(restarts "${mesh_id}_6") restarts"
[ ! -e mesh/tiny.0006.vdb ] && [ ! -e mesh/tiny.0006.obj ] || fail "frame 6 left outputs"
[ "$(state "$check_id")" = "FAILED 1:0" ] && ok "check job failed (exit 1)" || fail "check job: $(state "$check_id")"
grep -q "re-run them with --frames 6$" "logs/check_$check_id.log" && ok "check job lists frame 6 as missing" \
  || { fail "check log"; show "logs/check_$check_id.log"; }
[ "$(ls logs/mesh_"${mesh_id}"_*.log | wc -l)" -eq 6 ] && ok "6 per-task logs" || fail "per-task logs: $(ls logs)"

phase "cancel a running mesh task of frame 3, then re-run it alone"
mkdir -p ref && cp mesh/tiny.0003.vdb mesh/tiny.0003.obj ref/
rm mesh/tiny.0003.vdb mesh/tiny.0003.obj
# A slower setting (finer voxels, 1 thread) so the cancel usually lands while the task runs.
slow=(--voxel-size 0.0015)
kill_id=$(sbatch --parsable --array=3 --output="logs/kill_%A_%a.log" "$farm/slurm_mesh_array.sh" \
            'cache/tiny.$F4.h5part' "${mesh_opts[@]}" "${slow[@]}")
limit=$((SECONDS + 30))
until [ "$(squeue -h -j "$kill_id" -o %t 2> /dev/null)" = "R" ] || [ $SECONDS -ge $limit ]; do sleep 0.05; done
sleep 0.3
scancel "$kill_id"
wait_jobs 30 "$kill_id" || exit 1
ks=$(state "${kill_id}_3")
echo "cancelled task: $ks"; tail -3 "logs/kill_${kill_id}_3.log" || true
case $ks in
  CANCELLED*) ok "task cancelled while running"
              [ "$(restarts "${kill_id}_3")" = 0 ] && ok "cancelled task not requeued" \
                || fail "cancelled task requeued $(restarts "${kill_id}_3") times"
              # No output, or (the cancel landed after the files were renamed into place) both
              # whole: a frame's files appear together, each complete.
              if [ -e mesh/tiny.0003.vdb ] || [ -e mesh/tiny.0003.obj ]; then
                [ -e mesh/tiny.0003.vdb ] && [ -e mesh/tiny.0003.obj ] && vdb_print mesh/tiny.0003.vdb > /dev/null \
                  && tail -c 1 mesh/tiny.0003.obj | od -An -c | grep -q '\\n' \
                  && ok "the cancel came after the frame's files were in place: both whole" \
                  || fail "a cancelled task left a partial frame 3"
              else
                ok "a cancelled task left no output"
              fi ;;
  COMPLETED*) echo "note: the task finished before the cancel arrived (nothing to check)" ;;
  *) fail "cancelled task in state $ks" ;;
esac
leftovers=$(find mesh cache -name '.tmp.*')
[ -z "$leftovers" ] && ok "no temporary files left" || fail "temporary files left: $leftovers"

rerun_id=$(sbatch --parsable --array=3 --output="logs/rerun_%A_%a.log" "$farm/slurm_mesh_array.sh" \
             'cache/tiny.$F4.h5part' "${mesh_opts[@]}")
wait_jobs 30 "$rerun_id" || exit 1
[ "$(state "${rerun_id}_3")" = "COMPLETED 0:0" ] && ok "re-run task completed" || fail "re-run: $(state "${rerun_id}_3")"
cmp ref/tiny.0003.vdb mesh/tiny.0003.vdb && cmp ref/tiny.0003.obj mesh/tiny.0003.obj \
  && ok "re-run outputs are byte-identical to the first run" || fail "re-run outputs differ"

phase "requeue: a mesher that fails with exit 4 once, one that always does"
# A stand-in mesher (the test's fault injection): exit 4, as for a full disk, while its marker
# file is missing (and then creates it), else the real mesher.
cat > flaky_mesher.sh <<EOF
#!/usr/bin/env bash
if [ ! -e "\$FLAKY_MARKER" ]; then
  echo "flaky_mesher: injected output failure (exit 4)" >&2; : > "\$FLAKY_MARKER" 2> /dev/null; exit 4
fi
exec "$mesher" "\$@"
EOF
chmod +x flaky_mesher.sh
rm -f once.marker
once_id=$(FLAKY_MARKER=$PWD/once.marker VDB_ANISO_MESH=$PWD/flaky_mesher.sh sbatch --parsable --array=2 \
            --output="logs/once_%A_%a.log" "$farm/slurm_mesh_array.sh" 'cache/tiny.$F4.h5part' --obj 'mesh_once/tiny.$F4.obj')
# Always failing: the marker's folder does not exist, so the marker is never created.
always_id=$(FLAKY_MARKER=$PWD/no/such/folder/marker VDB_ANISO_MESH=$PWD/flaky_mesher.sh MESH_MAX_RETRIES=1 \
              sbatch --parsable --array=2 --output="logs/always_%A_%a.log" "$farm/slurm_mesh_array.sh" \
              'cache/tiny.$F4.h5part' --obj 'mesh_always/tiny.$F4.obj')
wait_requeued 60 "$once_id" && wait_requeued 60 "$always_id" || exit 1
once_log=logs/once_${once_id}_2.log
[ "$(state "${once_id}_2")" = "COMPLETED 0:0" ] && [ "$(restarts "${once_id}_2")" = 1 ] \
  && ok "a task failing with exit 4 once was requeued once and completed" \
  || { fail "flaky task: $(state "${once_id}_2"), $(restarts "${once_id}_2") restarts"; show "$once_log"; }
grep -q "frame 2 exit 4 (output could not be written)" "$once_log" && grep -q "requeueing job ${once_id}_2 (retry 1 of 2)" "$once_log" \
  && grep -q "frame 2 exit 0 (ok)" "$once_log" && [ "$(grep -c "slurm_mesh_array: frame 2  job" "$once_log")" -eq 2 ] \
  && ok "the requeued task appended to its log: both runs in it" || { fail "requeued task's log"; show "$once_log"; }
cmp mesh/tiny.0002.obj mesh_once/tiny.0002.obj && ok "the requeued task's output is byte-identical" \
  || fail "the requeued task's output differs"
always_log=logs/always_${always_id}_2.log
[ "$(state "${always_id}_2")" = "FAILED 4:0" ] && [ "$(restarts "${always_id}_2")" = 1 ] \
  && grep -q "giving up (MESH_MAX_RETRIES=1)" "$always_log" \
  && ok "a task always failing with exit 4 gave up after MESH_MAX_RETRIES=1 requeue" \
  || { fail "always-failing task: $(state "${always_id}_2"), $(restarts "${always_id}_2") restarts"; show "$always_log"; }

phase "a failing sim: the mesh array is cancelled, the check job still runs and fails"
printf '{"name": "broken"}\n' > broken_scene.json          # aniso_sph: missing keys, exit 3
out=$("$farm/slurm_submit.sh" --scene broken_scene.json --cache 'cache2/b.$F4.h5part' --frames 1-3 \
        --sim-cpus 1 --mesh-cpus 1 --logs logs2 -- --obj 'mesh2/b.$F4.obj')
read -r _ sim_id mesh_id check_id <<< "$(grep '^jobs:' <<< "$out")"
wait_jobs 60 "$sim_id" "$mesh_id" "$check_id" || exit 1
[ "$(state "$sim_id")" = "FAILED 3:0" ] && ok "broken sim failed with exit code 3" || fail "broken sim: $(state "$sim_id")"
case $(state "${mesh_id}_1") in CANCELLED*) ok "mesh array cancelled (invalid dependency)" ;;
  *) fail "mesh array after a failed sim: $(state "${mesh_id}_1")" ;; esac
grep -q "re-run them with --frames 1-3$" "logs2/check_$check_id.log" && ok "check job reports frames 1-3 missing" \
  || { fail "check after a failed sim"; show "logs2/check_$check_id.log"; }

phase "done"
[ $fails -eq 0 ] && echo "PASS: slurm farm test" || echo "FAILED: $fails checks"
[ $fails -eq 0 ]
