// --usd: one frame's USD stage (surface/UsdaWriter.h) from the surfacing result and what the
// frame loop wrote beside it.
#pragma once

#include "vdb/SurfacePipeline.h"

#include <optional>
#include <string>

namespace aniso::tool {

struct UsdOutput {
    std::string path;            ///< the .usda to write
    std::string vdbPath;         ///< the frame's .vdb; empty: none written, no volume
    std::optional<double> timeCode;  ///< the frame number, when known
    double framesPerSecond;      ///< the cache's fps; NaN when unknown
    double metersPerUnit;        ///< --usd-meters-per-unit
    char upAxis;                 ///< --usd-up-axis
};

/// Writes the mesh as a UsdGeomMesh and, with a .vdb, a UsdVolVolume whose fields are the grids
/// writeVdb(result, vdbPath, vdbOptions) wrote. Throws OutputError.
void writeFrameUsd(const SurfaceResult& result, const VdbWriteOptions& vdbOptions, const UsdOutput& out);

}  // namespace aniso::tool
