#!/usr/bin/env python3
"""Scaling of the default method: wall time and peak memory of one mesh_bench process per
particle count (generated jittered blocks, r = 0.025, voxel 0.5 r), with the surface area of the
block for the memory plot. Writes bench/scaling.csv, bench/scaling.md and bench/scaling.png.

  tools/mesh_bench/scaling.py [--bench build/tools/mesh_bench/mesh_bench] [--counts 1e4,1e5,1e6]
"""
import argparse
import csv
import os
import platform
import re
import resource
import subprocess
import sys
import time

from machine import machine_line


def run_one(bench, count, method, runs):
    out = subprocess.run([bench, "--frame", f"block:{int(count)}", "--method", method, "--runs", str(runs)],
                         capture_output=True, text=True, check=True).stdout
    # ru_maxrss of children is the max over all children so far: run counts in increasing order.
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    particles = int(re.search(r", (\d+) particles", out).group(1))
    row = next(line for line in out.splitlines() if line.startswith(f"| {method} |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    return particles, float(cells[1]), peak, int(cells[4]), int(cells[5])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bench", default="build/tools/mesh_bench/mesh_bench")
    p.add_argument("--counts", default="1e4,3e4,1e5,3e5,1e6")
    p.add_argument("--method", default="wang")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--out", default="bench")
    a = p.parse_args()
    counts = sorted(float(c) for c in a.counts.split(","))
    rows = []
    for c in counts:
        particles, seconds, peak, voxels, triangles = run_one(a.bench, c, a.method, a.runs)
        side = round(c ** (1 / 3)) * 0.05
        rows.append(dict(particles=particles, seconds=seconds, peak_mib=round(peak, 1), voxels=voxels,
                         triangles=triangles, surface_m2=round(6 * side * side, 4)))
        print(rows[-1], file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "scaling.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(a.out, "scaling.md"), "w") as f:
        f.write(f"# Scaling of `{a.method}`\n\n`{' '.join(sys.argv)}` on {time.strftime('%Y-%m-%d')}, "
                f"{machine_line()} before the run, {platform.system()}.\n"
                f"Median of {a.runs} runs per count; peak memory of the whole process (ru_maxrss). Every stage "
                "including the level set (as for a .vdb output; an .obj-only run skips it).\n\n")
        f.write("| particles | seconds | s per 1e5 particles | peak MiB | active voxels | triangles | block surface m^2 |\n")
        f.write("|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r['particles']} | {r['seconds']:.3f} | {1e5 * r['seconds'] / r['particles']:.3f} | "
                    f"{r['peak_mib']} | {r['voxels']} | {r['triangles']} | {r['surface_m2']} |\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        n = [r["particles"] for r in rows]
        ax[0].loglog(n, [r["seconds"] for r in rows], "o-", label=a.method)
        ax[0].loglog(n, [rows[0]["seconds"] * x / n[0] for x in n], "k--", label="linear")
        ax[0].set_xlabel("particles"); ax[0].set_ylabel("wall time, s"); ax[0].legend()
        ax[1].plot([r["surface_m2"] for r in rows], [r["peak_mib"] for r in rows], "o-")
        ax[1].set_xlabel("surface area of the block, m^2"); ax[1].set_ylabel("peak memory, MiB")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "scaling.png"), dpi=90)
    except ImportError:
        print("scaling: matplotlib missing, no plot", file=sys.stderr)


if __name__ == "__main__":
    main()
