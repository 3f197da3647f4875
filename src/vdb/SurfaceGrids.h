// The OpenVDB grids of one reconstructed frame (included only by src/vdb and its tests).
#pragma once

#include <openvdb/openvdb.h>

namespace aniso {

struct SurfaceGrids {
    openvdb::FloatGrid::Ptr density;  ///< colour field phi, GRID_FOG_VOLUME; null for zhu-bridson
    openvdb::FloatGrid::Ptr surface;  ///< narrow-band signed distance, GRID_LEVEL_SET, < 0 inside
    openvdb::Vec3SGrid::Ptr velocity; ///< `v` on the surface's band, world units / s; null without velocities
};

/// The index-to-world transform shared by every grid: voxel (i,j,k) is centred at
/// (i,j,k) * voxelSize in world units, a lattice fixed in the world so that consecutive
/// frames sample the same points (no lattice flicker).
openvdb::math::Transform::Ptr surfaceTransform(double voxelSize);

}  // namespace aniso
