# shellcheck shell=bash
# Sourced by the farm tests (openjd_test.sh, slurm_test.sh): parse_farm_args "$@" reads
# --sim EXE --mesher EXE --work DIR into $sim, $mesher (absolute, executable) and $work
# (absolute); bad or missing options print the usage and exit 2. It also defines the checks'
# report: fail MESSAGE (counted in $fails), ok MESSAGE, show FILES (cat, quiet when missing).
parse_farm_args() {
  sim="" mesher="" work=""
  while [ $# -gt 0 ]; do
    case $1 in --sim) sim=$2 ;; --mesher) mesher=$2 ;; --work) work=$2 ;; *) echo "bad option $1"; exit 2 ;; esac
    shift 2
  done
  [ -x "$sim" ] && [ -x "$mesher" ] && [ -n "$work" ] || { echo "usage: $0 --sim EXE --mesher EXE --work DIR"; exit 2; }
  sim=$(realpath "$sim"); mesher=$(realpath "$mesher"); work=$(realpath -m "$work")
}

fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }
show() { cat "$@" 2> /dev/null || true; }
