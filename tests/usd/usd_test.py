#!/usr/bin/env python3
"""vdb_aniso_mesh --usd and tools/usd/usd_sequence.py, read back with Pixar's usd-core.

A 5-frame cache of the farm's tiny scene (aniso_sph, 25 fps, with velocities) is meshed with
--vdb --density --ply --usd; every .usda is opened with usd-core and checked against the .ply of
the same run (points, normals, velocities, faces), the .vdb (field paths, grid names), the stage
metadata, and USD's own validators (UsdValidation, the checks `usdchecker` runs; the
ComplianceChecker of older usd-core where UsdValidation is missing). Exit 77 (ctest SKIP) only
when usd-core cannot be imported.

    usd_test.py --exe vdb_aniso_mesh --sim aniso_sph --scene tiny_scene.json \\
                --sequence tools/usd/usd_sequence.py --work DIR TEST
"""
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from cli_harness import check, cli_main  # noqa: E402

try:
    import numpy as np
    from pxr import Sdf, Usd, UsdGeom, UsdVol
except ImportError as e:
    print(f"SKIPPED: usd-core (pip install usd-core) or numpy cannot be imported: {e}")
    sys.exit(77)

FRAMES = (1, 5)  # the cache's frames 1-5
FPS = 25.0       # tiny_scene.json's fps
ARGS = {}


def read_ply(path):
    """The binary PLY vdb_aniso_mesh writes: {property: array} of the vertices, and the faces."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    n_vertex = n_face = 0
    props = []
    for line in header:
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            n_vertex = int(words[2])
        elif words[:2] == ["element", "face"]:
            n_face = int(words[2])
        elif words[0] == "property" and words[1] != "list":
            props.append((words[2], "<f8" if words[1] == "double" else "<f4"))
    vertices = np.frombuffer(data, dtype=np.dtype(props), count=n_vertex, offset=end)
    faces = np.frombuffer(data, dtype=np.dtype([("n", "u1"), ("i", "<u4", 3)]), count=n_face,
                          offset=end + vertices.nbytes)
    check(np.all(faces["n"] == 3), f"{path}: not all faces are triangles")
    return vertices, faces["i"]


def column3(vertices, names):
    return np.stack([vertices[n].astype(np.float64) for n in names], axis=1)


def validation_errors(path):
    """Errors of USD's validators on the stage at `path` (what usdchecker reports)."""
    stage = Usd.Stage.Open(path)
    try:
        from pxr import UsdValidation
    except ImportError:
        from pxr import UsdUtils
        checker = UsdUtils.ComplianceChecker()
        checker.CheckCompliance(path)
        return list(checker.GetErrors()) + list(checker.GetFailedChecks())
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    check(len(validators) > 10, f"only {len(validators)} USD validators loaded")
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [f"{e.GetValidator().GetMetadata().name if e.GetValidator() else '?'}: {e.GetMessage()}"
            for e in errors if e.GetType() == UsdValidation.ValidationErrorType.Error]


def make_frames(c, *mesh_options):
    """Simulates frames 1-5 of the tiny scene and meshes them; returns the frame pattern of out/."""
    cache = c.path("cache", "tiny.$F4.h5part")
    subprocess.run([ARGS["sim"], ARGS["scene"], "--out", cache, "--frames", f"{FRAMES[0]}-{FRAMES[1]}"],
                   check=True, capture_output=True, cwd=c.work)
    c.run(cache, "--frames", f"{FRAMES[0]}-{FRAMES[1]}", *mesh_options, "-q", expect=0)


def frame_numbers():
    return range(FRAMES[0], FRAMES[1] + 1)


def test_frames(c):
    """Every frame's stage: schema types, values against the .ply and the .vdb, metadata, validators."""
    make_frames(c, "--vdb", "mesh/tiny.$F4.vdb", "--density", "--ply", "mesh/tiny.$F4.ply",
                "--usd", "usd/tiny.$F4.usda")
    for f in frame_numbers():
        path = c.path("usd", f"tiny.{f:04d}.usda")
        stage = Usd.Stage.Open(path)
        check(stage is not None, f"{path}: usd-core cannot open it")
        check(stage.GetDefaultPrim().GetPath() == Sdf.Path("/Fluid"), f"{path}: defaultPrim is not /Fluid")
        check(UsdGeom.GetStageMetersPerUnit(stage) == 1.0, f"{path}: metersPerUnit {UsdGeom.GetStageMetersPerUnit(stage)}")
        check(UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y, f"{path}: upAxis {UsdGeom.GetStageUpAxis(stage)}")
        check(stage.GetTimeCodesPerSecond() == FPS and stage.GetFramesPerSecond() == FPS,
              f"{path}: timeCodesPerSecond {stage.GetTimeCodesPerSecond()}, expected the cache's {FPS}")
        check(stage.GetStartTimeCode() == f and stage.GetEndTimeCode() == f, f"{path}: time codes are not {f}")

        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Fluid/mesh"))
        check(mesh and mesh.GetPrim().GetTypeName() == "Mesh", f"{path}: /Fluid/mesh is not a UsdGeomMesh")
        check(mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none, f"{path}: subdivisionScheme is not none")
        check(mesh.GetPointsAttr().GetTimeSamples() == [float(f)], f"{path}: points are not sampled at {f} only")
        vertices, faces = read_ply(c.path("mesh", f"tiny.{f:04d}.ply"))
        check(len(vertices) > 100, f"frame {f}: only {len(vertices)} vertices")

        world = np.array(mesh.ComputeLocalToWorldTransform(f).ExtractTranslation())
        points = np.array(mesh.GetPointsAttr().Get(f), dtype=np.float64) + world
        ply_points = column3(vertices, "xyz")
        check(points.shape == ply_points.shape, f"frame {f}: {len(points)} points, the .ply has {len(ply_points)}")
        err = np.abs(points - ply_points).max()
        check(err <= 1e-6, f"frame {f}: points differ from the .ply's by {err}")
        normals = np.array(mesh.GetNormalsAttr().Get(f))
        check(mesh.GetNormalsInterpolation() == UsdGeom.Tokens.vertex, f"{path}: normals not vertex-interpolated")
        check(np.abs(normals - column3(vertices, ("nx", "ny", "nz"))).max() == 0, f"frame {f}: normals differ")
        velocities = np.array(mesh.GetVelocitiesAttr().Get(f), dtype=np.float64)
        ply_v = column3(vertices, ("vx", "vy", "vz"))
        check(np.abs(velocities - ply_v).max() == 0, f"frame {f}: velocities differ from the .ply's")
        if f > 1:  # the fluid falls: units per second, tens of cm/s after 0.04 s (not per frame)
            speed = np.linalg.norm(velocities, axis=1).max()
            check(0.05 < speed < 5, f"frame {f}: largest speed {speed} m/s is not plausible in units per second")
        counts = np.array(mesh.GetFaceVertexCountsAttr().Get(f))
        indices = np.array(mesh.GetFaceVertexIndicesAttr().Get(f)).reshape(-1, 3)
        check(np.all(counts == 3) and len(counts) == len(faces), f"frame {f}: faceVertexCounts differ from the .ply's")
        check(np.array_equal(indices, faces), f"frame {f}: faceVertexIndices differ from the .ply's faces")
        extent = np.array(mesh.GetExtentAttr().Get(f))
        computed = np.array(UsdGeom.Boundable.ComputeExtentFromPlugins(mesh, f))
        check(np.array_equal(extent, computed), f"frame {f}: extent {extent} is not the points' {computed}")

        volume = UsdVol.Volume(stage.GetPrimAtPath("/Fluid/volume"))
        check(volume and volume.GetPrim().GetTypeName() == "Volume", f"{path}: no UsdVolVolume /Fluid/volume")
        fields = volume.GetFieldPaths()
        check(sorted(fields) == ["density", "surface", "v"], f"{path}: fields {sorted(fields)}")
        vdb = os.path.realpath(c.path("mesh", f"tiny.{f:04d}.vdb"))
        expected = {"surface": ("float", "levelSet"), "density": ("float", "fogVolume"), "v": ("float3", None)}
        for name, field_path in fields.items():
            asset = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(field_path))
            check(asset and asset.GetPrim().GetTypeName() == "OpenVDBAsset", f"{path}: {field_path} is not an OpenVDBAsset")
            file_path = asset.GetFilePathAttr().Get(f)
            check(file_path.path == f"../mesh/tiny.{f:04d}.vdb", f"{path}: filePath {file_path.path} is not relative")
            check(os.path.realpath(file_path.resolvedPath) == vdb, f"{path}: filePath resolves to {file_path.resolvedPath}")
            check(asset.GetFieldNameAttr().Get() == name, f"{path}: {field_path} fieldName {asset.GetFieldNameAttr().Get()}")
            data_type, field_class = expected[name]
            check(asset.GetFieldDataTypeAttr().Get() == data_type, f"{path}: {name} fieldDataType")
            check(asset.GetFieldClassAttr().Get() == field_class, f"{path}: {name} fieldClass")
        grids = subprocess.run(["vdb_print", vdb], capture_output=True, text=True)
        if grids.returncode == 0:  # libopenvdb-tools (tools/setup.sh); the grids USD names are in the file
            for name in fields:
                check(any(line.split()[:1] == [name] for line in grids.stdout.splitlines()),
                      f"{vdb}: no grid {name} in vdb_print's listing")
        errors = validation_errors(path)
        check(not errors, f"{path}: USD validation errors: {errors}")


def test_sequence(c):
    """usd_sequence.py: one stage with a time sample a frame, at the cache's fps."""
    make_frames(c, "--vdb", "mesh/tiny.$F4.vdb", "--ply", "mesh/tiny.$F4.ply", "--usd", "usd/tiny.$F4.usda")
    frames = [c.path("usd", f"tiny.{f:04d}.usda") for f in reversed(frame_numbers())]  # any order
    out = c.path("seq", "tiny.usda")
    proc = subprocess.run([sys.executable, ARGS["sequence"], out, *frames], capture_output=True, text=True)
    print(proc.stdout, proc.stderr)
    check(proc.returncode == 0, f"usd_sequence exit {proc.returncode}")
    stage = Usd.Stage.Open(out)
    check(stage.GetTimeCodesPerSecond() == FPS and stage.GetFramesPerSecond() == FPS, "sequence: fps")
    check((stage.GetStartTimeCode(), stage.GetEndTimeCode()) == FRAMES, "sequence: start/end time codes")
    check(UsdGeom.GetStageMetersPerUnit(stage) == 1.0 and UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y,
          "sequence: metersPerUnit / upAxis")
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Fluid/mesh"))
    check(mesh and mesh.GetPrim().GetTypeName() == "Mesh", "sequence: /Fluid/mesh is not a Mesh")
    expected_times = [float(f) for f in frame_numbers()]
    for attr in (mesh.GetPointsAttr(), mesh.GetVelocitiesAttr(), mesh.GetFaceVertexIndicesAttr()):
        check(attr.GetTimeSamples() == expected_times, f"sequence: {attr.GetName()} samples {attr.GetTimeSamples()}")
    surface = UsdVol.OpenVDBAsset(stage.GetPrimAtPath("/Fluid/volume/surface"))
    velocity = UsdVol.OpenVDBAsset(stage.GetPrimAtPath("/Fluid/volume/v"))
    check(surface and velocity, "sequence: no surface or v field")
    check(surface.GetFilePathAttr().GetTimeSamples() == expected_times, "sequence: filePath samples")
    for f in frame_numbers():
        vertices, faces = read_ply(c.path("mesh", f"tiny.{f:04d}.ply"))
        world = np.array(mesh.ComputeLocalToWorldTransform(f).ExtractTranslation())
        points = np.array(mesh.GetPointsAttr().Get(f), dtype=np.float64) + world
        check(points.shape[0] == len(vertices) and np.abs(points - column3(vertices, "xyz")).max() <= 1e-6,
              f"sequence: points at {f} are not frame {f}'s")
        velocities = np.array(mesh.GetVelocitiesAttr().Get(f), dtype=np.float64)
        check(np.abs(velocities - column3(vertices, ("vx", "vy", "vz"))).max() == 0,
              f"sequence: velocities at {f} are not frame {f}'s .ply values")
        check(np.array_equal(np.array(mesh.GetFaceVertexIndicesAttr().Get(f)).reshape(-1, 3), faces),
              f"sequence: faces at {f}")
        vdb = os.path.realpath(c.path("mesh", f"tiny.{f:04d}.vdb"))
        for field in (surface, velocity):
            asset = field.GetFilePathAttr().Get(f)
            check(asset.path == f"../mesh/tiny.{f:04d}.vdb", f"sequence: filePath {asset.path} at {f}")
            check(os.path.realpath(asset.resolvedPath) == vdb, f"sequence: filePath at {f} resolves to {asset.resolvedPath}")
    errors = validation_errors(out)
    check(not errors, f"sequence: USD validation errors: {errors}")

    # Refusals: a frame twice, a file without a frame number.
    again = subprocess.run([sys.executable, ARGS["sequence"], c.path("seq", "b.usda"), frames[0], frames[0]],
                           capture_output=True, text=True)
    check(again.returncode == 3 and "same time code" in again.stderr, f"duplicate frame: exit {again.returncode}")
    c.run(c.path("cache", "tiny.0003.h5part"), "--usd", "single.usda", "-q", expect=0)
    single = subprocess.run([sys.executable, ARGS["sequence"], c.path("seq", "c.usda"), c.path("single.usda")],
                            capture_output=True, text=True)
    check(single.returncode == 3 and "startTimeCode" in single.stderr, f"unnumbered frame: exit {single.returncode}")


def test_options(c):
    """--usd-up-axis, --usd-meters-per-unit; no .vdb: no volume; no frame number: default values."""
    make_frames(c, "--usd", "usd/tiny.$F4.usda", "--usd-up-axis", "Z", "--usd-meters-per-unit", "0.01")
    stage = Usd.Stage.Open(c.path("usd", "tiny.0002.usda"))
    check(UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z, "--usd-up-axis Z: upAxis")
    check(UsdGeom.GetStageMetersPerUnit(stage) == 0.01, "--usd-meters-per-unit 0.01")
    check(not stage.GetPrimAtPath("/Fluid/volume"), "a volume without a .vdb")
    check(UsdGeom.Mesh(stage.GetPrimAtPath("/Fluid/mesh")).GetVelocitiesAttr().HasValue(), "--usd alone: no velocities")
    check(not validation_errors(c.path("usd", "tiny.0002.usda")), "validation errors with up axis Z")

    c.run(c.path("cache", "tiny.0002.h5part"), "--usd", "plain.usda", "--vdb", "plain.vdb", "-q", expect=0)
    stage = Usd.Stage.Open(c.path("plain.usda"))
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/Fluid/mesh")).GetPointsAttr()
    check(points.GetNumTimeSamples() == 0 and len(points.Get()) > 100, "no frame number: points are not defaults")
    check(not stage.HasAuthoredTimeCodeRange(), "no frame number: a time code range")
    asset = UsdVol.OpenVDBAsset(stage.GetPrimAtPath("/Fluid/volume/surface")).GetFilePathAttr().Get()
    check(asset.path == "./plain.vdb", f"same folder: filePath {asset.path}")
    check(not validation_errors(c.path("plain.usda")), "validation errors without a frame number")

    # --skip-existing redoes a cut .usda, keeps a whole one.
    whole = open(c.path("usd", "tiny.0003.usda"), "rb").read()
    with open(c.path("usd", "tiny.0003.usda"), "wb") as f:
        f.write(whole[: len(whole) // 2])
    before = os.stat(c.path("usd", "tiny.0002.usda")).st_mtime_ns
    c.run(c.path("cache", "tiny.$F4.h5part"), "--frames", "2-3", "--usd", "usd/tiny.$F4.usda", "--usd-up-axis", "Z",
          "--usd-meters-per-unit", "0.01", "--skip-existing", "-q", expect=0)
    check(open(c.path("usd", "tiny.0003.usda"), "rb").read() == whole, "--skip-existing: the cut .usda is not redone")
    check(os.stat(c.path("usd", "tiny.0002.usda")).st_mtime_ns == before, "--skip-existing: a whole .usda was redone")

    for bad in (["--usd-up-axis", "X"], ["--usd-meters-per-unit", "0"], ["--usd-meters-per-unit", "-1"]):
        c.run(c.path("cache", "tiny.0002.h5part"), "--usd", "bad.usda", *bad, expect=2)
    c.run(c.path("cache", "tiny.0002.h5part"), "--obj", "x.obj", "--usd-up-axis", "Z", expect=2)  # needs --usd
    c.run(c.path("cache", "tiny.0002.h5part"), "--usd", "same.x", "--obj", "same.x", expect=2)


TESTS = {"frames": test_frames, "sequence": test_sequence, "options": test_options}

if __name__ == "__main__":
    for option in ("--sim", "--scene", "--sequence"):
        i = sys.argv.index(option)
        ARGS[option[2:]] = os.path.abspath(sys.argv[i + 1])
        del sys.argv[i:i + 2]
    sys.exit(cli_main(TESTS))
