#!/usr/bin/env bash
# tools/farm/openjd_mesh_tiles.yaml under `openjd run` (openjd-cli, installed with pip when
# missing; exit 77 = ctest SKIP without it): frame 2 of the tiny scene as 8 tile tasks
# (MeshTiles: Frame x Tile) and a Merge task, then CheckFrames; the merged .vdb must be byte for
# byte the untiled one and the OBJ the same vertices and triangles.
#   openjd_tiles_test.sh --sim EXE --mesher EXE --work DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
template=$(cd "$here/../../tools/farm" && pwd)/openjd_mesh_tiles.yaml
# shellcheck source=farm_args.sh
. "$here/farm_args.sh"
parse_farm_args "$@"
command -v openjd > /dev/null || timeout 180 python3 -m pip install --quiet openjd-cli > /dev/null 2>&1 || true
hash -r
command -v openjd > /dev/null || { echo "SKIP: openjd-cli not installed (pip install openjd-cli)"; exit 77; }

rm -rf "$work" && mkdir -p "$work/cache" && cd "$work"
"$sim" "$here/tiny_scene.json" --out 'cache/tiny.$F4.h5part' --frames 1-2 --threads 1 -q
openjd check "$template" && echo "ok: openjd check" || fail "openjd check"
more="--voxel-size 0.25r --density"
params=(-p 'CacheInput=cache/tiny.$F4.h5part' -p 'VdbOutput=mesh/tiny.$F4.vdb' -p 'ObjOutput=mesh/tiny.$F4.obj'
        -p "Mesher=$mesher" -p Threads=1 -p Frames=2 -p Tiles=2x2x2 -p TileCount=8 -p "MeshArgs=$more")
if openjd run "$template" --step CheckFrames --run-dependencies "${params[@]}" > run.log 2>&1; then
  echo "ok: openjd run CheckOptions + MeshTiles + Merge + CheckFrames"
else
  fail "openjd run"; tail -40 run.log
fi
[ "$(grep -c -- "--tile [0-7]/8" run.log)" -ge 8 ] && echo "ok: 8 tile tasks ran" || fail "not 8 tile tasks"
grep -q -- "--merge" run.log && echo "ok: the merge task ran" || fail "no merge task"
read -r -a extra <<< "$more"
"$mesher" 'cache/tiny.$F4.h5part' --frame 2 --vdb ref/tiny.0002.vdb --obj ref/tiny.0002.obj --threads 1 -q "${extra[@]}"
cmp ref/tiny.0002.vdb mesh/tiny.0002.vdb && echo "ok: merged .vdb byte-identical to an untiled run" \
  || fail "merged .vdb differs from the untiled run"
python3 "$here/../support/obj_compare.py" ref/tiny.0002.obj mesh/tiny.0002.obj && echo "ok: merged OBJ = untiled OBJ (vertices, triangles)" || fail "OBJ differs"
[ $fails -eq 0 ] && echo "PASS: openjd tiles test" || echo "FAILED: $fails checks"
[ $fails -eq 0 ]
