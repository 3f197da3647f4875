#!/usr/bin/env python3
"""The paper's Table 1 and figures 9-10 at a scale that runs here: per-frame time of yu-turk
against wang over a simulated sequence, with the share of near-surface particles per frame.
Runs vdb_aniso_mesh (.obj output, so no level set) with --stats over the whole sequence for each
method, the two methods alternated --runs times; per frame the median of the runs. Writes NAME.md,
NAME.csv and NAME.png into --out; --about adds a paragraph on how the sequence was made.

  tools/mesh_bench/sequence.py 'cache/double_dam_break.$F4.h5part' --frames 1-41x2 \
      --name table1_double_dam_break [--runs 3] [--about TEXT] [--out bench/paper]
      [--mesher build/tools/vdb_aniso_mesh/vdb_aniso_mesh]
"""
import argparse
import csv
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

from machine import machine_line


def run(mesher, pattern, frames, method, tmp):
    stats = os.path.join(tmp, f"{method}.json")
    cmd = [mesher, pattern, "--frames", frames, "--method", method, "--obj", os.path.join(tmp, method + ".$F4.obj"),
           "--stats", stats, "-q"]
    start = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - start
    with open(stats) as f:
        return json.load(f)["frames"], wall, cmd


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("pattern")
    p.add_argument("--frames", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--out", default="bench/paper")
    p.add_argument("--mesher", default="build/tools/vdb_aniso_mesh/vdb_aniso_mesh")
    p.add_argument("--runs", type=int, default=3, help="runs of each method, alternated (default 3)")
    p.add_argument("--about", default="", help="a paragraph on how the sequence was made (markdown)")
    a = p.parse_args()
    if a.runs < 1:
        p.error("--runs must be at least 1")
    seconds = {"yu-turk": [], "wang": []}  # per run: per-frame total seconds
    walls = {"yu-turk": [], "wang": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.runs):
            for method in ("yu-turk", "wang"):
                frames, wall, _ = run(a.mesher, a.pattern, a.frames, method, tmp)
                seconds[method].append([f["total_seconds"] for f in frames])
                walls[method].append(wall)
                if method == "wang":
                    wg = frames
    yt_wall, wg_wall = statistics.median(walls["yu-turk"]), statistics.median(walls["wang"])
    rows = []
    for i, w in enumerate(wg):
        y_s = statistics.median(run_s[i] for run_s in seconds["yu-turk"])
        w_s = statistics.median(run_s[i] for run_s in seconds["wang"])
        rows.append(dict(frame=w["frame"], particles=w["particles"], near_surface=w["near_surface_particles"],
                         near_share=round(w["near_surface_particles"] / max(1, w["particles"]), 4),
                         yu_turk_s=round(y_s, 4), wang_s=round(w_s, 4), speedup=round(y_s / max(1e-9, w_s), 3)))
    os.makedirs(a.out, exist_ok=True)
    base = os.path.join(a.out, a.name)
    with open(base + ".csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    ty, tw = sum(r["yu_turk_s"] for r in rows), sum(r["wang_s"] for r in rows)
    with open(base + ".md", "w") as f:
        argv = [("'(the paragraph below)'" if prev == "--about" else shlex.quote(arg)) for prev, arg in zip([""] + sys.argv, sys.argv)]
        f.write(f"# {a.name}: yu-turk against wang per frame\n\n`{' '.join(argv)}` on "
                f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {machine_line()}. Per-frame seconds from `--stats` (whole frame: read to .obj written), "
                f"median of {a.runs} runs of each method over the whole sequence, the methods alternated; "
                "the paper (Table 1) reports whole-run totals.\n\n")
        if a.about:
            f.write(a.about.strip() + "\n\n")
        f.write(f"**Whole sequence: yu-turk {ty:.2f} s, wang {tw:.2f} s, speed-up {ty / tw:.2f}x** "
                f"(median wall of a run: {yt_wall:.1f} s and {wg_wall:.1f} s). The paper: 1.42x (double dam break), "
                "1.65x (16 blocks).\n\n")
        f.write("| frame | particles | near-surface | share | yu-turk s | wang s | speed-up |\n|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r['frame']} | {r['particles']} | {r['near_surface']} | {r['near_share']:.2f} | "
                    f"{r['yu_turk_s']:.3f} | {r['wang_s']:.3f} | {r['speedup']:.2f} |\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fr = [r["frame"] for r in rows]
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        ax[0].plot(fr, [r["yu_turk_s"] for r in rows], "o-", label="yu-turk")
        ax[0].plot(fr, [r["wang_s"] for r in rows], "s-", label="wang")
        ax[0].set_xlabel("frame"); ax[0].set_ylabel("seconds per frame"); ax[0].legend()
        ax[1].plot(fr, [100 * r["near_share"] for r in rows], "o-")
        ax[1].set_xlabel("frame"); ax[1].set_ylabel("near-surface particles, %")
        fig.suptitle(a.name)
        fig.tight_layout()
        fig.savefig(base + ".png", dpi=90)
    except ImportError:
        print("sequence: matplotlib missing, no plot", file=sys.stderr)
    print(f"sequence: yu-turk {ty:.2f} s, wang {tw:.2f} s, {ty / tw:.2f}x; wrote {base}.md", file=sys.stderr)


if __name__ == "__main__":
    main()
