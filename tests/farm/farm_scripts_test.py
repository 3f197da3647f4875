#!/usr/bin/env python3
"""Tests of tools/farm without a scheduler: framespec, check_frames.py, local_mesh.py (with the
real binaries, plus a fake mesher for the retry path) and the syntax of every farm script.

  farm_scripts_test.py --sim ANISO_SPH --mesher VDB_ANISO_MESH --work DIR [unittest options]
"""
import argparse
import glob
import os
import shutil
import signal
import subprocess
import sys
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
FARM = os.path.normpath(os.path.join(HERE, "..", "..", "tools", "farm"))
sys.path.insert(0, FARM)
import framespec  # noqa: E402

ARGS = None


def run(cmd, cwd):
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout


class FrameSpec(unittest.TestCase):
    def test_parse_like_vdb_aniso_mesh(self):
        self.assertEqual(framespec.parse_frames("12"), [12])
        self.assertEqual(framespec.parse_frames("1-9x4, 20,1"), [1, 5, 9, 20])
        self.assertEqual(framespec.parse_frames("-3--1"), [-3, -2, -1])
        for bad in ["", "1-", "5-1", "1-5x0", "a", "1,,2", "1:5"]:
            with self.assertRaises(ValueError, msg=bad):
                framespec.parse_frames(bad)

    def test_expand_tokens(self):
        e = framespec.expand
        self.assertEqual(e("f.$F4.h5part", 12), "f.0012.h5part")
        self.assertEqual(e("f.####.%03d.%d.$F", 7), "f.0007.007.7.7")
        self.assertEqual(e("f.$F4.vdb", -12), "f.-012.vdb")             # printf's %04d of -12
        for frame in (-12, -3, -1, -1234, -12345, 0, 7):
            for width in (1, 2, 3, 4, 5, 9):
                ref = "%0*d" % (width, frame)                          # C printf's rule
                self.assertEqual(e("p.%%0%dd.#%s" % (width, "#" * (width - 1)), frame), "p.%s.%s" % (ref, ref))
                self.assertEqual(e("p.$F%d" % width, frame), "p." + ref)
        self.assertEqual(e("$FPS.$F45.%4d.%0d", 3), "$FPS.$F45.%4d.%0d")   # not tokens
        self.assertFalse(framespec.has_pattern("fluid.h5part"))

    def test_compact_and_slurm_array(self):
        self.assertEqual(framespec.compact([7, 1, 2, 3, 9, 10]), "1-3,7,9-10")
        self.assertEqual(framespec.slurm_array(framespec.parse_frames("1-240x2")), "1-239:2")
        self.assertEqual(framespec.slurm_array([5, 9, 20, 21]), "5,9,20-21")
        self.assertEqual(framespec.slurm_array(framespec.parse_frames("1001-1240"), 1000), "1-240")
        with self.assertRaises(ValueError):
            framespec.slurm_array([5], 10)


def compiles(path):
    with open(path) as f:
        compile(f.read(), path, "exec")


class Scripts(unittest.TestCase):
    def test_syntax(self):
        for name in sorted(os.listdir(FARM)):
            path = os.path.join(FARM, name)
            if name.endswith(".sh"):
                self.assertEqual(run(["bash", "-n", path], FARM)[0], 0, name)
            elif name.endswith(".py"):
                compiles(path)
        for sub in ("deadline", "tractor"):
            for name in os.listdir(os.path.join(FARM, sub)):
                path = os.path.join(FARM, sub, name)
                if name.endswith(".sh"):
                    self.assertEqual(run(["bash", "-n", path], FARM)[0], 0, name)
                elif name.endswith(".py"):
                    compiles(path)


FAKE_SBATCH = r"""#!/usr/bin/env bash
# Records the call (arguments, then the script given on stdin) and prints the next job id.
n=$(( $(cat "$FAKE_DIR/count" 2> /dev/null || echo 0) + 1 )); echo $n > "$FAKE_DIR/count"
[ "$n" != "${FAKE_SBATCH_FAIL_AT:-0}" ] || { echo "sbatch: error: Batch job submission failed" >&2; exit 1; }
{ printf '%s\n' "$*"; cat; echo "=="; } >> "$FAKE_DIR/calls"
echo $(( 1000 + n ))
"""


class SlurmSubmitWithFakeSbatch(unittest.TestCase):
    """slurm_submit.sh's job graph and argument checks, with sbatch/scontrol/scancel stand-ins
    (the real cluster run is slurm_test.sh)."""

    def setUp(self):
        self.dir = os.path.join(ARGS.work, "fake_sbatch", self.id().split(".")[-1])
        shutil.rmtree(self.dir, ignore_errors=True)
        bin_dir = os.path.join(self.dir, "bin")
        os.makedirs(bin_dir)
        scripts = {"sbatch": FAKE_SBATCH,
                   "scontrol": "#!/bin/sh\necho 'MaxArraySize            = 1001'\n",
                   "scancel": '#!/bin/sh\necho "$*" >> "$FAKE_DIR/scancel"\n'}
        for name, text in scripts.items():
            with open(os.path.join(bin_dir, name), "w") as f:
                f.write(text)
            os.chmod(os.path.join(bin_dir, name), 0o755)
        self.env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ["PATH"], FAKE_DIR=self.dir,
                        ANISO_SPH=ARGS.sim, VDB_ANISO_MESH=ARGS.mesher)

    def submit(self, *args, **env):
        p = subprocess.run(["bash", os.path.join(FARM, "slurm_submit.sh"), *args], cwd=self.dir,
                           env=dict(self.env, **env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        calls = []
        if os.path.exists(os.path.join(self.dir, "calls")):
            with open(os.path.join(self.dir, "calls")) as f:
                calls = [c.strip() for c in f.read().split("==") if c.strip()]
        return p.returncode, p.stdout, calls

    def test_three_jobs_with_dependencies(self):
        rc, out, calls = self.submit("--scene", os.path.join(HERE, "tiny_scene.json"), "--cache", "c/f.$F4.h5part",
                                     "--frames", "1-240x2", "--max-running", "8", "--", "--vdb", "m/f.$F4.vdb")
        self.assertEqual(rc, 0, out)
        self.assertIn("jobs: 1001 1002 1003", out)
        self.assertEqual(len(calls), 3)
        sim, mesh, check = calls
        self.assertIn("--job-name f-sim", sim)
        self.assertIn(f"exec {ARGS.sim} ", sim)                        # absolute binary
        self.assertIn("--frames 1-240x2", sim)
        self.assertIn("--dependency afterok:1001", mesh)
        self.assertIn("--array 1-239:2%8", mesh)
        self.assertIn(f"VDB_ANISO_MESH={ARGS.mesher},FRAME_OFFSET=0", mesh)
        self.assertIn("slurm_mesh_array.sh c/f.$F4.h5part --vdb m/f.$F4.vdb", mesh)
        self.assertIn("--dependency afterany:1002", check)
        self.assertIn("check_frames.py --frames 1-240x2 m/f.\\$F4.vdb", check)   # printf %q
        self.assertTrue(os.path.isdir(os.path.join(self.dir, "logs")))

    def test_frame_offset_and_no_sim(self):
        rc, out, _ = self.submit("--no-sim", "--cache", "c.$F4.h5part", "--frames", "1001-1010", "--", "--obj", "o.$F4.obj")
        self.assertEqual(rc, 2, out)
        self.assertIn("use --frame-offset", out)
        rc, out, calls = self.submit("--no-sim", "--cache", "c.$F4.h5part", "--frames", "1001-1010",
                                     "--frame-offset", "1000", "--", "--obj", "o.$F4.obj")
        self.assertEqual(rc, 0, out)
        self.assertEqual(len(calls), 2)                                # mesh + check
        self.assertIn("--array 1-10 ", calls[0])
        self.assertIn("FRAME_OFFSET=1000", calls[0])
        self.assertNotIn("afterok", calls[0])

    def test_tiles_then_merge(self):
        """--tiles: tiles x frames in one array (id frame * 8 + I), a merge array afterok on it, the check after the merge."""
        rc, out, calls = self.submit("--no-sim", "--cache", "c.$F4.h5part", "--frames", "2-3", "--tiles", "2x2x2",
                                     "--", "--vdb", "v.$F4.vdb")
        self.assertEqual(rc, 0, out)
        self.assertIn("merge: 1002", out)
        self.assertEqual(len(calls), 3)                                # tiles, merge, check
        tiles, merge, check = calls
        self.assertIn("--array 16-31 ", tiles)
        self.assertIn("TILES_PER_FRAME=8", tiles)
        self.assertIn("--vdb v.$F4.vdb --tiles 2x2x2", tiles)
        self.assertIn("--array 2-3 ", merge)
        self.assertIn("--dependency afterok:1001", merge)
        self.assertIn("MERGE_TILES=1", merge)
        self.assertNotIn("TILES_PER_FRAME", merge)
        self.assertIn("--dependency afterany:1002", check)
        for bad in ("2x2", "1x1x1"):
            rc, out, _ = self.submit("--no-sim", "--cache", "c.$F4.h5part", "--frames", "1", "--tiles", bad,
                                     "--", "--vdb", "v.$F4.vdb")
            self.assertEqual(rc, 2, out)

    def test_refusals(self):
        base = ["--no-sim", "--cache", "c.$F4.h5part", "--frames", "1-5"]
        for args in (base, base + ["--", "--threads", "2"], base + ["--", "--vdb", "v.vdb", "--frame", "3"],
                     ["--no-sim", "--cache", "c", "--frames", "5-1", "--", "--vdb", "v.$F4.vdb"],
                     ["--scene", "missing.json", "--cache", "c", "--frames", "1", "--", "--vdb", "v"]):
            rc, out, calls = self.submit(*args)
            self.assertEqual(rc, 2, f"{args}: {out}")
            self.assertEqual(calls, [])
        rc, out, _ = self.submit("--no-sim", "--cache", "c.$F4.h5part", "--frames", "1-5", "--", "--vdb", "v.$F4.vdb",
                                 FAKE_SBATCH_FAIL_AT="2")
        self.assertEqual(rc, 1, out)
        self.assertIn("sbatch failed", out)
        with open(os.path.join(self.dir, "scancel")) as f:
            self.assertEqual(f.read().split(), ["1001"])                # the mesh job submitted before


class DeadlineAndTractor(unittest.TestCase):
    """Both schedulers are proprietary: the generators run in --dry-run mode, their output must equal
    the committed examples (so the examples stay what the scripts write), the .alf must parse."""
    SHOT = "/shows/demo/shot010"
    COMMON = ["--scene", SHOT + "/fx/fluid.json", "--cache", SHOT + "/cache/fluid.$F4.h5part",
              "--aniso-sph", "/opt/aniso/bin/aniso_sph", "--vdb-aniso-mesh", "/opt/aniso/bin/vdb_aniso_mesh",
              "--farm-tools", "/opt/aniso/tools/farm"]
    MESH = ["--", "--vdb", SHOT + "/mesh/fluid.$F4.vdb", "--obj", SHOT + "/mesh/fluid.$F4.obj"]

    def test_deadline_job_files_match_example(self):
        out = os.path.join(ARGS.work, "deadline")
        shutil.rmtree(out, ignore_errors=True)
        rc, log = run([sys.executable, os.path.join(FARM, "deadline", "submit_deadline.py"), *self.COMMON,
                       "--frames", "1-240", "--pool", "fx", "--group", "linux_16c", "--batch", "shot010_fluid",
                       "--workdir", self.SHOT, "--python", "/usr/bin/python3", "--out-dir", out, "--dry-run",
                       *self.MESH, "--voxel-size", "0.5r"], FARM)
        self.assertEqual(rc, 0, log)
        example = os.path.join(FARM, "deadline", "example")
        self.assertEqual(sorted(os.listdir(out)), sorted(os.listdir(example)))
        for name in os.listdir(out):
            with open(os.path.join(out, name)) as a, open(os.path.join(example, name)) as b:
                self.assertEqual(a.read(), b.read(), name)

    def test_tractor_job_matches_example_and_parses(self):
        alf = os.path.join(ARGS.work, "shot010_fluid.alf")
        rc, log = run([sys.executable, os.path.join(FARM, "tractor", "tractor_mesh_job.py"), *self.COMMON,
                       "--frames", "1-5", "--title", "shot010_fluid", "--service", "linux16", "-o", alf,
                       "--dry-run", *self.MESH], FARM)
        self.assertEqual(rc, 0, log)
        with open(alf) as a, open(os.path.join(FARM, "tractor", "example", "shot010_fluid.alf")) as b:
            self.assertEqual(a.read(), b.read())
        if not shutil.which("tclsh"):
            self.skipTest("tclsh not installed: .alf syntax not checked")
        rc, out = run(["tclsh", os.path.join(HERE, "alf_check.tcl"), alf], HERE)
        self.assertEqual(rc, 0, out)
        cmds = [line[4:].split("\x1f") for line in out.splitlines() if line.startswith("CMD ")]
        self.assertEqual(len(cmds), 7)                                  # sim, 5 frames, check
        self.assertEqual(cmds[3], ["/opt/aniso/bin/vdb_aniso_mesh", self.SHOT + "/cache/fluid.$F4.h5part",
                                   *self.MESH[1:], "--progress-format", "tractor", "--frame", "3"])
        self.assertEqual(cmds[-1][1:4], ["/opt/aniso/tools/farm/check_frames.py", "--frames", "1-5"])


class WithCache(unittest.TestCase):
    """A 5-frame cache simulated once in WORK/shot."""

    @classmethod
    def setUpClass(cls):
        cls.shot = os.path.join(ARGS.work, "shot")
        shutil.rmtree(cls.shot, ignore_errors=True)
        os.makedirs(os.path.join(cls.shot, "cache"))
        rc, out = run([ARGS.sim, os.path.join(HERE, "tiny_scene.json"), "--out", "cache/tiny.$F4.h5part",
                       "--frames", "1-5", "--threads", "1", "-q"], cls.shot)
        assert rc == 0, out

    def local_mesh(self, *args, mesher=None, logs="logs"):
        cmd = [sys.executable, os.path.join(FARM, "local_mesh.py"), "--mesher", mesher or ARGS.mesher,
               "--logs", logs, *args]
        return run(cmd, self.shot)

    def test_1_local_mesh_all_frames(self):
        rc, out = self.local_mesh("--frames", "1-5", "-j", "2", "--", "cache/tiny.$F4.h5part",
                                  "--vdb", "mesh/tiny.$F4.vdb", "--obj", "mesh/tiny.$F4.obj")
        self.assertEqual(rc, 0, out)
        self.assertIn("5/5 frames done, 0 failed, 0 retried", out)
        rc, out = run([sys.executable, os.path.join(FARM, "check_frames.py"), "--frames", "1-5",
                       "mesh/tiny.$F4.vdb", "mesh/tiny.$F4.obj"], self.shot)
        self.assertEqual(rc, 0, out)
        self.assertIn("all 5 frames present", out)

    def test_2_failed_frame_retried_once(self):
        rc, out = self.local_mesh("--frames", "4-6", "-j", "3", "--", "cache/tiny.$F4.h5part",
                                  "--obj", "bad/tiny.$F4.obj", logs="logs_bad")
        self.assertEqual(rc, 3, out)                       # the mesher's "input missing" code
        self.assertIn("2/3 frames done, 1 failed, 1 retried", out)
        self.assertIn("re-run the failed frames with --frames 6", out)
        with open(os.path.join(self.shot, "logs_bad", "mesh.0006.log")) as f:
            log = f.read()
        self.assertIn("# attempt 2: exit 3", log)
        rc, out = run([sys.executable, os.path.join(FARM, "check_frames.py"), "--frames", "4-6:1",
                       "bad/tiny.$F4.obj"], self.shot)
        self.assertEqual(rc, 1, out)
        self.assertIn("MISSING 1: 6", out)

    def test_3_retry_succeeds_and_usage_errors_are_not_retried(self):
        fake = os.path.join(self.shot, "flaky_mesher.sh")   # fails with 4 once per frame, then works
        with open(fake, "w") as f:
            f.write('#!/usr/bin/env bash\nwhile [ "$1" != --frame ]; do shift; done\n'
                    '[ -e "seen.$2" ] && exit 0\ntouch "seen.$2"; exit 4\n')
        os.chmod(fake, 0o755)
        rc, out = self.local_mesh("--frames", "1-3", "--", "in.$F4", "--obj", "o.$F4.obj", mesher=fake,
                                  logs="logs_flaky")
        self.assertEqual(rc, 0, out)
        self.assertIn("3/3 frames done, 0 failed, 3 retried", out)
        rc, out = self.local_mesh("--frames", "1-2", "--", "cache/tiny.$F4.h5part", "--obj", "x.$F4.obj",
                                  "--voxel-size", "-1", logs="logs_usage")
        self.assertEqual(rc, 2, out)
        self.assertIn("0 retried", out)
        rc, out = self.local_mesh("--frames", "1", "--", "cache/tiny.$F4.h5part", "--frame", "1")
        self.assertEqual(rc, 2, out)

    def test_4_ctrl_c_stops_everything(self):
        slow = os.path.join(self.shot, "slow_mesher.sh")     # like the mesher: SIGINT -> exit 5
        with open(slow, "w") as f:
            # The background sleep ignores SIGINT (non-interactive shell): the trap ends it, so it
            # cannot hold the log open after the "mesher" has exited.
            # It says it is ready (its trap set) with a file named after its process id.
            f.write("#!/usr/bin/env bash\ntrap 'kill $! 2>/dev/null; exit 5' INT\ntouch \"ready.$$\"\n"
                    "sleep 30 & wait\n")
        os.chmod(slow, 0o755)
        cmd = [sys.executable, os.path.join(FARM, "local_mesh.py"), "--mesher", slow, "--logs", "logs_int",
               "--frames", "1-6", "-j", "2", "--", "in.$F4", "--obj", "o.$F4.obj"]
        for r in glob.glob(os.path.join(self.shot, "ready.*")):
            os.remove(r)
        p = subprocess.Popen(cmd, cwd=self.shot, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True)
        # Both frames of -j 2 running, their traps set (a loaded machine can take seconds).
        ready = os.path.join(self.shot, "ready.*")
        for _ in range(600):
            if len(glob.glob(ready)) >= 2:
                break
            time.sleep(0.05)
        self.assertGreaterEqual(len(glob.glob(ready)), 2, "the slow mesher did not start twice in 30 s")
        os.killpg(p.pid, signal.SIGINT)                      # Ctrl-C: the whole process group
        out, _ = p.communicate(timeout=20)
        self.assertEqual(p.returncode, 5, out)
        self.assertIn("interrupted; not done: --frames 1-6", out)
        self.assertIn("frame 1 FAILED: exit 5 (interrupted)", out)
        self.assertFalse(os.path.exists(os.path.join(self.shot, "logs_int", "mesh.0003.log")))   # not started


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--mesher", required=True)
    ap.add_argument("--work", required=True)
    ARGS, rest = ap.parse_known_args()
    ARGS.sim, ARGS.mesher, ARGS.work = (os.path.abspath(p) for p in (ARGS.sim, ARGS.mesher, ARGS.work))
    os.makedirs(ARGS.work, exist_ok=True)
    unittest.main(argv=[sys.argv[0], *rest], verbosity=2)
