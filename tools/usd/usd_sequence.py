#!/usr/bin/env python3
"""Assembles the per-frame USD stages of `vdb_aniso_mesh --usd` into one stage of the sequence.

    tools/usd/usd_sequence.py out/fluid.usda out/usd/fluid.*.usda [--fps 25]

Writes three layers beside OUT (each atomically: a temporary, then a rename):
  OUT                  the stage to open (Solaris, usdview, Katana): stage metadata
                       (timeCodesPerSecond = framesPerSecond = the cache's fps, start/endTimeCode
                       = the first and last frame, metersPerUnit, upAxis, defaultPrim), the
                       per-frame files as USD value clips of /Fluid/mesh (points, normals,
                       velocities, topology: one clip a frame, clip time = stage time = the
                       frame number), and for each volume field a time-sampled filePath, one
                       sample a frame, relative to OUT's folder
  OUT.topology.usda    the prims and attributes of the frames (UsdUtils.StitchClipsTopology)
  OUT.manifest.usda    the clips' time-varying attributes (UsdUtils.StitchClipsManifest)

The frames are ordered by their time code (the frame number vdb_aniso_mesh wrote as their
startTimeCode); files without one (written without a frame number) are refused. Needs Pixar's
usd-core (pip install usd-core). Exit codes: 0 written, 2 bad command line, 3 a frame file is
missing, unreadable or inconsistent, 4 an output cannot be written.
"""
import argparse
import os
import sys
import tempfile

try:
    from pxr import Sdf, Usd, UsdGeom, UsdUtils
except ImportError:  # pragma: no cover - depends on the machine
    sys.stderr.write("usd_sequence: needs Pixar's usd-core: python3 -m pip install usd-core\n")
    sys.exit(2)

MESH_PATH = Sdf.Path("/Fluid/mesh")
VOLUME_PATH = Sdf.Path("/Fluid/volume")


class InputProblem(Exception):
    pass


def asset_path(target, folder):
    """`target` relative to `folder`, anchored ("./x", "../x": never a USD search path)."""
    rel = os.path.relpath(os.path.abspath(target), os.path.abspath(folder)).replace(os.sep, "/")
    return rel if rel.startswith("../") else "./" + rel


def read_frames(paths):
    """[(time code, path, layer)] ordered by time code; checks fps, units and up axis agree."""
    frames = []
    for path in paths:
        if not os.path.isfile(path):
            raise InputProblem(f"{path}: no such file")
        layer = Sdf.Layer.FindOrOpen(path)
        if layer is None:
            raise InputProblem(f"{path}: not a USD layer")
        if not layer.HasStartTimeCode():
            raise InputProblem(f"{path}: has no startTimeCode (written without a frame number?)")
        frames.append((layer.startTimeCode, path, layer))
    frames.sort(key=lambda f: f[0])
    for (t0, p0, _), (t1, p1, _) in zip(frames, frames[1:]):
        if t0 == t1:
            raise InputProblem(f"{p0} and {p1}: the same time code {t0}")
    for key in ("timeCodesPerSecond", "metersPerUnit", "upAxis"):
        values = {str(layer.pseudoRoot.GetInfo(key)) for _, _, layer in frames if layer.pseudoRoot.HasInfo(key)}
        if len(values) > 1:
            raise InputProblem(f"the frames disagree on {key}: {sorted(values)}")
    return frames


def field_samples(frames, out_folder):
    """{field prim path: [(time, asset path relative to out_folder)]} of every frame's volume."""
    samples = {}
    for time, path, layer in frames:
        volume = layer.GetPrimAtPath(VOLUME_PATH)
        if volume is None:
            continue
        for field in volume.nameChildren:
            attr = field.attributes.get("filePath")
            if attr is None:
                continue
            value = layer.QueryTimeSample(attr.path, time) if layer.GetNumTimeSamplesForPath(attr.path) else attr.default
            if value is None:
                raise InputProblem(f"{path}: {attr.path} has no value")
            target = layer.ComputeAbsolutePath(value.path)
            samples.setdefault(field.path, []).append((time, asset_path(target, out_folder)))
    return samples


def stage_metadata(first):
    """The stage metadata the sequence takes from the frames (the first one; they agree)."""
    root = first.pseudoRoot
    return {key: root.GetInfo(key) for key in ("metersPerUnit", "upAxis") if root.HasInfo(key)}


def build_layers(frames, out, fps, scratch):
    """{file name: layer} of root, topology and manifest, asset paths relative to out's folder.
    UsdUtils saves the topology and manifest it stitches: they are made in `scratch`, a folder."""
    folder = os.path.dirname(os.path.abspath(out))
    base = os.path.basename(out)
    stem = base[:-5] if base.endswith(".usda") else base
    topology_name, manifest_name = f"{stem}.topology.usda", f"{stem}.manifest.usda"
    files = [os.path.abspath(p) for _, p, _ in frames]

    topology = Sdf.Layer.CreateNew(os.path.join(scratch, topology_name))
    UsdUtils.StitchClipsTopology(topology, files)
    manifest = Sdf.Layer.CreateNew(os.path.join(scratch, manifest_name))
    UsdUtils.StitchClipsManifest(manifest, topology, files, MESH_PATH)
    for key in ("startTimeCode", "endTimeCode", "timeCodesPerSecond", "framesPerSecond"):  # the root layer's
        topology.pseudoRoot.ClearInfo(key)

    root = Sdf.Layer.CreateNew(os.path.join(scratch, base))  # beside the topology, as OUT will be
    root.subLayerPaths.append("./" + topology_name)
    stage = Usd.Stage.Open(root)
    first, last = frames[0][0], frames[-1][0]
    stage.SetStartTimeCode(first)
    stage.SetEndTimeCode(last)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    for key, value in stage_metadata(frames[0][2]).items():
        stage.SetMetadata(key, value)
    root.defaultPrim = "Fluid"
    root.comment = ""
    root.documentation = f"usd_sequence: {len(frames)} frames {first:g}-{last:g} at {fps:g} fps"

    clips = Usd.ClipsAPI(stage.OverridePrim(MESH_PATH))
    clips.SetClipPrimPath(str(MESH_PATH))
    clips.SetClipAssetPaths([Sdf.AssetPath(asset_path(f, folder)) for f in files])
    clips.SetClipManifestAssetPath(Sdf.AssetPath("./" + manifest_name))
    clips.SetClipActive([(t, i) for i, (t, _, _) in enumerate(frames)])
    clips.SetClipTimes([(t, t) for t, _, _ in frames])

    for field_path, samples in field_samples(frames, folder).items():
        attr = stage.OverridePrim(field_path).CreateAttribute("filePath", Sdf.ValueTypeNames.Asset)
        for time, path in samples:
            attr.Set(Sdf.AssetPath(path), time)
    return {base: root, topology_name: topology, manifest_name: manifest}


def write_atomically(path, text):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".tmp.", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the sequence stage to write (.usda)")
    parser.add_argument("frames", nargs="+", help="per-frame .usda files of vdb_aniso_mesh --usd")
    parser.add_argument("--fps", type=float, help="frames per second (default: the frames' timeCodesPerSecond)")
    args = parser.parse_args(argv)
    if not args.out.endswith(".usda"):
        parser.error(f"{args.out}: the sequence stage must be a .usda file")
    if args.fps is not None and not args.fps > 0:
        parser.error(f"--fps {args.fps}: must be > 0")
    try:
        frames = read_frames(args.frames)
        fps = args.fps
        if fps is None:
            first = frames[0][2]
            if not first.pseudoRoot.HasInfo("timeCodesPerSecond"):
                raise InputProblem(f"{frames[0][1]}: no timeCodesPerSecond (the cache had no fps): give --fps")
            fps = first.timeCodesPerSecond
    except InputProblem as e:
        sys.stderr.write(f"usd_sequence: {e}\n")
        return 3
    folder = os.path.dirname(os.path.abspath(args.out))
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".usd_sequence.", dir=folder) as scratch:
            try:
                layers = build_layers(frames, args.out, fps, scratch)
            except InputProblem as e:
                sys.stderr.write(f"usd_sequence: {e}\n")
                return 3
            for name, layer in layers.items():
                write_atomically(os.path.join(folder, name), layer.ExportToString())
    except OSError as e:
        sys.stderr.write(f"usd_sequence: cannot write {e.filename or args.out}: {e.strerror}\n")
        return 4
    print(f"usd_sequence: {args.out}: {len(frames)} frames {frames[0][0]:g}-{frames[-1][0]:g} at {fps:g} fps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
