#!/usr/bin/env bash
# A frame untiled against the farm's shape (N tile tasks, --tile I/N, one after the other, then
# --merge), alternated run by run: wall seconds and peak RSS (--stats peak_memory_mib) of the
# untiled run, of the tile tasks (sum and largest) and of the merge; and whether the merged .vdb
# is the untiled one byte for byte.
#   tools/bench/tiles/farm_tiles.sh MESHER FRAME RADIUS TILES RUNS [WORK]
#   tools/bench/tiles/farm_tiles.sh build/tools/vdb_aniso_mesh/vdb_aniso_mesh \
#       tests/data/external/hilbert_46843_particles.bgeo 0.025 2x2x2 5
set -euo pipefail
[ $# -ge 5 ] || { echo "usage: farm_tiles.sh MESHER FRAME RADIUS TILES RUNS [WORK]" >&2; exit 2; }
mesher=$(realpath "$1") frame=$(realpath "$2") radius=$3 tiles=$4 runs=$5 work=${6:-$(mktemp -d)}
[[ $tiles =~ ^([0-9]+)x([0-9]+)x([0-9]+)$ ]] || { echo "TILES '$tiles': must be NxMxK" >&2; exit 2; }
n=$(( BASH_REMATCH[1] * BASH_REMATCH[2] * BASH_REMATCH[3] ))
args=("$frame" --radius "$radius" -q --threads 2)
now() { date +%s.%N; }
peak() { python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['frames'][0]['peak_memory_mib'])" "$1"; }
cd "$work"
for run in $(seq "$runs"); do
  rm -rf u m
  s=$(now); "$mesher" "${args[@]}" --vdb u/f.vdb --obj u/f.obj --stats u/s.json; e=$(now)
  whole=$(python3 -c "print(f'{$e - $s:.2f}')")
  sum=0 max=0 pmax=0
  for ((i = 0; i < n; i++)); do
    s=$(now); "$mesher" "${args[@]}" --vdb m/f.vdb --obj m/f.obj --tiles "$tiles" --tile "$i/$n" --stats "m/t$i.json"; e=$(now)
    read -r sum max pmax <<< "$(python3 -c "t = $e - $s; print(f'{$sum + t:.2f} {max($max, t):.2f} {max($pmax, $(peak "m/t$i.json")):.0f}')")"
  done
  s=$(now); "$mesher" "${args[@]}" --vdb m/f.vdb --obj m/f.obj --tiles "$tiles" --merge --stats m/m.json; e=$(now)
  merge=$(python3 -c "print(f'{$e - $s:.2f}')")
  cmp -s u/f.vdb m/f.vdb && same="byte-identical" || same="DIFFERS"
  echo "run $run: untiled $whole s $(peak u/s.json) MiB | $n tiles: sum $sum s, largest $max s, peak $pmax MiB | merge $merge s $(peak m/m.json) MiB | .vdb $same"
done
