#!/usr/bin/env python3
"""Records the mesher's speed figures in bench/mesh_bench.md: mesh_bench on a generated
64,000-particle block (all methods, with and without the level set; Wang's ablation) and on the
46,843-particle hilbert frame of tests/data/external, and the peer splashsurf (pysplashsurf,
raw, -l 2.0 -t 0.6 at cube size 0.5 r) against `vdb_aniso_mesh --method wang --obj` on the same
files in the same invocation (median of --runs wall times, ratio to splashsurf).

  tools/mesh_bench/record.py [--build build] [--runs 3] [--out bench/mesh_bench.md]
      [--frame fc/fluid_cube.0008.h5part:0.01 ...] [--peers-only]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from machine import machine_line

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
EXTERNAL = os.path.join(ROOT, "tests", "data", "external")


def sh(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def run_measured(cmd):
    """(wall seconds, peak resident MiB) of one whole process (wait4's ru_maxrss, KiB on Linux)."""
    t = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise subprocess.CalledProcessError(p.returncode, cmd, stderr=err)
    return wall, usage.ru_maxrss / 1024.0


def measure(cmds, runs):
    """Median wall seconds and median peak MiB of each command, the commands alternated run by run
    (same drift): [(seconds, MiB), ...]."""
    times = [[] for _ in cmds]
    peaks = [[] for _ in cmds]
    for _ in range(runs):
        for k, cmd in enumerate(cmds):
            wall, mib = run_measured(cmd)
            times[k].append(wall)
            peaks[k].append(mib)
    return [(statistics.median(t), statistics.median(m)) for t, m in zip(times, peaks)]


def xyz_for_splashsurf(path, tmp):
    """splashsurf reads no H5Part: the positions as raw little-endian float32 triplets."""
    if not path.endswith(".h5part"):
        return path
    import h5py
    import numpy as np
    with h5py.File(path, "r") as f:
        step = f[sorted(k for k in f if k.startswith("Step#"))[0]]
        pts = np.stack([step[a][...] for a in ("x", "y", "z")], axis=1).astype("<f4")
    out = os.path.join(tmp, os.path.basename(path) + ".xyz")
    pts.tofile(out)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--out", default=os.path.join(ROOT, "bench", "mesh_bench.md"))
    p.add_argument("--frame", action="append", default=[], metavar="FILE:RADIUS",
                   help="another frame for the splashsurf table (an .h5part is converted to .xyz for it), "
                        "e.g. fc/fluid_cube.0008.h5part:0.01")
    p.add_argument("--peers-only", action="store_true",
                   help="only the whole-process table against splashsurf (no mesh_bench sections)")
    a = p.parse_args()
    bench = os.path.join(a.build, "tools", "mesh_bench", "mesh_bench")
    mesher = os.path.join(a.build, "tools", "vdb_aniso_mesh", "vdb_aniso_mesh")
    hilbert = os.path.join(EXTERNAL, "hilbert_46843_particles.bgeo")
    runs = str(a.runs)
    command = " ".join(["tools/mesh_bench/record.py"] + sys.argv[1:])
    parts = [f"# Mesher speed{' and memory against splashsurf' if a.peers_only else ''}\n\n`{command}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{machine_line()} before the run.\n"
             "Times are wall seconds, median of the runs; ratios are against the first row, measured in the same invocation.\n"]
    sections = [
        ("Every method, 64,000-particle jittered block (r = 0.025, voxel 0.5 r, l = 8 r), with the level set (a .vdb run)",
         [bench, "--frame", "block64k", "--runs", runs]),
        ("The same, mesh only (an .obj run: no level set)", [bench, "--frame", "block64k", "--runs", runs, "--no-level-set"]),
        ("Wang's parts one by one (ablation), 64,000-particle block, mesh only",
         [bench, "--frame", "block64k", "--runs", runs, "--ablation", "--no-level-set"]),
        ("hilbert_46843_particles.bgeo (SPlisHSPlasH frame, r = 0.025), mesh only",
         [bench, "--frame", hilbert, "--runs", runs, "--no-level-set"]),
    ]
    for title, cmd in [] if a.peers_only else sections:
        print(f"record: {title}", file=sys.stderr)
        out = sh(cmd)
        table = "\n".join(l for l in out.splitlines() if l.startswith("|") or l.startswith("peak"))
        parts.append(f"## {title}\n\n`{' '.join(os.path.relpath(c, ROOT) if os.path.isabs(c) else c for c in cmd)}`\n\n{table}\n")
    if shutil.which("pysplashsurf"):
        with tempfile.TemporaryDirectory() as tmp:
            rows = []
            frames = [(os.path.join(EXTERNAL, n), "0.025") for n in
                      ["hilbert_46843_particles.bgeo", "dam_break_frame_23_24389_particles.bgeo"]]
            frames += [tuple(f.rsplit(":", 1)) for f in a.frame]
            for path, radius in frames:
                print(f"record: splashsurf against wang on {path}", file=sys.stderr)
                (ss, ss_mib), (w, w_mib), (wv, wv_mib), (yt, _) = measure([
                    ["pysplashsurf", "reconstruct", xyz_for_splashsurf(path, tmp), "-r", radius, "-l", "2.0", "-c",
                     "0.5", "-t", "0.6", "-o", os.path.join(tmp, "ss.obj"), "-q"],
                    [mesher, path, "--radius", radius, "--obj", os.path.join(tmp, "w.obj"), "-q"],
                    [mesher, path, "--radius", radius, "--vdb", os.path.join(tmp, "w.vdb"), "--obj",
                     os.path.join(tmp, "w2.obj"), "-q"],
                    [mesher, path, "--radius", radius, "--method", "yu-turk", "--obj", os.path.join(tmp, "y.obj"), "-q"],
                ], a.runs)
                sh([mesher, path, "--radius", radius, "--obj", os.path.join(tmp, "w.obj"), "--stats",
                    os.path.join(tmp, "s.json"), "-q"])
                with open(os.path.join(tmp, "s.json")) as f:
                    count = json.load(f)["frames"][0]["particles"]
                rows.append(f"| {os.path.basename(path)} | {count:,} | {radius} | {ss:.2f} | {w:.2f} | {w / ss:.2f} | "
                            f"{wv:.2f} | {wv / ss:.2f} | {yt:.2f} | {yt / w:.2f} | {ss_mib:.0f} | {w_mib:.0f} | "
                            f"{w_mib / ss_mib:.2f} | {wv_mib:.0f} |")
            parts.append("## Against splashsurf (the fastest peer), whole processes\n\n"
                         "Extra frames (--frame) are simulated by aniso_sph, e.g. `aniso_sph scenes/fluid_cube.json "
                         "--out 'fc/fluid_cube.$F4.h5part' --frames 1-8` (the paper's figure 7 scene at full "
                         "resolution, frame 8: the cube still falling), or by SPlisHSPlasH (DFSPH), frames the code "
                         "was not tuned on: `tools/bench/splash_frames.py --out sp` (calm_pool.bgeo, r = 0.009: a "
                         "pool at rest; violent_splash.bgeo, r = 0.01: two columns colliding).\n\n"
                         "`pysplashsurf reconstruct FILE -r R -l 2.0 -c 0.5 -t 0.6 -o ss.obj -q` against "
                         "`vdb_aniso_mesh FILE --radius R --obj w.obj -q` (wang, voxel 0.5 r, every default), with "
                         "`--vdb` too, and with `--method yu-turk`; the four commands alternated run by run, median "
                         "of the runs. x yu-turk: yu-turk's time over wang's (the speed-up of the classification). "
                         "MiB: the whole process's peak resident memory (wait4's ru_maxrss), median of the runs; "
                         "splashsurf's includes its Python launcher (about 30 MiB), ours the program before it reads "
                         "a particle (about 40 MiB, most of it OpenVDB's code).\n\n"
                         "| frame | particles | r | splashsurf s | wang .obj s | x splashsurf | wang .vdb+.obj s | "
                         "x splashsurf | yu-turk .obj s | x wang | splashsurf MiB | wang .obj MiB | x splashsurf | "
                         "wang .vdb+.obj MiB |\n"
                         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n")
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(parts))
    print(f"record: wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
