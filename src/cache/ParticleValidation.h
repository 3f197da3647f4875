// Checks of a frame before any stage runs.
#pragma once

#include "core/ParticleFrame.h"

#include <cstddef>
#include <string>

namespace aniso {

/// Throws InputError (`<path>: frame <n>: <k> particles with non-finite positions, first at
/// index <i>`) when a position is NaN/Inf and `dropInvalid` is false; otherwise removes those
/// particles from every per-particle array and returns how many were dropped. Also throws
/// InputError when an optional array's length differs from the particle count.
std::size_t validateFrame(ParticleFrame& frame, const std::string& path, bool dropInvalid);

}  // namespace aniso
