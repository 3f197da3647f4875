// The `density` grid of the .vdb: the colour field as a fog volume in [0, 1], as renderers and
// Houdini's volume tools expect (a fog volume's 1 is "full").
#pragma once

#include <openvdb/openvdb.h>

namespace aniso {

/// density = clamp(phi / (2 c), 0, 1) of the colour field phi and the iso value c: monotone in
/// phi, 0 where no kernel reaches, exactly 0.5 on the surface (phi = c), linear (phi recovered as
/// 2 c density) up to phi = 2 c, 1 deeper inside. A new grid named "density", GRID_FOG_VOLUME,
/// background 0, with the same topology (active voxels and tiles) and transform as `colourField`,
/// and the metadata aniso_density_mapping = "clamp(phi / (2 * aniso_iso), 0, 1)".
/// Throws std::invalid_argument unless 0 < c < 1.
openvdb::FloatGrid::Ptr densityFog(const openvdb::FloatGrid& colourField, double isoValue);

}  // namespace aniso
