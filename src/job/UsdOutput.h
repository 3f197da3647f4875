// One frame's USD layer (io/UsdaWriter.h) from the surfacing result and the .vdb written beside
// it (job/MeshFrame.h writes it for a job's usdPath).
#pragma once

#include "vdb/SurfacePipeline.h"

#include <optional>
#include <string>

namespace aniso {

struct UsdOutput {
    std::string path;            ///< the .usda to write
    std::string vdbPath;         ///< the frame's .vdb; empty: none written, no volume
    std::optional<double> timeCode;  ///< the frame number, when known
    double framesPerSecond = 0;  ///< the cache's fps; NaN when unknown
    double metersPerUnit = 1;    ///< the stage's metersPerUnit
    char upAxis = 'Y';           ///< the stage's upAxis, 'Y' or 'Z'
    std::string doc;             ///< the layer's doc string (the program and its version)
};

/// Writes the mesh as a UsdGeomMesh and, with a .vdb, a UsdVolVolume whose fields are the grids
/// writeVdb(result, vdbPath, vdbOptions) wrote. Throws OutputError.
void writeFrameUsd(const SurfaceResult& result, const VdbWriteOptions& vdbOptions, const UsdOutput& out);

}  // namespace aniso
