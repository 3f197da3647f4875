#!/usr/bin/env python3
"""Outputs under failure (issue 17, items 1-3 and 9), registered with ctest by CMakeLists.txt.

    output_failures.py --mesh vdb_aniso_mesh --sph aniso_sph --convert aniso_convert
                       --maker make_test_cache --scene tiny_scene.json --work DIR TEST

Every writer of the three programs, on a full disk (a small tmpfs that the test mounts, when it
runs as root; skipped with a message otherwise), past a file-size limit (RLIMIT_FSIZE), into
devices, FIFOs, descriptors and symbolic links, as two tasks with the same PID writing the same
outputs (`unshare --pid`), and killed: each output is then complete (byte-identical to a run
that had room) or absent, never cut under its final name; the exit code says what happened
(4: an output could not be written) and the message names the file and the frame.
"""
import argparse
import contextlib
import filecmp
import os
import resource
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from cli_harness import Failure, check  # noqa: E402

FRAMES = range(1, 6)
MESH_OUTPUTS = ("vdb", "obj", "ply")


class Run:
    def __init__(self, args):
        self.a = args
        self.work = os.path.abspath(args.work)

    def path(self, *parts):
        return os.path.join(self.work, *parts)

    def cmd(self, exe, *args, expect=None, limit_fsize=None, timeout=300, prefix=()):
        def limits():
            if limit_fsize is not None:
                resource.setrlimit(resource.RLIMIT_FSIZE, (limit_fsize, limit_fsize))
        proc = subprocess.run([*prefix, exe, *args], cwd=self.work, capture_output=True, text=True,
                              timeout=timeout, preexec_fn=limits)
        print(f"$ {' '.join([*prefix, os.path.basename(exe), *args])}\n-> exit {proc.returncode}")
        for name, text in (("stdout", proc.stdout), ("stderr", proc.stderr)):
            if text.strip():
                print(f"{name}:", text[-2500:])
        if expect is not None:
            check(proc.returncode == expect, f"exit code {proc.returncode}, expected {expect}")
        return proc

    def mesh(self, *args, **kw):
        return self.cmd(self.a.mesh, *args, **kw)

    def caches(self):
        """in.$F.h5part for frames 1-5: lattices of 9..13 particles a side (outputs differ per frame)."""
        os.makedirs(self.path("in"), exist_ok=True)
        for f in FRAMES:
            if os.path.exists(self.path("in", f"in.{f}.h5part")):
                continue
            subprocess.run([self.a.maker, self.path("in", f"in.{f}.h5part"), "--n", str(8 + f), "--frame", str(f)],
                           check=True)
        return "in/in.$F.h5part"

    def mesh_args(self, folder, iso=None):
        args = [self.caches(), "--frames", "1-5", "--density", "-q", "--stats", f"{folder}/stats.json"]
        for kind in MESH_OUTPUTS:
            args += [f"--{kind}", f"{folder}/o.$F.{kind}"]
        if iso is not None:
            args += ["--iso", str(iso)]
        return args


@contextlib.contextmanager
def tmpfs(folder, size_bytes):
    """A tmpfs of `size_bytes` (rounded up to pages) at `folder`; skips the caller if it cannot mount."""
    os.makedirs(folder, exist_ok=True)
    pages = (size_bytes + 4095) // 4096
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={pages * 4096}", "tmpfs", folder],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise Skipped(f"cannot mount a tmpfs ({proc.stderr.strip() or 'not root'})")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", folder], check=False)


class Skipped(Exception):
    pass


def temporaries(folder):
    return [n for n in os.listdir(folder) if ".tmp." in n]


def namespace_of_child(pid):
    """The PID namespace number (as in /proc/PID/ns/pid, "pid:[N]") of the child of `pid`
    (unshare --fork's), or None when it has none (yet or any more)."""
    children = []
    for entry in filter(str.isdigit, os.listdir("/proc")):  # /proc/N/stat: "N (name) state ppid ..."
        try:
            with open(f"/proc/{entry}/stat") as f:
                if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                    children.append(entry)
        except (OSError, ValueError, IndexError):  # gone meanwhile
            continue
    for child in children:
        try:
            return os.readlink(f"/proc/{child}/ns/pid").split("[")[1].rstrip("]")
        except (OSError, IndexError):
            continue
    return None


def check_complete_or_absent(folder, reference, names, foreign_namespace=None):
    """Each of `names` in `folder` is byte-identical to the one in `reference`, or absent, and no
    temporary is left, except those of a task killed in PID namespace `foreign_namespace` (a
    number): no other task can tell whether a task of another namespace is alive, so
    removeStaleTemporaries leaves them (src/io/AtomicFile.h)."""
    present = []
    for name in names:
        p = os.path.join(folder, name)
        if os.path.exists(p):
            check(filecmp.cmp(p, os.path.join(reference, name), shallow=False),
                  f"{name} is under its final name but differs from the complete file (cut or damaged)")
            present.append(name)
    left = [n for n in temporaries(folder)
            if foreign_namespace is None or f".{foreign_namespace}." not in n]
    check(not left, f"temporary files left behind: {left}")
    return present


def mesh_names():
    return [f"o.{f}.{kind}" for f in FRAMES for kind in MESH_OUTPUTS]


def reference_mesh(r, iso=None, name="ref"):
    r.mesh(*r.mesh_args(name, iso), expect=0)
    return r.path(name)


def size_of(folder, names):
    """Bytes that `names` take on a tmpfs (whole pages)."""
    return sum(pages(os.path.getsize(os.path.join(folder, n))) for n in names)


def pages(size):
    return (size + 4095) // 4096 * 4096


# --- the tests -------------------------------------------------------------------------------

def test_disk_full_mesh(r):
    """vdb_aniso_mesh: the disk fills in frame 3; exit 4 naming frame 3 and one of its files,
    frames 1-2 complete, none of frame 3's files in place (they are written at once and renamed
    together, so the room left decides when the disk fills, not which file reports it)."""
    ref = reference_mesh(r)
    # Frames 1-2, and the statistics twice (the new one is written beside the old, then renamed).
    room = size_of(ref, [f"o.{f}.{k}" for f in (1, 2) for k in MESH_OUTPUTS]) + 2 * size_of(ref, ["stats.json"])
    for where, extra in (("vdb", 0), ("obj", os.path.getsize(os.path.join(ref, "o.3.vdb"))),
                         ("ply", size_of(ref, ["o.3.vdb", "o.3.obj"]))):
        with tmpfs(r.path("full"), room + extra + os.path.getsize(os.path.join(ref, f"o.3.{where}")) // 2) as full:
            proc = r.mesh(*r.mesh_args(full))
            check(proc.returncode == 4, f"disk full while writing o.3.{where}: exit {proc.returncode}, expected 4")
            check("frame 3" in proc.stderr and any(f"o.3.{k}" in proc.stderr for k in MESH_OUTPUTS),
                  "the message names neither the frame nor the file")
            present = check_complete_or_absent(full, ref, mesh_names())
            check(all(f"o.{f}.{k}" in present for f in (1, 2) for k in MESH_OUTPUTS),
                  f"frames 1-2 should be complete: {present}")
            check(not any(n.startswith(("o.3.", "o.4.", "o.5.")) for n in present),
                  f"frames 3-5 must be absent (full at frame 3's {where}): {present}")
            # A rerun with room and --skip-existing completes the frame range without loss.
            room_dir = r.path("rerun")
            shutil.rmtree(room_dir, ignore_errors=True)
            shutil.copytree(full, room_dir)
        r.mesh(*r.mesh_args("rerun"), "--skip-existing", expect=0)
        check_complete_or_absent(room_dir, ref, mesh_names())
        check(all(os.path.exists(os.path.join(room_dir, n)) for n in mesh_names()), "the rerun left frames missing")


def test_disk_full_stats(r):
    """--stats on a disk with room for the meshes but not the statistics: exit 4, no cut JSON."""
    ref = reference_mesh(r)
    with tmpfs(r.path("full"), 4096) as full:
        open(os.path.join(full, "filler"), "wb").write(b"x" * 4096)  # the disk is full from the start
        proc = r.mesh(r.caches(), "--frames", "1-5", "--obj", "o.$F.obj", "--stats", f"{full}/stats.json", "-q")
        check(proc.returncode == 4 and "stats.json" in proc.stderr, "a full disk for --stats must give exit 4")
        check(not temporaries(full), "temporary left")
        check(not os.path.exists(os.path.join(full, "stats.json")), "a stats file on a full disk")
    del ref


def test_fsize_limit(r):
    """A file-size limit (RLIMIT_FSIZE, like a quota) below the biggest output: exit 4, nothing cut."""
    ref = reference_mesh(r)
    for kind in MESH_OUTPUTS:
        biggest = max(os.path.getsize(os.path.join(ref, f"o.{f}.{kind}")) for f in FRAMES)
        out = r.path(f"limit_{kind}")
        shutil.rmtree(out, ignore_errors=True)
        proc = r.mesh(*r.mesh_args(out.replace(r.work + "/", "")), limit_fsize=biggest - 1)
        check(proc.returncode == 4, f"RLIMIT_FSIZE below the biggest .{kind}: exit {proc.returncode}, expected 4")
        check("File too large" in proc.stderr, "the message should say the file is too large")
        check_complete_or_absent(out, ref, mesh_names())


def test_disk_full_sph(r):
    """aniso_sph: caches, rigid-body JSON and the checkpoint on a full disk: exit 4, nothing cut."""
    import h5py
    scene = os.path.abspath(r.a.scene)
    r.cmd(r.a.sph, scene, "--out", "ref/c.$F4.h5part", "--frames", "1-6", "-q", expect=0)
    one = os.path.getsize(r.path("ref", "c.0001.h5part"))
    with tmpfs(r.path("full"), 3 * one + one // 2) as full:
        proc = r.cmd(r.a.sph, scene, "--out", f"{full}/c.$F4.h5part", "--frames", "1-6", "-q")
        check(proc.returncode == 4, f"aniso_sph on a full disk: exit {proc.returncode}, expected 4")
        check(not temporaries(full), f"temporary files left behind: {temporaries(full)}")
        names = sorted(n for n in os.listdir(full) if n.endswith(".h5part"))
        check(0 < len(names) < 6, f"some frames should fit, not all: {names}")
        for n in names:
            with h5py.File(os.path.join(full, n)) as a, h5py.File(r.path("ref", n)) as b:
                for key in b["Step#0"]:
                    check((a["Step#0"][key][...] == b["Step#0"][key][...]).all(), f"{n}: {key} differs")
    with tmpfs(r.path("full2"), 4096) as full:
        open(os.path.join(full, "filler"), "wb").write(b"x" * 4096)
        proc = r.cmd(r.a.convert, r.path("ref", "c.0001.h5part"), f"{full}/conv.h5part", "-q")
        check(proc.returncode == 4, f"aniso_convert on a full disk: exit {proc.returncode}, expected 4")
        check(os.listdir(full) == ["filler"], f"aniso_convert left {os.listdir(full)}")
    out = r.path("lim")
    proc = r.cmd(r.a.sph, scene, "--out", "lim/c.$F4.h5part", "--frames", "1-6", "-q", limit_fsize=one - 1)
    check(proc.returncode == 4 and not temporaries(out), "aniso_sph past RLIMIT_FSIZE: exit 4, no temporaries")


def test_special_targets(r):
    """Devices, FIFOs, /dev/stdout and symbolic links are written, never replaced by a file."""
    ref = reference_mesh(r)
    cache = r.caches()
    one = cache.replace("$F", "1")
    is_root = os.geteuid() == 0
    # /dev/null stays a character device (as root a rename would have replaced it).
    r.mesh(one, "--obj", "/dev/null", "--vdb", "/dev/null", "--ply", "/dev/null", "--stats", "/dev/null", "-q",
           expect=0)
    check(stat.S_ISCHR(os.stat("/dev/null").st_mode), "/dev/null is no longer a device")
    # --stats /dev/stdout: the JSON on standard output.
    proc = r.mesh(one, "--obj", "x.obj", "--stats", "/dev/stdout", "-q", expect=0)
    check(proc.stdout.lstrip().startswith("{") and '"frames"' in proc.stdout, "--stats /dev/stdout printed no JSON")
    # A FIFO: its reader gets the whole OBJ, and it stays a FIFO.
    fifo = r.path("pipe.obj")
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()), daemon=True)
    reader.start()
    r.mesh(one, "--obj", fifo, "-q", expect=0)
    reader.join(60)
    check(stat.S_ISFIFO(os.stat(fifo).st_mode), "the FIFO was replaced")
    r.mesh(one, "--obj", "plain.obj", "-q", expect=0)
    check(got and got[0] == open(r.path("plain.obj"), "rb").read(), "the FIFO's reader did not get the OBJ")
    # A symbolic link: its target is replaced, the link kept; a dangling link creates its target.
    os.makedirs(r.path("real"))
    open(r.path("real", "t.obj"), "w").write("old")
    os.symlink("real/t.obj", r.path("link.obj"))
    os.symlink("real/new.obj", r.path("dangling.obj"))
    r.mesh(one, "--obj", "link.obj", "-q", expect=0)
    r.mesh(one, "--obj", "dangling.obj", "-q", expect=0)
    for link, target in (("link.obj", "t.obj"), ("dangling.obj", "new.obj")):
        check(os.path.islink(r.path(link)), f"{link} is no longer a symbolic link")
        check(filecmp.cmp(r.path("real", target), r.path("plain.obj"), shallow=False), f"{target} not written")
    check(not temporaries(r.path("real")) and not temporaries(r.work), "temporaries left")
    # A symlink loop: a clear error, exit 4.
    os.symlink("loop_b.obj", r.path("loop_a.obj"))
    os.symlink("loop_a.obj", r.path("loop_b.obj"))
    proc = r.mesh(one, "--obj", "loop_a.obj", "-q", expect=4)
    check("symbolic links" in proc.stderr, "a symlink loop should be named as such")
    # Caches too: aniso_convert into /dev/null and a FIFO (HDF5 builds the file in memory).
    r.cmd(r.a.convert, r.path(one), "/dev/null", "-q", expect=0)
    check(stat.S_ISCHR(os.stat("/dev/null").st_mode), "/dev/null is no longer a device")
    cache_fifo = r.path("pipe.h5part")
    os.mkfifo(cache_fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(cache_fifo, "rb").read()), daemon=True)
    reader.start()
    r.cmd(r.a.convert, r.path(one), cache_fifo, "-q", expect=0)
    reader.join(60)
    r.cmd(r.a.convert, r.path(one), "plain.h5part", "-q", expect=0)
    check(got and got[0] == open(r.path("plain.h5part"), "rb").read(), "the FIFO's reader did not get the cache")
    print("as root" if is_root else "not root: the device checks could not have been damaged anyway")
    del ref


def test_same_pid_tasks(r):
    """Two tasks with the same PID (each PID 1 in its own namespace) writing the same outputs with
    different --iso: both finish, each file is wholly one task's (never the other's bytes under a
    temporary it shared)."""
    if subprocess.run(["unshare", "--pid", "--fork", "true"], capture_output=True).returncode != 0:
        raise Skipped("unshare --pid is not permitted here")
    refs = {iso: reference_mesh(r, iso, f"ref{iso}") for iso in (0.3, 0.4)}
    for trial in range(3):
        out = f"dup{trial}"
        procs = [subprocess.Popen(["unshare", "--pid", "--fork", r.a.mesh, *r.mesh_args(out, iso)], cwd=r.work,
                                  stderr=subprocess.PIPE, text=True) for iso in refs]
        for p in procs:
            _, err = p.communicate(timeout=300)
            check(p.returncode == 0, f"trial {trial}: a task failed (exit {p.returncode}): {err[-800:]}")
        for name in mesh_names():
            got = r.path(out, name)
            check(any(filecmp.cmp(got, os.path.join(ref, name), shallow=False) for ref in refs.values()),
                  f"trial {trial}: {name} is neither task's output")
        check(not temporaries(r.path(out)), "temporaries left")


def test_stale_temporaries(r):
    """Temporaries of a dead task on this host are removed; a live task's and another host's kept."""
    ref = reference_mesh(r)
    import socket
    host = "".join(c if c.isalnum() or c == "-" else "-" for c in socket.gethostname())[:64]
    ns = "".join(c for c in os.readlink("/proc/self/ns/pid") if c.isdigit())
    dead = subprocess.Popen(["true"])
    dead.wait()
    live = subprocess.Popen(["sleep", "60"])
    out = r.path("stale")
    os.makedirs(out)
    names = {
        "dead": f".o.1.obj.tmp.{host}.{ns}.{dead.pid}.0123456789abcdef",
        "live": f".o.1.obj.tmp.{host}.{ns}.{live.pid}.0123456789abcdef",
        "other host": f".o.1.obj.tmp.elsewhere.{ns}.{dead.pid}.0123456789abcdef",
        "other namespace": f".o.1.obj.tmp.{host}.1.{dead.pid}.0123456789abcdef",
        "not ours": ".o.1.obj.tmp.notes",
    }
    old = time.time() - 3600
    for n in names.values():
        open(os.path.join(out, n), "w").write("partial")
        os.utime(os.path.join(out, n), (old, old))
    # Changed after the run started: written before it, but dated 30 s ahead, so the run's clean-up
    # always sees it (a file written while the run starts raced with a slow start under load).
    recent = f".o.2.obj.tmp.{host}.{ns}.{dead.pid}.fedcba9876543210"
    open(os.path.join(out, recent), "w").write("partial")
    ahead = time.time() + 30
    os.utime(os.path.join(out, recent), (ahead, ahead))
    try:
        proc = subprocess.Popen([r.a.mesh, *r.mesh_args("stale")], cwd=r.work, stderr=subprocess.PIPE, text=True)
        _, err = proc.communicate(timeout=300)
        check(proc.returncode == 0, f"exit {proc.returncode}: {err}")
    finally:
        live.kill()
    left = set(os.listdir(out))
    check(names["dead"] not in left, "the dead task's temporary was not removed")
    for what in ("live", "other host", "other namespace", "not ours"):
        check(names[what] in left, f"the temporary of a {what} task was removed")
    check(recent in left, "a temporary newer than the run was removed")
    del ref


def test_kill_and_rerun(r):
    """SIGKILL at random moments of a frame range, then --skip-existing: nothing cut, nothing lost."""
    ref = reference_mesh(r)
    for delay in (0.05, 0.2, 0.4, 0.8):
        out = r.path(f"kill{delay}")
        p = subprocess.Popen([r.a.mesh, *r.mesh_args(os.path.basename(out))], cwd=r.work)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
        if os.path.isdir(out):
            for n in temporaries(out):  # a killed task's temporaries: only ours, never final names
                check(n.startswith("."), f"{n}: a temporary that is not hidden")
            names = [n for n in os.listdir(out) if not n.startswith(".") and n != "stats.json"]
            for n in names:
                check(filecmp.cmp(os.path.join(out, n), os.path.join(ref, n), shallow=False), f"{n} is cut")
        time.sleep(1.1)  # the killed task's temporaries are then older than the rerun (whole seconds)
        r.mesh(*r.mesh_args(os.path.basename(out)), "--skip-existing", expect=0)
        check_complete_or_absent(out, ref, mesh_names())
        check(all(os.path.exists(os.path.join(out, n)) for n in mesh_names()), "frames missing after the rerun")


def test_farm_like(r):
    """A bad day on a farm, on one output folder: the disk fills (exit 4, never 0), two copies of
    the task with the same PID run at once, one is SIGKILLed mid-write, then the task is rerun
    with --skip-existing once there is room: every frame complete, byte-identical, nothing left."""
    if subprocess.run(["unshare", "--pid", "--fork", "true"], capture_output=True).returncode != 0:
        raise Skipped("unshare --pid is not permitted here")
    ref = reference_mesh(r)
    room = size_of(ref, [f"o.{f}.{k}" for f in (1, 2) for k in MESH_OUTPUTS]) + 2 * size_of(ref, ["stats.json"])
    with tmpfs(r.path("farm"), room + 4096) as out:
        rel = os.path.relpath(out, r.work)
        proc = r.mesh(*r.mesh_args(rel))
        check(proc.returncode == 4, f"full disk: exit {proc.returncode}, expected 4 (a silent success loses frames)")
        check_complete_or_absent(out, ref, mesh_names())
        subprocess.run(["mount", "-o", "remount,size=64m", out], check=True)  # the farm frees space
        twins = [subprocess.Popen(["unshare", "--pid", "--fork", r.a.mesh, *r.mesh_args(rel)], cwd=r.work,
                                  stderr=subprocess.DEVNULL) for _ in range(2)]
        time.sleep(0.3)
        # The killed twin's PID namespace: where the kill lands (mid-write or not) is timing, and
        # a kill mid-write leaves temporaries named with that namespace, which no task outside it
        # may remove; any other temporary left is a failure.
        killed_ns = namespace_of_child(twins[0].pid)
        twins[0].send_signal(signal.SIGKILL)  # unshare forwards nothing: kill the namespace's init
        subprocess.run(["pkill", "-KILL", "-P", str(twins[0].pid)], check=False)
        twins[0].wait()
        check(twins[1].wait(timeout=300) == 0, "the surviving twin failed")
        check_complete_or_absent(out, ref, [n for n in mesh_names()], killed_ns)
        time.sleep(1.1)  # the killed twin's temporaries are then older than the rerun
        r.mesh(*r.mesh_args(rel), "--skip-existing", expect=0)
        check_complete_or_absent(out, ref, mesh_names(), killed_ns)
        check(all(os.path.exists(os.path.join(out, n)) for n in mesh_names()), "frames missing after the rerun")


TESTS = {
    "farm-like": test_farm_like,
    "disk-full-mesh": test_disk_full_mesh,
    "disk-full-stats": test_disk_full_stats,
    "fsize-limit": test_fsize_limit,
    "disk-full-sph": test_disk_full_sph,
    "special-targets": test_special_targets,
    "same-pid-tasks": test_same_pid_tasks,
    "stale-temporaries": test_stale_temporaries,
    "kill-and-rerun": test_kill_and_rerun,
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name in ("mesh", "sph", "convert", "maker", "scene", "work"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("test", choices=sorted(TESTS))
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    try:
        TESTS[args.test](Run(args))
    except Skipped as e:
        print("SKIPPED:", e)
        return 0
    except Failure as e:
        print("FAILED:", e)
        return 1
    print("PASSED")
    return 0


if __name__ == "__main__":
    sys.exit(main())
