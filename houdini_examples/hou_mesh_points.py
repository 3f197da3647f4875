"""Mesh the incoming points in Houdini's own process: a Python SOP over the module vdb_aniso_mesh.

No shell-out, no cache on disk: the SOP's input points (P; v and pscale when present) go to
vdb_aniso_mesh.reconstruct() as numpy arrays, the triangles come back as polygons with N (and v,
for motion blur). Needs the module importable in Houdini's Python (built for the same Python
version: README "Python module"), and houdini_examples/ on PYTHONPATH (aniso_houdini.json).

Set-up, once, in Houdini's Python shell on a Python SOP wired to the points:
    import hou_mesh_points
    hou_mesh_points.add_parameters(hou.node("/obj/fluid/mesh"))
which adds one parameter a row of vdb_aniso_mesh.settings_table() (name = its keyword, default,
range and help from the table: the command line's options come from the same table). Code:
    import hou, hou_mesh_points
    hou_mesh_points.cook(hou.pwd())
radius 0 takes the radius from pscale (the median, as the cache export does); iso_value 0: the
method's default. Esc stops the meshing (hou.InterruptableOperation). Not run in Houdini (none
here): tests/python runs it against tests/houdini/fake_hou.py, the stand-in with hou's signatures.
"""
import numpy as np

import hou
import vdb_aniso_mesh as vam
from aniso_houdini.cache_io import radius_from_pscale
from hou_export_cache import point_arrays

# Real settings whose 0 in the SOP stands for a value a float parameter cannot hold.
_ZERO_MEANS = {"radius": None, "iso_value": None, "memory_limit": float("inf")}
_ZERO_HELP = {None: " 0: not given.", float("inf"): " 0: no limit."}


def parm_templates(table=None):
    """One hou.ParmTemplate a row of the settings table, named by its keyword."""
    templates = []
    for row in table or vam.settings_table():
        name, label = row["keyword"], row["keyword"].replace("_", " ").capitalize()
        if row["symbol"]:
            label += f" ({row['symbol']})"
        if row["type"] in ("length", "choice"):
            t = hou.StringParmTemplate(name, label, 1, default_value=(str(row["default"]),),
                                       menu_items=tuple(row["choices"]))
        else:
            low, high = row["low"], row["high"]
            default = row["default"]
            if row["type"] == "integer":
                t = hou.IntParmTemplate(name, label, 1, default_value=(int(default),),
                                        min=int(low or 0), max=int(high if high is not None else 4 * default),
                                        min_is_strict=low is not None, max_is_strict=high is not None)
            else:
                default = 0.0 if default is None or not np.isfinite(default) else float(default)
                t = hou.FloatParmTemplate(name, label, 1, default_value=(default,), min=float(low or 0.0),
                                          max=float(high if high is not None else max(4 * default, 1.0)),
                                          min_is_strict=low is not None, max_is_strict=high is not None)
        t.setHelp(row["help"] + (_ZERO_HELP[_ZERO_MEANS[name]] if name in _ZERO_MEANS else ""))
        templates.append(t)
    return templates


def add_parameters(node):
    """Adds the settings' parameters the node does not have yet (safe to run again)."""
    group = node.parmTemplateGroup()
    for t in parm_templates():
        if group.find(t.name()) is None:
            group.append(t)
    node.setParmTemplateGroup(group)


def settings_of(node):
    """The reconstruct() keywords from the node's parameters (those it has)."""
    kwargs = {}
    for row in vam.settings_table():
        if node.parm(row["keyword"]) is None:
            continue
        value = node.evalParm(row["keyword"])
        if row["keyword"] in _ZERO_MEANS and value == 0:
            value = _ZERO_MEANS[row["keyword"]]
        kwargs[row["keyword"]] = value
    return kwargs


def mesh_points(geo, settings, progress=None):
    """The mesh of a hou.Geometry's points (namespace of numpy arrays: vdb_aniso_mesh.reconstruct)."""
    P, v, _, pscale = point_arrays(geo)
    settings = dict(settings)
    if settings.get("radius") is None:
        settings["radius"] = radius_from_pscale(pscale)
        if settings["radius"] is None:
            raise hou.NodeError("no radius: give the radius parameter, or a positive pscale on the points")
    try:
        return vam.reconstruct(P, velocities=v, progress=progress, **settings)
    except (ValueError, MemoryError) as e:
        raise hou.NodeError(f"vdb_aniso_mesh: {e}") from e


def write_mesh(geo, mesh):
    """Replaces `geo` by the mesh: points, triangles (Houdini's clockwise winding seen from
    outside, so the front faces look out), N and v point attributes."""
    geo.clear()
    world = mesh.vertices.astype(np.float64) + np.asarray(mesh.origin)
    geo.createPoints(world)
    geo.createPolygons(mesh.triangles[:, ::-1].tolist())
    for name, values in (("N", mesh.normals), ("v", mesh.velocities)):
        if values is not None:
            geo.addAttrib(hou.attribType.Point, name, (0.0, 0.0, 0.0))
            geo.setPointFloatAttribValuesFromString(name, np.ascontiguousarray(values, np.float32).tobytes())


def cook(node):
    geo = node.geometry()  # a Python SOP's output starts as a copy of its first input
    with hou.InterruptableOperation("vdb_aniso_mesh", open_interrupt_dialog=True) as operation:
        # updateProgress raises hou.OperationInterrupted on Esc: that stops the meshing.
        mesh = mesh_points(geo, settings_of(node), progress=lambda stage, fraction: operation.updateProgress(fraction))
    write_mesh(geo, mesh)
