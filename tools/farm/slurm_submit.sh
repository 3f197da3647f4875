#!/usr/bin/env bash
# Submits a shot to SLURM as three jobs (four with --tiles):
#   1. sim    aniso_sph SCENE --out CACHE --frames SIM_FRAMES            (one job)
#   2. mesh   slurm_mesh_array.sh, one array task per frame        (--dependency=afterok:sim)
#             with --tiles NxMxK: one task per tile and frame (--tile I/N: a partial each)
#   2b. merge with --tiles: one task per frame, --merge            (--dependency=afterok:mesh)
#   3. check  check_frames.py: every output of every frame exists  (--dependency=afterany:mesh
#             or merge)
# The check job exits 1 and lists the missing frames when any frame failed.
#
#   tools/farm/slurm_submit.sh --scene scenes/default.json --cache 'cache/fluid.$F4.h5part' \
#       --frames 1-50 -- --vdb 'mesh/fluid.$F4.vdb' --obj 'mesh/fluid.$F4.obj'
#
# Everything after -- goes to vdb_aniso_mesh (its options without INPUT and --frame).
# Run it from the shot folder: relative paths are relative to the current directory, which is
# also the jobs' working directory (it must be on storage the compute nodes share).
# Binaries: $ANISO_SPH, $VDB_ANISO_MESH, else aniso_sph / vdb_aniso_mesh on PATH.
# Prints the three job ids (also on stdout as "jobs: SIM MESH CHECK"). Exit: 0 submitted,
# 2 bad command line, 1 sbatch refused a job (jobs already submitted are cancelled).
set -euo pipefail

usage() {
  cat <<'EOF'
usage: slurm_submit.sh --cache PATTERN --frames LIST [--scene SCENE.json | --no-sim] [options] -- MESH_OPTIONS
  --scene FILE        scene for aniso_sph (required unless --no-sim)
  --cache PATTERN     per-frame cache, e.g. 'cache/fluid.$F4.h5part' (sim output, mesh input)
  --frames LIST       frames to mesh: 1-240, 1-240x2, 1-10,20
  --sim-frames LIST   frames to simulate (default: --frames; the sim always starts at t = 0)
  --no-sim            mesh an existing cache: no sim job, the array starts at once
  --sim-resume        pass --resume to aniso_sph (continue from its checkpoint after a requeue)
  --sim-args "ARGS"   more aniso_sph options, e.g. "--particle-radius 0.01"
  --sim-cpus N        CPUs of the sim job (default 8)
  --mesh-cpus N       CPUs per mesh task (default 4); --threads follows it
  --mesh-mem SIZE     memory per mesh task, e.g. 16G (default: the partition's default)
  --max-running N     at most N mesh tasks at a time (array throttle %N)
  --max-retries N     requeues of a mesh task that failed with exit 4 or 5 (default 2; 0: none);
                      exits 1-3 are never retried (slurm_mesh_array.sh)
  --frame-offset K    array task id = frame - K (task ids stop at MaxArraySize - 1)
  --tiles NxMxK       each frame as N*M*K tile tasks (task id (frame - K) * tiles + I), then a
                      merge array (one task a frame) once every tile task succeeded (afterok)
  --partition P       partition for all jobs (default: the cluster's default)
  --time T            time limit per job, e.g. 2:00:00 (default: the partition's)
  --name NAME         job name prefix (default: the cache file name without frame and extension)
  --logs DIR          log folder (default: logs); per-task logs DIR/mesh_<job>_<task>.log
EOF
  exit 2
}
die() { echo "slurm_submit: error: $*" >&2; exit 2; }

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
scene="" cache="" frames="" sim_frames="" no_sim=0 sim_resume=0 sim_args="" sim_cpus=8 mesh_cpus=4
mesh_mem="" max_running="" max_retries=2 offset=0 partition="" time_limit="" name="" logs=logs tiles=""
while [ $# -gt 0 ]; do
  case $1 in
    --scene) scene=${2:?}; shift ;;
    --cache) cache=${2:?}; shift ;;
    --frames) frames=${2:?}; shift ;;
    --sim-frames) sim_frames=${2:?}; shift ;;
    --no-sim) no_sim=1 ;;
    --sim-resume) sim_resume=1 ;;
    --sim-args) sim_args=${2?}; shift ;;
    --sim-cpus) sim_cpus=${2:?}; shift ;;
    --mesh-cpus) mesh_cpus=${2:?}; shift ;;
    --mesh-mem) mesh_mem=${2:?}; shift ;;
    --max-running) max_running=${2:?}; shift ;;
    --max-retries) max_retries=${2:?}; shift ;;
    --frame-offset) offset=${2:?}; shift ;;
    --tiles) tiles=${2:?}; shift ;;
    --partition) partition=${2:?}; shift ;;
    --time) time_limit=${2:?}; shift ;;
    --name) name=${2:?}; shift ;;
    --logs) logs=${2:?}; shift ;;
    -h|--help) usage ;;
    --) shift; break ;;
    *) echo "slurm_submit: unknown option '$1' (vdb_aniso_mesh options go after --)" >&2; usage ;;
  esac
  shift
done
mesh_opts=("$@")

[ -n "$cache" ] && [ -n "$frames" ] || usage
[ $no_sim -eq 1 ] || [ -f "$scene" ] || die "scene '$scene' not found (--scene FILE, or --no-sim)"
case $max_retries in ''|*[!0-9]*) die "--max-retries '$max_retries': must be a whole number >= 0" ;; esac
[ ${#mesh_opts[@]} -gt 0 ] || die "no vdb_aniso_mesh options after --: give at least --vdb or --obj"
command -v sbatch > /dev/null || die "sbatch not found: is this a SLURM submit host?"

# Outputs the check job looks for: the --vdb/--obj patterns of the mesh options.
outputs=()
for ((i = 0; i < ${#mesh_opts[@]}; i++)); do
  case ${mesh_opts[i]} in
    --vdb|--obj) outputs+=("${mesh_opts[i+1]:-}") ;;
    --vdb=*|--obj=*) outputs+=("${mesh_opts[i]#*=}") ;;
    --frame|--frames|--frame=*|--frames=*) die "give frames with --frames before --, not after" ;;
  esac
done
[ ${#outputs[@]} -gt 0 ] || die "the mesh options have neither --vdb nor --obj: nothing to check"

per_frame=1
if [ -n "$tiles" ]; then
  [[ $tiles =~ ^([0-9]+)x([0-9]+)x([0-9]+)$ ]] || die "--tiles '$tiles': must be NxMxK"
  per_frame=$(( BASH_REMATCH[1] * BASH_REMATCH[2] * BASH_REMATCH[3] ))
  [ "$per_frame" -ge 2 ] || die "--tiles '$tiles': fewer than 2 tiles"
  mesh_opts+=(--tiles "$tiles")
fi
# Frame list -> array spec (also validates the list; the same syntax as vdb_aniso_mesh); with
# tiles, the tile tasks' ids (frame - offset) * tiles + I.
arrays=$(python3 - "$here" "$frames" "$offset" "$per_frame" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
import framespec
try:
    frames, offset, n = framespec.parse_frames(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    print(framespec.slurm_array(frames, offset))
    print(framespec.slurm_array([(f - offset) * n + i for f in frames for i in range(n)]))
except ValueError as e:
    sys.exit(f"slurm_submit: error: --frames / --frame-offset: {e}")
EOF
) || exit 2
{ read -r frame_array; read -r array; } <<< "$arrays"
max_id=$(tr ',:' '\n\n' <<< "$array" | tr '-' '\n' | sort -n | tail -1)
max_array=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" {print $3}')
if [ -n "$max_array" ] && [ "$max_id" -ge "$max_array" ]; then
  die "array task id $max_id >= MaxArraySize $max_array: use --frame-offset (e.g. $(( max_id - max_id % 1000 )))"
fi
[ -z "$max_running" ] || array="$array%$max_running"

# Absolute binaries, so the nodes run what was found here (shared storage assumed).
abs_exe() { local p; p=$(command -v "$1") || die "'$1' not found (set $2 or PATH)"; realpath "$p"; }
[ $no_sim -eq 1 ] || sim_exe=$(abs_exe "${ANISO_SPH:-aniso_sph}" ANISO_SPH)
mesh_exe=$(abs_exe "${VDB_ANISO_MESH:-vdb_aniso_mesh}" VDB_ANISO_MESH)
[ -n "$name" ] || { name=$(basename "$cache"); name=${name%%.*}; }
mkdir -p "$logs" "$(dirname "$cache")"
for o in "${outputs[@]}"; do mkdir -p "$(dirname "$o")"; done

common=(--parsable --chdir "$PWD" --kill-on-invalid-dep=yes)
[ -z "$partition" ] || common+=(--partition "$partition")
[ -z "$time_limit" ] || common+=(--time "$time_limit")
submitted=()
# The sim and check jobs are short bash scripts given to sbatch on stdin.
stdin_script=$(mktemp)
trap 'rm -f "$stdin_script"' EXIT
job_script() { printf '#!/usr/bin/env bash\nset -euo pipefail\nexec %s\n' "$(printf '%q ' "$@")" > "$stdin_script"; }
# submit ARGS... prints the job id (run in $(...): record it in submitted afterwards);
# on failure it cancels the jobs submitted before and exits 1.
submit() {
  local out
  if ! out=$(sbatch "${common[@]}" "$@" 2>&1 < "$stdin_script"); then
    echo "slurm_submit: sbatch failed: $out" >&2
    [ ${#submitted[@]} -eq 0 ] || scancel "${submitted[@]}" || true
    exit 1
  fi
  echo "${out%%;*}"                   # --parsable prints "id" or "id;cluster"
}

sim_dep=()
sim_id="-"
if [ $no_sim -eq 0 ]; then
  sim_cmd=("$sim_exe" "$scene" --out "$cache" --frames "${sim_frames:-$frames}" --threads "$sim_cpus" -v)
  [ $sim_resume -eq 0 ] || sim_cmd+=(--resume)
  read -r -a extra <<< "$sim_args"
  sim_cmd+=(${extra[@]+"${extra[@]}"})   # set -u on bash <= 4.3: "${a[@]}" of an empty a fails
  job_script "${sim_cmd[@]}"
  sim_id=$(submit --job-name "$name-sim" --cpus-per-task "$sim_cpus" --output "$logs/sim_%j.log")
  submitted+=("$sim_id")
  sim_dep=(--dependency "afterok:$sim_id")
fi

exports="ALL,VDB_ANISO_MESH=$mesh_exe,FRAME_OFFSET=$offset,MESH_MAX_RETRIES=$max_retries"
[ -z "$tiles" ] || exports+=",TILES_PER_FRAME=$per_frame"
mesh_args=(--job-name "$name-mesh" --array "$array" --cpus-per-task "$mesh_cpus"
           --output "$logs/mesh_%A_%a.log" --open-mode append --requeue --export "$exports")
[ -z "$mesh_mem" ] || mesh_args+=(--mem "$mesh_mem")
mesh_id=$(submit ${sim_dep[@]+"${sim_dep[@]}"} "${mesh_args[@]}" "$here/slurm_mesh_array.sh" "$cache" "${mesh_opts[@]}")
submitted+=("$mesh_id")
last_id=$mesh_id merge_id="-"
if [ -n "$tiles" ]; then
  # A frame's merge reads every tile's partial: it starts once the whole tile array succeeded.
  merge_args=(--job-name "$name-merge" --array "$frame_array" --cpus-per-task "$mesh_cpus"
              --output "$logs/merge_%A_%a.log" --open-mode append --requeue
              --export "ALL,VDB_ANISO_MESH=$mesh_exe,FRAME_OFFSET=$offset,MESH_MAX_RETRIES=$max_retries,MERGE_TILES=1")
  [ -z "$mesh_mem" ] || merge_args+=(--mem "$mesh_mem")
  merge_id=$(submit --dependency "afterok:$mesh_id" "${merge_args[@]}" "$here/slurm_mesh_array.sh" "$cache" "${mesh_opts[@]}")
  submitted+=("$merge_id")
  last_id=$merge_id
fi

job_script python3 "$here/check_frames.py" --frames "$frames" "${outputs[@]}"
check_id=$(submit --job-name "$name-check" --dependency "afterany:$last_id" --cpus-per-task 1 \
  --output "$logs/check_%j.log")

echo "slurm_submit: sim $sim_id -> mesh $mesh_id (array $array) -> merge $merge_id -> check $check_id; logs in $logs/" >&2
echo "slurm_submit: watch: squeue -j $(IFS=,; echo "${submitted[*]},$check_id")   result: cat $logs/check_$check_id.log" >&2
echo "jobs: $sim_id $mesh_id $check_id"
[ -z "$tiles" ] || echo "merge: $merge_id"
