// The merge of a frame's tile partials (vdb/TilePartial.h): the frame as reconstructSurfaceTiled
// computes it in one process, from the files the farm's tile tasks wrote.
#pragma once

#include "core/StageTimer.h"
#include "vdb/SurfacePipeline.h"
#include "vdb/TilePartial.h"

#include <cstdint>
#include <string>
#include <vector>

namespace aniso {

/// Reads the partials of tiles 0 .. partials.size() - 1 (partials[i] the files of tile i) and
/// assembles them: the grids' leaves and tiles of every box into one grid each, the level set
/// flood-filled and pruned, the mesh pieces welded in tile order by their unsmoothed vertices and
/// moved to world units. The result is reconstructSurfaceTiled's (vdb/TiledSurface.h) for the
/// same frame, settings and tiles: grids byte for byte, the mesh's vertices and triangles in the
/// same order (vertex velocities to float rounding, see TilePartial.h), so writeVdb/writeObj
/// write the untiled frame's files. Throws InputError naming `frame` and the file when a
/// partial is missing, damaged, of another tile count or index, or of other settings (its hash
/// is not `settingsHash`). Reads every header before any grid: a missing tile fails at once.
SurfaceResult mergeTilePartials(const std::vector<TilePartialPaths>& partials, std::uint64_t settingsHash,
                                const std::string& frame, StageTimer& timer);

}  // namespace aniso
