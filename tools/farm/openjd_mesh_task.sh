#!/usr/bin/env bash
# One task of tools/farm/openjd_mesh.yaml (Open Job Description): runs vdb_aniso_mesh on one
# frame with --progress-format openjd (openjd_progress: / openjd_fail: lines), under a time limit.
#   openjd_mesh_task.sh check|mesh MESHER INPUT VDB OBJ THREADS FRAME TIMEOUT_S "MESH_ARGS" [TILES PART]
# check: vdb_aniso_mesh --check over every frame (FRAME: the job's OpenJD range, 1-240:2), the
#        job's first task: a usage error (exit 2) fails it once, before any frame starts
#        (OpenJD has no rule to not retry an exit code; the farm's retry count applies to all).
# mesh:  the frame. After TIMEOUT_S seconds the mesher gets SIGTERM (it stops at its next stage,
#        exit 5), and SIGKILL 10 s later if it still runs (a read blocked on a hung file or a
#        FIFO); the task then fails with exit 124 (or 137) and an openjd_fail line naming the
#        timeout. OpenJD's own cancel (SIGTERM to this script) is passed on to the mesher.
# VDB or OBJ may be empty (not both); MESH_ARGS is split at spaces.
# TILES PART (openjd_mesh_tiles.yaml): the frame as TILES (NxMxK) tiles; PART is the tile task's
#        number 1..N (runs --tile PART-1/N: OpenJD ranges cannot subtract) or "merge" (--merge).
set -euo pipefail

die() { echo "openjd_fail: openjd_mesh_task: $*"; exit 2; }
[ $# -eq 9 ] || [ $# -eq 11 ] || die "expected 9 or 11 arguments (MODE MESHER INPUT VDB OBJ THREADS FRAME TIMEOUT_S MESH_ARGS [TILES PART]), got $#"
mode=$1 exe=$2 input=$3 vdb=$4 obj=$5 threads=$6 frame=$7 timeout_s=$8
read -r -a more <<< "$9"
[ -n "$vdb$obj" ] || die "set VdbOutput or ObjOutput"
case $timeout_s in ''|*[!0-9]*|0) die "TaskTimeout '$timeout_s': must be a whole number of seconds > 0" ;; esac

# set -u on bash <= 4.3: "${a[@]}" of an empty array a is an error, ${a[@]+"${a[@]}"} is not.
cmd=("$exe" "$input" --threads "$threads" --progress-format openjd ${more[@]+"${more[@]}"})
[ -z "$vdb" ] || cmd+=(--vdb "$vdb")
[ -z "$obj" ] || cmd+=(--obj "$obj")
if [ $# -eq 11 ]; then
  [[ ${10} =~ ^([0-9]+)x([0-9]+)x([0-9]+)$ ]] || die "Tiles '${10}': must be NxMxK"
  n=$(( BASH_REMATCH[1] * BASH_REMATCH[2] * BASH_REMATCH[3] ))
  cmd+=(--tiles "${10}")
  case ${11} in
    merge) cmd+=(--merge) ;;
    ''|*[!0-9]*) die "tile part '${11}': must be 1..$n or merge" ;;
    *) cmd+=(--tile "$(( ${11} - 1 ))/$n") ;;
  esac
fi
if [ "$mode" = check ]; then
  cmd+=(--frames "${frame//:/x}" --check)   # OpenJD's range 1-240:2 is vdb_aniso_mesh's 1-240x2
  echo "openjd_mesh: checking the command line: ${cmd[*]}"
  exec "${cmd[@]}"
fi
[ "$mode" = mesh ] || die "MODE '$mode': must be check or mesh"
cmd+=(--frame "$frame")

echo "openjd_mesh: frame $frame on $(hostname), time limit $timeout_s s: ${cmd[*]}"
start=$SECONDS
# --foreground keeps the mesher in this task's process group, which OpenJD kills at the end of
# a cancel; the mesher runs in the background so that this script can pass a SIGTERM on.
timeout --foreground --kill-after=10 "$timeout_s" "${cmd[@]}" &
child=$!
trap 'kill -TERM "$child" 2> /dev/null || true' TERM INT
rc=0
wait "$child" || rc=$?
while kill -0 "$child" 2> /dev/null; do   # a trap interrupted wait: wait for the real exit
  rc=0
  wait "$child" || rc=$?
done
elapsed=$(( SECONDS - start ))
if { [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; } && [ "$elapsed" -ge "$timeout_s" ]; then
  echo "openjd_fail: frame $frame: timed out after $elapsed s (TaskTimeout $timeout_s s; exit $rc): a hung input or output, or too small a limit"
elif [ "$rc" -eq 2 ]; then
  echo "openjd_mesh: frame $frame: exit 2 is a bad command line: fix the job's parameters, a retry fails the same way"
fi
echo "openjd_mesh: frame $frame exit $rc after $elapsed s"
exit "$rc"
