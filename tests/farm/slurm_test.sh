#!/usr/bin/env bash
# End-to-end farm test on a real one-node SLURM cluster (started here, stopped on exit):
#   1. slurm_submit.sh: sim (frames 1-5) -> mesh array (frames 1-6) -> check job
#   2. frames 1-5 meshed, frame 6 (never simulated) fails with exit code 3, the check job
#      fails and names frame 6; per-task logs; no temporary files left
#   3. a mesh task cancelled while it runs, then re-run alone: byte-identical outputs
# Exit 77 (ctest SKIP) when SLURM cannot be installed or started here.
#   slurm_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=$(cd "$here/../../tools/farm" && pwd)
check_py=$(cd "$here/../../tools" && pwd)/h5part_check.py
. "$here/farm_args.sh"
parse_farm_args "$@"

fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }
show() { cat "$@" 2> /dev/null || true; }
t0=$SECONDS
phase() { echo "--- [$(( SECONDS - t0 )) s] $*"; }

# shellcheck source=slurm_cluster.sh
source "$here/slurm_cluster.sh"
mkdir -p "$work"
trap 'slurm_stop' EXIT
rc=0; slurm_start "$work/slurm" || rc=$?
[ $rc -eq 0 ] || exit $rc

# state ID -> "STATE EXIT" of a job or array task (e.g. 12_3), from scontrol (kept 300 s).
state() { scontrol show job -o "$1" 2> /dev/null | head -1 |
          sed -E 's/.*JobState=([A-Z_]+).* ExitCode=([0-9]+):([0-9]+).*/\1 \2:\3/'; }
# wait_jobs SECONDS ID... : until none of the jobs is pending or running.
wait_jobs() {
  local limit=$((SECONDS + $1)); shift
  local ids; ids=$(IFS=,; echo "$*")
  while [ -n "$(squeue -h -j "$ids" 2> /dev/null)" ]; do
    [ $SECONDS -lt $limit ] || { fail "jobs $ids still queued after the time limit"; squeue; return 1; }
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
              [ ! -e mesh/tiny.0003.vdb ] || fail "a cancelled task left mesh/tiny.0003.vdb" ;;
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
