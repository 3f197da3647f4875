#!/usr/bin/env bash
# Farm tiles on a real one-node SLURM cluster (started here, stopped on exit): slurm_submit.sh
# --tiles 2x2x2 submits sim -> 8 tile tasks (one array, --tile I/8) -> the merge (afterok on the
# tile array) -> check; the merged frame must be the untiled one: the .vdb byte for byte, the
# OBJ the same vertices and triangles (tile_farm_test.py checks the same without SLURM).
# Exit 77 (ctest SKIP) when SLURM cannot be installed or started here.
#   slurm_tiles_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
farm=$(cd "$here/../../tools/farm" && pwd)
# shellcheck source=farm_args.sh
. "$here/farm_args.sh"
parse_farm_args "$@"


# shellcheck source=slurm_cluster.sh
source "$here/slurm_cluster.sh"
mkdir -p "$work"
trap 'slurm_stop' EXIT
rc=0; slurm_start "$work/slurm" || rc=$?
[ $rc -eq 0 ] || exit $rc

# shellcheck source=slurm_jobs.sh
source "$here/slurm_jobs.sh"

shot=$work/shot
rm -rf "$shot" && mkdir -p "$shot" && cd "$shot"
export ANISO_SPH=$sim VDB_ANISO_MESH=$mesher
# An explicit --memory-limit: the .vdb's metadata holds the settings, and the default limit (the
# task's cgroup) differs between a SLURM task and the untiled run below.
mesh_opts=(--vdb 'mesh/tiny.$F4.vdb' --density --obj 'mesh/tiny.$F4.obj' --memory-limit 8 --voxel-size 0.25r)
out=$("$farm/slurm_submit.sh" --scene "$here/tiny_scene.json" --cache 'cache/tiny.$F4.h5part' \
        --frames 3 --sim-cpus 1 --mesh-cpus 1 --tiles 2x2x2 -- "${mesh_opts[@]}")
echo "$out"
read -r _ sim_id mesh_id check_id <<< "$(grep '^jobs:' <<< "$out")"
read -r _ merge_id <<< "$(grep '^merge:' <<< "$out")"
wait_jobs 240 "$sim_id" "$mesh_id" "$merge_id" "$check_id" || exit 1

[ "$(state "$sim_id")" = "COMPLETED 0:0" ] || fail "sim job: $(state "$sim_id")"
for i in 0 1 2 3 4 5 6 7; do   # frame 3: task ids 3 * 8 + I
  t=$(( 24 + i ))
  [ "$(state "${mesh_id}_$t")" = "COMPLETED 0:0" ] && grep -q -- "--tile $i/8" "logs/mesh_${mesh_id}_$t.log" \
    || { fail "tile task $t (tile $i): $(state "${mesh_id}_$t")"; show "logs/mesh_${mesh_id}_$t.log"; }
done
ok "8 tile tasks done"
[ "$(state "${merge_id}_3")" = "COMPLETED 0:0" ] && ok "merge task done" \
  || { fail "merge task: $(state "${merge_id}_3")"; show logs/merge_*.log; }
[ "$(state "$check_id")" = "COMPLETED 0:0" ] && ok "check job done" || fail "check job: $(state "$check_id")"

"$mesher" cache/tiny.0003.h5part --frame 3 "${mesh_opts[@]/\$F4/untiled}" -q || fail "untiled run"
cmp mesh/tiny.untiled.vdb mesh/tiny.0003.vdb && ok "merged .vdb byte-identical to the untiled one" \
  || fail "merged .vdb differs from the untiled one"
python3 "$here/../support/obj_compare.py" mesh/tiny.untiled.obj mesh/tiny.0003.obj && ok "merged OBJ = untiled OBJ (vertices, triangles)" || fail "OBJ differs"
[ $fails -eq 0 ] && echo "PASS: slurm tiles test" || echo "FAILED: $fails checks"
[ $fails -eq 0 ]
