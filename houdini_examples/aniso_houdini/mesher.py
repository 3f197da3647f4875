"""Runs vdb_aniso_mesh for one frame from Houdini (or anywhere): plain subprocess, no `hou`.

  argv = mesh_command("cache/fluid.$F4.h5part", 12, vdb="mesh/fluid.$F4.vdb")   # or expanded paths
  result = run_mesher(argv)          # MeshResult(ok, code, message, outputs)
"""
import os
import re
import shlex
import shutil
import subprocess
from collections import namedtuple

# What the exit codes of vdb_aniso_mesh mean for an artist (its --help, "Exit codes").
EXIT_MEANING = {
    0: "ok",
    1: "internal error in vdb_aniso_mesh (a bug: report it with the command line)",
    2: "bad settings (see the message; e.g. no particle radius: set pscale or --radius)",
    3: "the particle cache is missing or invalid for this frame",
    4: "an output could not be written (folder permissions, disk full)",
    5: "interrupted",
}
MeshResult = namedtuple("MeshResult", "ok code message outputs")

_TOKEN = re.compile(r"\$F([1-9])?(?![A-Za-z0-9_])|(#+)|%(?:0(\d{1,2}))?d")


def expand(pattern, frame):
    """The frame tokens of vdb_aniso_mesh ($F, $F4, ####, %04d) -> this frame's path. In Houdini,
    hou.expandStringAtFrame does the same for $F4; this also covers #### and %04d. Negative
    frames are padded as printf's %04d pads them (the width counts the sign: -12 -> -012)."""
    def sub(m):
        width = len(m.group(2)) if m.group(2) else int(m.group(1) or m.group(3) or 1)
        return "%0*d" % (width, frame)
    return _TOKEN.sub(sub, pattern)


def find_mesher(explicit=None):
    """explicit path, else $VDB_ANISO_MESH, else vdb_aniso_mesh on PATH; None if not found."""
    for c in (explicit, os.environ.get("VDB_ANISO_MESH"), "vdb_aniso_mesh"):
        if c:
            found = shutil.which(c)
            if found:
                return found
    return None


def has_pattern(path):
    return _TOKEN.search(path) is not None


def mesh_command(cache, frame=None, vdb=None, obj=None, exe=None, radius=None, extra=(), threads=0,
                 skip_existing=False):
    """The argv of one frame. Paths with frame tokens need `frame`; paths Houdini already expanded
    (one file per frame, the usual case) need none: the mesher then reads the file's first step.
    extra: more options, a list or a string split like a shell. skip_existing: keep outputs that
    exist (scrubbing the timeline re-meshes nothing)."""
    if not vdb and not obj:
        raise ValueError("give a .vdb and/or an .obj output")
    if frame is None and any(p and has_pattern(p) for p in (cache, vdb, obj)):
        raise ValueError("paths with a frame token ($F4, ####, %04d) need the frame number")
    argv = [exe or find_mesher() or "vdb_aniso_mesh", cache]
    if frame is not None:
        argv += ["--frame", str(int(frame))]
    argv += ["--threads", str(int(threads)), "-q"]
    if vdb:
        argv += ["--vdb", vdb]
    if obj:
        argv += ["--obj", obj]
    if radius:
        argv += ["--radius", repr(float(radius))]
    if skip_existing:
        argv.append("--skip-existing")
    argv += shlex.split(extra) if isinstance(extra, str) else list(extra)
    return argv


def _option(argv, name):
    return argv[argv.index(name) + 1] if name in argv[:-1] else None


def run_mesher(argv, timeout=None):
    """Runs argv; MeshResult.outputs are this frame's expanded --vdb/--obj paths (written on ok)."""
    frame = _option(argv, "--frame")
    outputs = [p if frame is None else expand(p, int(frame))
               for p in (_option(argv, "--vdb"), _option(argv, "--obj")) if p]
    try:
        p = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=timeout)
    except FileNotFoundError:
        return MeshResult(False, 2, f"{argv[0]}: not found (set VDB_ANISO_MESH or PATH)", outputs)
    except subprocess.TimeoutExpired:
        return MeshResult(False, 5, f"timed out after {timeout} s", outputs)
    meaning = EXIT_MEANING.get(p.returncode, f"killed or unknown exit {p.returncode}")
    text = p.stdout.strip()
    message = meaning if p.returncode == 0 else f"exit {p.returncode}: {meaning}" + (f"\n{text}" if text else "")
    return MeshResult(p.returncode == 0, p.returncode, message, outputs)
