#!/usr/bin/env python3
"""Peak memory of two (or more) vdb_aniso_mesh commands on the same frames, alternated run by run:
whole processes, the peak resident memory from wait4 (ru_maxrss) and from --stats
(stage_peak_memory_mib), medians of the runs, and the ratio of each command to the first,
measured in the same invocation. A command is a binary with optional environment settings before
it (NAME=VALUE ... BINARY); the binaries may be copies of older builds (their libraries found
through LD_LIBRARY_PATH in the settings). Frames are FILE:RADIUS.

  tools/mesh_bench/peak_ab.py --runs 5 --cmd /tmp/old/run --cmd build/tools/vdb_aniso_mesh/vdb_aniso_mesh \
      --frame tests/data/external/hilbert_46843_particles.bgeo:0.025 [--args '--obj {out}.obj'] [--work DIR]
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import tempfile
import time

from record import run_measured


def parse_command(text):
    """(environment additions, argv prefix) of 'NAME=VALUE ... BINARY ARGS'."""
    words = shlex.split(text)
    env = {}
    while words and "=" in words[0] and not words[0].startswith(("/", ".")):
        name, value = words.pop(0).split("=", 1)
        env[name] = value
    return env, words


def run_process(command, frame, radius, extra, out):
    """One whole process on the frame: (wall s, its wait4 rusage, its --stats frame record)."""
    env_add, argv = parse_command(command)
    stats = out + ".json"
    cmd = argv + [frame, "--radius", str(radius), "--stats", stats, "-q"] + shlex.split(extra.format(out=out))
    env = dict(os.environ, **env_add)
    t = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{err}")
    with open(stats) as f:
        record = json.load(f)["frames"][0]
    return wall, usage, record


def run_once(command, frame, radius, extra, out):
    wall, usage, record = run_process(command, frame, radius, extra, out)
    return wall, usage.ru_maxrss / 1024.0, record.get("stage_peak_memory_mib", {}), record


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cmd", action="append", required=True, help="[NAME=VALUE ...] BINARY [ARGS]; the first is the base")
    ap.add_argument("--frame", action="append", required=True, help="FILE:RADIUS")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--args", default="--obj {out}.obj", help="output arguments, {out}: a path stem per command")
    ap.add_argument("--work", default=None)
    ap.add_argument("--stages", default="rasterise,mesh,smooth mesh", help="stage peaks to print")
    ap.add_argument("--same-output", action="store_true", help="also compare the commands' output files byte for byte")
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="peak_ab_")
    stages = [s for s in a.stages.split(",") if s]
    header = "| frame | command | s | peak MiB | x first |" + "".join(f" {s} MiB |" for s in stages)
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for spec in a.frame:
        frame, radius = spec.rsplit(":", 1)
        walls = [[] for _ in a.cmd]
        peaks = [[] for _ in a.cmd]
        stage_peaks = [{s: [] for s in stages} for _ in a.cmd]
        for _ in range(a.runs):
            for k, command in enumerate(a.cmd):
                out = os.path.join(work, f"c{k}")
                wall, peak, sp, _ = run_once(command, frame, float(radius), a.args, out)
                walls[k].append(wall)
                peaks[k].append(peak)
                for s in stages:
                    stage_peaks[k][s].append(sp.get(s, 0.0))
        if a.same_output:
            import filecmp
            same = all(filecmp.cmp(os.path.join(work, "c0.obj"), os.path.join(work, f"c{k}.obj"), shallow=False)
                       for k in range(1, len(a.cmd)))
            print(f"<!-- {os.path.basename(frame)}: .obj identical across commands: {same} -->")
        base = statistics.median(peaks[0])
        for k, command in enumerate(a.cmd):
            m = statistics.median(peaks[k])
            row = (f"| {os.path.basename(frame)} | `{command}` | {statistics.median(walls[k]):.2f} | {m:.0f} | "
                   f"{m / base:.2f} |")
            row += "".join(f" {statistics.median(stage_peaks[k][s]):.0f} |" for s in stages)
            print(row, flush=True)


if __name__ == "__main__":
    main()
