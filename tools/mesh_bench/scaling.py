#!/usr/bin/env python3
"""Scaling of the default method, whole processes: wall time and peak memory (wait4's ru_maxrss) of
one `vdb_aniso_mesh FRAME --obj` process per particle count and scene, and of splashsurf raw
(`pysplashsurf reconstruct -r R -l 2.0 -c 0.5 -t 0.6`) on the same frame in the same invocation,
the two alternated run by run. Scenes (r = 0.025, voxel 0.5 r), written as H5Part for us and as
raw float32 .xyz for splashsurf:
  block  a compact jittered n^3 block at spacing 2 r (surface ~ N^(2/3));
  spray  droplets of about 900 particles (balls 12 spacings across) spread through a box 3x their
         size apart (surface ~ N: the surface-dominated case).
Prints a markdown table (and --csv) with the growth exponents of time and memory against particles
and against triangles (log-log slopes between successive counts).
With --tiles-frame SCENE:COUNT, instead: that frame with `--vdb --obj` whole and as tiles
(--tile-configs: NxMxK for --tiles, mem:G for --memory-limit G), alternated run by run: wall time,
its ratio to the whole run (median of the runs' ratios), peak MiB, whether the .vdb and the .obj
are byte-identical to the whole run's, and the per-tile figures of --stats (frames[].tiles[]).

  tools/mesh_bench/scaling.py --mesher build/tools/vdb_aniso_mesh/vdb_aniso_mesh \
      --counts 1e5,1e6,3e6,1e7 --scenes block,spray --runs 1 [--splashsurf-max 1e7] [--work DIR]
  tools/mesh_bench/scaling.py --mesher ... --tiles-frame block:1e6 --tile-configs 2x2x2,3x3x3 --runs 3
"""
import argparse
import csv
import filecmp
import json
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from machine import machine_line

RADIUS = 0.025
SPACING = 2 * RADIUS
DROP_CELLS = 6  # droplet radius in spacings


def block_positions(count, rng):
    n = max(2, round(count ** (1 / 3)))
    g = np.arange(n) * SPACING
    p = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], 1)
    return p + rng.uniform(-0.1 * RADIUS, 0.1 * RADIUS, p.shape)


def spray_positions(count, rng):
    """Balls of DROP_CELLS spacings' radius on a jittered lattice of pitch 3 droplet diameters."""
    g = np.arange(-DROP_CELLS, DROP_CELLS + 1)
    cell = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], 1)
    ball = cell[np.linalg.norm(cell, axis=1) <= DROP_CELLS] * SPACING
    drops = max(1, round(count / len(ball)))
    side = math.ceil(drops ** (1 / 3))
    pitch = 3 * 2 * DROP_CELLS * SPACING
    idx = np.stack([a.ravel() for a in np.meshgrid(*[np.arange(side)] * 3, indexing="ij")], 1)[:drops]
    centres = idx * pitch + rng.uniform(-0.25 * pitch, 0.25 * pitch, idx.shape)
    p = (centres[:, None, :] + ball[None, :, :]).reshape(-1, 3)
    return p + rng.uniform(-0.1 * RADIUS, 0.1 * RADIUS, p.shape)


SCENES = {"block": block_positions, "spray": spray_positions}


def write_frame(scene, count, work):
    """(h5part path, xyz path, particles) of the scene at about `count` particles (cached in work)."""
    stem = os.path.join(work, f"{scene}_{int(count)}")
    h5, xyz = stem + ".h5part", stem + ".xyz"
    p = SCENES[scene](count, np.random.default_rng(1)).astype("<f4")
    if not (os.path.exists(h5) and os.path.exists(xyz)):
        import h5py
        with h5py.File(h5 + ".tmp", "w") as f:
            f.attrs["particle_radius"] = RADIUS
            s = f.create_group("Step#0")
            for k, name in enumerate("xyz"):
                s.create_dataset(name, data=np.ascontiguousarray(p[:, k]))
        os.replace(h5 + ".tmp", h5)
        p.tofile(xyz + ".tmp")
        os.replace(xyz + ".tmp", xyz)
    return h5, xyz, len(p)


def run_measured(cmd):
    """(wall seconds, peak resident MiB, stdout+stderr) of one whole process under nice -n 19."""
    t = time.perf_counter()
    p = subprocess.Popen(["nice", "-n", "19"] + cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    out = p.stdout.read().decode(errors="replace")
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    p.stdout.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise subprocess.CalledProcessError(os.waitstatus_to_exitcode(status), cmd, output=out)
    return wall, usage.ru_maxrss / 1024.0, out


def splashsurf_triangles(log):
    """splashsurf's info log: 'Surface with N vertices and M triangles'-style lines; the last count."""
    import re
    found = re.findall(r"(\d+) triangles", log)
    return int(found[-1]) if found else None


def slope(xs, ys):
    return math.log(ys[1] / ys[0]) / math.log(xs[1] / xs[0])


def print_tables(rows):
    """The markdown tables of the rows: figures, ratios, then the growth exponents."""
    fmt = lambda v, spec: "-" if v is None else format(v, spec)
    print("| scene | particles | ours s | ours peak MiB | ours triangles | splashsurf s | splashsurf peak MiB | "
          "splashsurf triangles | s x splashsurf | MiB x splashsurf |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ratio_t = r["seconds"] / r["ss_seconds"] if r["ss_seconds"] else None
        ratio_m = r["peak_mib"] / r["ss_peak_mib"] if r["ss_peak_mib"] else None
        print(f"| {r['scene']} | {int(r['particles']):,} | {r['seconds']:.2f} | {r['peak_mib']:.0f} | {int(r['triangles']):,} | "
              f"{fmt(r['ss_seconds'], '.2f')} | {fmt(r['ss_peak_mib'], '.0f')} | {fmt(r['ss_triangles'], ',.0f')} | "
              f"{fmt(ratio_t, '.2f')} | {fmt(ratio_m, '.2f')} |")
    print("\nGrowth exponents (log-log slope from the previous count; time ~ N^a, memory ~ N^b):\n")
    print("| scene | particles | triangles ~ N^ | ours time ~ N^ | ours MiB ~ N^ | ours time ~ tri^ | ours MiB ~ tri^ | "
          "splashsurf time ~ N^ | splashsurf MiB ~ N^ |")
    print("|---|---|---|---|---|---|---|---|---|")
    pairs = [(p, r) for p, r in zip(rows, rows[1:]) if p["scene"] == r["scene"]]
    for scene in dict.fromkeys(r["scene"] for r in rows):  # and first -> last count of each scene
        own = [r for r in rows if r["scene"] == scene]
        if len(own) > 2:
            pairs.append((own[0], own[-1]))
    for prev, r in pairs:
        n, t = (prev["particles"], r["particles"]), (prev["triangles"], r["triangles"])
        ss_t = slope(n, (prev["ss_seconds"], r["ss_seconds"])) if prev["ss_seconds"] and r["ss_seconds"] else None
        ss_m = slope(n, (prev["ss_peak_mib"], r["ss_peak_mib"])) if prev["ss_peak_mib"] and r["ss_peak_mib"] else None
        print(f"| {r['scene']} | {int(prev['particles']):,} -> {int(r['particles']):,} | {slope(n, t):.2f} | "
              f"{slope(n, (prev['seconds'], r['seconds'])):.2f} | {slope(n, (prev['peak_mib'], r['peak_mib'])):.2f} | "
              f"{slope(t, (prev['seconds'], r['seconds'])):.2f} | {slope(t, (prev['peak_mib'], r['peak_mib'])):.2f} | "
              f"{fmt(ss_t, '.2f')} | {fmt(ss_m, '.2f')} |")



def tiles_table(a):
    scene, count = a.tiles_frame.split(":")
    h5, _, n = write_frame(scene, float(count), a.work)
    configs = ["whole"] + a.tile_configs.split(",")
    out = {c: os.path.join(a.work, "t_" + c.replace(":", "")) for c in configs}
    times, peaks, stats = {c: [] for c in configs}, {c: [] for c in configs}, {}
    for _ in range(a.runs):
        for c in configs:
            cmd = [a.mesher, h5, "--radius", str(RADIUS), "--vdb", out[c] + ".vdb", "--obj", out[c] + ".obj",
                   "--stats", out[c] + ".json", "-q"]
            if c.startswith("mem:"):
                cmd += ["--memory-limit", c[4:]]
            elif c != "whole":
                cmd += ["--tiles", c]
            wall, mib, _ = run_measured(cmd)
            times[c].append(wall)
            peaks[c].append(mib)
            print(c, round(wall, 2), round(mib), file=sys.stderr, flush=True)
            with open(out[c] + ".json") as f:
                stats[c] = json.load(f)["frames"][0]
        same = {c: (filecmp.cmp(out["whole"] + ".vdb", out[c] + ".vdb", shallow=False),
                    filecmp.cmp(out["whole"] + ".obj", out[c] + ".obj", shallow=False)) for c in configs}
    print(f"{scene} of {n:,} particles, `--vdb --obj`, {a.runs} run(s) alternated\n")
    print("| run | tiles | seconds (median) | / whole | peak MiB | .vdb == whole | .obj == whole | "
          "sum of tiles' field particles / frame | largest tile: field particles, seconds, RSS MiB; the tiles' largest peak MiB |")
    print("|---|---|---|---|---|---|---|---|---|")
    for c in configs:
        ratio = statistics.median(t / w for t, w in zip(times[c], times["whole"]))
        tiles = stats[c].get("tiles", [])
        big = max(tiles, key=lambda x: x["field_particles"]) if tiles else None
        print(f"| {c} | {len(tiles) or 1} | {statistics.median(times[c]):.2f} | {ratio:.2f} | "
              f"{statistics.median(peaks[c]):.0f} | {same[c][0]} | {same[c][1]} | "
              f"{sum(x['field_particles'] for x in tiles) / n if tiles else 1:.2f} | "
              + (f"{big['field_particles']:,}, {big['seconds']:.1f}, {big['rss_mib']:.0f}; "
                 f"{max(x.get('peak_mib', 0) for x in tiles):.0f} |" if big else "- |"))
    for c in configs:
        print(f"\n{c} stage seconds: {json.dumps({k: round(v, 2) for k, v in stats[c]['stage_seconds'].items()})}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mesher", default="build/tools/vdb_aniso_mesh/vdb_aniso_mesh")
    p.add_argument("--counts", default="1e5,1e6,3e6,1e7")
    p.add_argument("--scenes", default="block,spray")
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("--splashsurf-max", type=float, default=1e7, help="no splashsurf run above this count")
    p.add_argument("--work", default="/tmp/aniso_scaling")
    p.add_argument("--csv", default=None)
    p.add_argument("--from-csv", default=None, help="a,b.csv: no runs, the tables of these --csv files")
    p.add_argument("--tiles-frame", default=None, help="SCENE:COUNT: the tiling table of this frame instead")
    p.add_argument("--tile-configs", default="2x2x2,3x3x3")
    a = p.parse_args()
    os.makedirs(a.work, exist_ok=True)
    if a.tiles_frame:
        print(f"`{' '.join(sys.argv)}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {machine_line()} "
              f"before the run.\n", flush=True)
        return tiles_table(a)
    if a.from_csv:
        rows = []
        for path in a.from_csv.split(","):
            with open(path) as f:
                rows += [{k: (None if v == "" else v if k == "scene" else float(v)) for k, v in r.items()}
                         for r in csv.DictReader(f)]
        rows.sort(key=lambda r: (r["scene"], r["particles"]))
        return print_tables(rows)
    counts = sorted(float(c) for c in a.counts.split(","))
    print(f"`{' '.join(sys.argv)}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {machine_line()} "
          f"before the run.\n", flush=True)
    rows = []
    for scene in a.scenes.split(","):
        for c in counts:
            h5, xyz, n = write_frame(scene, c, a.work)
            stats = os.path.join(a.work, "s.json")
            ours = [a.mesher, h5, "--radius", str(RADIUS), "--obj", os.path.join(a.work, "w.obj"), "--stats", stats, "-q"]
            theirs = ["pysplashsurf", "reconstruct", xyz, "-r", str(RADIUS), "-l", "2.0", "-c", "0.5", "-t", "0.6",
                      "-o", os.path.join(a.work, "ss.obj")]
            cmds = [ours] + ([theirs] if c <= a.splashsurf_max else [])
            times, peaks, logs = [[] for _ in cmds], [[] for _ in cmds], [None] * len(cmds)
            for _ in range(a.runs):
                for k, cmd in enumerate(cmds):
                    wall, mib, logs[k] = run_measured(cmd)
                    times[k].append(wall)
                    peaks[k].append(mib)
            with open(stats) as f:
                fr = json.load(f)["frames"][0]
            row = dict(scene=scene, particles=n, seconds=statistics.median(times[0]),
                       peak_mib=statistics.median(peaks[0]), triangles=fr.get("triangles"),
                       ss_seconds=None, ss_peak_mib=None, ss_triangles=None)
            if len(cmds) > 1:
                row.update(ss_seconds=statistics.median(times[1]), ss_peak_mib=statistics.median(peaks[1]),
                           ss_triangles=splashsurf_triangles(logs[1]))
            rows.append(row)
            print(row, file=sys.stderr, flush=True)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    print_tables(rows)

if __name__ == "__main__":
    main()
