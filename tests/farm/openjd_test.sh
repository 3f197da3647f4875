#!/usr/bin/env bash
# tools/farm/openjd_mesh.yaml with the real Open Job Description CLI (PyPI openjd-cli):
#   openjd check; openjd run of Mesh + CheckFrames on frames 1-5 (outputs byte-identical to a
#   direct vdb_aniso_mesh run), openjd_progress lines from 0 to 100 in every task; frames 5-6
#   with frame 6 missing: the run fails with task exit 3; a usage error fails the CheckOptions
#   task before any Mesh task; a task that hangs (writing to a FIFO nobody reads) is stopped at
#   TaskTimeout with an openjd_fail line and leaves no process.
# Exit 77 (ctest SKIP) when openjd-cli is not installed and pip cannot install it.
#   openjd_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
template=$(cd "$here/../../tools/farm" && pwd)/openjd_mesh.yaml
# shellcheck source=farm_args.sh
. "$here/farm_args.sh"
parse_farm_args "$@"

if ! command -v openjd > /dev/null; then
  echo "openjd_test: installing openjd-cli with pip"
  timeout 180 python3 -m pip install --quiet openjd-cli > /dev/null 2>&1 \
    || timeout 180 python3 -m pip install --quiet --break-system-packages openjd-cli > /dev/null 2>&1 || true
  hash -r
  command -v openjd > /dev/null || { echo "SKIP: openjd-cli not installed (pip install openjd-cli)"; exit 77; }
fi
echo "openjd_test: $(openjd --version 2>&1 | head -1)"

rm -rf "$work" && mkdir -p "$work/cache" && cd "$work"
"$sim" "$here/tiny_scene.json" --out 'cache/tiny.$F4.h5part' --frames 1-5 --threads 1 -q

openjd check "$template" && echo "ok: openjd check" || fail "openjd check"

params=(-p 'CacheInput=cache/tiny.$F4.h5part' -p 'VdbOutput=mesh/tiny.$F4.vdb' -p 'ObjOutput=mesh/tiny.$F4.obj'
        -p "Mesher=$mesher" -p Threads=1)
if openjd run "$template" --step CheckFrames --run-dependencies "${params[@]}" -p Frames=1-5 > run.log 2>&1; then
  echo "ok: openjd run Mesh + CheckFrames, frames 1-5"
else
  fail "openjd run frames 1-5"; tail -30 run.log
fi
# Progress: every Mesh task reports 0 first and 100 last, never going back (openjd-cli prefixes
# each log line with the time since the session started).
progress=$(sed -nE 's/^[0-9:.]+\s+openjd_progress: ([0-9.]+)$/\1/p' run.log | tr '\n' ' ')
echo "progress: $progress"
python3 - "$progress" <<'EOF' && echo "ok: openjd_progress 0 -> 100 in each of the 5 tasks" || fail "openjd_progress lines"
import sys
values = [float(v) for v in sys.argv[1].split()]
tasks, current = [], None
for v in values:
    if v == 0: current = [v]; tasks.append(current)
    else: current.append(v)
assert len(tasks) == 5, tasks
assert all(t[-1] == 100 and t == sorted(t) and len(t) >= 3 for t in tasks), tasks
EOF
grep -q "check_frames: all 5 frames present" run.log && echo "ok: CheckFrames step ran" || fail "no CheckFrames output"
"$mesher" 'cache/tiny.$F4.h5part' --frame 4 --vdb ref/tiny.0004.vdb --obj ref/tiny.0004.obj --threads 1 -q
cmp ref/tiny.0004.vdb mesh/tiny.0004.vdb && cmp ref/tiny.0004.obj mesh/tiny.0004.obj \
  && echo "ok: task output byte-identical to a direct run" || fail "openjd task output differs"

if openjd run "$template" --step Mesh "${params[@]}" -p Frames=5-6 > bad.log 2>&1; then
  fail "frames 5-6 (6 not simulated): openjd run succeeded"
else
  grep -q "exited with code: 3 " bad.log && echo "ok: frame 6 task failed with exit code 3" \
    || { fail "frame 6: no exit code 3"; tail -20 bad.log; }
fi

# A usage error: CheckOptions fails (exit 2, openjd_fail with the reason), no Mesh task runs.
if openjd run "$template" --step Mesh --run-dependencies "${params[@]}" -p Frames=1-5 -p "MeshArgs=--iso 3" > usage.log 2>&1; then
  fail "a usage error: openjd run succeeded"
else
  grep -q "openjd_fail: --iso 3" usage.log && grep -q "exited with code: 2 " usage.log \
    && echo "ok: usage error fails CheckOptions with exit 2 and openjd_fail" || { fail "usage error: no exit 2 / openjd_fail"; tail -20 usage.log; }
  ! grep -q "openjd_mesh: frame" usage.log && echo "ok: no Mesh task ran after the usage error" \
    || fail "a Mesh task ran after the usage error"
fi

# A hung task: the .obj goes to a FIFO nobody reads, so the mesher blocks opening it (SIGTERM
# does not end that: SIGKILL 10 s later does). TaskTimeout=2 stops it.
mkfifo hang.fifo
start=$SECONDS
if openjd run "$template" --step Mesh "${params[@]}" -p ObjOutput="$work/hang.fifo" -p VdbOutput= -p Frames=2 \
     -p TaskTimeout=2 > hang.log 2>&1; then
  fail "a hung task: openjd run succeeded"
else
  took=$(( SECONDS - start ))
  grep -q "openjd_fail: frame 2: timed out after" hang.log && [ $took -lt 60 ] \
    && echo "ok: hung task stopped at TaskTimeout (openjd run took $took s) with openjd_fail" \
    || { fail "hung task: no timeout in $took s"; tail -20 hang.log; }
fi
left=$(ps -eo pid=,args= | grep -F "$work/hang.fifo" | grep -v grep || true)
[ -z "$left" ] && echo "ok: no process of the hung task left" || fail "processes left: $left"

[ $fails -eq 0 ] && echo "PASS: openjd test" || echo "FAILED: $fails checks"
[ $fails -eq 0 ]
