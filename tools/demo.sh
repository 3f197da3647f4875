#!/usr/bin/env bash
# The README's main job: install and build (tools/setup.sh), simulate the shipped default scene
# (scenes/default.json, a small dam break) with aniso_sph, and mesh every frame with
# vdb_aniso_mesh (method wang). Writes into out/ (or $OUT):
#   out/cache/default.####.h5part   particle caches (H5Part; open them in ParaView)
#   out/mesh/default.####.vdb       level set "surface" + fog "density" (0-1) + "v" per frame
#   out/mesh/default.####.obj       triangle mesh per frame
#   out/usd/default.####.usda       USD stage per frame (mesh with velocities, volume of the .vdb)
#   out/default.usda                the USD stage of the sequence (tools/usd/usd_sequence.py)
#   out/stats.json                  per-frame figures and timings
#
#   tools/demo.sh               frames 1-25 (1 s at 25 fps, about a minute and a half on 2 cores)
#   FRAMES=1-10 tools/demo.sh   fewer frames
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
OUT=${OUT:-out}
FRAMES=${FRAMES:-1-25}
tools/setup.sh
mkdir -p "$OUT"
"$BUILD_DIR/tools/aniso_sph/aniso_sph" scenes/default.json --out "$OUT/cache/default.\$F4.h5part" --frames "$FRAMES"
"$BUILD_DIR/tools/vdb_aniso_mesh/vdb_aniso_mesh" "$OUT/cache/default.\$F4.h5part" --frames "$FRAMES" \
  --vdb "$OUT/mesh/default.\$F4.vdb" --density --obj "$OUT/mesh/default.\$F4.obj" --stats "$OUT/stats.json" \
  --usd "$OUT/usd/default.\$F4.usda"
python3 tools/usd/usd_sequence.py "$OUT/default.usda" "$OUT"/usd/default.*.usda
echo "demo: outputs in $OUT/ (cache/, mesh/, usd/, default.usda, stats.json)"
