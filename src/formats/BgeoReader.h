// Classic Houdini BGEO V5 ("Bgeo" magic, big-endian), as written by partio, SPlisHSPlasH
// and Houdini's .bhclassic export. Gzip-compressed or plain; only points are read.
#pragma once

#include "core/ParticleFrame.h"

#include <string>

namespace aniso {

/// Reads the points of a classic BGEO V5 file (gzip or plain). P (homogeneous x y z w, w
/// dropped) becomes position (float32 in the file); point attributes v/velocity -> velocity,
/// id -> id, density/rho -> density, mass -> mass; other 1-component float and int attributes
/// go to `extra`; the rest (vectors, strings) is skipped. No radius is stored in BGEO:
/// particle_radius stays NaN. Throws InputError naming the file and the problem (not BGEO,
/// new-style JSON/binary bgeo, not version 5, truncated data, unsupported attribute type).
ParticleFrame readBgeo(const std::string& path);

}  // namespace aniso
