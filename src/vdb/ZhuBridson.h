// The library baseline: OpenVDB's points::rasterizeSmoothSpheres (Zhu & Bridson 2005,
// "Animating sand as a fluid"): phi(x) = |x - xbar(x)| - rbar(x), with xbar the kernel-weighted
// average of the particles within the search radius.
#pragma once

#include "core/ParticleFrame.h"

#include <openvdb/openvdb.h>

namespace aniso {

struct ZhuBridsonOptions {
    double voxelSize = 0;      ///< world units
    double sphereRadius = 0;   ///< world units; default in the pipeline: r (a lone particle is a sphere of radius r)
    double searchRadius = 0;   ///< world units; default in the pipeline: h = 4 r
    double halfWidthVoxels = 3;
};

/// A narrow-band level set named "surface" (GRID_LEVEL_SET, negative inside).
openvdb::FloatGrid::Ptr zhuBridsonLevelSet(const ParticleFrame& frame, const ZhuBridsonOptions& options);

}  // namespace aniso
