#!/usr/bin/env python3
"""End-to-end tests of the vdb_aniso_mesh command (registered with ctest by CMakeLists.txt).

    cli_test.py --exe vdb_aniso_mesh --maker make_test_cache --work DIR --golden help.txt TEST

Each TEST runs the built binary in a fresh folder DIR and checks exit codes, messages and
outputs. Regenerate the --help golden file after an intended change of the help text:

    build/tools/vdb_aniso_mesh/vdb_aniso_mesh --help > tests/tools/golden/help.txt
or  python3 tests/tools/cli_test.py --exe build/tools/vdb_aniso_mesh/vdb_aniso_mesh \
        --golden tests/tools/golden/help.txt --work /tmp/x regenerate-golden
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from cli_harness import Failure, check, run_test  # noqa: E402

OPTIONS = [
    "--frames", "--frame", "--vdb", "--obj", "--density", "--stats", "--method", "--radius",
    "--voxel-size", "--kernel-radius", "--neighbour-radius", "--iso", "--kr", "--kn", "--neps",
    "--lambda", "--eta", "--kernel-scale", "--ks", "--eigen", "--adaptivity", "--half-width",
    "--max-voxels", "--memory-limit", "--tiles", "--mesh-smoothing-iters", "--mesh-smoothing-feature-angle", "--sharpen-edges", "--threads", "--verbose", "-v",
    "--quiet", "-q", "--skip-existing", "--no-clobber", "--continue-on-error", "--drop-invalid", "--version", "--help",
    "--progress-format", "--check",
]
FRAME_FIELDS = [
    "frame", "input", "status", "particles", "dropped", "near_surface_particles", "active_voxels",
    "leaf_nodes", "vertices", "triangles", "stage_seconds", "total_seconds", "peak_memory_mib",
    "leaf_visits", "allocated_voxels", "kernel_voxels", "estimated_memory_mib",
]
SETTINGS_FIELDS = [
    "method", "particle_radius", "particle_volume", "voxel_size", "kernel_radius", "neighbour_radius",
    "iso", "kr", "kn", "neps", "lambda", "eta", "kernel_scale", "ks", "eigen", "adaptivity",
    "half_width_voxels", "max_voxels", "memory_limit_gib", "mesh_smoothing_iters_given", "mesh_smoothing_iters",
    "mesh_smoothing_pass_band", "mesh_smoothing_feature_angle", "sharpen_edges_iters",
]




def nonempty(path):
    return os.path.isfile(path) and os.path.getsize(path) > 0


def obj_counts(path):
    counts = {"v": 0, "vn": 0, "f": 0}
    with open(path) as f:
        for line in f:
            tag = line.split(" ", 1)[0]
            if tag in counts:
                counts[tag] += 1
            else:
                check(tag.startswith("#"), f"{path}: unexpected line {line!r}")
    return counts


# --- tests ---------------------------------------------------------------------------------

def test_help(c):
    proc = c.run("--help", expect=0)
    for option in OPTIONS:
        check(option in proc.stdout, f"--help does not mention {option}")
    for word in ["Exit codes", "world units", "Default", "$F4", "####", "%04d", "Examples"]:
        check(word in proc.stdout, f"--help does not mention {word!r}")
    c.run("-h", expect=0)


def test_help_golden(c):
    proc = c.run("--help", expect=0)
    with open(c.golden) as f:
        golden = f.read()
    if proc.stdout != golden:
        import difflib
        diff = "".join(difflib.unified_diff(golden.splitlines(True), proc.stdout.splitlines(True),
                                            "golden/help.txt", "vdb_aniso_mesh --help"))
        raise Failure("--help differs from the golden file (regenerate it if intended):\n" + diff)


def regenerate_golden(c):
    proc = c.run("--help", expect=0)
    with open(c.golden, "w") as f:
        f.write(proc.stdout)
    print("wrote", c.golden)


def test_version(c):
    proc = c.run("--version", expect=0)
    check(proc.stdout.startswith("vdb_aniso_mesh "), "--version does not name the program")


def test_usage_errors(c):
    cache = c.cache("lattice.h5part")
    cases = [
        (["--no-such-option"], "--no-such-option"),
        ([cache], "output"),                                  # no output at all
        ([cache, "--obj", "a.obj", "--eta", "0.9"], "--eta 0.9: must be >= 1"),
        ([cache, "--obj", "a.obj", "--iso", "1.5"], "--iso 1.5"),
        ([cache, "--obj", "a.obj", "--voxel-size", "-0.5r"], "-0.5r"),
        ([cache, "--obj", "a.obj", "--kernel-radius", "abc"], "abc"),
        ([cache, "--obj", "a.obj", "--radius", "nan"], "--radius"),
        ([cache, "--obj", "a.obj", "--iso", "nan"], "--iso"),
        ([cache, "--obj", "a.obj", "--method", "marching"], "marching"),
        ([cache, "--obj", "a.obj", "--eigen", "qr"], "qr"),
        ([cache, "--obj", "a.obj", "--kernel-scale", "big"], "big"),
        ([cache, "--obj", "a.obj", "--threads", "-1"], "--threads"),
        ([cache, "--obj", "a.obj", "--mesh-smoothing-iters", "-1"], "--mesh-smoothing-iters -1: must be in [0, 1000]"),
        ([cache, "--obj", "a.obj", "--mesh-smoothing-feature-angle", "200"],
         "--mesh-smoothing-feature-angle 200: must be in [0, 180]"),
        ([cache, "--obj", "a.obj", "--sharpen-edges", "1001"], "--sharpen-edges 1001: must be in [0, 1000]"),
        ([cache, "--obj", "a.obj", "--frame", "1", "--frames", "1-3"], "--frame"),
        ([cache, "--obj", "a.obj", "--frames", "3-1"], "3-1"),
        ([cache, "--obj", "a.obj", "--frames", "1-3"], "a.obj"),  # 3 frames, one output name
        ([cache, "--vdb", "a.vdb", "--obj", "a.obj", "-q", "-v"], "--quiet"),
        ([cache, "--obj", "a.obj", "--density"], "--density"),    # needs --vdb
        ([cache, "--obj", cache], "input"),                       # output == input
        ([cache, "--vdb", "x.vdb", "--obj", "./x.vdb"], "same"),
        (["c.$F4.h5part", "--obj", "o.$F4.obj"], "--frame"),      # pattern without frames
    ]
    for args, needle in cases:
        proc = c.run(*args, expect=2)
        check("vdb_aniso_mesh: error: " in proc.stderr, f"{args}: no 'vdb_aniso_mesh: error:' line")
        check(needle in proc.stderr, f"{args}: message does not mention {needle!r}")
    check(not os.path.exists(c.path("a.obj")), "a usage error wrote an output")


def test_missing_input(c):
    missing = c.path("no", "such", "cache.h5part")
    proc = c.run(missing, "--obj", "out.obj", expect=3)
    check(missing in proc.stderr, "the message does not name the missing file")
    proc = c.run(c.path("fluid.$F4.h5part"), "--frame", "7", "--obj", "out.$F4.obj", expect=3)
    check(c.path("fluid.0007.h5part") in proc.stderr and "frame 7" in proc.stderr,
          "the message does not name the file and the frame")


def test_unwritable_output(c):
    cache = c.cache("lattice.h5part")
    with open(c.path("blocker"), "w") as f:
        f.write("a regular file, not a folder\n")
    proc = c.run(cache, "--obj", c.path("blocker", "mesh.obj"), expect=4)
    check("blocker" in proc.stderr, "the message does not name the output")


def test_mesh_lattice(c):
    cache = c.cache("lattice.h5part")
    c.run(cache, "--vdb", "out/lattice.vdb", "--obj", "out/lattice.obj", "--density", expect=0)
    check(nonempty(c.path("out", "lattice.vdb")), "no .vdb written")
    counts = obj_counts(c.path("out", "lattice.obj"))
    check(counts["v"] > 0 and counts["f"] > 0 and counts["vn"] == counts["v"], f"bad OBJ: {counts}")
    leftovers = [n for n in os.listdir(c.path("out")) if n.startswith(".")]
    check(not leftovers, f"temporary files left: {leftovers}")
    vdb_print = shutil.which("vdb_print")
    if vdb_print:
        out = subprocess.run([vdb_print, c.path("out", "lattice.vdb")], capture_output=True, text=True).stdout
        print(out)
        check("surface" in out and "density" in out, "the .vdb lacks the surface or density grid")
    for method in ["isotropic", "yu-turk", "zhu-bridson"]:
        c.run(cache, "--method", method, "--obj", f"{method}.obj", "-q", expect=0)
        check(obj_counts(c.path(f"{method}.obj"))["f"] > 0, f"{method}: empty OBJ")


def test_deterministic(c):
    """The same OBJ bytes with 1 thread, 2 threads and every core."""
    cache = c.cache("lattice.h5part")
    outputs = []
    for threads in ("1", "2", "0"):
        c.run(cache, "--obj", f"t{threads}.obj", "--threads", threads, "-q", expect=0)
        with open(c.path(f"t{threads}.obj"), "rb") as f:
            outputs.append(f.read())
    check(outputs[0] == outputs[1] == outputs[2], "the OBJ depends on the thread count")


def obj_sets(path):
    """The vertices and the triangles (as vertex texts, rotated to start at the smallest) of an OBJ."""
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append(line.split()[1:4])
            elif line.startswith("f "):
                faces.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    tris = []
    for face in faces:
        k = [tuple(vertices[i]) for i in face]
        m = k.index(min(k))
        tris.append(tuple(k[m:] + k[:m]))
    return sorted(map(tuple, vertices)), sorted(tris)


def check_as_untiled(c, untiled, tiled, what):
    """UNTILED.vdb and TILED.vdb byte for byte the same, and their OBJs the same vertices and triangles."""
    with open(c.path(f"{untiled}.vdb"), "rb") as a, open(c.path(f"{tiled}.vdb"), "rb") as b:
        check(a.read() == b.read(), f"{what}: the .vdb differs from the untiled one")
    check(obj_sets(c.path(f"{untiled}.obj")) == obj_sets(c.path(f"{tiled}.obj")),
          f"{what}: the OBJ's vertices or triangles differ from the untiled one")


def test_tiles(c):
    """--tiles NxMxK and tiling under --memory-limit: the .vdb byte for byte the untiled one, the
    OBJ the same vertices and triangles, every tile in the stats."""
    data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "external")
    small = [os.path.join(data, "dam_break_frame_9_6859_particles.bgeo"), "--radius", "0.025", "-q"]
    # 51 MiB, a few MiB above the program and the frame: refused, or met (here: 8 tiles, ~47 MiB).
    # First: a child's ru_maxrss starts from this process's resident set, which reading OBJs grows.
    proc = c.run(*small, "--obj", "z.obj", "--memory-limit", "0.05", "--stats", "z.json")
    check(proc.returncode in (0, 4), f"--memory-limit 0.05: exit {proc.returncode}")
    if proc.returncode == 0:
        with open(c.path("z.json")) as f:
            peak = json.load(f)["frames"][0]["peak_memory_mib"]
        check(peak <= 0.05 * 1024, f"--memory-limit 0.05: peak {peak:.1f} MiB over the limit")
    c.run(*small, "--vdb", "u.vdb", "--density", "--obj", "u.obj", expect=0)
    for tiles in ("2x1x1", "2x2x2"):
        c.run(*small, "--vdb", f"t{tiles}.vdb", "--density", "--obj", f"t{tiles}.obj", "--tiles", tiles,
              "--stats", f"t{tiles}.json", expect=0)
        check_as_untiled(c, "u", f"t{tiles}", f"--tiles {tiles}")
        with open(c.path(f"t{tiles}.json")) as f:
            record = json.load(f)["frames"][0]
        n = eval(tiles.replace("x", "*"))
        check(len(record["tiles"]) == n, f"--tiles {tiles}: {len(record.get('tiles', []))} tiles in the stats")
        check(sum(t["own_particles"] for t in record["tiles"]) == record["particles"],
              f"--tiles {tiles}: the tiles' own particles do not add up to the frame's")
    # Under a memory limit of 0.8 x the whole frame's estimate (a frame big enough for tiles to
    # be smaller: the 70 MB base dominates small ones): tiled, the same OBJ. (The .vdb's
    # metadata holds the settings, the limit among them: the OBJ is compared.)
    big = [os.path.join(data, "hilbert_46843_particles.bgeo"), "--radius", "0.025", "-q"]
    c.run(*big, "--obj", "h.obj", "--stats", "h.json", expect=0)
    with open(c.path("h.json")) as f:
        whole = json.load(f)["frames"][0]["estimated_memory_mib"]
    c.run(*big, "--obj", "m.obj", "--memory-limit", f"{0.8 * whole / 1024:.4f}", "--stats", "m.json", expect=0)
    check(obj_sets(c.path("h.obj")) == obj_sets(c.path("m.obj")), "--memory-limit: the tiled OBJ differs")
    with open(c.path("m.json")) as f:
        check(len(json.load(f)["frames"][0].get("tiles", [])) >= 8, "--memory-limit: not done as tiles")
    for bad, needle in (("2x2", "NxMxK"), ("0x1x1", "1..64"), ("2x2x2x", "NxMxK")):
        proc = c.run(*small, "--obj", "b.obj", "--tiles", bad, expect=2)
        check(needle in proc.stderr, f"--tiles {bad}: the message does not say {needle!r}")
    proc = c.run(*small, "--obj", "b.obj", "--tiles", "2x1x1", "--method", "zhu-bridson", expect=2)
    check("zhu-bridson" in proc.stderr, "--tiles with zhu-bridson: no message naming it")


def test_tiles_h5part(c):
    """An H5Part frame that is tiled is read tile by tile (job/TileByTileRead.h), by --tiles and by
    a --memory-limit that tiles it: the .vdb byte for byte the untiled one's, the OBJ the same
    vertices and triangles; --stats gives each tile's particles read from the file (its field's,
    fewer than the frame's). A NaN position fails tiled as untiled: the same message and exit
    code, no output written. Farm tile tasks read only their tile too, and their merge is the
    untiled frame."""
    cache = c.cache("t.h5part", "--n", "24")  # 13,824 particles
    c.run(cache, "-q", "--vdb", "u.vdb", "--obj", "u.obj", "--stats", "u.json", expect=0)
    with open(c.path("u.json")) as f:
        whole = json.load(f)["frames"][0]
    check(not whole.get("tiles"), "the untiled run reports tiles")
    for tiles in ("2x1x1", "2x2x2"):
        c.run(cache, "-q", "--vdb", f"t{tiles}.vdb", "--obj", f"t{tiles}.obj", "--tiles", tiles, "--stats", f"t{tiles}.json",
              expect=0)
        check_as_untiled(c, "u", f"t{tiles}", f"--tiles {tiles}")
        with open(c.path(f"t{tiles}.json")) as f:
            record = json.load(f)["frames"][0]
        check(len(record["tiles"]) == eval(tiles.replace("x", "*")), f"--tiles {tiles}: tiles missing in the stats")
        for t in record["tiles"]:
            check(t["read_particles"] == t["field_particles"] + t["velocity_particles"],
                  f"--tiles {tiles}: tile {t['index']} read {t['read_particles']} particles, not its field's and velocities'")
            check(0 < t["field_particles"] < whole["particles"],
                  f"--tiles {tiles}: tile {t['index']} has {t['field_particles']} of the frame's {whole['particles']} particles")
    # A memory limit that tiles the frame: its tiles are read from the file too.
    c.run(cache, "-q", "--obj", "m.obj", "--memory-limit", f"{0.8 * whole['estimated_memory_mib'] / 1024:.4f}",
          "--stats", "m.json", expect=0)
    with open(c.path("m.json")) as f:
        tiled = json.load(f)["frames"][0].get("tiles", [])
    check(len(tiled) >= 8 and all(t["read_particles"] > 0 for t in tiled), "--memory-limit: not tiled, or not read tile by tile")
    check(obj_sets(c.path("u.obj")) == obj_sets(c.path("m.obj")), "--memory-limit: the OBJ differs")
    # Farm tasks (--tile I/N, then --merge) read their tile from the file too (read_particles: what
    # its field and velocities need; this frame is narrower than a tile's mesh margin, so that is
    # all of it), and the merged .vdb is the untiled one.
    for i in range(8):
        c.run(cache, "-q", "--vdb", "f.vdb", "--obj", "f.obj", "--tiles", "2x2x2", "--tile", f"{i}/8",
              "--stats", f"f{i}.json", expect=0)
        with open(c.path(f"f{i}.json")) as f:
            task = json.load(f)["frames"][0]["tiles"]
        check(len(task) == 1 and task[0].get("read_particles") == task[0]["field_particles"] + task[0]["velocity_particles"],
              f"--tile {i}/8: not read from the file tile by tile: {task}")
    # A wider frame (48^3 particles, 96 r across): the corner task of 27 reads about half of it.
    wide = c.cache("wide.h5part", "--n", "48")
    c.run(wide, "-q", "--obj", "w.obj", "--tiles", "3x3x3", "--tile", "0/27", "--stats", "w.json", expect=0)
    with open(c.path("w.json")) as f:
        record = json.load(f)["frames"][0]
    check(0 < record["tiles"][0]["read_particles"] < 0.75 * record["particles"],
          f"--tile 0/27: read {record['tiles'][0]['read_particles']} of the frame's {record['particles']} particles")
    c.run(cache, "-q", "--vdb", "f.vdb", "--obj", "f.obj", "--tiles", "2x2x2", "--merge", expect=0)
    check_as_untiled(c, "u", "f", "--tile I/8 then --merge")
    # A NaN position: the same failure whole and tiled.
    bad = c.cache("nan.h5part", "--n", "24", "--nan", "1")
    failed = []
    for args in ((), ("--tiles", "2x2x2")):
        proc = c.run(bad, "-q", "--vdb", "b.vdb", "--obj", "b.obj", *args)
        check(proc.returncode != 0, f"NaN position {' '.join(args)}: exit 0")
        check(not os.path.exists(c.path("b.vdb")) and not os.path.exists(c.path("b.obj")),
              f"NaN position {' '.join(args)}: an output was written")
        failed.append((proc.returncode, proc.stderr))
    check(failed[0] == failed[1], f"NaN position: tiled {failed[1]} against untiled {failed[0]}")
    check("non-finite positions, first at index 0" in failed[0][1], "NaN position: the message does not name it")


def test_tiles_peak(c):
    """A frame over --memory-limit is tiled (chosen before its statistics): the tiled run's peak
    (--stats peak_memory_mib, the process's ru_maxrss) is below the untiled run's, every tile
    reports its own peak, at most the process's, and the OBJ is the untiled one. A frame of 1e6
    particles: below that the merged mesh and the tiles' mesh margins outweigh the per-particle
    stages (a 512,000-particle block peaked higher tiled, 244 against 200 MiB). Slow: ~1.5 min
    untiled, ~6 min tiled (27 tiles) on 2 cores at load 16."""
    block = [c.cache("block.h5part", "--n", "100"), "-q"]  # 1e6 particles, 200 r across
    c.run(*block, "--obj", "u.obj", "--stats", "u.json", expect=0)
    with open(c.path("u.json")) as f:
        whole = json.load(f)["frames"][0]
    # 0.85: at 0.75 of the untiled peak (303 MiB since the rasteriser's cut, 359 before) a tile's
    # own estimate exceeds its share of the limit and the run refuses (exit 4), old binary too.
    limit_mib = 0.85 * whole["peak_memory_mib"]
    c.run(*block, "--obj", "t.obj", "--memory-limit", f"{limit_mib / 1024:.4f}", "--stats", "t.json", expect=0)
    with open(c.path("t.json")) as f:
        tiled = json.load(f)["frames"][0]
    tiles = tiled.get("tiles", [])
    check(len(tiles) >= 8, f"--memory-limit {limit_mib:.0f} MiB: {len(tiles)} tiles, not tiled")
    check(tiled["peak_memory_mib"] < whole["peak_memory_mib"],
          f"tiled peak {tiled['peak_memory_mib']:.0f} MiB, not below the untiled {whole['peak_memory_mib']:.0f} MiB")
    for t in tiles:
        check(0 < t["peak_mib"] <= tiled["peak_memory_mib"] + 1,
              f"tile {t['index']}: peak {t['peak_mib']} MiB outside (0, the process's {tiled['peak_memory_mib']}]")
    check(obj_sets(c.path("u.obj")) == obj_sets(c.path("t.obj")), "--memory-limit: the tiled OBJ differs")


def vdb_same_but_limit(a, b):
    """Whether two .vdb files of one frame differ only where a run's --memory-limit shows: the
    header's file UUID (hashed from the rest, vdb/VdbWriter.h) and the one digit of the limit in
    the aniso_settings metadata (the limits given as 0.xyz and 9.xyz)."""
    with open(a, "rb") as f, open(b, "rb") as g:
        x, y = f.read(), g.read()
    if len(x) != len(y):
        return False
    uuid = range(21, 21 + 36)  # magic 8, file version 4, library version 8, offsets flag 1, UUID 36 chars
    other = [i for i in range(len(x)) if x[i] != y[i] and i not in uuid]
    return len(other) <= 1 and all({x[i], y[i]} == {ord("0"), ord("9")} for i in other)


def test_memory_peak(c):
    """--memory-limit bounds the whole process (the budget counts the resident set measured as
    the tiles start and after their colour field, and the mesh phase: vdb/TileChoice.h): on a
    64,000-particle block (`--vdb --obj`, its untiled peak P ~75 MiB, ~44 MiB of it the program and
    the frame), a limit of 1.2 P is met (the old budget, a 70 MB model base plus the frame, refused
    it), with the untiled grids and mesh; at 0.92 P the run is refused (exit 4) or meets it. The
    tiled run's floor is ~83 MiB (the model's stage-A guard, surface/SurfaceMemory.h, counts a
    tile's mesh work too): 1.12 P was 97 MiB when P was 87 MiB, and is at that floor since the
    leaf mesher and the level set's seed records brought P to 75 MiB. The
    peaks are --stats peak_memory_mib and wait4's ru_maxrss. Every run comes before the OBJs are
    read: a child's ru_maxrss starts from this process's resident set at the fork. 2-4 s a run."""
    block = [c.cache("block.h5part", "--n", "40"), "-q"]

    def measured(*args):
        proc = subprocess.Popen([c.exe, *block, *args], cwd=c.work, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        stderr = proc.stderr.read().decode(errors="replace")
        _, status, usage = os.wait4(proc.pid, 0)
        proc.stderr.close()
        proc.returncode = code = os.waitstatus_to_exitcode(status)
        print(f"$ vdb_aniso_mesh {' '.join(args)}\n-> exit {code}, ru_maxrss {usage.ru_maxrss / 1024:.1f} MiB\nstderr: {stderr[:2000]}")
        return code, usage.ru_maxrss / 1024.0, stderr

    def stats(name):
        with open(c.path(name)) as f:
            return json.load(f)["frames"][0]

    code, _, _ = measured("--vdb", "u.vdb", "--obj", "u.obj", "--stats", "u.json")
    check(code == 0, f"untiled run: exit {code}")
    whole = stats("u.json")["peak_memory_mib"]
    runs = []
    for share, must_fit in ((1.2, True), (0.92, False)):
        limit = f"{share * whole / 1024:.3f}"  # GiB, "0.xyz"
        tag = f"m{share}"
        code, rss, stderr = measured("--vdb", f"{tag}.vdb", "--obj", f"{tag}.obj", "--memory-limit", limit, "--stats", f"{tag}.json")
        if code == 0:  # the untiled run with a limit of the same digits, 9.xyz GiB: the same .vdb but for that digit
            check(measured("--vdb", f"{tag}.w.vdb", "--obj", f"{tag}.w.obj", "--memory-limit", "9" + limit[1:])[0] == 0,
                  f"untiled run with --memory-limit 9{limit[1:]} failed")
        runs.append((share, must_fit, limit, tag, code, rss, stderr))
    for share, must_fit, limit, tag, code, rss, stderr in runs:
        limit_mib = float(limit) * 1024
        what = f"--memory-limit {limit} ({limit_mib:.1f} MiB, {share} x the untiled peak {whole:.1f} MiB)"
        if code == 4 and not must_fit:
            check("not enough memory" in stderr and "memory limit of" in stderr, f"{what}: refused without saying why")
            continue
        check(code == 0, f"{what}: exit {code}")
        peak = stats(f"{tag}.json")["peak_memory_mib"]
        check(peak <= limit_mib, f"{what}: peak {peak:.1f} MiB (--stats) over the limit")
        check(rss <= limit_mib, f"{what}: ru_maxrss {rss:.1f} MiB over the limit")
        check(vdb_same_but_limit(c.path(f"{tag}.vdb"), c.path(f"{tag}.w.vdb")), f"{what}: the .vdb differs from the untiled one")
        check(obj_sets(c.path("u.obj")) == obj_sets(c.path(f"{tag}.obj")), f"{what}: the OBJ differs from the untiled one")


def test_frame_pattern(c):
    for frame in (1, 2, 3):
        c.cache(f"fluid.{frame:04d}.h5part", "--frame", str(frame))
    proc = c.run("fluid.$F4.h5part", "--frames", "1-3", "--obj", "mesh/fluid.####.obj",
                 "--vdb", "mesh/fluid.%04d.vdb", expect=0)
    for frame in (1, 2, 3):
        check(nonempty(c.path("mesh", f"fluid.{frame:04d}.obj")), f"frame {frame}: no OBJ")
        check(nonempty(c.path("mesh", f"fluid.{frame:04d}.vdb")), f"frame {frame}: no VDB")
    check("[3/3]" in proc.stderr and "ETA" in proc.stderr, "no progress lines")
    check("3 done" in proc.stderr, "no summary")
    proc = c.run("fluid.$F4.h5part", "--frames", "1-3", "--obj", "q.$F.obj", "-q", expect=0)
    check(proc.stderr == "", "-q printed something")
    check(nonempty(c.path("q.2.obj")), "$F not expanded")


def test_multistep_file(c):
    c.cache("steps.h5part", "--steps", "3")
    c.run("steps.h5part", "--frame", "2", "--obj", "step.$F4.obj", expect=0)
    check(nonempty(c.path("step.0002.obj")), "--frame on a multi-step file wrote nothing")
    c.run("steps.h5part", "--frames", "1-3", "--obj", "all.$F.obj", expect=0)
    for frame in (1, 2, 3):
        check(nonempty(c.path(f"all.{frame}.obj")), f"frame {frame} of the multi-step file missing")


def test_skip_existing(c):
    for frame in (1, 2):
        c.cache(f"fluid.{frame}.h5part", "--frame", str(frame))
    c.run("fluid.$F.h5part", "--frames", "1-2", "--obj", "m.$F.obj", expect=0)
    before = {f: os.stat(c.path(f"m.{f}.obj")).st_mtime_ns for f in (1, 2)}
    os.truncate(c.path("m.2.obj"), 0)  # an empty output does not count as done
    proc = c.run("fluid.$F.h5part", "--frames", "1-2", "--obj", "m.$F.obj", "--skip-existing",
                 "--stats", "s.json", expect=0)
    check(os.stat(c.path("m.1.obj")).st_mtime_ns == before[1], "frame 1 was redone")
    check(nonempty(c.path("m.2.obj")), "the empty frame 2 output was not redone")
    check("skipped" in proc.stderr and "1 skipped" in proc.stderr, "the skip is not reported")
    with open(c.path("s.json")) as f:
        stats = json.load(f)
    check([fr["status"] for fr in stats["frames"]] == ["skipped", "done"], "stats status wrong")
    c.run("fluid.$F.h5part", "--frames", "1-2", "--obj", "m.$F.obj", "--no-clobber", expect=0)


def test_stats_json(c):
    cache = c.cache("lattice.h5part")
    c.run(cache, "--frame", "1", "--obj", "o.obj", "--vdb", "o.vdb", "--stats", "stats/run.json", "-v", expect=0)
    subprocess.run([sys.executable, "-m", "json.tool", c.path("stats", "run.json")], check=True,
                   stdout=subprocess.DEVNULL)
    with open(c.path("stats", "run.json")) as f:
        stats = json.load(f)
    for field in SETTINGS_FIELDS:
        check(field in stats["settings"], f"settings lack {field}")
    check(stats["settings"]["method"] == "wang", "method not recorded")
    check(abs(stats["settings"]["voxel_size"] - 0.0125) < 1e-12, "voxel size not in world units")
    check(abs(stats["settings"]["particle_radius"] - 0.025) < 1e-12, "radius not from the cache")
    check(isinstance(stats["settings"]["iso"], float), "iso value not resolved")
    check(len(stats["frames"]) == 1, "one frame expected")
    frame = stats["frames"][0]
    for field in FRAME_FIELDS:
        check(field in frame, f"frame record lacks {field}")
    check(frame["frame"] == 1 and frame["particles"] == 1000 and frame["triangles"] > 0, f"bad record {frame}")
    check(frame["stage_seconds"], "no stage timings")
    check(stats["exit_code"] == 0, "exit code not recorded")
    # Names that need escaping in JSON.
    odd = c.path('odd "name" \\ dir', "lat tice.h5part")
    os.makedirs(os.path.dirname(odd))
    shutil.copy(cache, odd)
    c.run(odd, "--obj", "odd.obj", "--stats", "odd.json", "-q", expect=0)
    with open(c.path("odd.json")) as f:
        check(json.load(f)["frames"][0]["input"] == odd, "the input path did not survive JSON escaping")


def test_stats_on_failure(c):
    c.cache("f.1.h5part", "--frame", "1")
    c.cache("f.3.h5part", "--frame", "3", "--nan", "2")
    proc = c.run("f.$F.h5part", "--frames", "1-3", "--obj", "o.$F.obj", "--continue-on-error",
                 "--stats", "s.json", expect=3)
    check(nonempty(c.path("o.1.obj")), "frame 1 not done after later failures")
    check("f.2.h5part" in proc.stderr and "f.3.h5part" in proc.stderr, "failed frames not named")
    check("2 failed (2, 3)" in proc.stderr, "the summary does not list the failed frames")
    with open(c.path("s.json")) as f:
        stats = json.load(f)
    check([fr["status"] for fr in stats["frames"]] == ["done", "failed", "failed"], "statuses")
    check(stats["exit_code"] == 3, "exit code not recorded")
    # Without --continue-on-error the run stops at frame 2, and the stats are still valid JSON.
    c.run("f.$F.h5part", "--frames", "1-3", "--obj", "p.$F.obj", "--stats", "t.json", expect=3)
    with open(c.path("t.json")) as f:
        stats = json.load(f)
    check(len(stats["frames"]) == 2 and not os.path.exists(c.path("p.3.obj")), "did not stop at frame 2")
    # --drop-invalid meshes frame 3 and counts the dropped particles.
    c.run("f.$F.h5part", "--frame", "3", "--obj", "d.obj", "--drop-invalid", "--stats", "d.json", expect=0)
    with open(c.path("d.json")) as f:
        frame = json.load(f)["frames"][0]
    check(frame["dropped"] == 2 and frame["particles"] == 998, f"drop counts wrong: {frame}")


def test_empty_frame(c):
    cache = c.cache("empty.h5part", "--empty")
    proc = c.run(cache, "--obj", "e.obj", "--vdb", "e.vdb", expect=0)
    check("no particles" in proc.stderr, "the empty frame is not reported")
    check(os.path.isfile(c.path("e.obj")) and obj_counts(c.path("e.obj"))["v"] == 0, "bad empty OBJ")
    check(nonempty(c.path("e.vdb")), "no empty VDB")
    vdb_print = shutil.which("vdb_print")
    if vdb_print:
        out = subprocess.run([vdb_print, c.path("e.vdb")], capture_output=True, text=True)
        print(out.stdout, out.stderr)
        check(out.returncode == 0 and "surface" in out.stdout, "the empty VDB has no surface grid")
    # Without a radius anywhere, an empty frame still writes valid empty outputs.
    bare = c.cache("bare.h5part", "--empty", "--no-radius")
    c.run(bare, "--obj", "b.obj", "--vdb", "b.vdb", "-q", expect=0)
    check(os.path.isfile(c.path("b.obj")) and nonempty(c.path("b.vdb")), "no outputs for a bare empty frame")


def test_interrupt(c):
    """SIGINT stops between frames: exit 5, finished frames kept, no temporary file left."""
    import signal
    cache = c.cache("lattice.h5part")
    frames = 400
    for frame in range(1, frames + 1):
        os.symlink(cache, c.path(f"in.{frame}.h5part"))
    proc = subprocess.Popen([c.exe, "in.$F.h5part", "--frames", f"1-{frames}", "--obj", "out/o.$F.obj",
                             "--stats", "s.json"], cwd=c.work, stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()  # the progress line of frame 1
    print("first line:", first.strip())
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    code = proc.wait(timeout=300)
    print("exit", code, "\n" + rest[-2000:])
    check(code == 5, f"exit code {code}, expected 5")
    done = sorted(n for n in os.listdir(c.path("out")) if n.endswith(".obj"))
    check(0 < len(done) < frames, f"{len(done)} frames written")
    check(not [n for n in os.listdir(c.path("out")) if n.startswith(".")], "temporary files left")
    for name in done:
        check(obj_counts(c.path("out", name))["f"] > 0, f"{name} is incomplete")
    with open(c.path("s.json")) as f:
        stats = json.load(f)
    check(stats["interrupted"] is True and stats["exit_code"] == 5, "stats do not say interrupted")
    check(stats["frames_done"] == len(done), "stats and outputs disagree")


def test_missing_radius(c):
    cache = c.cache("noradius.h5part", "--no-radius")
    proc = c.run(cache, "--obj", "n.obj", expect=2)
    check("--radius" in proc.stderr, "the message does not suggest --radius")
    c.run(cache, "--obj", "n.obj", "--radius", "0.025", "-q", expect=0)


def progress_values(stderr, prefix):
    """The numbers of the `prefix` lines of stderr, in order (the % of Tractor's stripped)."""
    return [float(line[len(prefix):].strip().rstrip("%")) for line in stderr.splitlines() if line.startswith(prefix)]


def test_progress_format(c):
    """--progress-format openjd / tractor: progress from 0 to 100 that never goes back, one
    failure line with the reason; plain (the default) prints neither."""
    for frame in (1, 2, 3):
        c.cache(f"fluid.{frame:04d}.h5part", "--frame", str(frame))
    args = ["fluid.$F4.h5part", "--frames", "1-3", "--obj", "o.$F.obj"]
    for fmt, prefix in (("openjd", "openjd_progress:"), ("tractor", "TR_PROGRESS ")):
        proc = c.run(*args, "--progress-format", fmt, "-q", expect=0)
        values = progress_values(proc.stderr, prefix)
        print(fmt, values)
        check(values and values[0] == 0 and values[-1] == 100, f"{fmt}: progress does not run 0 to 100: {values}")
        check(values == sorted(values), f"{fmt}: progress goes back: {values}")
        check(len(values) >= 3 * 3, f"{fmt}: fewer than 3 lines a frame: {values}")
        pattern = r"openjd_progress: \d+(\.\d+)?" if fmt == "openjd" else r"TR_PROGRESS \d{1,3}%"
        bad = [line for line in proc.stderr.splitlines() if line.startswith(prefix) and not re.fullmatch(pattern, line)]
        check(not bad, f"{fmt}: malformed lines {bad}")
        check("openjd_fail" not in proc.stderr, f"{fmt}: a failure line on success")
    proc = c.run(*args, expect=0)
    check("openjd_" not in proc.stderr and "TR_PROGRESS" not in proc.stderr, "plain printed farm lines")
    # Failures: the reason on one openjd_fail line, for an input (3), a usage (2) error, a bad option.
    proc = c.run("fluid.$F4.h5part", "--frame", "7", "--obj", "o.$F.obj", "--progress-format", "openjd", expect=3)
    fails = [line for line in proc.stderr.splitlines() if line.startswith("openjd_fail: ")]
    check(len(fails) == 1 and "fluid.0007.h5part" in fails[0], f"missing input: {fails}")
    proc = c.run(*args, "--iso", "3", "--progress-format", "openjd", expect=2)
    fails = [line for line in proc.stderr.splitlines() if line.startswith("openjd_fail: ")]
    check(len(fails) == 1 and "--iso" in fails[0], f"usage error: {fails}")
    proc = c.run(*args, "--progress-format", "openjd", "--no-such-option", expect=2)
    check(proc.stderr.count("openjd_fail: ") == 1, "unknown option: no single openjd_fail line")
    # --check: exit 2 with the reason for a usage error, 0 otherwise, and nothing read or written.
    proc = c.run(*args, "--iso", "3", "--check", "--progress-format", "openjd", expect=2)
    check("openjd_fail: --iso 3" in proc.stderr, "--check: no openjd_fail naming the usage error")
    c.run("missing.$F4.h5part", "--frames", "1-3", "--obj", "checked/o.$F.obj", "--check", expect=0)
    check(not os.path.exists(c.path("checked")), "--check created the output folder")
    proc = c.run(*args, "--progress-format", "json", expect=2)
    check("must be openjd, tractor or plain" in proc.stderr, "bad format: no message naming the choices")


TESTS = {name[5:].replace("_", "-"): fn for name, fn in globals().items() if name.startswith("test_")}
TESTS["regenerate-golden"] = regenerate_golden


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--exe", required=True)
    parser.add_argument("--maker")
    parser.add_argument("--golden")
    parser.add_argument("--work", required=True)
    parser.add_argument("test", choices=sorted(TESTS))
    return run_test(parser.parse_args(), TESTS)


if __name__ == "__main__":
    sys.exit(main())
