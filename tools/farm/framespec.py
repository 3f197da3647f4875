"""Frame lists and frame patterns, exactly as vdb_aniso_mesh reads them (src/cache/FramePattern.cc).

Shared by the farm scripts in this folder (standard library only, Python >= 3.8):
  parse_frames("1-10x2,20")      -> [1, 3, 5, 7, 9, 20]
  expand("mesh/fluid.$F4.vdb", 12) -> "mesh/fluid.0012.vdb"   ($F, $F2..$F9, ####, %d, %04d)
  compact([1, 2, 3, 7])          -> "1-3,7"                    (for messages and resubmission)
"""
import re

# $F / $F1..$F9 not followed by an identifier character ($FPS, $FSTART stay literal),
# a run of '#', or %d / %0Nd (N: 1 or 2 digits).
_TOKEN = re.compile(r"\$F([1-9])?(?![A-Za-z0-9_])|(#+)|%(?:0(\d{1,2}))?d")


def _width(m):
    if m.group(2):
        return len(m.group(2))
    return int(m.group(1) or m.group(3) or 1)


def has_pattern(path):
    return _TOKEN.search(path) is not None


def expand(pattern, frame):
    """Replaces every frame token by the frame, zero-padded as printf's %0Nd pads it: the width
    counts the sign, so -12 in a 4-wide token is -012."""
    return _TOKEN.sub(lambda m: "%0*d" % (_width(m), frame), pattern)


def parse_frames(text):
    """'12', '1-240', '1-240x2', '1-10,20,30-40' -> list of ints (in order, no duplicates)."""
    frames, seen = [], set()
    if not text.strip():
        raise ValueError(f"bad frame range '{text}': empty")
    for item in (s.strip() for s in text.split(",")):
        m = re.fullmatch(r"([-+]?\d+)(?:-([-+]?\d+)(?:x(\d+))?)?", item)
        if not m:
            raise ValueError(f"bad frame range '{text}': '{item}' (expected e.g. 12, 1-240, 1-240x2, 1-10,20)")
        first = int(m.group(1))
        last = int(m.group(2)) if m.group(2) is not None else first
        step = int(m.group(3)) if m.group(3) is not None else 1
        if step < 1 or last < first:
            raise ValueError(f"bad frame range '{text}': step < 1 or end before start in '{item}'")
        if (last - first) // step + 1 + len(frames) > 10_000_000:
            raise ValueError(f"bad frame range '{text}': more than 10000000 frames")
        for f in range(first, last + 1, step):
            if f not in seen:
                seen.add(f)
                frames.append(f)
    return frames


def compact(frames):
    """Sorted list of ints -> '1-3,7,9-10' (runs of consecutive frames)."""
    out, frames = [], sorted(set(frames))
    i = 0
    while i < len(frames):
        j = i
        while j + 1 < len(frames) and frames[j + 1] == frames[j] + 1:
            j += 1
        out.append(str(frames[i]) if i == j else f"{frames[i]}-{frames[j]}")
        i = j + 1
    return ",".join(out)


def slurm_array(frames, offset=0):
    """Frames -> a SLURM --array spec of task ids (frame - offset): '1-240', '1-239:2', '5,9'."""
    ids = sorted({f - offset for f in frames})
    if ids and ids[0] < 0:
        raise ValueError(f"frame {ids[0] + offset} - offset {offset} is negative: SLURM task ids are >= 0")
    out, i = [], 0
    while i < len(ids):
        step = ids[i + 1] - ids[i] if i + 1 < len(ids) else 1
        j = i
        while j + 1 < len(ids) and ids[j + 1] - ids[j] == step:
            j += 1
        if j - i >= 2 or (j > i and step == 1):   # a run: a-b or a-b:s (3+ frames when stepped)
            out.append(f"{ids[i]}-{ids[j]}" + (f":{step}" if step > 1 else ""))
            i = j + 1
        else:
            out.append(str(ids[i]))
            i += 1
    return ",".join(out)
