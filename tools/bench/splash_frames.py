#!/usr/bin/env python3
"""Simulates the benchmark's peer frames with SPlisHSPlasH (PyPI pysplishsplash, DFSPH), so that
the mesher is compared on frames our own simulator did not make and the code was not tuned on.

Two scenes, both DFSPH (simulationMethod 4) with volume-map boundaries (boundaryHandlingMethod 2),
CFL time steps, 25 frames a second exported as partio BGEO with velocities:
  calm_pool       a 1.2 x 0.8 x 0.8 m tank with 0.25 m of water at rest, r = 9 mm: the frame
                  at 0.6 s is a nearly flat pool (the surface a TD meshes most often).
  violent_splash  a 1.6 x 1.0 x 0.8 m tank, two 0.35 x 0.6 x 0.8 m columns released at both
                  ends, r = 10 mm: they meet in the middle and throw a sheet and droplets up;
                  the frame at 0.56 s is the splash.

Usage: tools/bench/splash_frames.py --out DIR [--scene calm_pool|violent_splash|all]
Writes DIR/<scene>.bgeo (the chosen frame) and DIR/<scene>.json (the SPlisHSPlasH scene), and
prints the particle count and radius of each (the radius to pass to --radius).
"""
import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

# Debian's libGLdispatch must be preloaded for the wheel's `splash` to start on this machine
# (tools/bench/sph_bench.py).
GL_DISPATCH = "/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0"

SCENES = {
    "calm_pool": {
        "radius": 0.009, "frame_time": 0.6,
        "tank": {"translation": [0, 0.4, 0], "scale": [1.2, 0.8, 0.8]},
        "blocks": [([-0.6, 0.0, -0.4], [0.6, 0.25, 0.4])],
    },
    "violent_splash": {
        "radius": 0.01, "frame_time": 0.56,
        "tank": {"translation": [0, 0.5, 0], "scale": [1.6, 1.0, 0.8]},
        "blocks": [([-0.8, 0.0, -0.4], [-0.45, 0.6, 0.4]), ([0.45, 0.0, -0.4], [0.8, 0.6, 0.4])],
    },
}
FPS = 25


def scene_json(spec, models):
    return {
        "Configuration": {
            "particleRadius": spec["radius"], "simulationMethod": 4, "gravitation": [0, -9.81, 0],
            "cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": 0.005, "boundaryHandlingMethod": 2,
            "stopAt": spec["frame_time"] + 0.5 / FPS, "numberOfStepsPerRenderUpdate": 4,
            "enablePartioExport": True, "enableVTKExport": False, "enableRigidBodyExport": False,
            "dataExportFPS": FPS, "particleAttributes": "velocity",
            "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.05, "maxIterationsV": 100,
                      "maxErrorV": 0.1, "enableDivergenceSolver": True},
        },
        "Materials": [{"id": "Fluid", "density0": 1000, "viscosityMethod": 1,
                       "Standard viscosity": {"viscosity": 0.01}}],
        "RigidBodies": [{"geometryFile": os.path.join(models, "UnitBox.obj"),
                         "translation": spec["tank"]["translation"], "rotationAxis": [1, 0, 0],
                         "rotationAngle": 0, "scale": spec["tank"]["scale"], "isDynamic": False,
                         "isWall": True, "mapInvert": True, "mapThickness": 0.0,
                         "mapResolution": [30, 30, 30]}],
        "FluidBlocks": [{"denseMode": 0, "start": a, "end": b} for a, b in spec["blocks"]],
    }


def simulate(splash, name, spec, out):
    models = os.path.join(os.path.dirname(os.path.realpath(splash)), "data", "models")
    if not os.path.isdir(models):  # a pyenv shim: the wheel's data sit beside the real script
        models = os.path.join(os.path.dirname(sys.executable), "data", "models")
    work = tempfile.mkdtemp(prefix="splash_%s_" % name)
    scene_path = os.path.join(out, name + ".json")
    with open(scene_path, "w") as f:
        json.dump(scene_json(spec, models), f, indent=1)
    env = dict(os.environ, LD_PRELOAD=GL_DISPATCH)
    t0 = time.time()
    p = subprocess.run([splash, "--no-gui", "--no-initial-pause", "--output-dir", work, scene_path],
                       capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit("splash failed on %s (exit %d): %s" % (name, p.returncode, (p.stdout + p.stderr)[-2000:]))
    files = glob.glob(os.path.join(work, "partio", "ParticleData_Fluid_*.bgeo"))
    number = lambda f: int(re.search(r"_(\d+)\.bgeo$", f).group(1))
    files.sort(key=number)
    # Export n is at time (n - 1) / FPS (the first export is the initial state).
    want = int(round(spec["frame_time"] * FPS)) + 1
    chosen = [f for f in files if number(f) == want]
    if not chosen:
        sys.exit("splash wrote no export %d for %s (has %s)" % (want, name, [number(f) for f in files]))
    target = os.path.join(out, name + ".bgeo")
    shutil.copyfile(chosen[0], target)
    shutil.rmtree(work, ignore_errors=True)
    m = re.search(r"Number of fluid particles:\s*(\d+)", p.stdout + p.stderr)
    print("%s: %s particles, r = %g, t = %.2f s, export %d, %.0f s of simulation -> %s" % (
        name, m.group(1) if m else "?", spec["radius"], spec["frame_time"], want, time.time() - t0, target),
        flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="folder for <scene>.bgeo and <scene>.json")
    ap.add_argument("--scene", default="all", choices=["all"] + sorted(SCENES))
    ap.add_argument("--splash", default=shutil.which("splash") or "", help="SPlisHSPlasH's splash (pysplishsplash)")
    args = ap.parse_args()
    if not args.splash:
        sys.exit("splash not found: pip install pysplishsplash")
    os.makedirs(args.out, exist_ok=True)
    for name in sorted(SCENES) if args.scene == "all" else [args.scene]:
        simulate(args.splash, name, SCENES[name], args.out)


if __name__ == "__main__":
    main()
