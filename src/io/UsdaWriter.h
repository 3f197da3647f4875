// Writing a frame as a USD stage in the .usda text format: a UsdGeomMesh of the triangle mesh
// and, when the frame's grids went to a .vdb, a UsdVolVolume whose UsdVolOpenVDBAsset fields
// name that file. Plain text written by this file, not by the USD library (no USD C++ package
// on Debian 12; the Python tests read every file with Pixar's usd-core and its compliance
// checker). Layout of a file (prim paths):
//
//   /Fluid                    Xform, the defaultPrim
//   /Fluid/mesh               Mesh: points (float3, relative to xformOp:translate = the mesh's
//                             local origin, world units), normals (vertex interpolation),
//                             faceVertexCounts/Indices (triangles, counter-clockwise seen from
//                             outside: orientation rightHanded), velocities (world units per
//                             second, when the particles had velocities), extent,
//                             subdivisionScheme "none"
//   /Fluid/volume             Volume, rel field:NAME -> /Fluid/volume/NAME
//   /Fluid/volume/NAME        OpenVDBAsset: filePath (the .vdb), fieldName (its grid), ...
//
// With a time code (a numbered frame) every varying value is one time sample at it, so the
// per-frame files work as USD value clips (tools/usd/usd_sequence.py assembles them); without,
// they are default values.
#pragma once

#include "surface/Mesh.h"

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace aniso {

/// One grid of the frame's .vdb as a UsdVolOpenVDBAsset field.
struct UsdVolumeField {
    std::string name;        ///< the grid's name in the .vdb (fieldName), also the prim's: "surface"
    std::string dataType;    ///< fieldDataType token: "float", "float3", ...
    std::string fieldClass;  ///< fieldClass token: "levelSet", "fogVolume"; empty: not authored
    std::string roleHint;    ///< vectorDataRoleHint token ("Vector"); empty: not authored
};

struct UsdFrameOptions {
    double metersPerUnit = 1;  ///< stage metadata: metres per world unit
    char upAxis = 'Y';         ///< stage metadata: 'Y' or 'Z'
    /// The frame number: values are time samples at it, start/endTimeCode = it. None: defaults.
    std::optional<double> timeCode;
    /// timeCodesPerSecond and framesPerSecond (the cache's fps); NaN: not authored (USD's 24).
    double framesPerSecond = std::numeric_limits<double>::quiet_NaN();
    /// The .vdb as an asset path (usdAssetPath); empty: no volume.
    std::string vdbAssetPath;
    std::vector<UsdVolumeField> fields;
    std::string doc;  ///< the layer's doc string (creator, frame); may be empty
};

/// Writes the stage to `path` atomically (AtomicFile). Throws OutputError naming the file
/// (disk full, ...); UsageError for an up axis other than Y or Z, metersPerUnit <= 0, or an
/// asset path USD cannot quote (containing "@@@").
void writeUsda(const TriangleMesh& mesh, const std::string& path, const UsdFrameOptions& options);

/// `target` as an asset path in a layer written to `layerPath`: relative to the layer's folder
/// ("./x.vdb", "../mesh/x.vdb": anchored, never a search path) when both are regular paths, else
/// absolute (a layer written to /dev/stdout, a target on another root).
std::string usdAssetPath(const std::string& layerPath, const std::string& target);

/// Whether `path` holds a whole .usda file as writeUsda leaves it (its first line and its last).
bool completeUsda(const std::string& path);

}  // namespace aniso
