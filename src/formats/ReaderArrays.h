// Helpers shared by the foreign-format readers for filling a ParticleFrame's arrays.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace aniso::formats_internal {

/// False for the names the H5Part writer keeps for its fixed arrays (x y z, id, velocity_0..2,
/// density, mass, coords_0..2) and for names HDF5 cannot hold: an `extra` array may not use them.
bool extraNameAllowed(const std::string& name);

/// Ids that arrive as doubles: only exact integers in int64 range are ids. Fills `out` and
/// returns true, or clears it and returns false.
bool idsFromDoubles(const std::vector<double>& values, std::vector<std::int64_t>& out);

}  // namespace aniso::formats_internal
