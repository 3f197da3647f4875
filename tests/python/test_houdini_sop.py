"""houdini_examples/hou_mesh_points.py (the in-process Python SOP) against the stand-in hou of
tests/houdini/fake_hou.py: parameters from the settings table, the points meshed through the module
as reconstruct() meshes them, errors and Esc on the node."""
import os
import sys

import numpy as np
import pytest

import vdb_aniso_mesh as vam

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "houdini"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "houdini_examples"))
import fake_hou  # noqa: E402

sys.modules["hou"] = fake_hou
import hou_mesh_points  # noqa: E402

R = 0.025


def fluid_points(with_v=True, pscale=R):
    g = np.stack(np.meshgrid(*[np.arange(-0.2, 0.2001, 2 * R)] * 3, indexing="ij"), -1).reshape(-1, 3)
    P = g[np.linalg.norm(g, axis=1) <= 0.2].astype(np.float32)
    geo = fake_hou.Geometry()
    geo.createPoints(P)
    v = None
    if with_v:
        v = np.tile(np.float32([1.0, -2.0, 0.5]), (len(P), 1))
        geo.addAttrib(fake_hou.attribType.Point, "v", (0.0, 0.0, 0.0))
        geo.setPointFloatAttribValuesFromString("v", v.tobytes())
    if pscale is not None:
        geo.addAttrib(fake_hou.attribType.Point, "pscale", 1.0)
        geo.setPointFloatAttribValuesFromString("pscale", np.full(len(P), pscale, np.float32).tobytes())
    return geo, P, v


def sop(geo):
    fake_hou.reset()
    node = fake_hou.add_sop("/obj/fluid/mesh", geo)
    hou_mesh_points.add_parameters(node)
    return node


def test_parameters_are_the_settings_table():
    node = sop(fake_hou.Geometry())
    table = vam.settings_table()
    entries = node.parmTemplateGroup().entries()
    assert [t.name() for t in entries] == [row["keyword"] for row in table]
    for t, row in zip(entries, table):
        assert row["help"] in t.help()
        if row["type"] in ("length", "choice"):
            assert node.evalParm(row["keyword"]) == row["default"]
            assert tuple(t.kwargs["menu_items"]) == tuple(row["choices"])
        elif row["default"] is not None and np.isfinite(row["default"]):
            assert node.evalParm(row["keyword"]) == row["default"]
            assert t.kwargs["min_is_strict"] == (row["low"] is not None)
    hou_mesh_points.add_parameters(node)  # again: nothing added twice
    assert len(node.parmTemplateGroup().entries()) == len(table)


def test_cook_meshes_the_points_as_the_module_does():
    geo, P, v = fluid_points()
    node = sop(geo)
    node.values["allowed_anisotropy_ratio"] = 3.0
    node.values["voxel_size"] = "0.4r"
    hou_mesh_points.cook(node)
    r_pscale = float(np.float32(R))  # pscale is float32: its median, as the cache export takes it
    mesh = vam.reconstruct(P, velocities=v, radius=r_pscale, allowed_anisotropy_ratio=3.0, voxel_size="0.4r")
    out = node.geometry()
    assert out.n == len(mesh.vertices) > 500
    assert np.array_equal(out.attribs["P"][2].astype(np.float32), mesh.vertices)
    assert out.polygons == [tuple(t[::-1]) for t in mesh.triangles.tolist()]  # Houdini's clockwise winding
    assert np.array_equal(out.attribs["N"][2], mesh.normals)
    assert np.array_equal(out.attribs["v"][2], mesh.velocities)
    assert "pscale" not in out.attribs  # the points' attributes are gone: the output is the mesh
    assert fake_hou.InterruptableOperation.updates[-1] == 1.0  # progress reported up to the end


def test_radius_from_pscale_or_the_parameter():
    geo, P, _ = fluid_points(with_v=False, pscale=None)
    node = sop(geo)
    with pytest.raises(fake_hou.NodeError, match="radius"):
        hou_mesh_points.cook(node)
    node.values["radius"] = R
    hou_mesh_points.cook(node)
    assert np.array_equal(node.geometry().attribs["P"][2].astype(np.float32), vam.reconstruct(P, radius=R).vertices)
    assert "v" not in node.geometry().attribs


def test_bad_parameter_is_a_node_error_naming_it():
    geo, _, _ = fluid_points()
    node = sop(geo)
    node.values["allowed_anisotropy_ratio"] = 0.5
    with pytest.raises(fake_hou.NodeError, match="allowed_anisotropy_ratio 0.5: must be >= 1"):
        hou_mesh_points.cook(node)
    node.values["allowed_anisotropy_ratio"] = 4.0
    node.values["method"] = "marching"
    with pytest.raises(fake_hou.NodeError, match="method marching"):
        hou_mesh_points.cook(node)


def test_esc_stops_the_meshing():
    geo, P, _ = fluid_points()
    node = sop(geo)
    fake_hou.InterruptableOperation.INTERRUPT_AFTER = 1
    try:
        with pytest.raises(fake_hou.OperationInterrupted):
            hou_mesh_points.cook(node)
    finally:
        fake_hou.InterruptableOperation.INTERRUPT_AFTER = None
    assert len(fake_hou.InterruptableOperation.updates) == 2  # stopped at the second stage's report
    assert node.geometry().n == len(P)  # nothing written: Houdini keeps no output of a failed cook
