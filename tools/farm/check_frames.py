#!/usr/bin/env python3
"""Checks that every frame of a farm job was written: the last job of a submission.

  check_frames.py --frames 1-240 'mesh/fluid.$F4.vdb' ['mesh/fluid.$F4.obj' ...]

A frame counts as done when every pattern expands to an existing, non-empty file (outputs are
written atomically, so an existing file is complete). Prints one summary line per pattern and
the missing frames in a form that can be pasted into a resubmission (sbatch --array, local_mesh.py
--frames). Exit codes: 0 every frame present, 1 some frame missing, 2 bad command line.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import framespec  # noqa: E402


def missing_frames(pattern, frames):
    """Frames whose file for `pattern` is absent or empty."""
    out = []
    for f in frames:
        path = framespec.expand(pattern, f)
        try:
            if os.path.getsize(path) > 0:
                continue
        except OSError:
            pass
        out.append(f)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", required=True, help="frame list: 1-240, 1-240x2 (or 1-240:2), 1-10,20")
    ap.add_argument("patterns", nargs="+", metavar="PATTERN", help="output path with a frame token")
    args = ap.parse_args(argv)
    try:
        # Also the a-b:s step syntax of SLURM arrays and OpenJD ranges (same meaning as a-bxs).
        frames = framespec.parse_frames(args.frames.replace(":", "x"))
    except ValueError as e:
        ap.error(str(e))
    for p in args.patterns:
        if not framespec.has_pattern(p) and len(frames) > 1:
            ap.error(f"{p}: no frame token ($F4, ####, %04d) but {len(frames)} frames")

    all_missing = set()
    for p in args.patterns:
        miss = missing_frames(p, frames)
        all_missing.update(miss)
        status = "OK" if not miss else f"MISSING {len(miss)}: {framespec.compact(miss)}"
        print(f"check_frames: {p}: {len(frames) - len(miss)}/{len(frames)} frames present  {status}")
    if all_missing:
        print(f"check_frames: FAILED: {len(all_missing)} of {len(frames)} frames incomplete; "
              f"re-run them with --frames {framespec.compact(all_missing)}")
        return 1
    print(f"check_frames: all {len(frames)} frames present")
    return 0


if __name__ == "__main__":
    sys.exit(main())
