#!/usr/bin/env bash
# preview_test.sh MAKE_TEST_CACHE VDB_ANISO_MESH VDB_PREVIEW_PY WORKDIR
set -euo pipefail
maker=$1 mesher=$2 preview=$3 work=$4
command -v vdb_render > /dev/null || { echo "SKIP: no vdb_render"; exit 77; }
python3 -c "import matplotlib" 2> /dev/null || { echo "SKIP: no matplotlib"; exit 77; }
rm -rf "$work"; mkdir -p "$work"
for f in 1 2; do "$maker" "$work/c.000$f.h5part" --n 8 --frame "$f"; done
"$mesher" "$work/c.\$F4.h5part" --frames 1-2 --vdb "$work/m.\$F4.vdb" -q
python3 "$preview" "$work/m.\$F4.vdb" --frames 1-2 --out "$work/png" --res 160x90 -q
for f in m.0001.png m.0002.png contact_sheet.png; do
  [ -s "$work/png/$f" ] || { echo "FAIL: $f missing"; exit 1; }
done
# The block is in view: the image is not all black.
python3 - "$work/png/m.0001.png" <<'PY'
import sys, matplotlib.image as im
a = im.imread(sys.argv[1])
lit = (a[..., :3].max(axis=2) > 0.2).mean()
print(f"lit fraction {lit:.3f}")
sys.exit(0 if 0.02 < lit < 0.9 else 1)
PY
# A missing frame is an input error (exit 3).
set +e; python3 "$preview" "$work/m.\$F4.vdb" --frames 1-3 --out "$work/png" -q; rc=$?; set -e
[ "$rc" -eq 3 ] || { echo "FAIL: missing frame gave exit $rc, expected 3"; exit 1; }
echo "preview ok"
