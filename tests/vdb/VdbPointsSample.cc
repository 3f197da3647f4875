// Test support (VdbPointsSample.h): PointDataGrids written by OpenVDB's own point conversion.
#include "VdbPointsSample.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tools/PointIndexGrid.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace aniso::test {
namespace {

using namespace openvdb;
using V3d = openvdb::Vec3d;  // aniso::Vec3d is Eigen's
using V3f = openvdb::Vec3f;
using points::PointAttributeVector;
using points::PointDataGrid;

template <typename T>
void addAttribute(PointDataGrid& grid, const tools::PointIndexGrid& index, const std::string& name,
                  const std::vector<T>& values) {
    points::appendAttribute<T>(grid.tree(), name);
    points::populateAttribute(grid.tree(), index.tree(), name, PointAttributeVector<T>(values));
}

PointDataGrid::Ptr pointsGrid(const VdbPointsSample& s, const std::string& name, const V3d& shift) {
    const math::Transform::Ptr xform = math::Transform::createLinearTransform(s.voxelSize);
    xform->postTranslate(V3d(s.translation.x(), s.translation.y(), s.translation.z()));
    std::vector<V3d> world;
    world.reserve(s.position.size());
    for (const auto& p : s.position) world.emplace_back(p.x() + shift.x(), p.y() + shift.y(), p.z() + shift.z());
    const PointAttributeVector<V3d> positions(world);
    const auto index = tools::createPointIndexGrid<tools::PointIndexGrid>(positions, *xform);
    PointDataGrid::Ptr grid =
        s.fixedPointPositions
            ? points::createPointDataGrid<points::FixedPointCodec<false>, PointDataGrid>(*index, positions, *xform)
            : points::createPointDataGrid<points::NullCodec, PointDataGrid>(*index, positions, *xform);
    grid->setName(name);
    if (!s.velocity.empty()) {
        if (s.doubleAttributes) {
            std::vector<V3d> v;
            for (const auto& x : s.velocity) v.emplace_back(x.x(), x.y(), x.z());
            addAttribute(*grid, *index, "v", v);
        } else {
            std::vector<V3f> v;
            for (const auto& x : s.velocity) v.emplace_back(x.x(), x.y(), x.z());
            addAttribute(*grid, *index, "v", v);
        }
    }
    if (!s.id.empty()) {
        if (s.doubleAttributes) addAttribute(*grid, *index, "id", std::vector<Int64>(s.id.begin(), s.id.end()));
        else addAttribute(*grid, *index, "id", std::vector<Int32>(s.id.begin(), s.id.end()));
    }
    if (!s.pscale.empty()) {
        if (s.doubleAttributes) addAttribute(*grid, *index, "pscale", s.pscale);
        else addAttribute(*grid, *index, "pscale", std::vector<float>(s.pscale.begin(), s.pscale.end()));
    }
    int nan = s.nanPositions;
    for (auto leaf = grid->tree().beginLeaf(); leaf && nan > 0; ++leaf) {
        points::AttributeWriteHandle<V3f> p(leaf->attributeArray("P"));
        for (auto it = leaf->beginIndexOn(); it && nan > 0; ++it, --nan)
            p.set(*it, V3f(std::numeric_limits<float>::quiet_NaN()));
    }
    if (s.renamePositions) points::renameAttributes(grid->tree(), {"P"}, {"Q"});
    if (s.frameMetadata) grid->insertMeta("frame", Int64Metadata(*s.frameMetadata));
    if (s.fpsMetadata) grid->insertMeta("fps", DoubleMetadata(*s.fpsMetadata));
    return grid;
}

}  // namespace

VdbPointsSample latticeSample(int n, double spacing, const Vec3d& offset, unsigned seed, bool varyingPscale) {
    VdbPointsSample s;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.1 * spacing, 0.1 * spacing), vary(0.9, 1.1);
    const double count = double(n) * n * n;
    std::int64_t i = 0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
            for (int c = 0; c < n; ++c, ++i) {
                s.position.push_back(offset + spacing * Vec3d(a, b, c) + Vec3d(jitter(rng), jitter(rng), jitter(rng)));
                s.velocity.emplace_back(float(i / count), float(-2 * i / count), 0.5f);
                s.id.push_back(1000 + i);
                s.pscale.push_back(0.5 * spacing * (varyingPscale ? vary(rng) : 1.0));
            }
    return s;
}

void writeVdbPointsSample(const std::string& path, const VdbPointsSample& s) {
    initialize();
    GridPtrVec grids;
    if (s.leadingFogGrid) {
        FloatGrid::Ptr fog = FloatGrid::create(0.0f);
        fog->setName("density");
        fog->tree().setValue(Coord(0, 0, 0), 1.0f);
        grids.push_back(fog);
    }
    if (!s.withoutPoints) grids.push_back(pointsGrid(s, s.gridName, V3d(0, 0, 0)));
    if (s.secondPointsGrid) grids.push_back(pointsGrid(s, "other", V3d(1, 0, 0)));
    io::File file(path);
    file.write(grids);
    file.close();
}

}  // namespace aniso::test
