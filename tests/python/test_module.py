"""The Python module vdb_aniso_mesh (python/): analytic shapes, the CLI's output on the same frame,
ValueError for bad arguments, interruption. Run by ctest (python.module) with PYTHONPATH at the
built module and VAM_CLI at the vdb_aniso_mesh program."""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import vdb_aniso_mesh as vam

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "houdini_examples"))
from aniso_houdini import cache_io  # noqa: E402 (writes our H5Part cache from numpy)

R_PARTICLE = 0.025  # world units


def lattice(lo, hi, spacing):
    axes = [np.arange(a, b + 1e-9, spacing) for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def ball(radius):
    g = lattice([-radius] * 3, [radius] * 3, 2 * R_PARTICLE)
    return g[np.linalg.norm(g, axis=1) <= radius]


def enclosed_volume(mesh):
    """Divergence theorem over the closed, outward-oriented triangles."""
    v = (mesh.vertices.astype(np.float64) + np.asarray(mesh.origin))[mesh.triangles]
    return np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0


def particle_volume(n):
    return n * (2 * R_PARTICLE) ** 3  # V = (2r)^3 a particle (no masses, densities)


@pytest.mark.parametrize("method", ["wang", "yu-turk", "isotropic", "zhu-bridson"])
def test_sphere_against_the_ball_of_the_particles_volume(method):
    points = ball(0.3)
    mesh = vam.reconstruct(points, radius=R_PARTICLE, method=method)
    r_v = (3 * particle_volume(len(points)) / (4 * np.pi)) ** (1 / 3)
    d = np.linalg.norm(mesh.vertices, axis=1)
    # Measured (wang): mean 0.3022 against R_v 0.3019, volume 0.4 % low; zhu-bridson 4.5 % low.
    assert abs(d.mean() - r_v) < 0.25 * R_PARTICLE
    assert d.min() > r_v - 1.0 * R_PARTICLE and d.max() < r_v + 1.0 * R_PARTICLE
    assert abs(enclosed_volume(mesh) / (4 / 3 * np.pi * r_v ** 3) - 1) < 0.06
    assert mesh.vertices.dtype == np.float32 and mesh.vertices.shape[1] == 3
    assert mesh.triangles.dtype == np.uint32 and mesh.triangles.max() < len(mesh.vertices)
    assert mesh.normals.shape == mesh.vertices.shape
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-3)
    # Outward normals: they point away from the centre.
    assert np.mean(np.sum(mesh.normals * mesh.vertices, axis=1) > 0) > 0.99
    assert mesh.velocities is None and mesh.particles == len(points)


def test_box_volume_and_extent():
    size = np.array([0.5, 0.4, 0.3])
    points = lattice([0, 0, 0], size, 2 * R_PARTICLE)
    mesh = vam.reconstruct(points, radius=R_PARTICLE)
    # Measured: 2.8 % below the particles' volume (rounded edges and corners), faces 1.27 r out.
    assert abs(enclosed_volume(mesh) / particle_volume(len(points)) - 1) < 0.05
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert np.all(lo > -1.5 * R_PARTICLE) and np.all(lo < 0)
    assert np.all(hi < size + 1.5 * R_PARTICLE) and np.all(hi > size)


def read_ply(path):
    """Binary little-endian PLY as written by vdb_aniso_mesh: (vertex fields dict, triangles)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    n_vertices = next(int(line.split()[2]) for line in header if line.startswith("element vertex"))
    n_faces = next(int(line.split()[2]) for line in header if line.startswith("element face"))
    types = {"float": "<f4", "double": "<f8"}
    props = [(line.split()[2], types[line.split()[1]]) for line in header
             if line.startswith("property ") and not line.startswith("property list")]
    vertices = np.frombuffer(data, dtype=np.dtype(props), count=n_vertices, offset=end)
    faces = np.frombuffer(data, dtype=np.dtype([("n", "u1"), ("i", "<u4", 3)]), count=n_faces,
                          offset=end + vertices.nbytes)
    assert np.all(faces["n"] == 3)
    return vertices, faces["i"]


def test_identical_to_the_cli_on_the_same_frame(tmp_path):
    rng = np.random.default_rng(7)
    points = ball(0.25) + rng.normal(scale=0.2 * R_PARTICLE, size=(1, 3))
    points = (points + rng.normal(scale=0.1 * R_PARTICLE, size=points.shape)).astype(np.float32)  # as the cache
    velocities = rng.normal(size=points.shape).astype(np.float32)
    cache = str(tmp_path / "frame.h5part")
    cache_io.write_cache(cache, points, v=velocities, radius=R_PARTICLE)
    ply = str(tmp_path / "frame.ply")
    subprocess.run([os.environ["VAM_CLI"], cache, "--ply", ply, "--kr", "3", "--voxel-size", "0.4r", "-q"],
                   check=True)
    cli_vertices, cli_triangles = read_ply(ply)
    mesh = vam.reconstruct(points, velocities=velocities, radius=R_PARTICLE, allowed_anisotropy_ratio=3,
                           voxel_size="0.4r")
    assert len(mesh.vertices) == len(cli_vertices) > 1000
    for i, axis in enumerate("xyz"):
        assert np.array_equal(mesh.vertices[:, i], cli_vertices[axis])
        assert np.array_equal(mesh.normals[:, i], cli_vertices["n" + axis])
        assert np.array_equal(mesh.velocities[:, i], cli_vertices["v" + axis])
    assert np.array_equal(mesh.triangles, cli_triangles)


def test_thread_count_does_not_change_the_mesh():
    points = ball(0.2)
    one = vam.reconstruct(points, radius=R_PARTICLE, threads=1)
    two = vam.reconstruct(points, radius=R_PARTICLE, threads=2)
    assert np.array_equal(one.vertices, two.vertices) and np.array_equal(one.triangles, two.triangles)


def test_float32_and_radii_give_the_same_mesh():
    points = ball(0.2).astype(np.float32)
    a = vam.reconstruct(points.astype(np.float64), radius=R_PARTICLE)
    b = vam.reconstruct(points, radii=np.full(len(points), R_PARTICLE))  # float64: r exactly 0.025
    assert np.array_equal(a.vertices, b.vertices)


@pytest.mark.parametrize("kwargs, named", [
    ({"allowed_anisotropy_ratio": 0.5}, "allowed_anisotropy_ratio 0.5: must be >= 1"),
    ({"smoothing_weight": 1.5}, "smoothing_weight 1.5: must be in [0, 1]"),
    ({"iso_value": 1.0}, "iso_value 1: must be in (0, 1)"),
    ({"voxel_size": -1.0}, "voxel_size"),
    ({"voxel_size": "abc"}, "voxel_size"),
    ({"kernel_radius": 0}, "kernel_radius 0: must be > 0"),
    ({"neighbour_threshold": 2.5}, "neighbour_threshold 2.5: must be a whole number"),
    ({"neighbour_threshold": -1}, "neighbour_threshold -1: must be >= 0"),
    ({"mesh_smoothing_iterations": 1001}, "mesh_smoothing_iterations 1001: must be in [0, 1000]"),
    ({"method": "marching"}, "method marching: expected isotropic, zhu-bridson, yu-turk or wang"),
    ({"kernel_scale": 3}, "kernel_scale"),
    ({"radius": -0.01}, "radius -0.01: must be > 0"),
    ({"radius": "big"}, "radius big: not a number"),
    ({"allowed_anisotropy_ratio": None}, "allowed_anisotropy_ratio None"),
    ({"allowed_anisotropy_ratio": [1]}, "allowed_anisotropy_ratio"),
    ({"threads": -1}, "threads"),
])
def test_bad_settings_raise_value_error_naming_the_keyword(kwargs, named):
    kwargs = {"radius": R_PARTICLE, **kwargs}
    with pytest.raises(ValueError) as e:
        vam.reconstruct(ball(0.1), **kwargs)
    assert named in str(e.value)


def test_bad_arrays_raise_value_error():
    points = ball(0.1)
    for bad, named in [(points[:, :2], "points: expected shape (n, 3)"), (points.ravel(), "points"),
                       (np.array([["a", "b", "c"]]), "points")]:
        with pytest.raises(ValueError, match=r"points"):
            vam.reconstruct(bad, radius=R_PARTICLE)
    with pytest.raises(ValueError, match=r"velocities: 3 rows for"):
        vam.reconstruct(points, radius=R_PARTICLE, velocities=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"radii"):
        vam.reconstruct(points, radii=np.zeros(2))
    with pytest.raises(ValueError, match=r"radius"):  # none given, none per particle
        vam.reconstruct(points)
    nan = points.copy()
    nan[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"non-finite|NaN|nan"):
        vam.reconstruct(nan, radius=R_PARTICLE)
    assert vam.reconstruct(nan, radius=R_PARTICLE, drop_invalid=True).dropped == 1
    with pytest.raises(TypeError, match=r"no_such_setting"):
        vam.reconstruct(points, radius=R_PARTICLE, no_such_setting=1)


def test_defaults_and_keywords_come_from_one_table():
    rows = vam.settings_table()
    keywords = [row["keyword"] for row in rows]
    assert len(set(keywords)) == len(keywords) == 22  # SurfaceSettings has 22 fields (test_settings_table counts them)
    by_keyword = {row["keyword"]: row for row in rows}
    assert by_keyword["allowed_anisotropy_ratio"]["symbol"] == "k_r"
    assert by_keyword["allowed_anisotropy_ratio"]["default"] == 4
    assert by_keyword["method"]["default"] == "wang"
    assert by_keyword["radius"]["default"] is None
    # Every default, given explicitly, is accepted and gives the default's mesh.
    points = ball(0.15)
    explicit = {row["keyword"]: row["default"] for row in rows if row["default"] is not None}
    a = vam.reconstruct(points, radius=R_PARTICLE)
    b = vam.reconstruct(points, radius=R_PARTICLE, **explicit)
    assert np.array_equal(a.vertices, b.vertices)


class Stop(Exception):
    pass


def test_a_raising_progress_callback_stops_the_work():
    stages = []

    def progress(stage, fraction):
        stages.append((stage, fraction))
        if stage == "statistics":
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        vam.reconstruct(ball(0.3), radius=R_PARTICLE, progress=progress)
    assert [s for s, _ in stages] == ["neighbours", "statistics"]  # nothing after the raise
    assert 0 < stages[0][1] < stages[1][1] < 1


def test_an_interrupter_stops_the_work_with_interrupted():
    asked, stages = threading.Event(), []

    def progress(stage, fraction):
        stages.append(stage)
        asked.wait(timeout=60)  # releases the GIL: the calling thread polls the interrupter meanwhile

    def interrupter():
        if not stages:
            return False
        asked.set()
        return True

    with pytest.raises(vam.Interrupted):
        vam.reconstruct(ball(0.3), radius=R_PARTICLE, interrupter=interrupter, progress=progress)
    assert issubclass(vam.Interrupted, KeyboardInterrupt)
    assert stages == ["neighbours"]  # stopped at the next stage's start


def test_sigint_raises_keyboard_interrupt_and_stops_the_work():
    """Ctrl-C: SIGINT during the work (sent from the first stage's callback) is raised there."""
    stages = []

    def progress(stage, fraction):
        stages.append(stage)
        if stage == "neighbours":
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)  # GIL released: the calling thread sees the signal (it polls every 20 ms)

    with pytest.raises(KeyboardInterrupt) as e:
        vam.reconstruct(ball(0.3), radius=R_PARTICLE, progress=progress)
    assert not isinstance(e.value, vam.Interrupted)  # Python's own, from its SIGINT handler
    assert stages == ["neighbours"]


def test_the_gil_is_released_during_the_work():
    ticks, stop = [0], threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1

    seen = []
    t = threading.Thread(target=count)
    t.start()
    try:
        vam.reconstruct(ball(0.5), radius=R_PARTICLE,
                        progress=lambda stage, fraction: seen.append(ticks[0]))
    finally:
        stop.set()
        t.join()
    assert seen[-1] > seen[0]  # the other thread ran between the first and the last stage


def test_vdb_path_writes_the_grids(tmp_path):
    path = tmp_path / "sphere.vdb"
    mesh = vam.reconstruct(ball(0.2), radius=R_PARTICLE, vdb_path=str(path), vdb_density=True)
    assert mesh.vdb_path == str(path)
    data = path.read_bytes()
    assert data[:4] == b" BDV"  # OpenVDB's magic number, little-endian
    assert b"surface" in data and b"density" in data
    try:
        import pyopenvdb  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match="pyopenvdb"):
            vam.reconstruct(ball(0.2), radius=R_PARTICLE, grids=True)
    else:
        grids = vam.reconstruct(ball(0.2), radius=R_PARTICLE, grids=True).grids
        assert "surface" in [g.name for g in grids]
