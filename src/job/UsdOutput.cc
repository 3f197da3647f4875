#include "job/UsdOutput.h"

#include "io/UsdaWriter.h"

namespace aniso {

namespace {

/// A .vdb grid as a UsdVolOpenVDBAsset field: OpenVDB's type and class names as UsdVol's tokens.
UsdVolumeField usdField(const VdbGridInfo& grid) {
    UsdVolumeField f;
    f.name = grid.name;
    f.dataType = grid.valueType == "vec3s" ? "float3" : "float";
    f.fieldClass = grid.gridClass == "level set" ? "levelSet" : grid.gridClass == "fog volume" ? "fogVolume" : "";
    if (grid.valueType == "vec3s") f.roleHint = "Vector";
    return f;
}

}  // namespace

void writeFrameUsd(const SurfaceResult& result, const VdbWriteOptions& vdbOptions, const UsdOutput& out) {
    UsdFrameOptions o;
    o.metersPerUnit = out.metersPerUnit;
    o.upAxis = out.upAxis;
    o.timeCode = out.timeCode;
    o.framesPerSecond = out.framesPerSecond;
    o.doc = out.doc;
    if (out.timeCode) o.doc += (o.doc.empty() ? "frame " : ": frame ") + std::to_string(std::int64_t(*out.timeCode));
    if (!out.vdbPath.empty()) {
        o.vdbAssetPath = usdAssetPath(out.path, out.vdbPath);
        for (const VdbGridInfo& grid : vdbGrids(result, vdbOptions)) o.fields.push_back(usdField(grid));
    }
    writeUsda(result.mesh, out.path, o);
}

}  // namespace aniso
