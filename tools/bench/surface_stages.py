#!/usr/bin/env python3
"""Alternates two vdb_aniso_mesh binaries on one frame, run by run, and prints a markdown table
of the median of every stage (--stats: frames[0].stage_seconds) and of the whole frame for each,
with the ratio OLD / NEW measured in the same invocation; then whether their outputs are
byte-identical (the last run of each).

    surface_stages.py OLD_EXE NEW_EXE FRAME RUNS [vdb_aniso_mesh options...]

The options name the outputs with the placeholder OUT (e.g. `--obj OUT.obj --ply OUT.ply
--radius 0.025`); OUT becomes a file in a temporary folder, one per binary.
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile


def main(argv):
    old, new, frame, runs = argv[0], argv[1], argv[2], int(argv[3])
    extra = argv[4:]
    tmp = tempfile.mkdtemp(prefix="surface_stages_")
    res = {"old": [], "new": []}
    outputs = {}
    try:
        for _ in range(runs):
            for tag, exe in (("old", old), ("new", new)):
                stats = os.path.join(tmp, tag + ".json")
                args = [a.replace("OUT", os.path.join(tmp, tag)) for a in extra]
                outputs[tag] = [a for a in args if a.startswith(tmp) and not a.endswith(".json")]
                subprocess.run([exe, frame, "--stats", stats, "-q"] + args, check=True)
                res[tag].append(json.load(open(stats))["frames"][0])
        stages = list(res["old"][0]["stage_seconds"].keys())
        for k in res["new"][0]["stage_seconds"]:
            if k not in stages:
                stages.append(k)
        med = {tag: {k: statistics.median(r["stage_seconds"].get(k, 0.0) for r in res[tag]) for k in stages}
               for tag in res}
        for tag in res:
            med[tag]["frame"] = statistics.median(r["total_seconds"] for r in res[tag])
        print(f"`{os.path.basename(frame)}`, {res['new'][0]['triangles']:,} triangles, {runs} runs each, alternated")
        print()
        print("| stage | old s | new s | old / new |")
        print("|---|---|---|---|")
        for k in stages + ["frame"]:
            o, n = med["old"][k], med["new"][k]
            print(f"| {k} | {o:.3f} | {n:.3f} | {o / n if n > 0 else float('nan'):.2f} |")
        same = all(open(a, "rb").read() == open(b, "rb").read() for a, b in zip(outputs["old"], outputs["new"]))
        print()
        print(f"outputs byte-identical: {'yes' if same else 'NO'} ({', '.join(os.path.basename(p) for p in outputs['new'])})")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
