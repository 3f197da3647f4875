#!/usr/bin/env python3
"""Wall time, process CPU time and per-stage seconds of two (or more) vdb_aniso_mesh commands on
the same frames, alternated run by run in one invocation: medians of the runs and each command's
ratio to the first (the load of a shared machine falls on both alike). Commands and frames as in
peak_ab.py (NAME=VALUE ... BINARY; FILE:RADIUS); the stage seconds come from --stats.

  tools/mesh_bench/stage_ab.py --runs 7 --cmd "LD_LIBRARY_PATH=/old /old/vdb_aniso_mesh" \
      --cmd build/tools/vdb_aniso_mesh/vdb_aniso_mesh --frame bench/frames/violent_splash.bgeo:0.01 \
      [--args '--obj {out}.obj'] [--stages "mesh,smooth mesh,write obj"] [--work DIR]
"""
import argparse
import os
import statistics
import tempfile

from peak_ab import run_process


def run_once(command, frame, radius, extra, out):
    """(wall s, CPU s of the process, its --stats frame record)."""
    wall, usage, record = run_process(command, frame, radius, extra, out)
    return wall, usage.ru_utime + usage.ru_stime, record


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cmd", action="append", required=True, help="[NAME=VALUE ...] BINARY [ARGS]; the first is the base")
    ap.add_argument("--frame", action="append", required=True, help="FILE:RADIUS")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--args", default="--obj {out}.obj", help="output arguments, {out}: a path stem per command")
    ap.add_argument("--stages", default="statistics,rasterise,mesh,smooth mesh,write obj", help="stages to print")
    ap.add_argument("--work")
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="stage_ab_")
    stages = [s for s in a.stages.split(",") if s]
    header = "| frame | command | wall s | x first | CPU s | x first |" + "".join(f" {s} s |" for s in stages)
    print(header)
    print("|" + "---|" * (header.count("|") - 1), flush=True)
    for spec in a.frame:
        frame, radius = spec.rsplit(":", 1)
        walls = [[] for _ in a.cmd]
        cpus = [[] for _ in a.cmd]
        times = [{s: [] for s in stages} for _ in a.cmd]
        for _ in range(a.runs):
            for k, command in enumerate(a.cmd):
                wall, cpu, record = run_once(command, frame, float(radius), a.args, os.path.join(work, f"c{k}"))
                walls[k].append(wall)
                cpus[k].append(cpu)
                for s in stages:
                    times[k][s].append(record.get("stage_seconds", {}).get(s, 0.0))
        w0, c0 = statistics.median(walls[0]), statistics.median(cpus[0])
        for k, command in enumerate(a.cmd):
            w, c = statistics.median(walls[k]), statistics.median(cpus[k])
            row = f"| {os.path.basename(frame)} | `{command}` | {w:.3f} | {w / w0:.2f} | {c:.3f} | {c / c0:.2f} |"
            row += "".join(f" {statistics.median(times[k][s]):.3f} |" for s in stages)
            print(row, flush=True)


if __name__ == "__main__":
    main()
