"""Error of a triangle mesh against an analytic surface (shapes.py), area-weighted.

Distances are in the units of the shape (multiples of the particle radius r in the benchmark).

Sampling: every triangle gives 4 points (its centroid and the points (4a+b+c)/6 etc., halfway between
the centroid and each corner), each weighted by
a quarter of the triangle's area: a quadrature exact for linear functions on the triangle.
The maximum error also looks at every vertex. The normal error compares each triangle's
normal with the exact outward normal (SDF gradient) at its centroid.

Topology comes from the connectivity after welding vertices at identical positions (some
meshers write each face's corners separately): closed (every edge in exactly two triangles),
edge-manifold (no edge in more than two), consistently oriented (no directed edge twice),
the number of connected components, and the Euler characteristic / genus.
"""
import math
import re

import numpy as np


def read_obj(path):
    """Vertices (V,3) float64 and triangles (F,3) int64 of an OBJ file (polygons are fanned)."""
    with open(path, "r", errors="replace") as f:
        lines = f.read().splitlines()
    vl = [ln[2:] for ln in lines if ln.startswith("v ")]
    fl = [ln[2:] for ln in lines if ln.startswith("f ")]
    vt = " ".join(vl).split()
    if len(vt) == 3 * len(vl):
        V = np.array(vt, dtype=np.float64).reshape(-1, 3)
    else:
        V = np.array([ln.split()[:3] for ln in vl], dtype=np.float64).reshape(-1, 3)
    ft = re.sub(r"/\S*", "", " ".join(fl)).split()  # keep vertex indices of "v/vt/vn"
    k = len(ft) // len(fl) if fl else 3
    if fl and k in (3, 4) and len(ft) == k * len(fl):
        P = np.array(ft, dtype=np.int64).reshape(-1, k)
        F = P[:, :3] if k == 3 else np.concatenate([P[:, [0, 1, 2]], P[:, [0, 2, 3]]])
    else:
        faces = []
        for ln in fl:
            idx = [int(t.split("/")[0]) for t in ln.split()]
            for j in range(1, len(idx) - 1):
                faces.append((idx[0], idx[j], idx[j + 1]))
        F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F):
        F = np.where(F > 0, F - 1, F + len(V))  # OBJ is 1-based; negative = relative
    return V, F


def weld(V, F):
    """Merge vertices at identical positions; drop degenerate triangles. Returns V, F, dropped."""
    if len(V) == 0:
        return V, F, 0
    Vc = np.ascontiguousarray(V)
    _, first, inv = np.unique(Vc.view(np.dtype((np.void, 24))).reshape(-1), return_index=True,
                              return_inverse=True)
    Vu = Vc[first]
    inv = inv.reshape(-1)
    F = inv[F]
    good = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])
    return Vu, F[good], int((~good).sum())


def _components(nv, F):
    """Connected components of triangles sharing vertices: (count, label per face)."""
    # Hook the larger root onto the smaller across every edge, then jump pointers to the roots.
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    label = np.arange(nv)
    while True:
        l0, l1 = label[e[:, 0]], label[e[:, 1]]
        diff = l0 != l1
        if not diff.any():
            break
        np.minimum.at(label, np.maximum(l0, l1)[diff], np.minimum(l0, l1)[diff])
        while True:
            nl = label[label]
            if np.array_equal(nl, label):
                break
            label = nl
    used = np.unique(F)
    roots = np.unique(label[used])
    return len(roots), label[F[:, 0]]


def topology(V, F):
    out = {}
    if len(F) == 0:
        return dict(closed=False, manifold=False, oriented=False, components=0, euler=0, genus=float("nan"),
                    boundary_edges=0, nonmanifold_edges=0)
    nv_all = np.int64(len(V))
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    und = np.sort(directed, axis=1)
    _, counts = np.unique(und[:, 0] * nv_all + und[:, 1], return_counts=True)
    _, dcounts = np.unique(directed[:, 0] * nv_all + directed[:, 1], return_counts=True)
    out["boundary_edges"] = int((counts == 1).sum())
    out["nonmanifold_edges"] = int((counts > 2).sum())
    out["closed"] = bool(out["boundary_edges"] == 0 and out["nonmanifold_edges"] == 0)
    out["manifold"] = bool(out["nonmanifold_edges"] == 0)
    out["oriented"] = bool((dcounts == 1).all())
    ncomp, _ = _components(len(V), F)
    out["components"] = int(ncomp)
    nv = len(np.unique(F))
    chi = nv - len(counts) + len(F)
    out["euler"] = int(chi)
    out["genus"] = (2 * ncomp - chi) / 2.0 if out["closed"] else float("nan")
    return out


def _weighted_quantile(x, w, q):
    o = np.argsort(x)
    cw = np.cumsum(w[o])
    return float(x[o][min(np.searchsorted(cw, q * cw[-1]), len(x) - 1)])


def samples(V, F):
    """Area-weighted sample points: 4 per triangle. Returns points, weights, face index."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    g = (a + b + c) / 3.0
    pts = [g, (4 * a + b + c) / 6.0, (a + 4 * b + c) / 6.0, (a + b + 4 * c) / 6.0]
    P = np.concatenate(pts)
    W = np.tile(area / 4.0, 4)
    idx = np.tile(np.arange(len(F)), 4)
    return P, W, idx, cross, area


def signed_volume(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def evaluate(obj_path, scene):
    """All metrics of one mesh against `scene` (shapes.Scene). Returns a flat dict."""
    V, F = read_obj(obj_path)
    out = dict(vertices=len(V), triangles=len(F))
    if len(F) == 0:
        out.update(empty=True)
        return out
    V, F, dropped = weld(V, F)
    out["degenerate"] = dropped
    out.update(topology(V, F))
    Vs = scene.to_shape(V)  # into the shape's frame
    vol = signed_volume(Vs, F)
    out["flipped"] = bool(vol < 0)
    if vol < 0:  # globally inward-facing mesh: judge it as if oriented outwards
        F = F[:, ::-1]
        vol = -vol
    shape = scene.shape
    out["volume_error"] = (vol - shape.volume) / shape.volume
    P, W, fidx, cross, area = samples(Vs, F)
    keep = W > 0
    P, W, fidx = P[keep], W[keep], fidx[keep]
    d = shape.sdf(P)
    Wt = W.sum()
    out["area"] = float(Wt)
    out["area_error"] = float(Wt / _true_area(shape) - 1.0) if _true_area(shape) else float("nan")
    bias = float((W * d).sum() / Wt)
    out["bias"] = bias
    out["roughness"] = float(math.sqrt(max((W * (d - bias) ** 2).sum() / Wt, 0.0)))
    out["rms"] = float(math.sqrt((W * d * d).sum() / Wt))
    out["p99"] = _weighted_quantile(np.abs(d), W, 0.99)
    dv = np.abs(shape.sdf(Vs[np.unique(F)]))
    out["max"] = float(max(np.abs(d).max(), dv.max()))
    # normal error at centroids
    good = area > 0
    nf = cross[good] / (2 * area[good])[:, None]
    a, b, c = Vs[F[good, 0]], Vs[F[good, 1]], Vs[F[good, 2]]
    g = shape.grad((a + b + c) / 3.0)
    ang = np.degrees(np.arccos(np.clip((nf * g).sum(1), -1.0, 1.0)))
    wa = area[good]
    out["normal_rms_deg"] = float(math.sqrt((wa * ang * ang).sum() / wa.sum()))
    out["normal_p99_deg"] = _weighted_quantile(ang, wa, 0.99)
    out["uncovered"] = uncovered_fraction(shape, P)
    if shape.name in ("box", "settled_box", "sheet"):
        out.update(box_metrics(shape, P, W, d))
    if shape.name == "sheet":
        out.update(sheet_metrics(shape, P, W))
    return out


def _true_area(shape):
    n = shape.name
    if n == "sphere":
        return 4 * math.pi * shape.R**2
    if n in ("box", "settled_box", "sheet"):
        x, y, z = 2 * shape.b
        return 2 * (x * y + y * z + x * z)
    if n == "torus":
        return 4 * math.pi**2 * shape.R * shape.a
    if n == "droplets":
        return 2 * 4 * math.pi * shape.R**2
    return 0.0


def surface_points(shape, n=20000, seed=1):
    """Points on the true surface, roughly uniform: random points projected onto it."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n * 4, 3))
    p = p / np.linalg.norm(p, axis=1, keepdims=True) * rng.uniform(0, shape.radius_bound, (n * 4, 1))
    for _ in range(30):
        d = shape.sdf(p)
        p = p - d[:, None] * shape.grad(p)
    p = p[np.abs(shape.sdf(p)) < 1e-6]
    return p[:n]


def uncovered_fraction(shape, mesh_points, cell=1.0):
    """Fraction of true-surface points with no mesh sample in their 3x3x3 block of `cell`-sized
    cells (so no mesh within about 1 r, none for sure within 2 r: holes and missing parts)."""
    S = _cached_surface_points(shape)
    keys = np.floor(mesh_points / cell).astype(np.int64)
    base = np.floor(S / cell).astype(np.int64)
    off = np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), -1).reshape(-1, 3)

    def enc(k):
        return (k[..., 0] + (1 << 20)) * (1 << 42) + (k[..., 1] + (1 << 20)) * (1 << 21) + (k[..., 2] + (1 << 20))

    kset = np.unique(enc(keys))
    covered = np.zeros(len(S), bool)
    for o in off:
        k = enc(base + o)
        pos = np.minimum(np.searchsorted(kset, k), len(kset) - 1)
        covered |= kset[pos] == k
    return float(1.0 - covered.mean())


_SURF_CACHE = {}


def _cached_surface_points(shape):
    key = (shape.name, shape.radius_bound, shape.volume)
    if key not in _SURF_CACHE:
        _SURF_CACHE[key] = surface_points(shape)
    return _SURF_CACHE[key]


def box_metrics(shape, P, W, d, margin=4.0):
    """Flatness of the faces (RMS residual about each face's best-fit plane, area-weighted over
    the faces, samples at least `margin` from every edge) and sharpness at the edges: the inset
    of the mesh along each edge's bisector, relative to the two faces' offsets, and the
    equivalent radius of a rounded edge, inset / (sqrt 2 - 1). On the sheet only faces whose both
    in-face half extents exceed the margin count (its two big faces)."""
    b = shape.b
    q = np.abs(P) - b
    k = q.argmax(axis=1)
    face_stats, face_off = [], {}
    for ax in range(3):
        others = [j for j in range(3) if j != ax]
        if any(b[j] <= margin for j in others):
            continue
        for s in (-1, 1):
            m = (k == ax) & (np.sign(P[:, ax]) == s)
            for j in others:
                m &= np.abs(P[:, j]) < b[j] - margin
            if m.sum() < 10:
                continue
            x, w = P[m], W[m]
            c = (w[:, None] * x).sum(0) / w.sum()
            cov = ((x - c).T * w) @ (x - c) / w.sum()
            evals = np.linalg.eigvalsh(cov)
            face_stats.append((math.sqrt(max(evals[0], 0.0)), w.sum()))
            face_off[(ax, s)] = float((w * d[m]).sum() / w.sum())
    out = {}
    if face_stats:
        fs = np.array(face_stats)
        out["flatness"] = float((fs[:, 0] * fs[:, 1]).sum() / fs[:, 1].sum())
    if shape.name not in ("box", "settled_box"):
        return out
    insets = []
    for i in range(3):  # edge along axis i, between faces of axes j and k
        j, kk = [a for a in range(3) if a != i]
        for sj in (-1, 1):
            for sk in (-1, 1):
                m = (np.sign(P[:, j]) == sj) & (np.sign(P[:, kk]) == sk) & (np.abs(P[:, i]) < b[i] - margin)
                u = np.abs(P[:, j]) - b[j]
                v = np.abs(P[:, kk]) - b[kk]
                m &= (np.abs(u - v) < 0.5) & (u > -margin) & (v > -margin)
                if m.sum() < 3:
                    continue
                pos = float(np.median((u[m] + v[m]) / math.sqrt(2)))
                delta = 0.5 * (face_off.get((j, sj), 0.0) + face_off.get((kk, sk), 0.0))
                insets.append(math.sqrt(2) * delta - pos)
    if insets:
        e = float(np.median(insets))
        out["edge_inset"] = e
        out["edge_radius"] = e / (math.sqrt(2) - 1)
    return out


def sheet_metrics(shape, P, W, margin=6.0, cell=1.0):
    """Thickness kept (mean top z - mean bottom z over the central region, against 2 b_z) and
    holes: fraction of 1 r cells of the central region that lack mesh on the top or bottom."""
    b = shape.b
    m = (np.abs(P[:, 0]) < b[0] - margin) & (np.abs(P[:, 1]) < b[1] - margin)
    top = m & (P[:, 2] > 0)
    bot = m & (P[:, 2] <= 0)
    out = {}
    if top.any() and bot.any():
        zt = (W[top] * P[top, 2]).sum() / W[top].sum()
        zb = (W[bot] * P[bot, 2]).sum() / W[bot].sum()
        out["thickness_ratio"] = float((zt - zb) / (2 * b[2]))
    n = int((b[0] - margin) * 2 / cell)
    occ = np.zeros((2, n, n), bool)
    for side, mm in ((0, top), (1, bot)):
        ij = np.floor((P[mm, :2] + (b[:2] - margin)) / cell).astype(int)
        ij = ij[(ij >= 0).all(1) & (ij < n).all(1)]
        occ[side, ij[:, 0], ij[:, 1]] = True
    out["hole_fraction"] = float(1.0 - (occ[0] & occ[1]).mean())
    return out
