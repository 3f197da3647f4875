#!/usr/bin/env python3
"""Halo overhead of tiling: one frame meshed whole and as tiles, alternated run by run.

    halo.py VDB_ANISO_MESH FRAME RADIUS RUNS [TILES ...]     (TILES like 2x2x2; 1x1x1 is whole)

Per configuration: the median wall time of the frame (--stats total_seconds), its ratio to the
whole frame's, the process's peak RSS, the largest tile's particles (box + halo) and its share of
the frame, and the largest tile's RSS after its colour field (each tile's field, splats live).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run(exe, frame, radius, tiles, work):
    stats = os.path.join(work, f"s{tiles}.json")
    cmd = [exe, frame, "--radius", radius, "--vdb", os.path.join(work, f"o{tiles}.vdb"),
           "--obj", os.path.join(work, f"o{tiles}.obj"), "--stats", stats, "-q"]
    if tiles != "1x1x1":
        cmd += ["--tiles", tiles]
    subprocess.run(cmd, check=True)
    with open(stats) as f:
        return json.load(f)["frames"][0]


def main():
    exe, frame, radius, runs = sys.argv[1:5]
    configs = ["1x1x1"] + sys.argv[5:]
    results = {c: [] for c in configs}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(int(runs)):
            for c in configs:
                results[c].append(run(exe, frame, radius, c, work))
    whole = statistics.median(r["total_seconds"] for r in results["1x1x1"])
    print("| tiles | seconds (median) | / whole | peak RSS MiB | largest tile: particles (share) | its RSS MiB |")
    print("|---|---|---|---|---|---|")
    for c in configs:
        rs = results[c]
        t = statistics.median(r["total_seconds"] for r in rs)
        peak = statistics.median(r["peak_memory_mib"] for r in rs)
        tiles = rs[-1].get("tiles", [])
        n = rs[-1]["particles"]
        big = max(tiles, key=lambda x: x["field_particles"]) if tiles else None
        part = f"{big['field_particles']} ({big['field_particles'] / n:.2f})" if big else f"{n} (1.00)"
        rss = f"{max(x['rss_mib'] for x in tiles):.0f}" if tiles else "-"
        print(f"| {c} | {t:.2f} | {t / whole:.2f} | {peak:.0f} | {part} | {rss} |")


if __name__ == "__main__":
    main()
