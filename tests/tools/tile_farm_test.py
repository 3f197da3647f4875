#!/usr/bin/env python3
"""Farm tiles of vdb_aniso_mesh (registered with ctest by CMakeLists.txt): every `--tile I/N`
task, then `--merge`, give the untiled frame's files.

    tile_farm_test.py --exe vdb_aniso_mesh --work DIR TEST

merge-equals-untiled: a jittered particle sphere, a lattice box (cube_2366) and a real frame
(dam_break f9), 8 tiles (2x2x2): the merged .vdb is byte for byte the untiled one (grids and
file: the header's UUID is a hash of the content); the merged OBJ is byte for byte the one
`--tiles 2x2x2` writes in one process, and the untiled OBJ's vertices and triangles as sets,
exactly (the stated rounding: none, the vertices' printed digits are equal); it is closed
(every edge in two triangles) with no two vertices at one position (no seam, no duplicate);
the PLY is the one-process --tiles PLY: the same header, positions, normals and faces byte for
byte, the vertex velocities within 1e-6 of the largest |v| (a tile samples them at its piece's
float32 world vertices, which may round differently from the whole mesh's: measured 3.6e-7 on
dam_break f9; see vdb/TilePartial.h).
merge-refusals: a missing tile, a tile of other settings, bad --tile values: named errors.
"""
import argparse
import math
import os
import random
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from cli_harness import check, run_test  # noqa: E402
from obj_compare import as_sets, obj_mesh  # noqa: E402

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "external")
TILES = "2x2x2"
N = 8


def write_sphere_vtk(path, radius_in_r=10.0, r=0.025, seed=3):
    """A jittered lattice ball of radius radius_in_r particle radii (spacing 2 r), legacy VTK ASCII."""
    rng = random.Random(seed)
    points = []
    k = int(radius_in_r / 2) + 1
    for i in range(-k, k + 1):
        for j in range(-k, k + 1):
            for m in range(-k, k + 1):
                x, y, z = (2 * r * i, 2 * r * j, 2 * r * m)
                if math.sqrt(x * x + y * y + z * z) <= radius_in_r * r:
                    points.append([c + rng.uniform(-0.1, 0.1) * r + 1.0 for c in (x, y, z)])
    with open(path, "w") as f:
        f.write(f"# vtk DataFile Version 3.0\nsphere\nASCII\nDATASET POLYDATA\nPOINTS {len(points)} float\n")
        for p in points:
            f.write(f"{p[0]:.7f} {p[1]:.7f} {p[2]:.7f}\n")
    return path


def check_closed_no_duplicates(vertices, triangles, what):
    check(len(set(vertices)) == len(vertices), f"{what}: {len(vertices) - len(set(vertices))} duplicated vertices")
    edges = {}
    for t in triangles:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            edges[(a, b)] = edges.get((a, b), 0) + 1
    bad = [e for e, n in edges.items() if n != 1 or edges.get((e[1], e[0]), 0) != 1]
    check(not bad, f"{what}: {len(bad)} directed edges not matched by exactly one opposite edge (open or non-manifold)")


def ply_parts(path):
    """(header, per-vertex float tuples, the face bytes) of a binary PLY of float vertex properties."""
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            header += f.read(1)
        data = f.read()
    text = header.decode()
    n = int(next(line for line in text.splitlines() if line.startswith("element vertex")).split()[2])
    k = text.count("property float ")
    check("property double" not in text, f"{path}: double vertices: not read here")
    vertices = [struct.unpack_from(f"<{k}f", data, i * 4 * k) for i in range(n)]
    return header, vertices, data[n * 4 * k:]


def check_ply_to_rounding(tiled, merged, what):
    ht, vt, ft = ply_parts(tiled)
    hm, vm, fm = ply_parts(merged)
    check(ht == hm and ft == fm and len(vt) == len(vm), f"{what}: PLY header or faces differ")
    check(all(a[:6] == b[:6] for a, b in zip(vt, vm)), f"{what}: PLY positions or normals differ")
    if len(vt) and len(vt[0]) == 9:
        vmax = max(max(abs(c) for c in a[6:9]) for a in vt)
        dv = max(max(abs(p - q) for p, q in zip(a[6:9], b[6:9])) for a, b in zip(vt, vm))
        print(f"{what}: PLY velocities: max |dv| {dv:.3g}, max |v| {vmax:.3g}")
        check(dv <= 1e-6 * vmax, f"{what}: PLY velocities differ by {dv} (max |v| {vmax})")


def read(path):
    with open(path, "rb") as f:
        return f.read()


def tile_then_merge(c, name, args):
    """Untiled, one-process tiles, 8 tile tasks + merge; the checks of the module comment."""
    c.run(*args, "--vdb", f"{name}.u.vdb", "--density", "--obj", f"{name}.u.obj", "--ply", f"{name}.u.ply", expect=0)
    c.run(*args, "--vdb", f"{name}.t.vdb", "--obj", f"{name}.t.obj", "--ply", f"{name}.t.ply", "--tiles", TILES, expect=0)
    out = ["--vdb", f"m/{name}.vdb", "--density", "--obj", f"m/{name}.obj", "--ply", f"m/{name}.ply", "--tiles", TILES]
    for i in range(N):
        c.run(*args, *out, "--tile", f"{i}/{N}", expect=0)
        check(os.path.isfile(c.path("m", f"{name}.vdb.tile{i}of{N}.vdb")) and
              os.path.isfile(c.path("m", f"{name}.vdb.tile{i}of{N}.mesh")), f"{name}: tile {i}: no partial")
        check(not os.path.exists(c.path("m", f"{name}.vdb")), f"{name}: a tile task wrote the frame's .vdb")
    c.run(*args, *out, "--merge", expect=0)
    check(read(c.path(f"{name}.u.vdb")) == read(c.path("m", f"{name}.vdb")),
          f"{name}: the merged .vdb differs from the untiled one")
    check(read(c.path(f"{name}.t.obj")) == read(c.path("m", f"{name}.obj")),
          f"{name}: the merged OBJ differs from the one-process --tiles {TILES} OBJ")
    uv, ut = obj_mesh(c.path(f"{name}.u.obj"))
    mv, mt = obj_mesh(c.path("m", f"{name}.obj"))
    check(len(mt) > 100, f"{name}: only {len(mt)} triangles")
    check(as_sets(uv, ut) == as_sets(mv, mt), f"{name}: the merged OBJ's vertices or triangles differ from the untiled ones")
    check_closed_no_duplicates(mv, mt, f"{name}: merged OBJ")
    check_ply_to_rounding(c.path(f"{name}.t.ply"), c.path("m", f"{name}.ply"), name)
    return out


def test_merge_equals_untiled(c):
    sphere = write_sphere_vtk(c.path("sphere.vtk"))
    tile_then_merge(c, "sphere", [sphere, "--radius", "0.025", "-q"])
    tile_then_merge(c, "box", [os.path.join(DATA, "cube_2366_particles.vtk"), "--radius", "0.025", "-q"])
    tile_then_merge(c, "dam", [os.path.join(DATA, "dam_break_frame_9_6859_particles.bgeo"), "--radius", "0.025", "-q"])


def test_merge_refusals(c):
    args = [os.path.join(DATA, "cube_2366_particles.vtk"), "--radius", "0.025", "-q", "--vdb", "f.vdb", "--obj", "f.obj",
            "--tiles", TILES]
    for i in range(N):
        if i != 5:
            c.run(*args, "--tile", f"{i}/{N}", expect=0)
    proc = c.run(*args, "--merge", expect=3)
    check("tile 5 of 8" in proc.stderr and "partial missing" in proc.stderr and "f.vdb.tile5of8" in proc.stderr,
          "a missing tile: the message does not name it and its file")
    check(not os.path.exists(c.path("f.vdb")) and not os.path.exists(c.path("f.obj")), "a refused merge wrote outputs")
    c.run(*args, "--tile", f"5/{N}", "--iso", "0.35", expect=0)  # tile 5 of other settings
    proc = c.run(*args, "--merge", expect=3)
    check("tile 5 of 8" in proc.stderr and "other settings" in proc.stderr, "a tile of other settings: not refused by name")
    c.run(*args, "--tile", f"5/{N}", expect=0)
    c.run(*args, "--merge", expect=0)
    check(os.path.getsize(c.path("f.vdb")) > 0, "the merge wrote no .vdb")
    for bad, needle in (("8/8", "0..7"), ("1/4", "must be the number"), ("1", "I/N"), ("-1/8", "I/N")):
        proc = c.run(*args, "--tile", bad, expect=2)
        check(needle in proc.stderr, f"--tile {bad}: the message does not say {needle!r}")
    proc = c.run(args[0], "--radius", "0.025", "--obj", "f.obj", "--merge", expect=2)
    check("--merge needs --tiles" in proc.stderr, "--merge without --tiles: not refused")
    proc = c.run(*args, "--merge", "--tile", "1/8", expect=2)
    check("give one" in proc.stderr, "--merge with --tile: not refused")


TESTS = {name[5:].replace("_", "-"): fn for name, fn in globals().items() if name.startswith("test_")}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--exe", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("test", choices=sorted(TESTS))
    return run_test(parser.parse_args(), TESTS)


if __name__ == "__main__":
    sys.exit(main())
