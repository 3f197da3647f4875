#!/usr/bin/env python3
"""One TimeValue rule in every writer: TimeValue = (frame - 1) / fps (Houdini's hou.frameToTime,
frame 1 at t = 0), the same double from aniso_sph, aniso_convert (an input without a time: the
H5Part writer's fallback; BGEO with --frame/--fps; OpenVDB points with frame/fps metadata) and
the Houdini export (hou_export_cache.py against the stand-in fake_hou.py).

  time_value_rule.py --sph ANISO_SPH --convert ANISO_CONVERT [--vdb-maker MAKE_VDB_POINTS] --work DIR
Exit 77 (ctest SKIP) without h5py/numpy.
"""
import argparse
import os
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

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path[:0] = [os.path.join(ROOT, "houdini_examples"), HERE]
ARGS = None
FRAMES = (1, 2, 5)
SCENE = os.path.join(ROOT, "tests", "farm", "tiny_scene.json")  # fps 25
FPS = 25.0


def run(*argv):
    r = subprocess.run([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise AssertionError(f"{argv[0]} exit {r.returncode}: {r.stderr}")
    return r


def step0(path):
    """(TimeValue, frame, fps) of Step#0 (fps from the step or the root)."""
    with h5py.File(path, "r") as f:
        s = f["Step#0"]
        fps = s.attrs.get("fps", f.attrs.get("fps"))
        return float(s.attrs["TimeValue"]), int(s.attrs["frame"]), float(fps)


class TimeValueRule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = ARGS.work
        shutil.rmtree(cls.dir, ignore_errors=True)
        os.makedirs(cls.dir)
        run(ARGS.sph, SCENE, "--out", os.path.join(cls.dir, "sph.$F4.h5part"), "--frames", f"1-{max(FRAMES)}", "-q")
        cls.times = {"aniso_sph": {f: step0(os.path.join(cls.dir, "sph.%04d.h5part" % f)) for f in FRAMES}}

    def expect_rule(self, who, times):
        for frame, (t, stored_frame, fps) in times.items():
            self.assertEqual(stored_frame, frame, who)
            self.assertEqual(fps, FPS, who)
            self.assertEqual(t, (frame - 1) / FPS, f"{who}: frame {frame}")
            self.assertEqual(t, self.times["aniso_sph"][frame][0], f"{who} and aniso_sph differ at frame {frame}")

    def test_aniso_sph(self):
        self.expect_rule("aniso_sph", self.times["aniso_sph"])

    def test_aniso_convert_of_an_h5part_without_time(self):
        times = {}
        for f in FRAMES:
            src = os.path.join(self.dir, "notime.%04d.h5part" % f)
            shutil.copy(os.path.join(self.dir, "sph.%04d.h5part" % f), src)
            with h5py.File(src, "r+") as h:
                del h["Step#0"].attrs["TimeValue"]   # frame and fps stay: the writer derives it
            out = os.path.join(self.dir, "conv.%04d.h5part" % f)
            run(ARGS.convert, src, out, "-q")
            times[f] = step0(out)
        self.expect_rule("aniso_convert (H5Part without TimeValue)", times)

    def test_aniso_convert_of_bgeo_with_frame_and_fps(self):
        bgeo = os.path.join(ROOT, "tests", "data", "external", "dam_break_frame_9_6859_particles.bgeo")
        times = {}
        for f in FRAMES:
            out = os.path.join(self.dir, "bgeo.%04d.h5part" % f)
            run(ARGS.convert, bgeo, out, "--radius", 0.025, "--frame", f, "--fps", FPS, "-q")
            times[f] = step0(out)
        self.expect_rule("aniso_convert (BGEO --frame --fps)", times)

    def test_aniso_convert_of_vdb_points_with_frame_metadata(self):
        if not ARGS.vdb_maker:
            self.skipTest("no make_vdb_points")
        times = {}
        for f in FRAMES:
            vdb = os.path.join(self.dir, "pts.%04d.vdb" % f)
            run(ARGS.vdb_maker, vdb, "--n", 3, "--frame", f, "--fps", FPS)
            out = os.path.join(self.dir, "vdb.%04d.h5part" % f)
            run(ARGS.convert, vdb, out, "-q")
            times[f] = step0(out)
        self.expect_rule("aniso_convert (OpenVDB points)", times)

    def test_houdini_export(self):
        import fake_hou
        sys.modules["hou"] = fake_hou
        try:
            import hou_export_cache
            fake_hou._state["fps"] = FPS
            geo = fake_hou.Geometry()
            geo.createPoints([(0.01 * i, 0.0, 0.0) for i in range(20)])
            times = {}
            for f in FRAMES:
                fake_hou.setFrame(f)
                out = os.path.join(self.dir, "hou.%04d.h5part" % f)
                hou_export_cache.export_geometry(geo, out, f, radius=0.01)
                times[f] = step0(out)
        finally:
            del sys.modules["hou"]
        self.expect_rule("Houdini export", times)


def main():
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--sph", required=True)
    p.add_argument("--convert", required=True)
    p.add_argument("--vdb-maker")
    p.add_argument("--work", required=True)
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
