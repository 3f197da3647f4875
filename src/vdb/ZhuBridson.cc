#include "vdb/ZhuBridson.h"

#include "vdb/SurfaceGrids.h"

#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointRasterizeSDF.h>
#include <openvdb/tools/SignedFloodFill.h>

namespace aniso {

openvdb::FloatGrid::Ptr zhuBridsonLevelSet(const ParticleFrame& frame, const ZhuBridsonOptions& o) {
    openvdb::math::Transform::Ptr xform = surfaceTransform(o.voxelSize);
    openvdb::FloatGrid::Ptr sdf;
    if (frame.empty()) {
        sdf = openvdb::createLevelSet<openvdb::FloatGrid>(o.voxelSize, float(o.halfWidthVoxels));
        sdf->setTransform(xform);
    } else {
        std::vector<openvdb::Vec3R> positions(frame.size());
        for (std::size_t i = 0; i < positions.size(); ++i)
            positions[i] = openvdb::Vec3R(frame.position[i].x(), frame.position[i].y(), frame.position[i].z());
        // Points are bucketed in voxels of the search radius (the library's recommendation).
        openvdb::math::Transform::Ptr pointXform = openvdb::math::Transform::createLinearTransform(o.searchRadius);
        auto points = openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(
            positions, *pointXform);
        sdf = openvdb::points::rasterizeSmoothSpheres<openvdb::points::PointDataGrid, openvdb::FloatGrid>(
            *points, o.sphereRadius, o.searchRadius, o.halfWidthVoxels, xform);
        // The library leaves the region beyond the band at the positive background: mark the
        // inside negative so the level set (and its mesh) has no hollow interior.
        openvdb::tools::signedFloodFill(sdf->tree());
    }
    sdf->setGridClass(openvdb::GRID_LEVEL_SET);
    sdf->setName("surface");
    return sdf;
}

}  // namespace aniso
