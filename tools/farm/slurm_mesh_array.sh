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
#   MESH_MAX_RETRIES  requeues of a task that failed with exit 4 or 5 (default 2; 0: none)
#   TILES_PER_FRAME N  a tiled frame (the arguments hold --tiles NxMxK, N = N*M*K): task id
#                   (frame - FRAME_OFFSET) * N + I runs tile I of the frame (--tile I/N)
#   MERGE_TILES=1   a tiled frame's merge (--merge; the arguments hold --tiles): one task a frame
# Threads: --threads from SLURM_CPUS_PER_TASK (sbatch -c N) unless given in the arguments.
# The mesher runs as a job step (srun), so sacct and sstat show its time and memory.
#
# Exit code: vdb_aniso_mesh's own (0 ok, 1 internal, 2 usage, 3 input missing/invalid,
# 4 output failure, 5 interrupted: a signal), 2 for a bad setup here.
# Retries: a task that fails with 4 (storage full or unreachable, out of memory) or 5 (a
# signal that was not scancel or the time limit) requeues itself with `scontrol requeue`,
# at most MESH_MAX_RETRIES times (SLURM_RESTART_COUNT counts them); the requeued task appends
# to the same log (--open-mode=append) and runs again from the start (--skip-existing in the
# arguments keeps frames already written). 1, 2 and 3 are never retried: they fail the same
# way again. A cancelled or timed-out task is not requeued (SLURM refuses: it is finished).
#SBATCH --job-name=mesh
#SBATCH --cpus-per-task=1
#SBATCH --output=mesh_%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --kill-on-invalid-dep=yes
set -euo pipefail

die() { echo "slurm_mesh_array: error: $*" >&2; exit 2; }

[ $# -ge 1 ] || die "usage: slurm_mesh_array.sh INPUT [vdb_aniso_mesh options, without --frame]"
exe=${VDB_ANISO_MESH:-vdb_aniso_mesh}
command -v "$exe" > /dev/null || die "mesher '$exe' not found (set VDB_ANISO_MESH or PATH) on $(hostname)"

tile=()
if [ -n "${TILES_PER_FRAME:-}" ] && [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  case $TILES_PER_FRAME in ''|*[!0-9]*|0) die "TILES_PER_FRAME='$TILES_PER_FRAME': must be a whole number >= 1" ;; esac
  frame=$(( SLURM_ARRAY_TASK_ID / TILES_PER_FRAME + ${FRAME_OFFSET:-0} ))
  tile=(--tile "$(( SLURM_ARRAY_TASK_ID % TILES_PER_FRAME ))/$TILES_PER_FRAME")
elif [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  frame=$(( SLURM_ARRAY_TASK_ID + ${FRAME_OFFSET:-0} ))
elif [ -n "${FRAME:-}" ]; then
  frame=$FRAME
else
  die "no SLURM_ARRAY_TASK_ID: submit with sbatch --array=FIRST-LAST (or set FRAME=N to run by hand)"
fi

args=("$@" ${tile[@]+"${tile[@]}"})
[ "${MERGE_TILES:-0}" = 0 ] || args+=(--merge)
for a in "$@"; do
  case $a in
    --frame|--frame=*|--frames|--frames=*) die "do not pass $a: the frame comes from the array task id" ;;
  esac
done
case " $* " in
  *" --threads "*|*" --threads="*) ;;
  *) args+=(--threads "${SLURM_CPUS_PER_TASK:-0}") ;;
esac

echo "slurm_mesh_array: frame $frame ${tile[*]:+${tile[*]} } job ${SLURM_ARRAY_JOB_ID:-local}_${SLURM_ARRAY_TASK_ID:-}" \
     "on $(hostname) at $(date -u +%FT%TZ)"
echo "slurm_mesh_array: $exe ${args[*]} --frame $frame"
# Inside a job the mesher is a job step: srun passes the task's CPUs on (srun of SLURM 22.05
# does not read SLURM_CPUS_PER_TASK) and forwards signals; outside SLURM it runs directly.
step=()
if [ -n "${SLURM_JOB_ID:-}" ] && command -v srun > /dev/null; then
  step=(srun --ntasks=1 --nodes=1 --kill-on-bad-exit=1 --quiet)
  [ -z "${SLURM_CPUS_PER_TASK:-}" ] || step+=(--cpus-per-task "$SLURM_CPUS_PER_TASK")
fi

# retry_or_give_up RC: requeues this array task unless it was retried MESH_MAX_RETRIES times.
retry_or_give_up() {
  local restarts=${SLURM_RESTART_COUNT:-0} max=${MESH_MAX_RETRIES:-2}
  case $max in ''|*[!0-9]*) echo "slurm_mesh_array: MESH_MAX_RETRIES='$max' is not a whole number: no retry"; max=0 ;; esac
  local id=${SLURM_ARRAY_JOB_ID:-}_${SLURM_ARRAY_TASK_ID:-}
  [ -n "${SLURM_ARRAY_JOB_ID:-}" ] || id=${SLURM_JOB_ID:-}
  if [ -z "$id" ] || [ "$id" = "_" ]; then
    echo "slurm_mesh_array: frame $frame: exit $1 may succeed when run again (not under SLURM: no requeue)"
  elif [ "$restarts" -ge "$max" ]; then
    echo "slurm_mesh_array: frame $frame: exit $1 after $restarts requeue(s): giving up (MESH_MAX_RETRIES=$max)"
  else
    echo "slurm_mesh_array: frame $frame: exit $1: requeueing job $id (retry $(( restarts + 1 )) of $max)"
    # Refused for a task that scancel or the time limit ended: it stays CANCELLED / TIMEOUT.
    scontrol requeue "$id" 2>&1 || echo "slurm_mesh_array: frame $frame: requeue of $id refused: not retried"
  fi
}

start=$SECONDS
rc=0
# scancel / time limit / preemption signal every process of the task: the mesher stops and
# exits 5; bash runs this trap after it returned, so the last line below is still written.
# A task SLURM itself ended is not requeued by us (scancel means stop; SLURM requeues preempted
# tasks itself where its preemption mode says so; a time limit would hit again).
signalled=0
trap 'signalled=1; echo "slurm_mesh_array: SIGTERM (scancel, time limit or preemption)" >&2' TERM
${step[@]+"${step[@]}"} "$exe" "${args[@]}" --frame "$frame" || rc=$?
case $rc in
  0) what="ok" ;; 1) what="internal error" ;; 2) what="bad command line or settings" ;;
  3) what="input missing or invalid" ;; 4) what="output could not be written" ;;
  5) what="interrupted" ;; 129|13[0-9]|14[0-9]|15[0-9]) what="killed by signal $(( rc - 128 ))" ;;
  *) what="unknown failure" ;;
esac
echo "slurm_mesh_array: frame $frame exit $rc ($what) after $(( SECONDS - start )) s"
case $rc in
  4|5) if [ "$signalled" = 1 ]; then
         echo "slurm_mesh_array: frame $frame: ended by SLURM (SIGTERM): not requeued"
       else
         retry_or_give_up "$rc"
       fi ;;
  0) ;;
  1|2|3) echo "slurm_mesh_array: frame $frame: not retried (exit $rc fails the same way again)" ;;
  *) echo "slurm_mesh_array: frame $frame: not retried (exit $rc: scancel, the time limit or a crash)" ;;
esac
exit "$rc"
