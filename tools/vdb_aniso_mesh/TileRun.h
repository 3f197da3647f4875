// The farm's tile runs of vdb_aniso_mesh: `--tiles NxMxK --tile I/N` writes tile I's partial,
// `--tiles NxMxK --merge` assembles the frame from every tile's partial (vdb/TilePartial.h,
// vdb/MergeTiles.h). Both take the frame's command line otherwise unchanged.
#pragma once

#include "Options.h"

#include "surface/SurfaceSettings.h"
#include "vdb/TilePartial.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace aniso::tool {

/// "I/N" of --tile: I, checked against --tiles (N must be their product, I in 0..N-1). Throws UsageError.
int parseTileIndex(const std::string& text, const std::array<int, 3>& tiles);

/// Refuses (UsageError) --merge or --tile without --tiles, both together, and --usd (not tiled yet).
void checkTileRun(const Options& options);

/// The output a frame's partials sit beside: its --vdb, else --obj, else --ply path.
std::string partialOutput(const std::string& vdb, const std::string& obj, const std::string& ply);

/// The partials of tiles 0..N-1 beside `output`.
std::vector<TilePartialPaths> tilePartials(const std::string& output, int count);

/// The settings hash of a tile run (vdb/TilePartial.h): the given and resolved settings (without
/// the memory limit, which may differ from node to node and does not change the output), the
/// tiles, what the outputs need built (level set, velocities, colour field), the input and the frame.
std::uint64_t tileRunHash(const Options& options, const ResolvedSettings& resolved, const std::string& input,
                          std::int64_t frame);

}  // namespace aniso::tool
