#!/usr/bin/env python3
"""Triangles against error for vdb_aniso_mesh --adaptivity or --decimate-error (issue 13, point 1).

`--flag` names the option swept (default adaptivity; decimate-error for the decimation of the
smoothed mesh, values in voxels); `--adaptivity` holds its values, the first the reference.

Two parts, each a table in markdown on stdout (bench/adaptive_mesh.md holds a run):

1. The accuracy benchmark's lattice shapes (tools/bench/accuracy: sphere, box, torus, sheet,
   droplets; voxel 0.5 r, seeds 0..S-1): for each adaptivity A the mean triangles, roughness,
   bias, face-normal RMS (the benchmark's `normal RMS`), the render-relevant normal error (the
   OBJ's `vn` interpolated across each triangle against the exact normal, on the curved shapes
   sphere, torus and droplets only), and the share of closed (edge-manifold, no boundary) meshes.
2. Real frames (FILE:RADIUS): for each A the triangles, closed / manifold / oriented, the
   stage times from --stats, and the error against the mesh of A = 0 on the same frame: the
   signed distance of each triangle's centroid (weighted by its area) to the A = 0 mesh (nearest
   A = 0 vertex, along its normal: the reference mesh has ~2 vertices a voxel, so this is
   second-order close to the point-to-surface distance), its mean (bias) and spread (roughness),
   and the angle between the A mesh's face normal / vertex normals interpolated at the centroid
   and the reference normal there, in units of the voxel and degrees. Rows are printed as they
   are measured, then the table.

    tools/bench/adaptive_mesh.py --build build --adaptivity 0,0.01,0.05 \
        --frame tests/data/external/hilbert_46843_particles.bgeo:0.025
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "accuracy"))
import metrics  # noqa: E402
import run_accuracy  # noqa: E402
import shapes  # noqa: E402

CURVED = ("sphere", "torus", "droplets")


def read_obj_normals(path):
    """The `vn` lines of an OBJ in file order, (N, 3) float64 (one per vertex in our OBJs)."""
    with open(path) as f:
        vn = [ln[3:] for ln in f if ln.startswith("vn ")]
    return np.array(" ".join(vn).split(), dtype=np.float64).reshape(-1, 3)


FLAG = "--adaptivity"  # the option swept (main: --flag)
EXTRA = []  # options added to every run (main: --extra)


def mesh(exe, inp, out_obj, adaptivity, extra, stats=None):
    cmd = [exe, inp, "--obj", out_obj, FLAG, str(adaptivity), "-q"] + extra + EXTRA
    if stats:
        cmd += ["--stats", stats]
    subprocess.run(cmd, check=True)


def interpolated_normal_error(V, F, N, grad_of):
    """Area-weighted RMS angle (deg) between the vertex normals N interpolated at the 4 sample
    points of metrics.samples and grad_of(points) (unit vectors)."""
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    area = 0.5 * np.linalg.norm(np.cross(V[b] - V[a], V[c] - V[a]), axis=1)
    ang, w = [], []
    for wa, wb, wc in ((1 / 3, 1 / 3, 1 / 3), (4 / 6, 1 / 6, 1 / 6), (1 / 6, 4 / 6, 1 / 6), (1 / 6, 1 / 6, 4 / 6)):
        p = wa * V[a] + wb * V[b] + wc * V[c]
        n = wa * N[a] + wb * N[b] + wc * N[c]
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        g = grad_of(p)
        ang.append(np.degrees(np.arccos(np.clip((n * g).sum(1), -1, 1))))
        w.append(area / 4)
    ang, w = np.concatenate(ang), np.concatenate(w)
    return float(math.sqrt((w * ang * ang).sum() / w.sum()))


def shape_rows(exe, adaptivities, shape_names, seeds, work):
    rows = []
    for name in shape_names:
        for seed in range(seeds):
            scene = shapes.Scene(shapes.make_shape(name, 1.0), seed)
            files = run_accuracy.write_files(scene, work, f"{name}_s{seed}")
            for A in adaptivities:
                obj = os.path.join(work, f"{name}_s{seed}_{A}.obj")
                mesh(exe, files["h5part"], obj, A, ["--voxel-size", "0.5r"])
                m = metrics.evaluate(obj, scene)
                if name in CURVED:
                    V, F = metrics.read_obj(obj)
                    N = read_obj_normals(obj)
                    Vs, Ns = scene.to_shape(V), scene.dir_to_shape(N)
                    m["vn_rms_deg"] = interpolated_normal_error(Vs, F, Ns, scene.shape.grad)
                m.update(shape=name, seed=seed, A=A)
                rows.append(m)
                os.remove(obj)
            for f in files.values():
                os.remove(f)
    return rows


def shape_table(rows, adaptivities):
    out = ["| A | triangles (mean) | x A=0 | roughness r | bias r | normal RMS deg | vn RMS deg (curved) | "
           "box edge radius r | closed |", "|---|---|---|---|---|---|---|---|---|"]
    base = None
    for A in adaptivities:
        r = [x for x in rows if x["A"] == A]
        tri = np.mean([x["triangles"] for x in r])
        base = tri if base is None else base
        vn = [x["vn_rms_deg"] for x in r if "vn_rms_deg" in x]
        edge = [x["edge_radius"] for x in r if "edge_radius" in x and x["shape"] == "box"]
        closed = np.mean([bool(x.get("closed")) for x in r])
        out.append(f"| {A:g} | {tri:,.0f} | {tri / base:.2f} | {np.mean([x['roughness'] for x in r]):.3f} | "
                   f"{np.mean([x['bias'] for x in r]):+.3f} | {np.mean([x['normal_rms_deg'] for x in r]):.2f} | "
                   f"{np.mean(vn):.2f} | {np.mean(edge) if edge else float('nan'):.2f} | {100 * closed:.0f} % |")
    return "\n".join(out)


class NearestVertex:
    """Nearest reference vertex of query points, by a hash of cells `cell` wide (27 cells)."""

    def __init__(self, V, cell):
        self.V, self.cell = V, cell
        q = np.floor(V / cell).astype(np.int64)
        self.lo = q.min(0) - 2
        self.dims = q.max(0) - self.lo + 3
        key = self._key(q)
        self.order = np.argsort(key, kind="stable")
        self.keys = key[self.order]

    def _key(self, q):
        q = q - self.lo
        return (q[:, 0] * self.dims[1] + q[:, 1]) * self.dims[2] + q[:, 2]

    def query(self, P):
        q = np.clip(np.floor(P / self.cell).astype(np.int64), self.lo + 1, self.lo + self.dims - 2)
        best = np.full(len(P), np.inf)
        arg = np.zeros(len(P), dtype=np.int64)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    k = self._key(q + np.array([dx, dy, dz]))
                    start = np.searchsorted(self.keys, k, "left")
                    end = np.searchsorted(self.keys, k, "right")
                    j = 0
                    while True:
                        live = start + j < end
                        if not live.any():
                            break
                        idx = np.where(live)[0]
                        v = self.order[start[idx] + j]
                        d = ((P[idx] - self.V[v]) ** 2).sum(1)
                        better = d < best[idx]
                        best[idx[better]] = d[better]
                        arg[idx[better]] = v[better]
                        j += 1
        return arg, np.sqrt(best)


def frame_rows(exe, frames, adaptivities, work):
    rows = []
    for spec in frames:
        path, radius = spec.rsplit(":", 1)
        voxel = 0.5 * float(radius)
        ref = None
        for A in adaptivities:
            obj = os.path.join(work, f"frame_{A}.obj")
            stats = os.path.join(work, "stats.json")
            mesh(exe, path, obj, A, ["--radius", radius], stats)
            st = json.load(open(stats))["frames"][0]["stage_seconds"]
            V, F = metrics.read_obj(obj)
            N = read_obj_normals(obj)
            Vw, Fw, _ = metrics.weld(V, F)
            topo = metrics.topology(Vw, Fw)
            row = dict(frame=os.path.basename(path), A=A, triangles=len(F), vertices=len(V),
                       mesh_s=st.get("mesh", 0), smooth_s=st.get("smooth mesh", 0), write_s=st.get("write obj", 0),
                       decimate_s=st.get("decimate", 0),
                       **{k: topo[k] for k in ("closed", "manifold", "oriented", "boundary_edges", "nonmanifold_edges",
                                               "components")})
            if ref is None:
                ref = (V, N, NearestVertex(V, 2 * voxel))
                ref_rows = {tuple(v) for v in np.concatenate([V, N], axis=1)}
                row.update(bias=0.0, roughness=0.0, p99=0.0, face_deg=0.0, vn_deg=0.0, subset=True)
            else:
                Vr, Nr, nn = ref
                # Every vertex (position and normal, as written) one of the reference mesh's.
                row["subset"] = all(tuple(v) in ref_rows for v in np.concatenate([V, N], axis=1))
                # At the centroids, weighted by area (one nearest-vertex query per triangle).
                a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
                cross = np.cross(b - a, c - a)
                W = 0.5 * np.linalg.norm(cross, axis=1)
                keep = W > 0
                P, W, cross, Fk = ((a + b + c) / 3)[keep], W[keep], cross[keep], F[keep]
                arg, _ = nn.query(P)
                d = ((P - Vr[arg]) * Nr[arg]).sum(1) / voxel
                bias = float((W * d).sum() / W.sum())
                row.update(bias=bias, roughness=float(math.sqrt((W * (d - bias) ** 2).sum() / W.sum())),
                           p99=metrics._weighted_quantile(np.abs(d), W, 0.99))
                rms_deg = lambda ang: float(math.sqrt((W * ang * ang).sum() / W.sum()))  # noqa: E731
                nf = cross / (2 * W)[:, None]
                row["face_deg"] = rms_deg(np.degrees(np.arccos(np.clip((nf * Nr[arg]).sum(1), -1, 1))))
                nv = N[Fk].sum(1)  # the vertex normals interpolated at the centroid
                nv /= np.maximum(np.linalg.norm(nv, axis=1, keepdims=True), 1e-30)
                row["vn_deg"] = rms_deg(np.degrees(np.arccos(np.clip((nv * Nr[arg]).sum(1), -1, 1))))
            rows.append(row)
            print(frame_table([row]).splitlines()[-1], flush=True)
            os.remove(obj)
    return rows


def frame_table(rows):
    out = ["| frame | A | triangles | x A=0 | closed | manifold | oriented | vertices of A=0 | boundary / non-manifold edges | components | "
           "bias vox | roughness vox | p99 vox | face normal deg | vn deg | mesh s | smooth s | decimate s | write obj s |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    base = {}
    for r in rows:
        b = base.setdefault(r["frame"], r["triangles"])
        out.append(f"| {r['frame']} | {r['A']:g} | {r['triangles']:,} | {r['triangles'] / b:.2f} | "
                   f"{'yes' if r['closed'] else 'no'} | {'yes' if r['manifold'] else 'no'} | "
                   f"{'yes' if r.get('oriented') else 'no'} | {'yes' if r.get('subset') else 'no'} | "
                   f"{r['boundary_edges']} / {r['nonmanifold_edges']} | {r['components']} | {r['bias']:+.3f} | "
                   f"{r['roughness']:.3f} | {r['p99']:.3f} | {r['face_deg']:.2f} | {r['vn_deg']:.2f} | "
                   f"{r['mesh_s']:.3f} | {r['smooth_s']:.3f} | {r.get('decimate_s', 0):.3f} | {r['write_s']:.3f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--flag", default="adaptivity", choices=["adaptivity", "decimate-error"],
                    help="the option swept (without its dashes)")
    ap.add_argument("--adaptivity", default="0,0.005,0.01,0.02,0.05",
                    help="comma list of the swept option's values; the first is the reference")
    ap.add_argument("--extra", default="", help="more options for every run, space-separated")
    ap.add_argument("--shapes", default="sphere,box,torus,sheet,droplets", help="comma list, or '' for none")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--frame", action="append", default=[], help="FILE:RADIUS (repeatable)")
    ap.add_argument("--json", help="also write the rows as JSON here")
    a = ap.parse_args(argv)
    global FLAG, EXTRA
    FLAG, EXTRA = "--" + a.flag, a.extra.split()
    exe = run_accuracy.find_exe(a.build)
    adaptivities = [float(x) for x in a.adaptivity.split(",")]
    out = {}
    with tempfile.TemporaryDirectory(prefix="adaptive_mesh_") as work:
        if a.shapes:
            out["shapes"] = shape_rows(exe, adaptivities, a.shapes.split(","), a.seeds, work)
            print(shape_table(out["shapes"], adaptivities), flush=True)
        if a.frame:
            out["frames"] = frame_rows(exe, a.frame, adaptivities, work)
            print(frame_table(out["frames"]), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
