#!/usr/bin/env python3
"""Tests of houdini_examples/aniso_houdini (the Houdini-free part of the Houdini examples):
fake point arrays -> cache -> tools/h5part_check.py, h5py, aniso_convert and vdb_aniso_mesh.

  test_aniso_houdini.py [--convert ANISO_CONVERT] [--mesher VDB_ANISO_MESH] --work DIR
Tests that need a binary skip without it. Exit 77 (ctest SKIP) without h5py/numpy.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import unittest

try:
    import h5py
    import numpy as np
except ImportError as e:
    print(f"SKIP: needs h5py and numpy ({e})")
    sys.exit(77)

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
EXAMPLES = os.path.join(ROOT, "houdini_examples")
sys.path.insert(0, EXAMPLES)
from aniso_houdini import cache_io, mesher  # noqa: E402

ARGS = None


def fake_points(n=400, seed=1):
    """A 'Houdini' block of points on a jittered lattice (spacing 0.02 = 2 x radius 0.01)."""
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(8)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
    P = g * 0.02 + rng.normal(0, 0.001, (len(g), 3))
    v = rng.normal(0, 1, (len(g), 3))
    return P, v, np.arange(len(g)) + 100, np.full(len(g), 0.01)


def h5part_check(*paths):
    return subprocess.run([sys.executable, os.path.join(ROOT, "tools", "h5part_check.py"), *paths],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


class Work(unittest.TestCase):
    def setUp(self):
        self.dir = os.path.join(ARGS.work, self.id().split(".")[-1])
        shutil.rmtree(self.dir, ignore_errors=True)
        os.makedirs(self.dir)

    def path(self, name):
        return os.path.join(self.dir, name)


class Radius(unittest.TestCase):
    def test_median_of_positive_finite_pscale(self):
        self.assertEqual(cache_io.radius_from_pscale([0.01, 0.01, 0.02, 0.5, 0.01]), 0.01)
        self.assertEqual(cache_io.radius_from_pscale([0.0, -1, float("nan"), 0.02, 0.04]), 0.03)
        self.assertIsNone(cache_io.radius_from_pscale(None))
        self.assertIsNone(cache_io.radius_from_pscale([0.0, float("inf")]))


class Write(Work):
    def test_layout_full_attributes(self):
        P, v, ids, ps = fake_points()
        ps[:10] = 0.005                                   # a few smaller splash points
        out = self.path("fluid.0012.h5part")
        r = cache_io.write_cache(out, P, v=v, ids=ids, pscale=ps, frame=12, fps=24, scene="shot010")
        self.assertEqual(r, 0.01)                         # median, not mean
        chk = h5part_check(out)
        self.assertEqual(chk.returncode, 0, chk.stdout)
        with h5py.File(out, "r") as f:
            self.assertEqual(list(f), ["Step#0"])
            self.assertEqual(f.attrs["particle_radius"], 0.01)
            self.assertEqual(f.attrs["fps"], 24.0)
            s = f["Step#0"]
            self.assertEqual(s.attrs["TimeValue"].dtype, np.float64)
            self.assertAlmostEqual(float(s.attrs["TimeValue"]), 11 / 24)   # (frame - 1) / fps
            self.assertEqual(int(s.attrs["frame"]), 12)
            self.assertEqual({s[a].dtype for a in "xyz"}, {np.dtype(np.float32)})
            self.assertEqual(s["id"].dtype, np.int64)
            self.assertEqual(s["velocity_2"].dtype, np.float32)
            self.assertEqual(s["pscale"].dtype, np.float64)       # varying pscale kept per point
            self.assertFalse([k for k in s.attrs if k.lower().startswith("time") and k != "TimeValue"])
        c = cache_io.read_cache(out)
        np.testing.assert_allclose(c["P"], P, atol=1e-6)
        np.testing.assert_allclose(c["v"], v, atol=1e-6)
        np.testing.assert_array_equal(c["id"], ids)
        np.testing.assert_array_equal(c["pscale"], ps)
        self.assertEqual((c["frame"], c["scene"]), (12, "shot010"))
        self.assertEqual(os.listdir(self.dir), ["fluid.0012.h5part"])     # no temporary left

    def test_cache_mode_follows_umask(self):
        """Another artist or a farm user must be able to read an exported cache: the file gets
        0o666 minus the umask, as any new file does (mkstemp gave 0o600)."""
        P = fake_points()[0]
        for mask in (0o022, 0o002, 0o027):
            old = os.umask(mask)
            try:
                out = self.path(f"mode_{mask:03o}.h5part")
                cache_io.write_cache(out, P, radius=0.01)
            finally:
                os.umask(old)
            self.assertEqual(oct(os.stat(out).st_mode & 0o777), oct(0o666 & ~mask), out)
        self.assertEqual(sorted(os.listdir(self.dir)), ["mode_002.h5part", "mode_022.h5part", "mode_027.h5part"])

    def test_missing_v_id_and_constant_pscale(self):
        P, _, _, ps = fake_points()
        out = self.path("pts.h5part")
        cache_io.write_cache(out, P, pscale=ps, frame=3)
        self.assertEqual(h5part_check(out).returncode, 0)
        with h5py.File(out, "r") as f:
            self.assertEqual(sorted(f["Step#0"]), ["x", "y", "z"])   # no v, id, constant pscale
        c = cache_io.read_cache(out)
        self.assertIsNone(c["v"])
        self.assertIsNone(c["id"])
        np.testing.assert_array_equal(c["pscale"], np.full(len(P), 0.01))   # from the radius

    def test_no_pscale_no_radius(self):
        out = self.path("nor.h5part")
        self.assertIsNone(cache_io.write_cache(out, fake_points()[0]))
        with h5py.File(out, "r") as f:
            self.assertNotIn("particle_radius", f.attrs)
        self.assertIsNone(cache_io.read_cache(out)["pscale"])

    def test_refused_before_writing(self):
        P, v, ids, _ = fake_points()
        out = self.path("bad.h5part")
        for kwargs in ({"v": v[:5]}, {"ids": ids[:5]}):
            with self.assertRaises(ValueError):
                cache_io.write_cache(out, P, **kwargs)
        P[3, 1] = np.nan
        with self.assertRaises(ValueError):
            cache_io.write_cache(out, P)
        self.assertEqual(os.listdir(self.dir), [])                     # nothing, no temporary

    def test_read_multistep_by_frame_attribute(self):
        out = self.path("multi.h5part")
        with h5py.File(out, "w") as f:
            for k, fr in enumerate((10, 11)):
                s = f.create_group(f"Step#{k}")
                s.attrs["TimeValue"] = float(k)
                s.attrs["frame"] = fr
                for a in "xyz":
                    s[a] = np.full(3 + k, fr, dtype=np.float64)
        self.assertEqual(len(cache_io.read_cache(out, 11)["P"]), 4)
        with self.assertRaises(ValueError):
            cache_io.read_cache(out, 12)

    def test_read_coordinates_as_vtk_names_them(self):
        # vtkH5PartReader: per axis the first dataset in name order named x / coords_0 / coords0,
        # ignoring case (vdb_aniso_mesh and tools/h5part_check.py the same).
        for names in (("Coords_0", "Coords_1", "Coords_2"), ("X", "Y", "Z"), ("coords0", "COORDS1", "z")):
            out = self.path("coords.h5part")
            with h5py.File(out, "w") as f:
                s = f.create_group("Step#0")
                s.attrs["TimeValue"] = 0.0
                for k, a in enumerate(names):
                    s[a] = np.arange(3, dtype=np.float64) + 10 * k
            np.testing.assert_array_equal(cache_io.read_cache(out)["P"][1], [1, 11, 21])
            check = h5part_check(out)
            self.assertEqual(check.returncode, 0, check.stdout)


class Mesher(Work):
    def test_expand_and_command(self):
        self.assertEqual(mesher.expand("a.$F4.b.####.%03d", 7), "a.0007.b.0007.007")
        self.assertEqual(mesher.expand("a.$F4.b.####.%03d", -12), "a.-012.b.-012.-12")  # as printf pads
        argv = mesher.mesh_command("c.$F4.h5part", 7, vdb="m.$F4.vdb", exe="/x/vdb_aniso_mesh",
                                   extra="--voxel-size 0.5r", skip_existing=True)
        self.assertEqual(argv, ["/x/vdb_aniso_mesh", "c.$F4.h5part", "--frame", "7", "--threads", "0", "-q",
                                "--vdb", "m.$F4.vdb", "--skip-existing", "--voxel-size", "0.5r"])
        with self.assertRaises(ValueError):
            mesher.mesh_command("c.$F4.h5part", None, obj="m.obj")
        with self.assertRaises(ValueError):
            mesher.mesh_command("c.h5part", 1)

    def test_aniso_convert_reads_export_and_we_read_its_output(self):
        if not ARGS.convert:
            self.skipTest("no aniso_convert")
        P, v, ids, ps = fake_points()
        src, dst = self.path("houdini.0005.h5part"), self.path("converted.h5part")
        cache_io.write_cache(src, P, v=v, ids=ids, pscale=ps, frame=5, fps=25)
        p = subprocess.run([ARGS.convert, src, dst], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.assertEqual(p.returncode, 0, p.stdout)
        self.assertIn(f"{len(P)} particles, radius 0.01", p.stdout)
        self.assertEqual(h5part_check(dst).returncode, 0)
        c = cache_io.read_cache(dst)                          # the C++ writer's file, our reader
        np.testing.assert_allclose(c["P"], P, atol=1e-6)
        np.testing.assert_array_equal(c["id"], ids)
        self.assertEqual((c["frame"], c["radius"]), (5, 0.01))

    def test_mesh_exported_frames(self):
        if not ARGS.mesher:
            self.skipTest("no vdb_aniso_mesh")
        P, v, ids, ps = fake_points()
        for f in (1, 2):
            cache_io.write_cache(self.path(f"fluid.{f:04d}.h5part"), P + 0.01 * f, v=v, ids=ids, pscale=ps, frame=f)
        pat = self.path("fluid.$F4.h5part")
        r = mesher.run_mesher(mesher.mesh_command(pat, 2, vdb=self.path("m/fluid.$F4.vdb"),
                                                  obj=self.path("m/fluid.$F4.obj"), exe=ARGS.mesher))
        self.assertTrue(r.ok, r.message)
        self.assertEqual(r.outputs, [self.path("m/fluid.0002.vdb"), self.path("m/fluid.0002.obj")])
        self.assertTrue(all(os.path.getsize(o) > 0 for o in r.outputs))
        # Houdini-expanded paths, no --frame (the SOP's way): the same bytes
        r2 = mesher.run_mesher(mesher.mesh_command(self.path("fluid.0002.h5part"), obj=self.path("x.obj"),
                                                   exe=ARGS.mesher))
        self.assertTrue(r2.ok, r2.message)
        with open(r2.outputs[0], "rb") as a, open(r.outputs[1], "rb") as b:
            self.assertEqual(a.read(), b.read())
        bad = mesher.run_mesher(mesher.mesh_command(pat, 3, obj=self.path("m/fluid.$F4.obj"), exe=ARGS.mesher))
        self.assertEqual(bad.code, 3)
        self.assertIn("missing or invalid", bad.message)
        cache_io.write_cache(self.path("nor.h5part"), P)        # no pscale: the mesher wants --radius
        nor = mesher.run_mesher(mesher.mesh_command(self.path("nor.h5part"), obj=self.path("n.obj"), exe=ARGS.mesher))
        self.assertEqual(nor.code, 2, nor.message)
        ok = mesher.run_mesher(mesher.mesh_command(self.path("nor.h5part"), obj=self.path("n.obj"), radius=0.01,
                                                   exe=ARGS.mesher))
        self.assertTrue(ok.ok, ok.message)
        missing = mesher.run_mesher(mesher.mesh_command("c.h5part", obj="o.obj", exe=self.path("nope")))
        self.assertEqual(missing.code, 2)


class WithFakeHou(Work):
    """The hou_*.py scripts against fake_hou.py (a stand-in with the documented signatures)."""

    @classmethod
    def setUpClass(cls):
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import fake_hou
        sys.modules["hou"] = fake_hou
        cls.hou = fake_hou
        import hou_export_cache, hou_load_cache, hou_mesh_frame, tops_mesh_network  # noqa: E401
        cls.export, cls.load, cls.meshsop = hou_export_cache, hou_load_cache, hou_mesh_frame
        cls.tops = tops_mesh_network

    def setUp(self):
        super().setUp()
        self.hou.reset(hip=self.dir)
        self.hou.INT_STORAGE = self.hou.numericData.Int32

    @classmethod
    def tearDownClass(cls):
        del sys.modules["hou"]

    def houdini_points(self, with_v_id=True):
        P, v, ids, ps = fake_points()
        geo = self.hou.Geometry()
        geo.createPoints([tuple(p) for p in P])
        if with_v_id:
            geo.addAttrib(self.hou.attribType.Point, "v", (0.0, 0.0, 0.0))
            geo.setPointFloatAttribValuesFromString("v", v.astype(np.float32).tobytes())
            geo.addAttrib(self.hou.attribType.Point, "id", 0)
            geo.setPointIntAttribValuesFromString("id", ids.astype(np.int32).tobytes())
        geo.addAttrib(self.hou.attribType.Point, "pscale", 1.0)
        geo.setPointFloatAttribValuesFromString("pscale", ps.astype(np.float32).tobytes())
        return geo, P, v, ids

    def test_export_then_load(self):
        geo, P, v, ids = self.houdini_points()
        out = self.export.export_geometry(geo, self.path("fluid.$F4.h5part"), 7)
        self.assertEqual(out, self.path("fluid.0007.h5part"))
        self.assertEqual(h5part_check(out).returncode, 0)
        c = cache_io.read_cache(out)
        np.testing.assert_allclose(c["P"], P, atol=1e-6)
        np.testing.assert_allclose(c["v"], v, atol=1e-6)
        np.testing.assert_array_equal(c["id"], ids)
        self.assertAlmostEqual(c["radius"], 0.01, places=7)            # float32 pscale, median
        self.assertEqual((c["frame"], c["scene"]), (7, "shot010.hip"))
        self.assertAlmostEqual(c["time"], 6 / 24)
        back = self.hou.Geometry()
        self.assertEqual(self.load.load_into(back, out), len(P))
        np.testing.assert_allclose(back.attribs["P"][2], P, atol=1e-6)
        np.testing.assert_array_equal(back.attribs["id"][2], ids)
        np.testing.assert_allclose(back.attribs["pscale"][2], 0.01, atol=1e-7)
        self.assertEqual(back.globals["cache_frame"], 7)
        with self.assertRaises(self.hou.NodeError):
            self.load.load_into(back, self.path("missing.h5part"))

    def test_export_points_without_v_and_id(self):
        geo, P, _, _ = self.houdini_points(with_v_id=False)
        out = self.export.export_geometry(geo, self.path("p.####.h5part"), 12)
        c = cache_io.read_cache(out)
        self.assertEqual(out, self.path("p.0012.h5part"))
        self.assertIsNone(c["v"])
        self.assertIsNone(c["id"])
        back = self.hou.Geometry()
        self.load.load_into(back, out)
        self.assertNotIn("v", back.attribs)

    def test_ids_above_int32_kept_or_refused(self):
        """Houdini ids can be 64-bit: export and load keep all 64 bits when the id attribute is
        64-bit; a 32-bit one is refused with the file named, never loaded wrapped."""
        P, _, _, ps = fake_points()
        ids = np.int64(2**40) + np.arange(len(P), dtype=np.int64) * (2**31 + 7)
        self.hou.INT_STORAGE = self.hou.numericData.Int64
        geo = self.hou.Geometry()
        geo.createPoints([tuple(p) for p in P])
        geo.addAttrib(self.hou.attribType.Point, "id", 0)
        geo.setPointIntAttribValuesFromString("id", ids.tobytes(), int_type=self.hou.numericData.Int64)
        geo.addAttrib(self.hou.attribType.Point, "pscale", 1.0)
        geo.setPointFloatAttribValuesFromString("pscale", ps.astype(np.float32).tobytes())
        out = self.export.export_geometry(geo, self.path("big.$F4.h5part"), 1)
        np.testing.assert_array_equal(cache_io.read_cache(out)["id"], ids)
        back = self.hou.Geometry()
        self.load.load_into(back, out)
        self.assertEqual(back.findPointAttrib("id").numericDataType(), self.hou.numericData.Int64)
        np.testing.assert_array_equal(back.attribs["id"][2], ids)
        self.hou.INT_STORAGE = self.hou.numericData.Int32
        with self.assertRaisesRegex(self.hou.NodeError, re.escape(out) + ".*32-bit"):
            self.load.load_into(self.hou.Geometry(), out)

    def test_export_rop_renders_each_frame_then_mesh_rop(self):
        """The export runs from a ROP, frame by frame when it renders (not on SOP cooks), and the
        mesh network (ROP Fetch over a Shell ROP) takes it as its input."""
        geo, P, _, ids = self.houdini_points()
        self.hou.add_sop("/obj/fluid/OUT", geo)
        rop = self.export.build_export_rop("/obj/fluid/OUT", "$HIP/cache/fluid.$F4.h5part", 3, 5)
        self.assertEqual((rop.path(), rop.type().name()), ("/out/aniso_export", "shell"))
        self.assertEqual((rop.evalParm("command"), rop.evalParm("shellexec"), rop.evalParm("lpreframe")),
                         ("", 0, "python"))
        self.assertEqual((rop.evalParm("trange"), rop.parmTuple("f").eval()), (1, (3, 5, 1)))
        self.assertFalse(os.path.exists(self.path("cache")))            # building writes nothing
        fetch = self.tops.build(3, 5, after=rop)
        mesh = self.hou.node("/out/aniso_mesh")
        self.assertEqual(mesh.inputs, [rop])
        log = mesh.render()                                                # what a ROP Fetch cooks
        self.assertEqual(sorted(os.listdir(self.path("cache"))),
                         ["fluid.0003.h5part", "fluid.0004.h5part", "fluid.0005.h5part"])
        for f in (3, 4, 5):
            c = cache_io.read_cache(self.path(f"cache/fluid.{f:04d}.h5part"))
            self.assertEqual(c["frame"], f)
            np.testing.assert_array_equal(c["id"], ids)
        self.assertEqual([(n, f) for n, f, _ in log], [("/out/aniso_mesh", f) for f in (3, 4, 5)])
        self.assertIn(self.path("cache/fluid.0004.h5part"), log[1][2])   # $HIP, $F4 of frame 4
        self.assertEqual((mesh.evalParm("shellexec"), mesh.evalParm("trange"), mesh.parmTuple("f").eval()),
                         (0, 1, (3, 5, 1)))
        self.assertEqual((fetch.path(), fetch.type().name()), ("/obj/mesh_tops/mesh_frames", "ropfetch"))
        self.assertEqual(fetch.evalParm("roppath"), "/out/aniso_mesh")
        self.assertEqual(fetch.parm("framegeneration").menuLabels()[fetch.evalParm("framegeneration")],
                         "Frame Range")                                   # not the Single Frame default
        self.assertEqual((fetch.parmTuple("range").eval(), fetch.evalParm("framesperbatch")), ((3, 5, 1), 1))

    def test_generic_generator(self):
        gen = self.tops.build_generic_generator(1001, 1240)
        self.assertEqual((gen.path(), gen.type().name()), ("/obj/mesh_tops/mesh_frames_generic", "genericgenerator"))
        self.assertEqual((gen.evalParm("itemcount"), gen.evalParm("shellcommand")), (240, 0))
        cmd = gen.evalParm("pdg_command")
        self.assertIn("--frame `@pdg_index+1001`", cmd)
        self.assertNotIn("$F", cmd)                                       # Houdini would expand it

    def test_recipe_names_the_parameters_the_builders_set(self):
        with open(os.path.join(EXAMPLES, "tops_mesh_recipe.md")) as f:
            recipe = f.read()
        generic = recipe[recipe.index("## B."):recipe.index("## Python snippet")]
        self.assertIn("Command (`pdg_command`)", generic)
        self.assertIn("Shell Command (`shellcommand`): **off**", generic)
        self.assertNotIn("(`command`)", generic)
        names = {n for group in re.findall(r"\(`([a-z_0-9 ]+)`\)", recipe) for n in group.split()}
        known = {n for parms in self.hou.NODE_PARMS.values() for n in parms}
        self.assertGreaterEqual(len(names), 10)
        self.assertEqual(names - known, set())
        self.assertIn("Evaluate Using (`framegeneration`): **Frame Range**", recipe)
        self.assertIn("Execute in a Shell (`shellexec`): **off**", recipe)

    def test_mesh_sop(self):
        if not ARGS.mesher:
            self.skipTest("no vdb_aniso_mesh")
        geo, _, _, _ = self.houdini_points()
        cache = self.export.export_geometry(geo, self.path("fluid.0003.h5part"), 3)
        parms = {"cachefile": cache, "vdbfile": self.path("fluid.0003.vdb"), "objfile": "",
                 "mesher": ARGS.mesher, "meshargs": "--voxel-size 0.5r", "reuse": 1}

        class Node:
            def __init__(self):
                self.geo = WithFakeHou.hou.Geometry()

            def geometry(self):
                return self.geo

            def evalParm(self, name):  # noqa: N802
                return parms[name]
        node = Node()
        self.meshsop.cook(node)
        self.assertEqual([p for p, _ in node.geo.globals["loaded"]], [parms["vdbfile"]])
        parms["cachefile"] = self.path("fluid.0004.h5part")            # not there: error on the node
        parms["reuse"] = 0
        with self.assertRaisesRegex(self.hou.NodeError, "exit 3: the particle cache is missing"):
            self.meshsop.cook(node)


class Setup(unittest.TestCase):
    def test_package_json_names_the_folders(self):
        """aniso_houdini.json (a Houdini package): PYTHONPATH gets houdini_examples (and the pinned
        h5py folder), PATH the build's tool folders, once ANISO_ROOT (and ANISO_BUILD) are set."""
        with open(os.path.join(EXAMPLES, "aniso_houdini.json")) as f:
            pkg = json.load(f)
        self.assertIs(pkg["enable"], True)
        build = os.path.join(ROOT, "build")
        if ARGS.mesher:                                  # <build>/tools/vdb_aniso_mesh/vdb_aniso_mesh
            build = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(ARGS.mesher))))
        entries = {e["var"]: e for e in pkg["env"]}
        self.assertEqual(entries["ANISO_BUILD"]["value"], "$ANISO_ROOT/build")   # the default
        env = {"ANISO_ROOT": ROOT, "ANISO_BUILD": build}  # what the artist sets in the copy

        def expand(v):
            return re.sub(r"\$([A-Z_]+)", lambda m: env[m.group(1)], v)
        for var in ("PYTHONPATH", "PATH"):
            self.assertEqual(entries[var]["method"], "prepend")         # never replaces the PATH
        self.assertEqual([expand(v) for v in entries["PYTHONPATH"]["value"]],
                         [EXAMPLES, os.path.join(EXAMPLES, "pylib"), os.path.join(build, "python")])  # + the module
        self.assertTrue(os.path.isfile(os.path.join(EXAMPLES, "aniso_houdini", "cache_io.py")))
        path = [expand(v) for v in entries["PATH"]["value"]]
        self.assertEqual(path, [os.path.join(build, "tools", t) for t in ("vdb_aniso_mesh", "aniso_convert")])
        for exe in (ARGS.mesher, ARGS.convert):
            if exe:
                self.assertIn(os.path.dirname(os.path.abspath(exe)), path)

    def test_hython_pip_install_is_pinned_without_deps(self):
        """pip into hython may pull a numpy that shadows Houdini's: each hython pip command of the
        README pins h5py, passes --no-deps and installs into its own --target folder."""
        with open(os.path.join(EXAMPLES, "README.md")) as f:
            commands = re.findall(r"hython\"? -m pip install[^`\n]*", f.read())
        self.assertTrue(commands)
        for c in commands:
            self.assertRegex(c, r"--no-deps .*--target .*\bh5py==\d", c)


class HouScripts(unittest.TestCase):
    def test_hou_scripts_compile(self):
        """The hou-side scripts cannot run without Houdini: at least they must be valid Python."""
        names = [n for n in os.listdir(EXAMPLES) if n.endswith(".py")]
        self.assertGreaterEqual(len(names), 4)
        for n in names:
            with open(os.path.join(EXAMPLES, n)) as f:
                compile(f.read(), n, "exec")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--convert")
    ap.add_argument("--mesher")
    ap.add_argument("--work", required=True)
    ARGS, rest = ap.parse_known_args()
    os.makedirs(ARGS.work, exist_ok=True)
    unittest.main(argv=[sys.argv[0], *rest], verbosity=2)
