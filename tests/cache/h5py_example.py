# Writes a valid one-frame cache with h5py (the example of docs/cache_format.md).
import sys, h5py, numpy as np
path = sys.argv[1] if len(sys.argv) > 1 else "fluid.0012.h5part"
n = 1000
with h5py.File(path, "w") as f:
    f.attrs["particle_radius"] = 0.01              # world units (metres)
    f.attrs["scene"] = "dam_break"
    s = f.create_group("Step#0")                   # Step#0 .. Step#K-1, no zero padding
    s.attrs["TimeValue"] = np.float64((12 - 1) / 24)  # seconds, float64: (frame - 1) / fps
    s.attrs["frame"] = np.int64(12)                # not "time...": VisIt would take it as a time
    for a in "xyz":
        s[a] = np.random.rand(n).astype(np.float32)  # x y z: same type, same length
    s["id"] = np.arange(n, dtype=np.int64)
