// The one rule from frame numbers to times that every cache writer uses (H5Part TimeValue).
#pragma once

#include <cstdint>

namespace aniso {

/// Time in seconds of frame `frame` at `fps` frames per second: (frame - 1) / fps, Houdini's
/// hou.frameToTime (frame 1 is at t = 0). aniso_sph, the H5Part writer's fallback, aniso_convert
/// and the Houdini export (houdini_examples/aniso_houdini/cache_io.py) all follow it.
inline double frameToTime(std::int64_t frame, double fps) { return static_cast<double>(frame - 1) / fps; }

}  // namespace aniso
