# shellcheck shell=bash
# Sourced by the SLURM farm tests (slurm_test.sh, slurm_tiles_test.sh), after fail() is defined:
#   state ID          "STATE EXIT" of a job or array task (e.g. 12_3), from scontrol (kept 300 s)
#   wait_jobs S ID... until none of the jobs is pending or running; fail() after S seconds
state() { scontrol show job -o "$1" 2> /dev/null | head -1 |
          sed -E 's/.*JobState=([A-Z_]+).* ExitCode=([0-9]+):([0-9]+).*/\1 \2:\3/'; }
wait_jobs() {
  local limit=$((SECONDS + $1)); shift
  local ids; ids=$(IFS=,; echo "$*")
  while [ -n "$(squeue -h -j "$ids" 2> /dev/null)" ]; do
    [ $SECONDS -lt $limit ] || { fail "jobs $ids still queued after the time limit"; squeue; return 1; }
    sleep 0.2
  done
}
