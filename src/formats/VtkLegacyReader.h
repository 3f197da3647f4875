// Legacy VTK (.vtk) particle files: ASCII or BINARY (big-endian), DATASET POLYDATA or
// UNSTRUCTURED_GRID, as written by SPlisHSPlasH, splashsurf and ParaView.
#pragma once

#include "core/ParticleFrame.h"

#include <string>

namespace aniso {

/// Reads POINTS (float or double, any numeric type) and, when present, POINT_DATA arrays
/// (SCALARS / VECTORS / FIELD arrays): velocity (`velocity`, `vel`, `v`; 3 components),
/// density (`density`, `rho`), mass (`mass`, `m`), ids (`id`, `ids`, integer types); other
/// 1-component point arrays go to `extra`. Cells, cell data, lookup tables, normals etc. are
/// skipped; a keyword it does not know ends the parse once POINTS were read. A dataset-level
/// FIELD array `TIME` sets time. No radius is stored: particle_radius stays NaN.
/// Throws InputError naming the file and the problem (fewer values than announced, bad
/// header, no POINTS, unsupported dataset type).
ParticleFrame readVtkLegacy(const std::string& path);

}  // namespace aniso
