#!/usr/bin/env bash
# tools/farm/openjd_mesh.yaml with the real Open Job Description CLI (PyPI openjd-cli):
#   openjd check; openjd run of Mesh + CheckFrames on frames 1-5 (outputs byte-identical to a
#   direct vdb_aniso_mesh run); frames 5-6 with frame 6 missing: the run fails with task exit 3.
# Exit 77 (ctest SKIP) when openjd-cli is not installed and pip cannot install it.
#   openjd_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
template=$(cd "$here/../../tools/farm" && pwd)/openjd_mesh.yaml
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

fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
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

[ $fails -eq 0 ] && echo "PASS: openjd test" || echo "FAILED: $fails checks"
[ $fails -eq 0 ]
