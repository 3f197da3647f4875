#!/usr/bin/env python3
"""Hard cases of the vdb_aniso_mesh command (issue 5), registered with ctest by CMakeLists.txt.

    cli_hardcases.py --exe vdb_aniso_mesh --maker make_test_cache --work DIR TEST

Complements tests/tools/cli_test.py (which already covers: usage errors incl. --eta < 1 and a
negative --voxel-size, a missing input file and frame, NaN positions with and without
--drop-invalid, missing frames in a range with --continue-on-error, an empty --skip-existing
output, output == input, SIGINT). Here: every kind of bad cache through the command (exit 3,
message naming file and frame), the remaining parameter ranges, the memory guard, float32 far
from the origin, SIGKILL during writes, --skip-existing on truncated outputs, the input never
modified, output paths that are the input by a pattern, a symlink or a hard link.
Caches other than lattices are written with h5py; without it those cases are skipped (said so).
"""
import argparse
import hashlib
import os
import random
import resource
import shutil
import signal
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from cli_harness import check, run_test  # noqa: E402
import time




try:
    import h5py
    import numpy as np
except ImportError:  # pragma: no cover
    h5py = None


def need_h5py():
    if h5py is None:
        print("SKIPPED parts: h5py not installed (pip install h5py numpy)")
        return False
    return True


def lattice(n=10, spacing=0.05):
    g = np.arange(n) * spacing
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    return x.ravel(), y.ravel(), z.ravel()


def write_h5(path, step=None, root_attrs=None, dtype="f4", offset=0.0, layout="xyz"):
    """An H5Part-like file; `step` maps names to arrays (default: a 10^3 lattice)."""
    with h5py.File(path, "w") as f:
        for k, v in (root_attrs if root_attrs is not None else {"particle_radius": 0.025}).items():
            f.attrs[k] = v
        g = f.create_group("Step#0")
        g.attrs["TimeValue"] = 0.0
        g.attrs["frame"] = np.int64(3)
        if step is None:
            x, y, z = lattice()
            step = {"x": (x + offset).astype(dtype), "y": (y - offset).astype(dtype), "z": (z + offset / 2).astype(dtype)}
        for name, values in step.items():
            g.create_dataset(name, data=values)
    return path


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def ply_vertices(path):
    """The vertex table of a binary little-endian PLY written here: {property name: array}."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    count, props, element = 0, [], None
    for line in data[:end].decode().splitlines():
        words = line.split()
        if words[:1] == ["element"]:
            element = words[1]
            if element == "vertex":
                count = int(words[2])
        elif words[:1] == ["property"] and element == "vertex":
            props.append((words[2], {"float": "<f4", "double": "<f8"}[words[1]]))
    table = np.frombuffer(data, dtype=np.dtype(props), count=count, offset=end)
    return {name: table[name] for name, _ in props}


# --- tests ---------------------------------------------------------------------------------

def test_bad_inputs(c):
    """Every bad cache: exit 3, the message names the file, the frame and the problem."""
    good = c.cache("good.h5part")
    cases = []  # (name, needle)
    os.makedirs(c.path("dir.3.h5part"))
    cases.append(("dir", "is a directory"))
    open(c.path("empty.3.h5part"), "wb").close()
    cases.append(("empty", "empty file"))
    with open(c.path("text.3.h5part"), "w") as f:
        f.write("x y z\n0 0 0\n")
    cases.append(("text", "unknown format"))
    with open(good, "rb") as f:
        data = f.read()
    with open(c.path("cut.3.h5part"), "wb") as f:
        f.write(data[: len(data) // 2])
    cases.append(("cut", "truncated or corrupt"))
    # A file that crashes the HDF5 library itself (SIGSEGV in H5HG_read): read in a child first.
    regressions = os.path.join(os.path.dirname(os.path.abspath(__file__)), "regressions")
    shutil.copy(os.path.join(regressions, "hdf5lib-h5hg-read-segv.h5part"), c.path("segv.3.h5part"))
    cases.append(("segv", "the HDF5 library crashed reading it (SIGSEGV"))
    if need_h5py():
        x, y, z = lattice()
        write_h5(c.path("nodata.3.h5part"), step={"x": x.astype("f4")})
        cases.append(("nodata", "missing dataset y"))
        write_h5(c.path("lengths.3.h5part"), step={"x": x.astype("f4"), "y": y[:-1].astype("f4"), "z": z.astype("f4")})
        cases.append(("lengths", "values but x has"))
        write_h5(c.path("int.3.h5part"), step={"x": x.astype("i4"), "y": y.astype("i4"), "z": z.astype("i4")})
        cases.append(("int", "coordinates must be float32 or float64"))
        write_h5(c.path("twod.3.h5part"), step={"x": np.stack([x, x], 1), "y": y, "z": z})
        cases.append(("twod", "2-D"))
        with h5py.File(c.path("nostep.3.h5part"), "w") as f:
            f.create_group("data")
        cases.append(("nostep", "neither a Step#0"))
        x2 = x.astype("f4").copy()
        x2[5] = np.inf
        write_h5(c.path("inf.3.h5part"), step={"x": x2, "y": y.astype("f4"), "z": z.astype("f4")})
        cases.append(("inf", "non-finite"))
    for name, needle in cases:
        proc = c.run(f"{name}.$F.h5part", "--frame", "3", "--obj", f"o_{name}.$F.obj", expect=3)
        check(c.path(f"{name}.3.h5part") in proc.stderr or f"{name}.3.h5part" in proc.stderr,
              f"{name}: the message does not name the file")
        check("frame 3" in proc.stderr, f"{name}: the message does not name the frame")
        check(needle in proc.stderr, f"{name}: the message does not say {needle!r}")
        check(not os.path.exists(c.path(f"o_{name}.3.obj")), f"{name}: an output was written")
    if h5py is not None:
        proc = c.run("inf.$F.h5part", "--frame", "3", "--obj", "inf_ok.obj", "--drop-invalid", expect=0)
        check("1 invalid dropped" in proc.stderr, "--drop-invalid does not count the Inf particle")
        # A cache whose radius is zero or negative: not a radius (exit 2, suggests --radius).
        for value in (0.0, -0.025):
            write_h5(c.path("rad.h5part"), root_attrs={"particle_radius": value})
            proc = c.run("rad.h5part", "--obj", "rad.obj", expect=2)
            check("--radius" in proc.stderr, f"radius {value}: the message does not suggest --radius")
            c.run("rad.h5part", "--obj", "rad.obj", "--radius", "0.025", "-q", expect=0)


def test_bad_parameters(c):
    cache = c.cache("lattice.h5part")
    cases = [
        (["--radius", "0"], "--radius"), (["--radius", "-0.025"], "--radius"),
        (["--lambda", "1.5"], "--lambda"), (["--lambda", "-0.1"], "--lambda"),
        (["--voxel-size", "0"], "--voxel-size"), (["--voxel-size", "-0.01"], "--voxel-size"),
        (["--kernel-radius", "-4r"], "-4r"), (["--neighbour-radius", "0r"], "--neighbour-radius"),
        (["--kr", "0.5"], "--kr"), (["--kn", "0"], "--kn"), (["--neps", "-1"], "--neps"),
        (["--adaptivity", "2"], "--adaptivity"), (["--half-width", "0"], "--half-width"),
        (["--max-voxels", "0"], "--max-voxels"), (["--max-voxels", "-5"], "--max-voxels"),
        (["--eta", "-1"], "--eta"), (["--iso", "0"], "--iso"), (["--ks", "-1"], "--ks"),
    ]
    for extra, needle in cases:
        proc = c.run(cache, "--obj", "p.obj", *extra, expect=2)
        check(needle in proc.stderr, f"{extra}: the message does not name {needle!r}")
    check(not os.path.exists(c.path("p.obj")), "a usage error wrote an output")


def test_memory_guard(c):
    """Too small a voxel or too low a --max-voxels: exit 4 (not enough memory) at once, before any
    allocation, the frame named; below OpenVDB's smallest voxel a .vdb is a usage error (exit 2)."""
    cache = c.cache("lattice.h5part")
    start = time.monotonic()
    proc = c.run(cache, "--vdb", "m.vdb", "--voxel-size", "0.0001r", expect=2)  # below OpenVDB's limit
    check("smallest voxel OpenVDB accepts" in proc.stderr, "the OpenVDB voxel limit is not named")
    check(not os.path.exists(c.path("m.vdb")), "a .vdb was written")
    proc = c.run(cache, "--obj", "m.obj", "--voxel-size", "0.0001r", expect=4)  # an OBJ: the memory guard
    check("needs an estimated" in proc.stderr and "--voxel-size" in proc.stderr, "the memory guard did not name the voxel size")
    check("frame 1" in proc.stderr and "lattice.h5part" in proc.stderr, "the frame is not named")
    check("000000 leaf" not in proc.stderr, "a count is printed with %f digits")
    proc = c.run(cache, "--obj", "m.obj", "--voxel-size", "0.002r", expect=4)    # ~1e14 voxels
    seconds = time.monotonic() - start
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    print(f"refused in {seconds:.2f} s, peak memory {peak_mib:.0f} MiB")
    check("--voxel-size" in proc.stderr, "the message does not suggest a larger --voxel-size")
    check(seconds < 30 and peak_mib < 1024, "the guard came late (time or memory)")
    proc = c.run(cache, "--obj", "m.obj", "--max-voxels", "1000", expect=4)
    check("voxel cap is 1e+03" in proc.stderr, "the message does not name the voxel cap")
    check(not os.path.exists(c.path("m.obj")), "an output was written")
    c.run(cache, "--obj", "m.obj", "--max-voxels", "1e8", "-q", expect=0)


def test_memory_limit(c):
    """--memory-limit below a frame's estimate: exit 4 before the big allocations, the estimate
    and the limit named; the stats record the estimate of a frame done, at or above its peak."""
    import json
    import re
    cache = c.cache("big.h5part", "--n", "30")  # 27,000 particles
    c.run(cache, "--obj", "ok.obj", "--stats", "ok.json", "-q", expect=0)
    with open(c.path("ok.json")) as f:
        frame = json.load(f)["frames"][0]
    estimate, peak = frame["estimated_memory_mib"], frame["peak_memory_mib"]
    print(f"estimate {estimate:.0f} MiB, peak RSS {peak:.0f} MiB")
    check(frame["allocated_voxels"] > 0 and frame["leaf_visits"] > 0, "the stats miss the estimate's counts")
    check(peak <= estimate * 1.1, f"the estimate {estimate:.0f} MiB is below the measured peak {peak:.0f} MiB")
    limit_gib = 0.5 * estimate / 1024
    start = time.monotonic()
    proc = c.run(cache, "--obj", "m.obj", "--vdb", "m.vdb", "--memory-limit", f"{limit_gib:.4f}", expect=4)
    seconds = time.monotonic() - start
    check("not enough memory" in proc.stderr and "needs an estimated" in proc.stderr, "no estimate in the message")
    check(re.search(r"memory limit of [0-9.e+-]+ GiB", proc.stderr), "the limit is not named")
    check("big.h5part" in proc.stderr and "--memory-limit" in proc.stderr, "the input or the option is not named")
    check(not os.path.exists(c.path("m.obj")) and not os.path.exists(c.path("m.vdb")), "an output was written")
    check(seconds < 30, "the refusal came late")
    c.run(cache, "--obj", "m.obj", "--memory-limit", "0", expect=2)


def test_out_of_memory(c):
    """An allocation that fails (address space capped with RLIMIT_AS, as `ulimit -v` does) is
    exit 4 "out of memory", not exit 1 ("a bug"); the frame is named and no output is left."""
    cache = c.cache("big.h5part", "--n", "30")
    # 1 GiB of address space: the program starts, the 0.05 r voxel frame (about 7 GiB, 8x the
    # 0.1 r frame's 0.9 GiB peak) cannot be made, whatever the allocator's arenas take.
    limit = 1 << 30

    def capped():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    args = [c.exe, cache, "--obj", "m.obj", "--voxel-size", "0.05r", "--memory-limit", "1000", "--threads", "2"]
    proc = subprocess.run(args, cwd=c.work, capture_output=True, text=True, timeout=300, preexec_fn=capped)
    print(f"$ (ulimit -v {limit >> 10}) {' '.join(args[1:])}\n-> exit {proc.returncode}\nstderr: {proc.stderr[:2000]}")
    check(proc.returncode == 4, f"exit {proc.returncode}, expected 4")
    check("out of memory" in proc.stderr and "big.h5part" in proc.stderr, "the message does not say out of memory")
    check(not os.path.exists(c.path("m.obj")), "an output was written")


def test_far_from_origin(c):
    if not need_h5py():
        return
    write_h5(c.path("near.h5part"))
    c.run("near.h5part", "--obj", "near.obj", "-q", expect=0)
    # 1e5 (whole voxels of 0.0125): float32 holds the scene to 0.0078 = 0.31 r: meshed.
    write_h5(c.path("far5.h5part"), offset=1e5)
    c.run("far5.h5part", "--obj", "far5.obj", "-q", expect=0)
    with open(c.path("near.obj")) as a, open(c.path("far5.obj")) as b:
        ha, hb = a.readline(), b.readline()
    print("near:", ha.strip(), "| far 1e5:", hb.strip())
    check(ha.split()[2] != "0" and hb.split()[2] != "0", "empty mesh")
    # 1e7 in float32: 1 unit apart = 40 r: refused with the limit named.
    write_h5(c.path("far7.h5part"), offset=1e7)
    proc = c.run("far7.h5part", "--obj", "far7.obj", expect=3)
    for word in ("far7.h5part", "float32", "limit 0.5 r", "float64"):
        check(word in proc.stderr, f"1e7 float32: the message does not say {word!r}")
    # 1e7 in float64: an OBJ and a PLY are meshed too (vertices float32 relative to a local
    # origin, written as doubles: test far-mesh-exact).
    write_h5(c.path("far7d.h5part"), offset=1e7, dtype="f8")
    c.run("far7d.h5part", "--obj", "far7d.obj", "--ply", "far7d.ply", "-q", expect=0)
    check(b"property double x" in open(c.path("far7d.ply"), "rb").read(200), "PLY at 1e7: float32 positions")
    # A fluid spread over 2e5 units (two droplets): float32 relative to its centre is 0.62 r apart.
    x, y, z = lattice(4)
    step = {"x": np.concatenate([x, x + 2e5]), "y": np.concatenate([y, y]), "z": np.concatenate([z, z])}
    write_h5(c.path("wide.h5part"), step={k: v.astype("f8") for k, v in step.items()})
    proc = c.run("wide.h5part", "--obj", "wide.obj", expect=3)
    check("spans 2e+05" in proc.stderr and "limit 0.5 r" in proc.stderr, "the wide fluid's limit is not named")


def read_obj_vertices(path):
    with open(path) as f:
        return np.array([[float(w) for w in line.split()[1:4]] for line in f if line.startswith("v ")])


def read_ply_vertices(path):
    """x y z of a binary little-endian PLY (float or double properties)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    fields, count = [], 0
    for line in data[:end].decode().splitlines():
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            count = int(words[2])
        elif words[0] == "property" and words[1] != "list":
            fields.append((words[2], "<f8" if words[1] == "double" else "<f4"))
        elif words[:2] == ["element", "face"]:
            break
    v = np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end)
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64), fields[0][1]


def test_far_mesh_exact(c):
    """The same float64 shape (r = 0.025) at the origin and shifted by 1e4 and 1e5 (whole voxel
    leaves) gives the same OBJ and PLY vertices, shifted, within 0.01 r (the issue: up to 0.33 r
    along the normal at 1e5). PLY positions are double where float32 would lose more than 0.01 r;
    at the origin they stay float32."""
    if not need_h5py():
        return
    r = 0.025
    rng = np.random.default_rng(5)
    g = np.arange(-6, 7) * 2 * r
    p = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], 1)
    p = p[np.linalg.norm(p, axis=1) <= 6.2 * 2 * r] + rng.uniform(-0.2 * r, 0.2 * r, (1, 3))
    p = p + rng.uniform(-0.2 * r, 0.2 * r, p.shape)
    meshes = {}
    for offset in (0.0, 1e4, 1e5):
        shift = np.array([offset, -offset, offset / 2])
        q = p + shift
        write_h5(c.path(f"s{offset:g}.h5part"), step={"x": q[:, 0], "y": q[:, 1], "z": q[:, 2]})
        c.run(f"s{offset:g}.h5part", "--obj", f"s{offset:g}.obj", "--ply", f"s{offset:g}.ply", "-q", expect=0)
        obj = read_obj_vertices(c.path(f"s{offset:g}.obj")) - shift
        ply, ply_type = read_ply_vertices(c.path(f"s{offset:g}.ply"))
        meshes[offset] = (obj, ply - shift, ply_type)
    ref = meshes[0.0][0]
    check(len(ref) > 100, "no mesh at the origin")
    check(meshes[0.0][2] == "<f4" and meshes[1e5][2] == "<f8", "PLY positions: float32 at the origin, double at 1e5")
    for offset, (obj, ply, ply_type) in meshes.items():
        check(len(obj) == len(ref) and len(ply) == len(ref), f"{offset:g}: {len(obj)} vertices, {len(ref)} at the origin")
        d_obj = np.abs(obj - ref).max() / r
        d_ply = np.abs(ply - ref).max() / r
        print(f"offset {offset:g}: OBJ vertices differ by {d_obj:.2e} r, PLY ({ply_type}) by {d_ply:.2e} r")
        check(d_obj < 0.01 and d_ply < 0.01, f"{offset:g}: vertices off by {max(d_obj, d_ply):.3f} r")


def test_far_vdb_float64(c):
    """Float64 positions at 1e7 into a .vdb: meshed (the level set band is found in index space)."""
    if not need_h5py():
        return
    write_h5(c.path("far7d.h5part"), offset=1e7, dtype="f8")
    c.run("far7d.h5part", "--vdb", "far7d.vdb", "-q", expect=0)
    # 1e8 / 0.0125 = 8e9 voxels > 2^31: the 32-bit VDB index limit is named.
    write_h5(c.path("far8d.h5part"), offset=1e8, dtype="f8")
    proc = c.run("far8d.h5part", "--vdb", "far8d.vdb", expect=2)
    check("32-bit VDB index range" in proc.stderr, "1e8: the index limit is not named")


def test_nonfinite_velocity(c):
    """Issue 17 item 4: a NaN and an Inf velocity: exit 3 naming file, frame, index and array;
    with --drop-invalid both particles are dropped and no NaN/Inf reaches the PLY or the .vdb."""
    if not need_h5py():
        return
    x, y, z = lattice()
    v = [np.full(x.size, 0.5, "f4"), np.zeros(x.size, "f4"), np.zeros(x.size, "f4")]
    v[1][123] = np.nan
    v[2][456] = np.inf
    step = {"x": x.astype("f4"), "y": y.astype("f4"), "z": z.astype("f4")}
    step.update({f"velocity_{a}": v[a] for a in range(3)})
    write_h5(c.path("vel.3.h5part"), step=step)
    proc = c.run("vel.$F.h5part", "--frame", "3", "--ply", "v.ply", "--vdb", "v.vdb", expect=3)
    for word in ("vel.3.h5part", "frame 3", "2 particles with non-finite velocity", "first at index 123"):
        check(word in proc.stderr, f"the message does not say {word!r}")
    check(not os.path.exists(c.path("v.ply")) and not os.path.exists(c.path("v.vdb")), "an output was written")
    proc = c.run("vel.$F.h5part", "--frame", "3", "--ply", "v.ply", "--vdb", "v.vdb", "--drop-invalid", expect=0)
    check("2 invalid dropped" in proc.stderr, "--drop-invalid does not count the two particles")
    ply = ply_vertices(c.path("v.ply"))
    check(len(ply["x"]) > 0 and {"vx", "vy", "vz"} <= set(ply), "the PLY has no vertex velocities")
    for name, values in ply.items():
        check(np.isfinite(values).all(), f"PLY property {name}: {np.count_nonzero(~np.isfinite(values))} non-finite")
    check(np.allclose(ply["vx"], 0.5, atol=1e-5), "PLY vertex velocities are not the particles' 0.5")
    # The `v` grid's value range (vdb_print -l prints each grid's statistics).
    printed = subprocess.run(["vdb_print", "-l", c.path("v.vdb")], capture_output=True, text=True)
    print(printed.stdout)
    check(printed.returncode == 0, "vdb_print cannot read the .vdb")
    ranges = [line for line in printed.stdout.splitlines() if line.strip().startswith(("Min value", "Max value"))]
    check(len(ranges) >= 4, "vdb_print printed no value ranges")  # surface and v at least
    check(not any(w in line.lower() for line in ranges for w in ("nan", "inf")), f"non-finite grid values: {ranges}")


def test_messages(c):
    """Issue 17 item 12: each message says the problem (they said "no such file", "no
    particle_radius attribute", "truncated or corrupt?", or nothing)."""
    os.symlink("loop_b.h5part", c.path("loop_a.h5part"))
    os.symlink("loop_a.h5part", c.path("loop_b.h5part"))
    proc = c.run("loop_a.h5part", "--obj", "l.obj", expect=3)
    check("symbolic link loop" in proc.stderr and "no such file" not in proc.stderr, "a symlink loop is not named")
    if not need_h5py():
        return
    write_h5(c.path("nanr.h5part"), root_attrs={"particle_radius": np.nan})
    proc = c.run("nanr.h5part", "--obj", "n.obj", expect=2)
    check("particle_radius is nan" in proc.stderr and "no particle_radius attribute" not in proc.stderr,
          "a NaN particle_radius is reported as missing")
    x, y, z = lattice()
    with h5py.File(c.path("lzf.h5part"), "w") as f:
        f.attrs["particle_radius"] = 0.025
        g = f.create_group("Step#0")
        for name, values in (("x", x), ("y", y), ("z", z)):
            g.create_dataset(name, data=values.astype("f4"), compression="lzf", chunks=True)
    proc = c.run("lzf.h5part", "--obj", "z.obj", expect=3)
    check("unsupported HDF5 filter lzf" in proc.stderr and "truncated or corrupt" not in proc.stderr,
          "an LZF dataset is not named as an unsupported filter")
    with h5py.File(c.path("twice.h5part"), "w") as f:
        f.attrs["particle_radius"] = 0.025
        for step in range(3):
            g = f.create_group(f"Step#{step}")
            g.attrs["frame"] = np.int64(7 if step != 1 else 8)
            for name, values in (("x", x), ("y", y), ("z", z)):
                g.create_dataset(name, data=(values + step).astype("f4"))
    proc = c.run("twice.h5part", "--frame", "7", "--obj", "t.obj", expect=3)
    check("steps Step#0 and Step#2 both have frame attribute 7" in proc.stderr, "two steps of frame 7 not named")
    c.run("twice.h5part", "--frame", "8", "--obj", "t.obj", "-q", expect=0)


def test_kill_during_write(c):
    """SIGKILL at many moments: each output is the old file or the complete new one."""
    big = c.cache("big.h5part", "--n", "30")      # 27,000 particles: writes take a while
    small = c.cache("small.h5part", "--n", "4")
    c.run(big, "--obj", "ref.obj", "--vdb", "ref.vdb", "--density", "-q", expect=0)
    ref = {"obj": sha(c.path("ref.obj")), "vdb": sha(c.path("ref.vdb"))}
    start = time.monotonic()
    c.run(big, "--obj", "t.obj", "--vdb", "t.vdb", "--density", "-q", expect=0)
    total = time.monotonic() - start
    print(f"one full run: {total:.2f} s")
    outcomes = {"old": 0, "new": 0}
    kills = 8
    for k in range(kills):
        c.run(small, "--obj", "out.obj", "--vdb", "out.vdb", "--density", "-q", expect=0)
        old = {"obj": sha(c.path("out.obj")), "vdb": sha(c.path("out.vdb"))}
        proc = subprocess.Popen([c.exe, big, "--obj", "out.obj", "--vdb", "out.vdb", "--density", "-q"], cwd=c.work)
        time.sleep(total * (0.4 + 0.6 * k / (kills - 1)))  # the later part of the run: the writes
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for kind in ("obj", "vdb"):
            now = sha(c.path(f"out.{kind}"))
            check(now in (old[kind], ref[kind]), f"kill {k}: out.{kind} is neither the old nor the new file")
            outcomes["old" if now == old[kind] else "new"] += 1
        leftovers = [n for n in os.listdir(c.work) if n.startswith(".out.")]
        for n in leftovers:  # temporary files of the killed process: never under the final name
            os.remove(c.path(n))
    print(f"outcomes over {kills} kills x 2 files:", outcomes)
    check(outcomes["old"] > 0, "no kill landed before a rename: the test did not test the write")


def test_skip_incomplete(c):
    cache = c.cache("lattice.h5part")
    c.run(cache, "--obj", "s.obj", "--vdb", "s.vdb", "-q", expect=0)
    full = {k: sha(c.path(f"s.{k}")) for k in ("obj", "vdb")}

    def rerun():
        return c.run(cache, "--obj", "s.obj", "--vdb", "s.vdb", "--skip-existing", expect=0)

    proc = rerun()
    check("skipped" in proc.stderr, "complete outputs were not skipped")
    # Seeded garbage at several places, in the voxel values too (still a readable .vdb: the
    # header's content hash finds it) and in Blosc blocks (OpenVDB aborts reading some).
    damages = [("obj", "truncate", 0), ("vdb", "truncate", 0), ("obj", "garbage", 1)]
    damages += [("vdb", "garbage", seed) for seed in range(1, 9)]
    for kind, damage, seed in damages:
        p = c.path(f"s.{kind}")
        size = os.path.getsize(p)
        if damage == "truncate":
            os.truncate(p, size * 2 // 3)
        else:
            rng = random.Random(seed)
            with open(p, "r+b") as f:
                f.seek(size * rng.randint(2, 8) // 10)
                f.write(rng.randbytes(64))
        proc = rerun()
        check("1 done" in proc.stderr, f"{damage} {kind} (seed {seed}): not redone")
        check(sha(p) == full[kind], f"{damage} {kind} (seed {seed}): the redone file differs from a fresh one")


def test_skip_incomplete_ply(c):
    """Issue 17 item 5: --skip-existing took any non-empty PLY as complete. A truncated PLY, one
    with bytes appended, a NaN vertex, a face of 4 indices or an index past the vertices, and
    a damaged header are redone (a PLY has no checksum: a changed finite value is not found)."""
    cache = c.cache("lattice.h5part")
    c.run(cache, "--ply", "s.ply", "-q", expect=0)
    p = c.path("s.ply")
    full = sha(p)
    with open(p, "rb") as f:
        data = f.read()
    body = data.index(b"end_header\n") + len(b"end_header\n")
    vertices = len(ply_vertices(p)["x"])
    stride = 4 * len(ply_vertices(p))
    faces = body + vertices * stride  # first face record: count byte, 3 uint32
    proc = c.run(cache, "--ply", "s.ply", "--skip-existing", expect=0)
    check("1 skipped" in proc.stderr, "a complete PLY was not skipped")
    damages = {
        "truncated": data[: len(data) * 2 // 3],
        "cut by one byte": data[:-1],
        "garbage appended": data + b"\0" * 13,
        "NaN vertex": data[: body + 4] + b"\xff\xff\xff\x7f" + data[body + 8:],
        "face of 4": data[:faces] + b"\x04" + data[faces + 1:],
        "index out of range": data[: faces + 1] + b"\xff\xff\xff\xff" + data[faces + 5:],
        "header count": data.replace(b"element vertex %d" % vertices, b"element vertex %d" % (vertices - 1)),
        "header garbage": data[:4] + b"garbage" + data[11:],
    }
    for name, damaged in damages.items():
        with open(p, "wb") as f:
            f.write(damaged)
        proc = c.run(cache, "--ply", "s.ply", "--skip-existing", expect=0)
        check("1 done" in proc.stderr, f"{name} PLY: not redone")
        check(sha(p) == full, f"{name} PLY: the redone file differs from a fresh one")


def test_input_untouched(c):
    good = c.cache("in.1.h5part", "--frame", "1")
    bad = c.cache("in.2.h5part", "--frame", "2", "--nan", "3")
    before = {p: (sha(p), os.stat(p).st_mtime_ns, os.stat(p).st_mode) for p in (good, bad)}
    files = set(os.listdir(c.work))
    c.run("in.$F.h5part", "--frames", "1-2", "--obj", "out/o.$F.obj", "--vdb", "out/o.$F.vdb", "--density",
          "--drop-invalid", "--stats", "out/s.json", "-q", expect=0)
    c.run("in.$F.h5part", "--frames", "1-2", "--obj", "out/o.$F.obj", "--skip-existing", "-q", expect=0)
    c.run("in.$F.h5part", "--frames", "1-3", "--obj", "out/p.$F.obj", "--continue-on-error", "-q", expect=3)
    after = {p: (sha(p), os.stat(p).st_mtime_ns, os.stat(p).st_mode) for p in (good, bad)}
    check(before == after, "an input cache was modified")
    check(set(os.listdir(c.work)) == files | {"out"}, "files appeared beside the inputs")


def test_output_is_input(c):
    cache = c.cache("f.1.h5part", "--frame", "1")
    digest = sha(cache)
    os.makedirs(c.path("sub"))
    os.symlink(cache, c.path("link.obj"))
    os.link(cache, c.path("hard.obj"))
    cases = [
        ["f.$F.h5part", "--frame", "1", "--obj", "f.$F.h5part"],   # by the pattern
        ["f.$F.h5part", "--frames", "1-1", "--vdb", "./f.#.h5part"],
        [cache, "--obj", "link.obj"],                               # a symlink to the input
        [cache, "--vdb", "hard.obj"],                               # a hard link
        [c.path("sub", "..", "f.1.h5part"), "--obj", cache],
    ]
    for args in cases:
        proc = c.run(*args, expect=2)
        check("input" in proc.stderr, f"{args}: the message does not say it is the input")
    check(sha(cache) == digest, "the input was modified")


TESTS = {name[5:].replace("_", "-"): fn for name, fn in globals().items() if name.startswith("test_")}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--exe", required=True)
    parser.add_argument("--maker", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("test", choices=sorted(TESTS))
    return run_test(parser.parse_args(), TESTS)


if __name__ == "__main__":
    sys.exit(main())
