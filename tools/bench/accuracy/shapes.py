"""Analytic shapes with exact signed distance functions, and the particles that fill them.

Lengths are in multiples of the particle radius r (the benchmark writes r = 1 world unit, so
world units are r). Particles sit on a lattice of spacing d = 2r, randomly rotated and offset
against the shape, and are kept where the lattice point lies inside the shape; each stands for
a d^3 cell, so the true surface is the shape's boundary (up to the staircase of the cells,
|error| <= d/2, zero on average). Then every particle is jittered by up to `jitter` r per axis.
The whole scene (shape and particles) is finally rotated and moved by a random rigid motion,
so that neither the lattice nor the shape is aligned with the voxel grid of the mesher; the
metrics map mesh points back into the shape's frame with `Scene.to_shape`.

Each shape gives `sdf(p) -> (N,)` (negative inside) and `grad(p) -> (N, 3)` (the outward unit
normal of the nearest surface point), both exact.
"""
import math

import numpy as np


class Shape:
    name = "shape"
    radius_bound = 0.0  # radius of a ball about the origin that holds the shape
    volume = 0.0

    def sdf(self, p):
        raise NotImplementedError

    def grad(self, p):
        raise NotImplementedError


def _normalise(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


class Sphere(Shape):
    name = "sphere"

    def __init__(self, radius=16.0, centre=(0.0, 0.0, 0.0)):
        self.R = float(radius)
        self.c = np.asarray(centre, float)
        self.radius_bound = np.linalg.norm(self.c) + self.R
        self.volume = 4.0 / 3.0 * math.pi * self.R**3

    def sdf(self, p):
        return np.linalg.norm(p - self.c, axis=-1) - self.R

    def grad(self, p):
        return _normalise(p - self.c)


class Box(Shape):
    """Axis-aligned box with half extents b (in the shape frame): flat faces, sharp edges."""

    name = "box"

    def __init__(self, half=(16.0, 12.0, 8.0)):
        self.b = np.asarray(half, float)
        self.radius_bound = float(np.linalg.norm(self.b))
        self.volume = float(np.prod(2 * self.b))

    def sdf(self, p):
        q = np.abs(p) - self.b
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        inside = np.minimum(q.max(axis=-1), 0.0)
        return outside + inside

    def grad(self, p):
        q = np.abs(p) - self.b
        s = np.where(p < 0, -1.0, 1.0)
        g_out = _normalise(np.maximum(q, 0.0)) * s
        k = q.argmax(axis=-1)
        g_in = np.zeros_like(p)
        g_in[np.arange(len(p)), k] = s[np.arange(len(p)), k]
        return np.where((q.max(axis=-1) > 0)[:, None], g_out, g_in)


class Torus(Shape):
    """Torus about the z axis: major radius R (centre of the tube), minor radius a."""

    name = "torus"

    def __init__(self, major=14.0, minor=6.0):
        self.R, self.a = float(major), float(minor)
        self.radius_bound = self.R + self.a
        self.volume = 2.0 * math.pi**2 * self.R * self.a**2

    def _q(self, p):
        rho = np.hypot(p[:, 0], p[:, 1])
        return rho, np.stack([rho - self.R, p[:, 2]], axis=-1)

    def sdf(self, p):
        _, q = self._q(p)
        return np.linalg.norm(q, axis=-1) - self.a

    def grad(self, p):
        rho, q = self._q(p)
        qn = _normalise(q)
        radial = np.stack([p[:, 0], p[:, 1]], axis=-1) / np.where(rho > 0, rho, 1.0)[:, None]
        return np.concatenate([radial * qn[:, :1], qn[:, 1:]], axis=-1)


class Sheet(Box):
    """A thin plate: 2.5 particle spacings thick (2 to 3 particles across)."""

    name = "sheet"

    def __init__(self, half=(24.0, 24.0, 2.5)):
        super().__init__(half)


class Droplets(Shape):
    """Two spheres of radius R whose surfaces are `gap` apart (nearly touching) along x."""

    name = "droplets"

    def __init__(self, radius=10.0, gap=2.0):
        self.R, self.gap = float(radius), float(gap)
        off = self.R + self.gap / 2
        self.parts = [Sphere(radius, (-off, 0, 0)), Sphere(radius, (off, 0, 0))]
        self.radius_bound = off + self.R
        self.volume = 2 * self.parts[0].volume

    def sdf(self, p):
        return np.minimum(self.parts[0].sdf(p), self.parts[1].sdf(p))

    def grad(self, p):
        d0, d1 = self.parts[0].sdf(p), self.parts[1].sdf(p)
        return np.where((d0 <= d1)[:, None], self.parts[0].grad(p), self.parts[1].grad(p))


def make_shape(name, scale=1.0):
    """The benchmark's shapes; `scale` multiplies every size (not the gap or sheet thickness)."""
    s = float(scale)
    if name == "sphere":
        return Sphere(16.0 * s)
    if name == "box":
        return Box((16.0 * s, 12.0 * s, 8.0 * s))
    if name == "torus":
        return Torus(14.0 * s, 6.0 * s)
    if name == "sheet":
        return Sheet((24.0 * s, 24.0 * s, 2.5))
    if name == "droplets":
        return Droplets(10.0 * s, 2.0)
    raise ValueError(f"unknown shape {name}")


SHAPES = ["sphere", "box", "torus", "sheet", "droplets"]


def random_rotation(rng):
    """A rotation matrix uniformly distributed over SO(3)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


class Scene:
    """Particles (world frame) filling `shape`, with the rigid motion world = Q shape + t."""

    def __init__(self, shape, seed, spacing=2.0, jitter=0.1):
        rng = np.random.default_rng(seed)
        self.shape, self.seed, self.spacing, self.jitter = shape, seed, spacing, jitter
        d = spacing
        lattice_rot = random_rotation(rng)
        offset = rng.uniform(0.0, 1.0, 3)
        n = int(math.ceil(shape.radius_bound / d)) + 2
        i = np.arange(-n, n + 1, dtype=float)
        grid = np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 3)
        pts = ((grid + offset) * d) @ lattice_rot.T  # lattice points in the shape frame
        pts = pts[shape.sdf(pts) < 0.0]
        pts = pts + rng.uniform(-jitter, jitter, pts.shape)
        self.Q = random_rotation(rng)
        self.t = rng.uniform(-50.0, 50.0, 3)
        self.points_shape = pts
        self.points = pts @ self.Q.T + self.t  # world frame

    def to_shape(self, p):
        """World -> shape frame (row vectors)."""
        return (p - self.t) @ self.Q

    def dir_to_shape(self, v):
        return v @ self.Q

    @property
    def volume_error_of_cells(self):
        """(N d^3 - V) / V: how well the cells tile the shape (staircase, about +-1 %)."""
        return (len(self.points) * self.spacing**3 - self.shape.volume) / self.shape.volume


def lattice_ball(spacing=2.0, shells=6):
    """Figure 3's sphere: lattice points within `shells` spacings of the centre (925 points)."""
    i = np.arange(-shells, shells + 1, dtype=float)
    g = np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 3)
    g = g[(g**2).sum(-1) <= shells * shells + 1e-9]
    return g * spacing, g.astype(int)


def lattice_cube(spacing=2.0, n=10):
    """Figure 4's cube: an n x n x n lattice block (1000 points)."""
    i = np.arange(n, dtype=float)
    g = np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 3)
    return g * spacing, g.astype(int)


# --------------------------------------------------------------------------- settled particles

class SettledBox(Box):
    """A pool of water at rest, simulated: the box's particles come from a short aniso_sph run
    (a fluid block filling the bottom of a closed tank, under gravity) instead of a lattice, so
    they carry the disorder and the compression of real SPH particles. The true surface is the
    tank's walls and floor (the fluid touches them) and the free surface at the height that holds
    the particles' volume, sum m / rho_j over the floor's area (a little below the initial height:
    the fluid compresses under its weight)."""

    name = "settled_box"


# The tank and the block in particle radii (the lattice box's size: 32 x 24 x 16 r, y up).
SETTLED_SIZE = (32.0, 24.0, 16.0)
SETTLED_RADIUS_M = 0.01  # the simulation's particle radius, metres


def settled_scene_json(settle_seconds):
    """The aniso_sph scene of the settled box (SI units): the block fills the tank's bottom."""
    r = SETTLED_RADIUS_M
    w, h, d = (s * r for s in SETTLED_SIZE)
    return {
        "name": "settled_box",
        "description": "accuracy benchmark: a block of water settling in a closed tank (tools/bench/accuracy/shapes.py)",
        "particle_radius": r,
        "speed_of_sound": round(10.0 * math.sqrt(2.0 * 9.81 * h), 3),
        "viscosity": 0.05,
        "gravity": [0.0, -9.81, 0.0],
        "fps": 1.0 / settle_seconds,
        "end_time": settle_seconds,
        "container": {"min": [0.0, 0.0, 0.0], "max": [w, 1.6 * h, d]},
        "fluid": [{"min": [0.0, 0.0, 0.0], "max": [w, h, d]}],
    }


class SettledScene(Scene):
    """Particles of a settled box (`SettledBox`), in radii, with the same random rigid motion as
    Scene: `positions_m` and `density` from the simulator's last frame (metres, kg/m^3)."""

    def __init__(self, positions_m, density, rest_density, seed):
        rng = np.random.default_rng(seed)
        r = SETTLED_RADIUS_M
        w, _, d = SETTLED_SIZE
        pts = np.asarray(positions_m, float) / r
        volume = float(np.sum(8.0 * rest_density / np.asarray(density, float)))  # m / rho, m = rho0 (2r)^3
        height = volume / (w * d)
        self.shape = SettledBox((w / 2, height / 2, d / 2))
        self.seed, self.spacing, self.jitter = seed, 2.0, 0.0
        self.points_shape = pts - np.array([w / 2, height / 2, d / 2])
        self.Q = random_rotation(rng)
        self.t = rng.uniform(-50.0, 50.0, 3)
        self.points = self.points_shape @ self.Q.T + self.t
