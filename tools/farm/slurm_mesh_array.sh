#!/usr/bin/env bash
# One SLURM array task = one frame of vdb_aniso_mesh. The arguments are the vdb_aniso_mesh
# command line without --frame/--frames; the frame is SLURM_ARRAY_TASK_ID + FRAME_OFFSET.
#
#   mkdir -p logs
#   sbatch --array=1-240 --output='logs/mesh_%A_%a.log' tools/farm/slurm_mesh_array.sh \
#       'cache/fluid.$F4.h5part' --vdb 'mesh/fluid.$F4.vdb' --obj 'mesh/fluid.$F4.obj'
#
# Environment (sbatch passes the submitting shell's environment on by default):
#   VDB_ANISO_MESH  the mesher (default: vdb_aniso_mesh on PATH)
#   FRAME_OFFSET    added to the task id (default 0); array ids stop at MaxArraySize - 1
#                   (1000 by default), so shots at 1001-1240 use --array=1-240 FRAME_OFFSET=1000
#   FRAME           run outside SLURM (a test by hand): FRAME=12 slurm_mesh_array.sh ...
# Threads: --threads from SLURM_CPUS_PER_TASK (sbatch -c N) unless given in the arguments.
#
# Exit code: vdb_aniso_mesh's own (0 ok, 1 internal, 2 usage, 3 input missing/invalid,
# 4 output failure, 5 interrupted: scancel/preemption/time limit), 2 for a bad setup here.
# Retry on 4 and 5 (node or storage trouble); 2 and 3 fail the same way again.
#SBATCH --job-name=mesh
#SBATCH --cpus-per-task=1
#SBATCH --output=mesh_%A_%a.log
#SBATCH --kill-on-invalid-dep=yes
set -euo pipefail

die() { echo "slurm_mesh_array: error: $*" >&2; exit 2; }

[ $# -ge 1 ] || die "usage: slurm_mesh_array.sh INPUT [vdb_aniso_mesh options, without --frame]"
exe=${VDB_ANISO_MESH:-vdb_aniso_mesh}
command -v "$exe" > /dev/null || die "mesher '$exe' not found (set VDB_ANISO_MESH or PATH) on $(hostname)"

if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  frame=$(( SLURM_ARRAY_TASK_ID + ${FRAME_OFFSET:-0} ))
elif [ -n "${FRAME:-}" ]; then
  frame=$FRAME
else
  die "no SLURM_ARRAY_TASK_ID: submit with sbatch --array=FIRST-LAST (or set FRAME=N to run by hand)"
fi

args=("$@")
for a in "$@"; do
  case $a in
    --frame|--frame=*|--frames|--frames=*) die "do not pass $a: the frame comes from the array task id" ;;
  esac
done
case " $* " in
  *" --threads "*|*" --threads="*) ;;
  *) args+=(--threads "${SLURM_CPUS_PER_TASK:-0}") ;;
esac

echo "slurm_mesh_array: frame $frame  job ${SLURM_ARRAY_JOB_ID:-local}_${SLURM_ARRAY_TASK_ID:-}" \
     "on $(hostname) at $(date -u +%FT%TZ)"
echo "slurm_mesh_array: $exe ${args[*]} --frame $frame"
start=$SECONDS
rc=0
# scancel / time limit / preemption signal every process of the task: the mesher stops and
# exits 5; bash runs this trap after it returned, so the last line below is still written.
trap 'echo "slurm_mesh_array: SIGTERM (scancel, time limit or preemption)" >&2' TERM
"$exe" "${args[@]}" --frame "$frame" || rc=$?
case $rc in
  0) what="ok" ;; 1) what="internal error" ;; 2) what="bad command line or settings" ;;
  3) what="input missing or invalid" ;; 4) what="output could not be written" ;;
  5) what="interrupted" ;; *) what="killed or unknown failure" ;;
esac
echo "slurm_mesh_array: frame $frame exit $rc ($what) after $(( SECONDS - start )) s"
exit "$rc"
