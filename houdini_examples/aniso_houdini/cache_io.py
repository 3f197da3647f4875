"""Houdini points <-> our particle cache (H5Part in HDF5, docs/cache_format.md), with h5py + numpy.

No `hou` here: the Houdini scripts pass plain arrays in and out, so this file is tested outside
Houdini (tests/houdini). Attribute mapping:
  P (N,3)   -> x y z (float32)          v (N,3) -> velocity_0..2 (float32)     id -> id (int64)
  pscale    -> root @particle_radius = median(pscale) (the mesher uses one radius); when pscale
               varies it is also kept per particle as the float64 array `pscale`
Missing v or id are simply not written (both are optional in the format).
"""
import os
import secrets

import h5py
import numpy as np


def radius_from_pscale(pscale):
    """The cache's particle_radius from Houdini's pscale: the median of the finite, positive
    values (robust to a few splash particles scaled down); None when there is none."""
    if pscale is None:
        return None
    p = np.asarray(pscale, dtype=np.float64).ravel()
    p = p[np.isfinite(p) & (p > 0)]
    return float(np.median(p)) if p.size else None


def _vec3(name, a, n):
    a = np.asarray(a, dtype=np.float64)
    if a.shape != (n, 3):
        raise ValueError(f"{name}: expected shape ({n}, 3), got {a.shape}")
    return a


def _create_temporary(path):
    """Creates an empty, unique temporary beside `path` with mode 0o666 minus the process umask
    (what open() gives any new file), so the renamed cache is readable by the other artists and
    farm users the umask allows. tempfile.mkstemp would give 0o600: nobody else could read it."""
    folder, name = os.path.split(os.path.abspath(path))
    while True:
        tmp = os.path.join(folder, f".tmp.{name}.{secrets.token_hex(8)}")
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:
            continue


def write_cache(path, P, v=None, ids=None, pscale=None, radius=None, frame=None, fps=None,
                time=None, scene=None, extra=None):
    """Writes one frame as a per-frame cache file (Step#0), atomically (temporary file + rename).

    P: (N,3) positions; v: (N,3) velocities or None; ids: (N,) ints or None; pscale: (N,) or a
    scalar or None. radius overrides the pscale rule. time defaults to (frame - 1) / fps (Houdini's
    and aniso_sph's convention), else 0. extra: {name: (N,) array} written as float64 arrays.
    Returns the radius written (None when unknown: the mesher then needs --radius).
    """
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    n = len(P)
    if not np.all(np.isfinite(P)):
        raise ValueError(f"{path}: P has NaN or Inf values (the mesher refuses them)")
    ps = None if pscale is None else np.broadcast_to(np.asarray(pscale, dtype=np.float64), (n,))
    r = radius if radius is not None else radius_from_pscale(ps)
    if time is None:
        time = (frame - 1) / fps if frame is not None and fps else 0.0

    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = _create_temporary(path)                 # h5py "w" truncates it in place: mode kept
    try:
        with h5py.File(tmp, "w", libver=("v108", "v108")) as f:
            if r is not None:
                f.attrs["particle_radius"] = np.float64(r)
            if fps:
                f.attrs["fps"] = np.float64(fps)
            if scene:
                f.attrs["scene"] = str(scene)
            s = f.create_group("Step#0")              # Step#0 .. Step#K-1, no zero padding
            s.attrs["TimeValue"] = np.float64(time)   # the only step attribute starting with "Time"
            if frame is not None:
                s.attrs["frame"] = np.int64(frame)
            for k, axis in enumerate("xyz"):
                s[axis] = P[:, k].astype(np.float32)
            if v is not None:
                v = _vec3("v", v, n)
                for k in range(3):
                    s[f"velocity_{k}"] = v[:, k].astype(np.float32)
            if ids is not None:
                ids = np.asarray(ids).ravel()
                if ids.shape != (n,):
                    raise ValueError(f"id: expected {n} values, got {ids.shape[0]}")
                s["id"] = ids.astype(np.int64)
            if ps is not None and np.ptp(ps) > 0:
                s["pscale"] = ps.astype(np.float64)
            for name, a in (extra or {}).items():
                a = np.asarray(a, dtype=np.float64).ravel()
                if a.shape != (n,):
                    raise ValueError(f"extra array {name}: expected {n} values, got {a.shape[0]}")
                s[name] = a
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return r


def _step_for_frame(f, frame):
    steps = sorted((int(k[5:]), k) for k in f if k.startswith("Step#") and k[5:].isdigit())
    if not steps:
        raise ValueError(f"{f.filename}: no Step#<n> groups: not a particle cache")
    if frame is None:
        return f[steps[0][1]]
    for _, name in steps:                            # by the frame attribute first
        if "frame" in f[name].attrs and int(f[name].attrs["frame"]) == frame:
            return f[name]
    if not any("frame" in f[name].attrs for _, name in steps) and f"Step#{frame}" in f:
        return f[f"Step#{frame}"]                    # a file without frame attributes: step index
    raise ValueError(f"{f.filename}: no step for frame {frame}")


def read_cache(path, frame=None):
    """Reads one frame. Returns a dict: P (N,3) float64, v (N,3) or None, id (N,) int64 or None,
    pscale (N,) (the per-particle array if stored, else particle_radius; None if neither),
    radius, frame, time, fps, scene. frame picks a step of a multi-step file."""
    with h5py.File(path, "r") as f:
        s = _step_for_frame(f, frame)
        # vtkH5PartReader's rule, as vdb_aniso_mesh: per axis the first dataset in name order
        # named x / coords_0 / coords0 (y, z alike) in any case.
        datasets = sorted(k for k in s if isinstance(s[k], h5py.Dataset))
        names = [next((k for k in datasets if k.lower() in (a, "coords_%d" % i, "coords%d" % i)), None)
                 for i, a in enumerate("xyz")]
        if None in names:
            raise ValueError(f"{path}: no {'xyz'[names.index(None)]} coordinate dataset")
        P = np.stack([s[a][()] for a in names], axis=1).astype(np.float64)
        n = len(P)

        def attr(key):                                # a step attribute overrides the root's
            return s.attrs[key] if key in s.attrs else f.attrs.get(key)
        v = None
        if all(f"velocity_{k}" in s for k in range(3)):
            v = np.stack([s[f"velocity_{k}"][()] for k in range(3)], axis=1).astype(np.float64)
        ids = s["id"][()].astype(np.int64) if "id" in s else None
        radius = attr("particle_radius")
        radius = None if radius is None else float(radius)
        if "pscale" in s:
            pscale = s["pscale"][()].astype(np.float64)
        else:
            pscale = None if radius is None else np.full(n, radius)
        scene = attr("scene")
        if isinstance(scene, bytes):
            scene = scene.decode("utf-8")
        fr = s.attrs.get("frame")
        fps = attr("fps")
        return {"P": P, "v": v, "id": ids, "pscale": pscale, "radius": radius,
                "frame": None if fr is None else int(fr), "time": float(s.attrs.get("TimeValue", 0.0)),
                "fps": None if fps is None else float(fps), "scene": scene}
