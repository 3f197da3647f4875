#!/usr/bin/env python3
"""Writes a Pixar Tractor job (alfred .alf script) for a shot: sim, then one mesh task per frame,
then a check; spools it with tractor-spool unless --dry-run (Tractor is proprietary: not runnable
here; the generated text is checked by the farm tests only).

Task tree (Tractor runs a task's subtasks before its own command):
  Task "check"                    check_frames.py: every output exists
    Task "frames" -serialsubtasks   sim first, then the frame tasks in parallel
      Task "sim"                  aniso_sph SCENE --out CACHE --frames LIST
      Task "mesh"                 subtasks: Task "frame N" per frame, vdb_aniso_mesh ... --frame N
                                  (--progress-format tractor: TR_PROGRESS NN% lines for the blade)
A failed frame stays red with its log and exit code (3 input, 4 output, 5 interrupted: retry);
"check" then does not run until the frame is retried successfully.

  tractor_mesh_job.py --scene fx/fluid.json --cache 'cache/fluid.$F4.h5part' --frames 1-240 \\
      --service linux16 -o shot010_fluid.alf -- --vdb 'mesh/fluid.$F4.vdb'
"""
import argparse
import os
import subprocess
import sys

FARM = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, FARM)
import framespec  # noqa: E402


def tcl(word):
    """One word for a Tractor launch expression: braces group it, no substitution inside."""
    if any(c in word for c in "{}\\"):
        raise ValueError(f"argument {word!r}: braces and backslashes are not supported in Tractor commands")
    return "{" + word + "}" if (not word or any(c in word for c in " \t$[]\";")) else word


def cmd(argv, service, extra=""):
    return f"RemoteCmd {{{' '.join(tcl(a) for a in argv)}}} -service {{{service}}}{extra}"


def build(a, mesh_args):
    frames = framespec.parse_frames(a.frames)
    outputs = [mesh_args[i + 1] for i, v in enumerate(mesh_args[:-1]) if v in ("--vdb", "--obj")]
    sim = cmd([a.aniso_sph, a.scene, "--out", a.cache, "--frames", a.sim_frames or a.frames, "-v"],
              a.service, f" -atleast {a.sim_slots}")
    tasks = "\n".join(f"        Task {{frame {f}}} -cmds {{ {cmd([a.vdb_aniso_mesh, a.cache, *mesh_args, '--progress-format', 'tractor', '--frame', str(f)], a.service)} }}"
                      for f in frames)
    check = cmd([a.python, os.path.join(a.farm_tools, "check_frames.py"), "--frames", a.frames, *outputs], a.service)
    return f"""##AlfredToDo 3.0
Job -title {{{a.title} {a.frames}}} -subtasks {{
  Task {{check}} -subtasks {{
    Task {{frames}} -serialsubtasks 1 -subtasks {{
      Task {{sim}} -cmds {{ {sim} }}
      Task {{mesh}} -subtasks {{
{tasks}
      }}
    }}
  }} -cmds {{ {check} }}
}}
""", outputs


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    split = argv.index("--") if "--" in argv else len(argv)
    ap = argparse.ArgumentParser(prog="tractor_mesh_job.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", required=True)
    ap.add_argument("--cache", required=True)
    ap.add_argument("--frames", required=True, help="1-240, 1-240x2, 1-10,20")
    ap.add_argument("--sim-frames")
    ap.add_argument("--title", default="fluid mesh")
    ap.add_argument("--service", default="linux", help="Tractor service key (blade profile)")
    ap.add_argument("--sim-slots", default="8", help="slots the sim task needs (-atleast)")
    ap.add_argument("--aniso-sph", default="aniso_sph")
    ap.add_argument("--vdb-aniso-mesh", default="vdb_aniso_mesh")
    ap.add_argument("--python", default="python3")
    ap.add_argument("--farm-tools", default=FARM, help="folder of check_frames.py as the blades see it")
    ap.add_argument("-o", "--output", default="mesh_job.alf")
    ap.add_argument("--dry-run", action="store_true", help="write and print the job, do not spool it")
    a = ap.parse_args(argv[:split])
    try:
        text, outputs = build(a, argv[split + 1:])
    except ValueError as e:
        ap.error(str(e))
    if not outputs:
        ap.error("after -- give vdb_aniso_mesh options with --vdb and/or --obj")
    with open(a.output, "w") as f:
        f.write(text)
    if a.dry_run:
        print(text, end="")
        return 0
    try:
        return subprocess.call(["tractor-spool", a.output])
    except FileNotFoundError:
        print(f"tractor_mesh_job: wrote {a.output}; tractor-spool not found (Tractor not installed?)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
