#!/usr/bin/env python3
"""OpenVDB points input end to end: .vdb files with a PointDataGrid written by OpenVDB's own
points::createPointDataGrid (make_vdb_points), converted by aniso_convert to H5Part and meshed
by vdb_aniso_mesh, compared with the same particles written directly as H5Part.

  vdb_points_cli.py --maker make_vdb_points --convert aniso_convert --mesher vdb_aniso_mesh --work DIR
Exit 77 (ctest SKIP) without h5py/numpy.
"""
import argparse
import os
import shutil
import tempfile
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
ARGS = None


def run(*argv):
    return subprocess.run([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def load(path):
    """Positions (N,3), velocities (N,3), ids, root/step attributes of Step#0 of an H5Part file."""
    with h5py.File(path, "r") as f:
        s = f["Step#0"]
        P = np.stack([s[a][...] for a in "xyz"], 1)
        v = np.stack([s["velocity_%d" % k][...] for k in range(3)], 1) if "velocity_0" in s else None
        attrs = dict(f.attrs)
        attrs.update(s.attrs)
        return P, v, s["id"][...], attrs, s["x"].dtype


def by_id(P, ids):
    order = np.argsort(ids)
    return P[order], ids[order]


def obj_vertices(path):
    with open(path) as f:
        return np.array([[float(t) for t in line.split()[1:4]] for line in f if line.startswith("v ")])


class VdbPoints(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix=self._testMethodName + ".", dir=ARGS.work)
        self.path = lambda name: os.path.join(self.dir, name)

    def make(self, name, *options):
        r = run(ARGS.maker, self.path(name), "--reference", self.path(name + ".ref.h5part"), *options)
        self.assertEqual(r.returncode, 0, r.stderr)
        return self.path(name), self.path(name + ".ref.h5part")

    def convert(self, src, *options, code=0):
        out = self.path(os.path.basename(src) + ".h5part")
        r = run(ARGS.convert, src, out, "-q", *options)
        self.assertEqual(r.returncode, code, r.stderr)
        return out, r

    def test_convert_matches_the_particles(self):
        vdb, ref = self.make("a.vdb", "--n", 8, "--offset", 0.3, "--frame", 12, "--fps", 24)
        out, _ = self.convert(vdb)
        P, v, ids, attrs, dtype = load(out)
        Pr, vr, idr, _, _ = load(ref)
        self.assertEqual(len(P), 512)
        (P, ids_sorted), (Pr, idr_sorted) = by_id(P, ids), by_id(Pr, idr)
        np.testing.assert_array_equal(ids_sorted, idr_sorted)
        self.assertLess(np.abs(P - Pr).max(), 1e-7)        # float precision of the voxel offsets
        np.testing.assert_array_equal(v[np.argsort(ids)], vr[np.argsort(idr)])
        self.assertEqual(dtype, np.float64)
        self.assertEqual(float(attrs["particle_radius"]), float(np.float32(0.025)))  # pscale (float)
        self.assertEqual(int(attrs["frame"]), 12)
        self.assertEqual(float(attrs["fps"]), 24.0)
        self.assertEqual(float(attrs["TimeValue"]), 11 / 24)                   # (frame - 1) / fps
        check = run(sys.executable, os.path.join(ROOT, "tools", "h5part_check.py"), out)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)

    def test_far_from_the_origin_stays_float64(self):
        vdb, ref = self.make("far.vdb", "--n", 4, "--offset", 1e5, "--double")
        out, _ = self.convert(vdb)
        P, _, ids, _, dtype = load(out)
        Pr, _, idr, _, _ = load(ref)
        self.assertEqual(dtype, np.float64)
        self.assertLess(np.abs(by_id(P, ids)[0] - by_id(Pr, idr)[0]).max(), 1e-6)  # float32: 0.0078

    def test_no_pscale_needs_a_radius(self):
        vdb, _ = self.make("nor.vdb", "--n", 3, "--no-pscale")
        _, r = self.convert(vdb, code=2)
        self.assertIn("--radius", r.stderr)
        out, _ = self.convert(vdb, "--radius", 0.02)
        self.assertEqual(float(load(out)[3]["particle_radius"]), 0.02)

    def test_level_set_vdb_is_refused_naming_its_grids(self):
        vdb, ref = self.make("b.vdb", "--n", 6)
        surf = self.path("surface.vdb")
        r = run(ARGS.mesher, ref, "--vdb", surf, "-q")
        self.assertEqual(r.returncode, 0, r.stderr)
        _, r = self.convert(surf, code=3)
        self.assertIn(surf + ": no PointDataGrid", r.stderr)
        self.assertIn("'surface' (float)", r.stderr)
        _, r = self.convert(vdb, "--vdb-points-grid", "fluid", code=3)
        self.assertIn("no PointDataGrid named 'fluid' (PointDataGrids: 'points')", r.stderr)

    def test_mesh_from_vdb_points_matches_the_h5part_mesh(self):
        vdb, ref = self.make("m.vdb", "--n", 8, "--offset", 0.1, "--frame", 3, "--fps", 24)
        objs = []
        for src in (vdb, ref):
            obj = src + ".obj"
            r = run(ARGS.mesher, src, "--obj", obj, "-q")
            self.assertEqual(r.returncode, 0, r.stderr)
            objs.append(obj_vertices(obj))
        a, b = objs
        self.assertGreater(len(a), 1000)
        # positions ~1e-8 apart (float voxel offsets): the same surface, vertices within 1e-3 voxel
        # (voxel 0.0125; measured 5.6e-7). Compared per axis sorted (the particle order differs).
        self.assertEqual(len(a), len(b))
        self.assertLess(np.abs(np.sort(a, 0) - np.sort(b, 0)).max(), 1.25e-5)


def main():
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--maker", required=True)
    p.add_argument("--convert", required=True)
    p.add_argument("--mesher", required=True)
    p.add_argument("--work", required=True)
    ARGS, rest = p.parse_known_args()
    shutil.rmtree(ARGS.work, ignore_errors=True)
    os.makedirs(ARGS.work)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
