// Test support: .vdb files holding an OpenVDB PointDataGrid, written with OpenVDB's own
// points::createPointDataGrid and appendAttribute/populateAttribute (as Houdini's VDB from
// Particles and OpenVDB's tools write them). No OpenVDB header here: the tests that use it
// compile without OpenVDB.
#pragma once

#include "core/ParticleFrame.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace aniso::test {

struct VdbPointsSample {
    std::vector<Vec3d> position;   ///< world units
    std::vector<Vec3f> velocity;   ///< attribute v when not empty
    std::vector<std::int64_t> id;  ///< attribute id when not empty
    std::vector<double> pscale;    ///< attribute pscale when not empty
    double voxelSize = 0.05;       ///< world units; the transform is linear with this voxel size
    Vec3d translation{0, 0, 0};    ///< the transform's translation (world units)
    /// v as vec3d, pscale as double, id as int64; else vec3s, float, int32.
    bool doubleAttributes = false;
    /// P stored with FixedPointCodec<false> (16-bit voxel offsets, one of the position
    /// compressions of Houdini's Convert VDB Points SOP); else NullCodec (32-bit float offsets).
    bool fixedPointPositions = false;
    std::string gridName = "points";
    std::optional<std::int64_t> frameMetadata;  ///< grid metadata "frame" (int64)
    std::optional<double> fpsMetadata;          ///< grid metadata "fps" (double)
    int nanPositions = 0;        ///< the first K points in tree order get a NaN P (NullCodec only)
    bool renamePositions = false;  ///< P renamed to Q: a PointDataGrid without P
    bool leadingFogGrid = false;   ///< a FloatGrid "density" written before the points
    bool secondPointsGrid = false; ///< a second PointDataGrid "other" (positions shifted by +1 in x) after
    bool withoutPoints = false;    ///< write only the other grids (no PointDataGrid named gridName)
};

/// A jittered n x n x n lattice (spacing in world units, jitter 0.1 spacing, from `seed`) at
/// `offset`, with ids 1000 + i, velocities (i, -2 i, 0.5) / n^3 and pscale 0.5 spacing (varying by
/// +-10 % when `varyingPscale`).
VdbPointsSample latticeSample(int n, double spacing, const Vec3d& offset, unsigned seed, bool varyingPscale = false);

/// Writes `sample` to `path` (openvdb::io::File::write). Throws std::runtime_error.
void writeVdbPointsSample(const std::string& path, const VdbPointsSample& sample);

}  // namespace aniso::test
