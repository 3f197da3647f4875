#!/usr/bin/env python3
"""Checks particle cache files against the H5Part layout rules ParaView and VisIt impose
(see docs/cache_format.md).

Usage: h5part_check.py FILE [FILE ...]
Exit status 0 when every file passes, 1 when any rule is broken (one line per problem), 2 on
usage errors or an unreadable file.
"""
import re
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    sys.exit(f"h5part_check: needs h5py and numpy ({e}); pip install h5py numpy")

STEP = re.compile(r"^Step#(\d+)$")

# vtkH5PartReader's names for each axis (VTK IO/H5part), compared ignoring case.
COORDINATE_NAMES = (("x", "coords_0", "coords0"), ("y", "coords_1", "coords1"), ("z", "coords_2", "coords2"))


def coordinate_names(step):
    """The coordinate datasets of a step by vtkH5PartReader's rule (src/cache/H5PartCache.cc the
    same): per axis the first dataset in name order whose lower-cased name is in
    COORDINATE_NAMES; None for an axis without one."""
    datasets = sorted(k for k in step if isinstance(step[k], h5py.Dataset))
    return [next((k for k in datasets if k.lower() in names), None) for names in COORDINATE_NAMES]


def check(path):
    """Returns the list of broken rules (empty when the file is fine)."""
    problems = []
    with h5py.File(path, "r") as f:
        steps = {}
        for name in f:
            if not name.startswith("Step#"):
                continue
            m = STEP.match(name)
            if not m:
                problems.append(f"{name}: bad step name (expected Step#<n>)")
            elif len(m.group(1)) > 1 and m.group(1).startswith("0"):
                problems.append(f"{name}: zero-padded step name (ParaView reads 0 points)")
            else:
                steps[int(m.group(1))] = name
        if not steps and not problems:
            problems.append("no Step#<n> groups")
        for k in range(len(steps)):
            if k not in steps:
                problems.append(f"Step#{k} missing: steps must be Step#0 .. Step#{len(steps) - 1}, contiguous")
                break
        for k in sorted(steps):
            g = f[steps[k]]
            where = steps[k]
            if not isinstance(g, h5py.Group):
                problems.append(f"{where}: not a group")
                continue
            if "TimeValue" not in g.attrs:
                problems.append(f"{where}: no TimeValue attribute (ParaView falls back to 0, 1, 2)")
            else:
                t = np.asarray(g.attrs["TimeValue"])
                if t.dtype != np.float64 or t.size != 1:
                    problems.append(f"{where}: TimeValue is {t.dtype} shape {t.shape}, must be one float64")
            for a in g.attrs:
                if a != "TimeValue" and a.lower().startswith("time"):
                    problems.append(f"{where}: attribute '{a}' starts with Time/time (VisIt takes it as a time)")
            coords = coordinate_names(g)
            missing = [axis[0] for axis, c in zip(COORDINATE_NAMES, coords) if c is None]
            if missing:
                problems.append(f"{where}: missing coordinate datasets {' '.join(missing)} "
                                "(x y z, coords_0..2 or coords0..2, in any case)")
                continue
            ds = [g[c] for c in coords]
            for d in ds:
                if d.ndim != 1:
                    problems.append(f"{where}/{d.name.split('/')[-1]}: shape {d.shape}, must be 1-D")
                if d.dtype not in (np.float32, np.float64):
                    problems.append(f"{where}/{d.name.split('/')[-1]}: type {d.dtype}, must be float32 or float64")
            if len({d.dtype for d in ds}) > 1:
                problems.append(f"{where}: x y z must have the same float type ({', '.join(str(d.dtype) for d in ds)})")
            if len({d.shape for d in ds}) > 1:
                problems.append(f"{where}: x y z must have the same length ({', '.join(str(d.shape) for d in ds)})")
    return problems


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    status = 0
    for path in argv[1:]:
        try:
            problems = check(path)
        except (OSError, KeyError) as e:
            print(f"{path}: cannot read: {e}", file=sys.stderr)
            return 2
        for p in problems:
            print(f"{path}: {p}")
        if problems:
            status = 1
        else:
            print(f"{path}: OK")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv))
