"""Mesh the current frame with vdb_aniso_mesh and load the .vdb / .obj: a Python SOP.

Python SOP (no input) with string parameters cachefile ($HIP/cache/fluid.$F4.h5part),
vdbfile ($HIP/mesh/fluid.$F4.vdb, may be empty), objfile (may be empty), mesher (empty: PATH or
$VDB_ANISO_MESH), meshargs (e.g. --voxel-size 0.5r --method wang), toggle reuse (1: --skip-existing,
keep existing results, so scrubbing the timeline does not re-mesh). Code:
    import hou, hou_mesh_frame
    hou_mesh_frame.cook(hou.pwd())
The SOP outputs the level set (a VDB primitive "surface") and/or the polygons of the .obj.
Errors show on the node with the mesher's exit code in words (aniso_houdini.mesher.EXIT_MEANING).
Not run in Houdini (none here): tests/houdini runs it against fake_hou.py, a stand-in
with the documented hou signatures; command building and running (aniso_houdini.mesher) are tested.
"""
import hou
from aniso_houdini import mesher


def mesh_frame(cache, vdb, obj, exe=None, extra="", reuse=True):
    """Meshes one frame (paths already expanded by Houdini); returns the files to load."""
    exe = mesher.find_mesher(exe)
    if exe is None:
        raise hou.NodeError("vdb_aniso_mesh not found: set the mesher parameter, VDB_ANISO_MESH or PATH")
    if not vdb and not obj:
        raise hou.NodeError("set vdbfile and/or objfile")
    r = mesher.run_mesher(mesher.mesh_command(cache, vdb=vdb or None, obj=obj or None, exe=exe, extra=extra,
                                              skip_existing=reuse))
    if not r.ok:
        raise hou.NodeError(f"vdb_aniso_mesh {cache}: {r.message}")
    return r.outputs


def cook(node):
    geo = node.geometry()
    files = mesh_frame(node.evalParm("cachefile"), node.evalParm("vdbfile"), node.evalParm("objfile"),
                       node.evalParm("mesher") or None, node.evalParm("meshargs"),
                       bool(node.evalParm("reuse")))
    geo.clear()
    for path in files:                      # Houdini reads .vdb and .obj natively
        part = hou.Geometry()
        part.loadFromFile(path)
        geo.merge(part)
