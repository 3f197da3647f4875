#!/usr/bin/env python3
"""At which gap do two droplets stay apart? (issue 4: the cost of the iso value)

Two spheres of radius 10 r whose surfaces are `gap` apart, filled with the accuracy benchmark's
jittered, randomly rotated lattice (shapes.Droplets, shapes.Scene), several seeds; each mesh is
read back and its components counted (metrics.topology): 2 = kept apart, 1 = merged.

  tools/bench/accuracy/droplet_gap.py [--build build] [--out bench/accuracy] [--seeds 3]
      [--gaps 1,2,3,4] [--config 'label=extra options' ...]

Writes OUT/droplet_gap.md (a table: share of seeds kept apart per configuration and gap) and
prints each case. Exit status 0, or 1 when a mesh is missing or not closed.
"""
import argparse
import datetime
import os
import platform
import shlex
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from metrics import read_obj, topology  # noqa: E402
from run_accuracy import cpu_model, find_exe, load_average, write_files  # noqa: E402
from shapes import Droplets, Scene  # noqa: E402

DEFAULT_CONFIGS = [
    "wang (default)=",
    "wang iso 0.4=--iso 0.4",
    "wang iso 0.5=--iso 0.5",
    "isotropic=--method isotropic",
]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build", help="build folder holding vdb_aniso_mesh")
    ap.add_argument("--out", default="bench/accuracy", help="folder for droplet_gap.md")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per gap (default 3)")
    ap.add_argument("--gaps", default="1,2,3,4", help="surface gaps in r (default 1,2,3,4)")
    ap.add_argument("--config", action="append", help="'label=options' (default: wang, iso 0.4/0.5, isotropic)")
    args = ap.parse_args(argv)
    exe = find_exe(args.build)
    if not exe:
        print(f"droplet_gap: no vdb_aniso_mesh in {args.build} or PATH", file=sys.stderr)
        return 1
    configs = [c.split("=", 1) for c in (args.config or DEFAULT_CONFIGS)]
    gaps = [float(g) for g in args.gaps.split(",")]
    start = datetime.datetime.now(datetime.timezone.utc)
    load = load_average()[0]
    apart = {}  # (label, gap) -> seeds kept apart
    ok = True
    with tempfile.TemporaryDirectory() as work:
        for gap in gaps:
            for seed in range(args.seeds):
                files = write_files(Scene(Droplets(10.0, gap), seed), work, f"g{gap:g}_{seed}")
                for label, extra in configs:
                    out = os.path.join(work, "mesh.obj")
                    cmd = [exe, files["h5part"], "--obj", out, "-q"] + shlex.split(extra)
                    if subprocess.run(cmd).returncode != 0 or not os.path.exists(out):
                        print(f"droplet_gap: failed: {' '.join(cmd)}", file=sys.stderr)
                        ok = False
                        continue
                    t = topology(*read_obj(out))
                    ok = ok and t["closed"]
                    apart[(label, gap)] = apart.get((label, gap), 0) + (t["components"] >= 2)
                    print(f"gap {gap:g} r  seed {seed}  {label}: {t['components']} component(s)", flush=True)
                    os.remove(out)
    lines = [
        "# Two droplets: the smallest gap kept apart",
        "",
        f"`tools/bench/accuracy/droplet_gap.py --seeds {args.seeds} --gaps {args.gaps}` on "
        f"{start:%Y-%m-%d %H:%M} UTC; {cpu_model()}; {platform.platform()}; load average {load:.2f}.",
        "Two spheres of radius 10 r, surfaces `gap` apart, filled with the accuracy benchmark's jittered "
        "(0.1 r), randomly rotated lattice of spacing 2 r (so the outermost particle centres are "
        "about gap + 2 r apart); voxel 0.5 r. Cells: seeds whose mesh has two components (kept apart) "
        "out of all seeds.",
        "",
        "| configuration | " + " | ".join(f"gap {g:g} r" for g in gaps) + " |",
        "|---|" + "---|" * len(gaps),
    ]
    for label, extra in configs:
        cells = [f"{apart.get((label, g), 0)}/{args.seeds}" for g in gaps]
        lines.append(f"| {label} (`{extra or 'defaults'}`) | " + " | ".join(cells) + " |")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "droplet_gap.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
