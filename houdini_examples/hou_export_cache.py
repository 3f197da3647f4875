"""Export Houdini points (P, v, id, pscale) to our particle cache, one .h5part per frame.

Needs Houdini's Python 3 with h5py + numpy (numpy ships with Houdini; h5py: see README.md), and
houdini_examples/ on PYTHONPATH (or in $HOUDINI_USER_PREF_DIR/scripts/python).

1. hython, a frame range in batch (the usual way, also on a farm):
     hython hou_export_cache.py shot.hip /obj/fluid/OUT '$HIP/cache/fluid.$F4.h5part' 1 240
2. Python SOP (writes the file of the current frame whenever the node cooks; put it after the
   points, with a string parameter "cachefile" = $HIP/cache/fluid.$F4.h5part):
     import hou, hou_export_cache
     hou_export_cache.export_geometry(hou.pwd().geometry(), hou.pwd().evalParm("cachefile"), hou.intFrame())
Not run in Houdini (none here): tests/houdini runs it against fake_hou.py, a stand-in
with the documented hou signatures; the conversion it calls, aniso_houdini.cache_io, is tested.
"""
import sys

import numpy as np

import hou
from aniso_houdini import cache_io
from aniso_houdini.mesher import expand


def point_arrays(geo):
    """P (N,3), v (N,3) or None, id (N,) or None, pscale (N,) or None from a hou.Geometry."""
    def floats(name, size):
        a = geo.findPointAttrib(name)
        if a is None or a.dataType() != hou.attribData.Float or a.size() != size:
            return None
        raw = geo.pointFloatAttribValuesAsString(name, float_type=hou.numericData.Float32)
        return np.frombuffer(raw, dtype=np.float32).reshape(-1, size) if size > 1 else np.frombuffer(raw, np.float32)
    ids = None
    a = geo.findPointAttrib("id")
    if a is not None and a.dataType() == hou.attribData.Int and a.size() == 1:
        ids = np.frombuffer(geo.pointIntAttribValuesAsString("id", int_type=hou.numericData.Int64), np.int64)
    return floats("P", 3), floats("v", 3), ids, floats("pscale", 1)


def export_geometry(geo, path, frame, radius=None):
    """Writes this geometry's points as `path` (already expanded, or with a frame token)."""
    P, v, ids, pscale = point_arrays(geo)
    path = expand(path, frame)                    # #### and %04d too, which Houdini leaves alone
    r = cache_io.write_cache(path, P, v=v, ids=ids, pscale=pscale, radius=radius, frame=frame,
                             fps=hou.fps(), time=hou.frameToTime(frame), scene=hou.hipFile.basename())
    if r is None:
        print(f"hou_export_cache: {path}: no pscale attribute: meshing will need --radius", file=sys.stderr)
    return path


def main(argv):
    if len(argv) != 6:
        print("usage: hython hou_export_cache.py SCENE.hip SOP_PATH 'CACHE.$F4.h5part' START END", file=sys.stderr)
        return 2
    hip, sop, pattern, start, end = argv[1], argv[2], argv[3], int(argv[4]), int(argv[5])
    hou.hipFile.load(hip, suppress_save_prompt=True, ignore_load_warnings=True)
    node = hou.node(sop)
    if node is None:
        print(f"hou_export_cache: no node {sop} in {hip}", file=sys.stderr)
        return 2
    for f in range(start, end + 1):
        hou.setFrame(f)
        path = export_geometry(node.geometry(), hou.text.expandStringAtFrame(pattern, f), f)  # $HIP, $F4
        print(f"hou_export_cache: frame {f}: {len(node.geometry().points())} points -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
