#!/usr/bin/env python3
"""vdb_preview: render the `surface` level set of a frame range of .vdb files to PNG images with
OpenVDB's vdb_render (Debian libopenvdb-tools), plus a contact sheet of all frames.

One camera serves every frame (fitted to the union of the frames' bounding boxes), so a
sequence plays back without camera jitter.

  vdb_preview.py 'mesh/fluid.$F4.vdb' --frames 1-48x4 --out previews/ [--res 640x360]

Exit codes: 0 ok, 2 usage, 3 a .vdb is missing or has no `surface` grid, 4 rendering failed.
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys


def expand(pattern, frame):
    """The frame tokens of vdb_aniso_mesh: $F, $F2..$F9, runs of '#', %d / %0Nd."""
    pattern = re.sub(r"\$F(\d?)", lambda m: f"{frame:0{int(m.group(1) or 0)}d}", pattern)
    pattern = re.sub(r"#+", lambda m: f"{frame:0{len(m.group(0))}d}", pattern)
    return re.sub(r"%(0?\d*)d", lambda m: f"{frame:{m.group(1) or ''}d}", pattern)


def parse_frames(text):
    frames = []
    for part in text.split(","):
        m = re.fullmatch(r"(-?\d+)(?:-(-?\d+)(?:x(\d+))?)?", part.strip())
        if not m:
            raise ValueError(f"bad frame range {text!r}")
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) else a
        step = int(m.group(3) or 1)
        frames += [f for f in range(a, b + 1, step) if f not in frames]
    return frames


def surface_bbox(path):
    """World-space bounding box of the active voxels of the `surface` grid, via vdb_print -l."""
    out = subprocess.run(["vdb_print", "-l", path], capture_output=True, text=True)
    if out.returncode != 0:
        raise OSError(f"{path}: vdb_print failed: {out.stderr.strip()}")
    block = out.stdout.split("Name: surface", 1)
    if len(block) < 2:
        raise LookupError(f"{path}: no grid named 'surface'")
    block = block[1].split("\nName: ", 1)[0]
    voxel = float(re.search(r"voxel size: ([-0-9.eE+]+)", block).group(1))
    m = re.search(r"Bounding box of active voxels: \[(-?\d+), (-?\d+), (-?\d+)\] -> \[(-?\d+), (-?\d+), (-?\d+)\]", block)
    if not m:
        return None  # empty surface
    c = [int(v) * voxel for v in m.groups()]
    return c[:3], c[3:]


def camera(lo, hi, fov_deg=44.8, aspect=16 / 9):
    """A 3/4 view from the front, right and above, fitting the box."""
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    radius = 0.5 * math.dist(lo, hi)
    direction = [0.55, 0.45, 0.70]  # +x right, +y up, +z towards the viewer
    norm = math.sqrt(sum(d * d for d in direction))
    fov = math.radians(fov_deg) * min(1.0, aspect)
    dist = 1.05 * radius / math.sin(fov / 2)
    eye = [c + dist * d / norm for c, d in zip(centre, direction)]
    return eye, centre


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("pattern", help="a .vdb file or a frame pattern ($F4, ####, %%04d)")
    p.add_argument("--frames", default=None, help="frames, e.g. 1-240x10 (default: the file alone)")
    p.add_argument("--out", default="previews", help="output folder (default: previews)")
    p.add_argument("--res", default="640x360", help="image size WxH in pixels (default: 640x360)")
    p.add_argument("--samples", type=int, default=2, help="rays per pixel (default: 2)")
    p.add_argument("--columns", type=int, default=4, help="contact sheet columns (default: 4)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    a = p.parse_args(argv)
    if shutil.which("vdb_render") is None or shutil.which("vdb_print") is None:
        print("vdb_preview: error: vdb_render/vdb_print not found (apt-get install libopenvdb-tools)", file=sys.stderr)
        return 2
    try:
        frames = parse_frames(a.frames) if a.frames else [None]
        w, h = (int(v) for v in a.res.lower().split("x"))
    except ValueError as e:
        print(f"vdb_preview: error: {e}", file=sys.stderr)
        return 2
    paths = [(f, a.pattern if f is None else expand(a.pattern, f)) for f in frames]
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    try:
        for _, path in paths:
            if not os.path.isfile(path):
                raise FileNotFoundError(f"{path}: no such file")
            box = surface_bbox(path)
            if box:
                lo = [min(x, y) for x, y in zip(lo, box[0])]
                hi = [max(x, y) for x, y in zip(hi, box[1])]
    except (OSError, LookupError) as e:
        print(f"vdb_preview: error: {e}", file=sys.stderr)
        return 3
    if not math.isfinite(lo[0]):
        print("vdb_preview: error: every surface is empty", file=sys.stderr)
        return 3
    eye, target = camera(lo, hi, aspect=w / h)
    os.makedirs(a.out, exist_ok=True)
    images = []
    for k, (f, path) in enumerate(paths):
        name = os.path.splitext(os.path.basename(path))[0] + ".png"
        image = os.path.join(a.out, name)
        tmp = os.path.join(a.out, ".tmp." + name)
        cmd = ["vdb_render", path, tmp, "-name", "surface", "-res", f"{w}x{h}", "-shader", "diffuse",
               "-samples", str(a.samples), "-translate", ",".join(f"{v:.6g}" for v in eye),
               "-lookat", ",".join(f"{v:.6g}" for v in target), "-up", "0,1,0"]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0 or not os.path.isfile(tmp):
            print(f"vdb_preview: error: {path}: vdb_render failed: {run.stderr.strip()}", file=sys.stderr)
            return 4
        os.replace(tmp, image)
        images.append((f, image))
        if not a.quiet:
            print(f"vdb_preview: [{k + 1}/{len(paths)}] {image}", file=sys.stderr)
    sheet = contact_sheet(images, a.out, a.columns)
    if not a.quiet:
        print(f"vdb_preview: contact sheet {sheet}", file=sys.stderr)
    return 0


def contact_sheet(images, folder, columns):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    rows = math.ceil(len(images) / columns)
    cols = min(columns, len(images))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 1.9 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (f, path) in zip(axes.flat, images):
        ax.imshow(mpimg.imread(path))
        ax.set_title(f"frame {f}" if f is not None else os.path.basename(path), fontsize=8)
    fig.tight_layout()
    out = os.path.join(folder, "contact_sheet.png")
    tmp = os.path.join(folder, ".tmp.contact_sheet.png")
    fig.savefig(tmp, dpi=80, facecolor="black")
    plt.close(fig)
    os.replace(tmp, out)
    return out


if __name__ == "__main__":
    sys.exit(main())
