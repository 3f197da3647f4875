#!/usr/bin/env python3
"""Submits a shot to Thinkbox Deadline 10 as three CommandLine-plugin jobs (not runnable here:
Deadline is proprietary; --dry-run writes and prints the job files without submitting):

  sim    aniso_sph SCENE --out CACHE --frames LIST             (one task)
  mesh   vdb_aniso_mesh CACHE ... --frame <STARTFRAME>          (Frames=LIST, ChunkSize=1;
         JobDependencies=<sim>)
  check  check_frames.py --frames LIST OUTPUTS...               (after mesh, also if it failed:
         ResumeOnFailedDependencies=True; the job fails and lists the missing frames)

  submit_deadline.py --scene /shows/demo/shot010/fx/fluid.json \\
      --cache '/shows/demo/shot010/cache/fluid.$F4.h5part' --frames 1001-1240 \\
      --pool fx --group linux_16c -- --vdb '/shows/demo/shot010/mesh/fluid.$F4.vdb'

Paths must be what the workers see (Deadline path mapping applies to Executable/Arguments).
Each job is a pair of files, <name>_job_info.job and <name>_plugin_info.job, written to --out-dir
and submitted with `deadlinecommand JOB_INFO PLUGIN_INFO`; the JobID= line of its output links
the next job. Exit: 0 submitted (or dry run written), 1 deadlinecommand failed, 2 bad arguments.
"""
import argparse
import os
import shlex
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
FARM = os.path.dirname(HERE)


def quote(args):
    """Deadline's Arguments= is one string split like a Windows/.NET command line: double quotes."""
    return " ".join(f'"{a}"' if (not a or any(c in a for c in ' \t"')) else a for a in args)


def job_files(name, job, plugin):
    """Returns {file name: text} of one CommandLine job (key=value lines)."""
    lines = lambda d: "".join(f"{k}={v}\n" for k, v in d.items() if v not in (None, ""))  # noqa: E731
    return {f"{name}_job_info.job": lines({"Plugin": "CommandLine", **job}),
            f"{name}_plugin_info.job": lines({"Shell": "default", "ShellExecute": "False",
                                              "SingleFramesOnly": "True", **plugin})}


def build(a, mesh_args):
    """All three jobs as (name, files) with the placeholder DEPENDENCY for the previous job id."""
    outputs = [mesh_args[i + 1] for i, v in enumerate(mesh_args[:-1]) if v in ("--vdb", "--obj")]
    common = {"Pool": a.pool, "Group": a.group, "Priority": a.priority, "BatchName": a.batch,
              "OnJobComplete": "Nothing"}
    sim = job_files("sim", {"Name": f"{a.batch} sim", "Frames": "0", "ChunkSize": "1", **common},
                    {"Executable": a.aniso_sph, "StartupDirectory": a.workdir,
                     "Arguments": quote([a.scene, "--out", a.cache, "--frames", a.sim_frames or a.frames,
                                         "--threads", "0", "-v"])})
    mesh = job_files("mesh", {"Name": f"{a.batch} mesh", "Frames": a.frames, "ChunkSize": "1",
                              "JobDependencies": "DEPENDENCY", "MachineLimit": a.machine_limit,
                              "OverrideTaskFailureDetection": "True", "FailureDetectionTaskErrors": "2",
                              **common},
                     {"Executable": a.vdb_aniso_mesh, "StartupDirectory": a.workdir,
                      "Arguments": quote([a.cache, *mesh_args]) + " --frame <STARTFRAME>"})
    check = job_files("check", {"Name": f"{a.batch} check", "Frames": "0", "ChunkSize": "1",
                                "JobDependencies": "DEPENDENCY", "ResumeOnFailedDependencies": "True",
                                **common},
                      {"Executable": a.python, "StartupDirectory": a.workdir,
                       "Arguments": quote([os.path.join(a.farm_tools, "check_frames.py"), "--frames",
                                           a.frames.replace(":", "x"), *outputs])})
    return [("sim", sim), ("mesh", mesh), ("check", check)], outputs


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    split = argv.index("--") if "--" in argv else len(argv)
    ap = argparse.ArgumentParser(prog="submit_deadline.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", required=True)
    ap.add_argument("--cache", required=True, help="per-frame cache pattern, e.g. .../fluid.$F4.h5part")
    ap.add_argument("--frames", required=True, help="Deadline frame list: 1001-1240, 1-100x2, 1,5,9")
    ap.add_argument("--sim-frames", help="frames to simulate (default --frames)")
    ap.add_argument("--batch", default="fluid", help="Deadline batch name and job name prefix")
    ap.add_argument("--pool", default="")
    ap.add_argument("--group", default="")
    ap.add_argument("--priority", default="50")
    ap.add_argument("--machine-limit", default="", help="at most this many workers on the mesh job")
    ap.add_argument("--workdir", default=os.getcwd(), help="startup folder of every task")
    ap.add_argument("--aniso-sph", default="aniso_sph")
    ap.add_argument("--vdb-aniso-mesh", default="vdb_aniso_mesh")
    ap.add_argument("--python", default="python3")
    ap.add_argument("--farm-tools", default=FARM, help="folder of check_frames.py as the workers see it")
    ap.add_argument("--out-dir", default="deadline_jobs", help="where the job files are written")
    ap.add_argument("--dry-run", action="store_true", help="write and print the files, submit nothing")
    a = ap.parse_args(argv[:split])
    mesh_args = argv[split + 1:]
    jobs, outputs = build(a, mesh_args)
    if not outputs:
        ap.error("after -- give vdb_aniso_mesh options with --vdb and/or --obj")
    os.makedirs(a.out_dir, exist_ok=True)
    previous = ""
    for name, files in jobs:
        paths = []
        for fname, text in files.items():
            path = os.path.join(a.out_dir, fname)
            with open(path, "w") as f:
                f.write(text.replace("DEPENDENCY", previous or "<id of the previous job>"))
            paths.append(path)
        if a.dry_run:
            for p in paths:
                print(f"== {p}\n{open(p).read()}", end="")
            previous = f"<{name} job id>"
            continue
        cmd = ["deadlinecommand", *paths]
        try:
            out = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
        except FileNotFoundError:
            print("submit_deadline: deadlinecommand not found (Deadline client not installed?)", file=sys.stderr)
            return 1
        ids = [l.split("=", 1)[1].strip() for l in out.splitlines() if l.startswith("JobID=")]
        if not ids:
            print(f"submit_deadline: {shlex.join(cmd)} failed:\n{out}", file=sys.stderr)
            return 1
        previous = ids[0]
        print(f"submit_deadline: {name} job {previous}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
