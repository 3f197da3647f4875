"""results.md and the Pareto plots of the accuracy benchmark (run_accuracy.py).

  report.py FOLDER    # rewrite FOLDER/results.md and the plots from its results.csv and
                      # run_info.json (and FOLDER/notes.md, added as a Notes section)

Aggregation of one (configuration, voxel size) over the shapes and seeds:
- time: for each shape the median over its seeds (and each seed's value is already the median of
  the repeated runs), summed over the shapes: "seconds to mesh the whole shape set once";
- errors: the mean over every (shape, seed) of the per-mesh area-weighted values;
- topology: the share of meshes that are closed and manifold, and the share whose component
  count and genus are the shape's (1 and 0; torus genus 1; droplets 2 components).
"""
import math
import os
import statistics
from collections import defaultdict

import numpy as np

EXPECTED = {"sphere": (1, 0), "box": (1, 0), "torus": (1, 1), "sheet": (1, 0), "droplets": (2, 0),
            "settled_box": (1, 0)}
SETTLED = "settled_box"  # simulated particles: reported on their own, not in the lattice aggregates


def lattice_rows(rows):
    return [r for r in rows if r["shape"] != SETTLED]


def _f(x, nd=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}"
    return str(x)


def _ok_rows(rows):
    return [r for r in rows if "error" not in r and "rms" in r]


def _topology_ok(r):
    comps, genus = EXPECTED.get(r["shape"], (1, 0))
    return bool(r.get("closed")) and r.get("components") == comps and r.get("genus") == genus


def aggregate(rows):
    """{(config, voxel): dict of aggregated values} in the order configs first appear."""
    groups = defaultdict(list)
    order = []
    for r in rows:
        key = (r["config"], r["voxel_r"])
        if key not in groups:
            order.append(key)
        groups[key].append(r)
    out = {}
    for key in order:
        rs = groups[key]
        ok = _ok_rows(rs)
        per_shape = defaultdict(list)
        for r in rs:
            per_shape[r["shape"]].append(r["time_s"])
        per_shape_nols = defaultdict(list)
        for r in rs:
            per_shape_nols[r["shape"]].append(r.get("time_no_ls_s", r["time_s"]))
        agg = dict(n=len(rs), failed=len(rs) - len(ok), kind=rs[0]["kind"],
                   time=sum(statistics.median(v) for v in per_shape.values()),
                   time_nols=sum(statistics.median(v) for v in per_shape_nols.values()),
                   particles=sum(statistics.median([r["particles"] for r in rs if r["shape"] == s]) for s in per_shape))
        for m in ("bias", "roughness", "rms", "p99", "max", "normal_rms_deg", "volume_error"):
            vals = [r[m] for r in ok if m in r and math.isfinite(r[m])]
            agg[m] = float(np.mean(vals)) if vals else float("nan")
        agg["closed"] = float(np.mean([bool(r.get("closed")) and bool(r.get("manifold")) for r in ok])) if ok else 0.0
        agg["topo"] = float(np.mean([_topology_ok(r) for r in ok])) if ok else 0.0
        out[key] = agg
    return out


def _mean(rows, key):
    vals = [r[key] for r in rows if key in r and isinstance(r[key], (int, float)) and math.isfinite(r[key])]
    return float(np.mean(vals)) if vals else float("nan")


def write_report(out_dir, rows, info, failures):
    agg = aggregate(lattice_rows(rows))
    configs = list(dict.fromkeys(r["config"] for r in rows))
    voxels = sorted({r["voxel_r"] for r in rows}, reverse=True)
    shapes_ = list(dict.fromkeys(r["shape"] for r in rows))
    vref = 0.5 if 0.5 in voxels else voxels[len(voxels) // 2]
    L = []
    L.append("# Accuracy benchmark: speed against error (issue 4, part 1)\n")
    L.append("Made by `tools/bench/accuracy/run_accuracy.py` (method, metrics and shapes: the docstrings of "
             "`shapes.py`, `metrics.py`, `report.py` there). Every length is in multiples of the particle "
             "radius r; particles on a jittered (0.1 r), randomly rotated lattice of spacing 2r, the scene then "
             "moved by a random rigid motion; the true surface is the shape's boundary.\n")
    L.append("| | |\n|---|---|")
    L.append(f"| command | `{info['command']}` (from the source folder) |")
    L.append(f"| date | {info['started']} to {info['finished']} |")
    L.append(f"| machine | {info['cpu']}, {info['cores']} cores; {info['machine']}; Python {info['python']} |")
    L.append(f"| threads | {info['threads']} for every program |")
    la, lb = info["load_start"], info["load_end"]
    L.append(f"| load average | {la[0]:.2f} at the start, {lb[0]:.2f} at the end (1 min) |")
    L.append(f"| timing | wall clock of the whole process (start-up, reading, writing the OBJ included), "
             f"median of {info['repeat']} runs per case; per configuration summed over the shapes "
             f"(median over {info['seeds']} seed(s) each) |")
    for k, v in info["tools"].items():
        L.append(f"| {k} | `{v}` |")
    if info.get("missing"):
        L.append(f"| peers missing (not run) | {', '.join(info['missing'])} |")
    L.append("")
    particles = {s: int(statistics.median([r["particles"] for r in rows if r["shape"] == s])) for s in shapes_}
    L.append("Particles per shape: " + ", ".join(f"{s} {n}" for s, n in particles.items()) + ".\n")

    L.append(f"## All lattice shapes at voxel {vref} r\n")
    L.append("Errors: mean over shapes and seeds of the area-weighted values of each mesh (distance to the true "
             "surface, in r; normal error in degrees). closed: closed and edge-manifold; topology: also the "
             "right number of components and genus.\n")
    L.append("time s: wall clock; w/o LS: minus vdb_aniso_mesh's 'level set' stage (built only for a .vdb "
             "output since issue 4, so the same as time s in an --obj run like this one; peers: time s).\n")
    L.append("| configuration | time s | w/o LS s | x isotropic | bias | roughness | RMS | p99 | max | normal RMS deg | "
             "volume err | closed | topology | failed |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    tref = agg.get(("isotropic", vref), {}).get("time")
    for c in configs:
        a = agg.get((c, vref))
        if not a:
            continue
        ratio = a["time"] / tref if tref else float("nan")
        L.append(f"| {c} | {_f(a['time'])} | {_f(a['time_nols'])} | {_f(ratio, 2)} | {_f(a['bias'])} | {_f(a['roughness'])} | "
                 f"{_f(a['rms'])} | {_f(a['p99'])} | {_f(a['max'])} | {_f(a['normal_rms_deg'], 2)} | "
                 f"{_f(100 * a['volume_error'], 1)} % | {100 * a['closed']:.0f} % | {100 * a['topo']:.0f} % | "
                 f"{a['failed']} |")
    L.append("")

    ok = _ok_rows(rows)
    at = [r for r in ok if r["voxel_r"] == vref]
    L.append(f"## Per shape at voxel {vref} r: RMS error (r) / normal RMS (deg) / bias (r)\n")
    L.append("| configuration | " + " | ".join(shapes_) + " |")
    L.append("|---|" + "---|" * len(shapes_))
    for c in configs:
        cells = []
        for s in shapes_:
            rs = [r for r in at if r["config"] == c and r["shape"] == s]
            cells.append(f"{_f(_mean(rs, 'rms'))} / {_f(_mean(rs, 'normal_rms_deg'), 1)} / {_f(_mean(rs, 'bias'))}"
                         if rs else "-")
        L.append(f"| {c} | " + " | ".join(cells) + " |")
    L.append("")

    L.append(f"## Shape-specific checks at voxel {vref} r\n")
    L.append("box flatness: RMS distance of the face samples (4 r or more from an edge) to each face's best-fit "
             "plane; edge inset: how far the mesh lies inside the (bias-corrected) sharp edge along its bisector, "
             "edge radius = inset / (sqrt 2 - 1), the radius of a rounded edge with that inset. sheet: thickness "
             "kept (measured / true 5 r), hole fraction (1 r cells of the central part lacking mesh on a side), "
             "genus. droplets: mean component count (2 = kept apart), share merged into one.\n")
    L.append("| configuration | box flatness | box edge inset | box edge radius | sheet flatness | sheet thickness | "
             "sheet holes | sheet genus | droplets components | droplets merged |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for c in configs:
        b = [r for r in at if r["config"] == c and r["shape"] == "box"]
        s = [r for r in at if r["config"] == c and r["shape"] == "sheet"]
        d = [r for r in at if r["config"] == c and r["shape"] == "droplets"]
        merged = f"{100 * np.mean([r.get('components') == 1 for r in d]):.0f} %" if d else "-"
        L.append(f"| {c} | {_f(_mean(b, 'flatness'))} | {_f(_mean(b, 'edge_inset'))} | {_f(_mean(b, 'edge_radius'))} | "
                 f"{_f(_mean(s, 'flatness'))} | {_f(_mean(s, 'thickness_ratio'))} | {_f(_mean(s, 'hole_fraction'))} | "
                 f"{_f(_mean(s, 'genus'), 1)} | {_f(_mean(d, 'components'), 1)} | {merged} |")
    L.append("")

    settled = [r for r in at if r["shape"] == SETTLED]
    if settled:
        L.append(f"## Settled particles at voxel {vref} r: a pool simulated by aniso_sph\n")
        L.append("The box again (32 x 24 x 16 r), its particles from a short aniso_sph run instead of a lattice: "
                 "a block of water filling the bottom of a closed tank settles under gravity for 0.2, 0.3 and "
                 "0.4 s (the 3 seeds; each also gets its own random rigid motion), so the particles carry "
                 "the disorder and the compression of real SPH particles. True surface: the tank's walls and "
                 "floor, and the free surface at the height that holds the particles' volume (sum m / rho_j). "
                 "Not in the lattice aggregates above.\n")
        L.append("| configuration | bias | roughness | RMS | normal RMS deg | flatness | edge radius | closed |")
        L.append("|---|---|---|---|---|---|---|---|")
        for c in configs:
            rs = [r for r in settled if r["config"] == c]
            if not rs:
                continue
            closed = f"{100 * np.mean([bool(r.get('closed')) for r in rs]):.0f} %"
            L.append(f"| {c} | {_f(_mean(rs, 'bias'))} | {_f(_mean(rs, 'roughness'))} | {_f(_mean(rs, 'rms'))} | "
                     f"{_f(_mean(rs, 'normal_rms_deg'), 2)} | {_f(_mean(rs, 'flatness'))} | "
                     f"{_f(_mean(rs, 'edge_radius'))} | {closed} |")
        L.append("")

    if len(voxels) > 1:
        L.append("## Every voxel size: time s / RMS (r) / normal RMS (deg), all shapes\n")
        L.append("| configuration | " + " | ".join(f"{v} r" for v in voxels) + " |")
        L.append("|---|" + "---|" * len(voxels))
        for c in configs:
            cells = []
            for v in voxels:
                a = agg.get((c, v))
                if not a:
                    cells.append("-")
                elif a["failed"] == a["n"]:
                    cells.append(f"{_f(a['time'], 2)} / no mesh")
                else:
                    cells.append(f"{_f(a['time'], 2)} / {_f(a['rms'])} / {_f(a['normal_rms_deg'], 1)}"
                                 + (f" ({a['failed']} of {a['n']} no mesh)" if a["failed"] else ""))
            L.append(f"| {c} | " + " | ".join(cells) + " |")
        L.append("")
    L.append("Plots: `pareto_rms.png` (time against RMS error), `pareto_normal.png` (time against normal error); "
             "one line per configuration through its voxel sizes, the Pareto front (no configuration both "
             "faster and more accurate) drawn in black; x and dotted: isotropic, yu-turk and wang without "
             "their 'level set' stage. Every mesh: `results.csv`.\n")
    if info.get("notes"):
        L.append("## Notes\n")
        L.extend(info["notes"])
        L.append("")
    if failures:
        L.append("## Failures\n")
        L.extend(f"- `{f}`" for f in failures)
        L.append("")
    with open(os.path.join(out_dir, "results.md"), "w") as f:
        f.write("\n".join(L))


def _pareto(points):
    """Indices of the non-dominated (time, error) points, by time."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plots(out_dir, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agg = aggregate(lattice_rows(rows))
    configs = list(dict.fromkeys(k[0] for k in agg))
    cmap = plt.get_cmap("tab20")
    for metric, fname, ylabel in (("rms", "pareto_rms.png", "RMS distance to the true surface (r)"),
                                  ("normal_rms_deg", "pareto_normal.png", "RMS normal error (degrees)")):
        fig, ax = plt.subplots(figsize=(9, 6), dpi=110)
        allpts = []
        for i, c in enumerate(configs):
            keys = sorted([k for k in agg if k[0] == c], key=lambda k: -k[1])
            pts = [(agg[k]["time"], agg[k][metric], k[1]) for k in keys if math.isfinite(agg[k][metric])]
            if not pts:
                continue
            marker = "o" if agg[keys[0]]["kind"] not in ("splashsurf", "vdb_tool") else "s"
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=marker, color=cmap(i % 20), label=c, lw=1.2)
            if c in ("isotropic", "yu-turk", "wang"):  # the same run without the level set stage
                nols = [(agg[k]["time_nols"], agg[k][metric]) for k in keys if math.isfinite(agg[k][metric])]
                ax.plot([p[0] for p in nols], [p[1] for p in nols], marker="x", ls=":", color=cmap(i % 20),
                        lw=1.0, label=f"{c} w/o level set stage")
            for p in pts:
                ax.annotate(f"{p[2]:g}", (p[0], p[1]), textcoords="offset points", xytext=(3, 3), fontsize=6,
                            color=cmap(i % 20))
                allpts.append((p[0], p[1]))
        if allpts:
            fr = _pareto(allpts)
            ax.step([allpts[i][0] for i in fr], [allpts[i][1] for i in fr], where="post", color="k", lw=0.8,
                    ls="--")
            ax.scatter([allpts[i][0] for i in fr], [allpts[i][1] for i in fr], s=70, facecolors="none",
                       edgecolors="k", zorder=5, label="Pareto front")
        ax.set_xscale("log")
        if metric == "rms" and allpts and max(p[1] for p in allpts) > 10 * min(p[1] for p in allpts):
            ax.set_yscale("log")
        ax.set_xlabel("wall time for the shape set, s (log; numbers: voxel size in r)")
        ax.set_ylabel(ylabel)
        ax.set_title("Speed against error: sphere, box, torus, sheet, droplets")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, fname))
        plt.close(fig)


def load_csv(path):
    """results.csv back into rows with numbers and booleans (for regenerating the report)."""
    import csv

    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            row = {}
            for k, v in r.items():
                if v == "":
                    continue
                if v in ("True", "False"):
                    row[k] = v == "True"
                elif k in ("shape", "config", "kind", "error"):
                    row[k] = v
                else:
                    try:
                        x = float(v)
                        row[k] = int(x) if k in ("seed", "particles", "time_runs", "components", "euler",
                                                 "boundary_edges", "nonmanifold_edges", "vertices",
                                                 "triangles", "degenerate", "near_surface") else x
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows


if __name__ == "__main__":
    import json
    import sys

    folder = sys.argv[1] if len(sys.argv) > 1 else "."
    with open(os.path.join(folder, "run_info.json")) as f:
        info = json.load(f)
    notes = os.path.join(folder, "notes.md")
    if os.path.exists(notes):
        with open(notes) as f:
            info["notes"] = [f.read()]
    rows = load_csv(os.path.join(folder, "results.csv"))
    write_report(folder, rows, info, [])
    plots(folder, rows)
