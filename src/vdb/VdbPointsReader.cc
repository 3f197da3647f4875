// OpenVDB points input (vdb/VdbPointsReader.h): a PointDataGrid's attributes -> ParticleFrame.
#include "vdb/VdbPointsReader.h"

#include "core/Errors.h"
#include "formats/ReaderArrays.h"
#include "formats/ReaderRegistry.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/AttributeArray.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <optional>

namespace aniso {
namespace {

using openvdb::points::AttributeArray;
using openvdb::points::AttributeHandle;
using openvdb::points::PointDataGrid;
using openvdb::points::PointDataTree;
using LeafT = PointDataTree::LeafNodeType;

/// A number metadata value (int32, int64, float, double) of `map`, or false.
bool numberMeta(const openvdb::MetaMap& map, const std::string& name, double& out) {
    const openvdb::Metadata::ConstPtr m = map[name];
    if (!m) return false;
    if (const auto* v = dynamic_cast<const openvdb::Int32Metadata*>(m.get())) out = v->value();
    else if (const auto* v = dynamic_cast<const openvdb::Int64Metadata*>(m.get())) out = double(v->value());
    else if (const auto* v = dynamic_cast<const openvdb::FloatMetadata*>(m.get())) out = v->value();
    else if (const auto* v = dynamic_cast<const openvdb::DoubleMetadata*>(m.get())) out = v->value();
    else return false;
    return true;
}

/// frame, fps, time from the grid's metadata, else from the file's.
void readFrameMetadata(const std::string& path, const openvdb::MetaMap& grid, const openvdb::MetaMap& file,
                       ParticleFrame& frame) {
    double value = 0;
    for (const openvdb::MetaMap* map : {&file, &grid}) {  // the grid's override the file's
        if (numberMeta(*map, "frame", value)) {
            if (!std::isfinite(value) || value != std::floor(value) || std::fabs(value) > 9.0e15)
                throw InputError(path + ": metadata 'frame' is not an integer");
            frame.frame = static_cast<std::int64_t>(value);
            if (const auto m = (*map)["frame"]; auto* exact = dynamic_cast<const openvdb::Int64Metadata*>(m.get()))
                frame.frame = exact->value();  // exact above 2^53
        }
        if (numberMeta(*map, "fps", value)) frame.fps = value;
        if (numberMeta(*map, "time", value)) frame.time = value;
    }
}

/// Copies one attribute of every leaf into out[offset(leaf) + i], i the point's index in the
/// leaf, converted by `convert` from the handle's value type. Leaves in parallel.
template <typename Stored, typename Out, typename Convert>
void gather(const std::vector<const LeafT*>& leaves, const std::vector<std::size_t>& offsets, std::size_t index,
            std::vector<Out>& out, Convert convert) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size()), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t l = r.begin(); l != r.end(); ++l) {
            const LeafT& leaf = *leaves[l];
            const AttributeHandle<Stored> handle(leaf.constAttributeArray(index));
            std::size_t k = offsets[l];
            for (auto it = leaf.beginIndexOn(); it; ++it, ++k) out[k] = convert(handle.get(*it), it.getCoord());
        }
    });
}

/// A scalar attribute (float, double, int32, int64) as double values, or false for other types.
bool gatherScalar(const std::string& type, const std::vector<const LeafT*>& leaves,
                  const std::vector<std::size_t>& offsets, std::size_t index, std::vector<double>& out) {
    const auto toDouble = [](auto v, const openvdb::Coord&) { return static_cast<double>(v); };
    if (type == "float") gather<float>(leaves, offsets, index, out, toDouble);
    else if (type == "double") gather<double>(leaves, offsets, index, out, toDouble);
    else if (type == "int32") gather<openvdb::Int32>(leaves, offsets, index, out, toDouble);
    else if (type == "int64") gather<openvdb::Int64>(leaves, offsets, index, out, toDouble);
    else return false;
    return true;
}

double medianOfPositiveFinite(const std::vector<double>& values) {
    std::vector<double> v;
    v.reserve(values.size());
    for (double x : values)
        if (std::isfinite(x) && x > 0) v.push_back(x);
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    // numpy's median (cache_io.radius_from_pscale): the mean of the two middle values for an
    // even count.
    const std::size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(mid), v.end());
    const double upper = v[mid];
    if (v.size() % 2) return upper;
    return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + std::ptrdiff_t(mid)));
}

std::string gridSummary(const openvdb::GridBase& grid) {
    const std::string name = grid.getName().empty() ? std::string("(unnamed)") : "'" + grid.getName() + "'";
    return name + " (" + grid.valueType() + ")";
}

std::string joined(const std::vector<std::string>& items) {
    std::string s;
    for (const auto& item : items) s += (s.empty() ? "" : ", ") + item;
    return s.empty() ? "no grids" : s;
}

ParticleFrame framePoints(const std::string& path, const PointDataGrid& grid) {
    const PointDataTree& tree = grid.constTree();
    std::vector<const LeafT*> leaves;
    std::vector<std::size_t> offsets;
    std::size_t count = 0;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        leaves.push_back(leaf.getLeaf());
        offsets.push_back(count);
        count += static_cast<std::size_t>(leaf->pointCount());
    }
    ParticleFrame frame;
    frame.position_is_double = true;
    if (leaves.empty()) return frame;

    const std::string where = path + ": PointDataGrid " + gridSummary(grid);
    const auto& descriptor = leaves.front()->attributeSet().descriptor();
    const auto typeOf = [&](std::size_t index) { return leaves.front()->constAttributeArray(index).type().first; };
    const std::size_t pIndex = descriptor.find("P");
    if (pIndex == openvdb::points::AttributeSet::INVALID_POS)
        throw InputError(where + " has no position attribute 'P'");
    if (typeOf(pIndex) != "vec3s")
        throw InputError(where + ": attribute 'P' is " + typeOf(pIndex) + ", not vec3s");

    const openvdb::math::Transform& xform = grid.constTransform();
    frame.position.resize(count);
    gather<openvdb::Vec3f>(leaves, offsets, pIndex, frame.position, [&](const openvdb::Vec3f& p, const openvdb::Coord& ijk) {
        const openvdb::Vec3d w = xform.indexToWorld(ijk.asVec3d() + openvdb::Vec3d(p));
        return Vec3d(w.x(), w.y(), w.z());
    });

    for (const auto& [name, index] : descriptor.map()) {
        if (name == "P") continue;
        const std::string type = typeOf(index);
        if (name == "v" && (type == "vec3s" || type == "vec3d")) {
            frame.velocity.resize(count);
            const auto toVec3f = [](const auto& v, const openvdb::Coord&) { return Vec3f(float(v.x()), float(v.y()), float(v.z())); };
            if (type == "vec3s") gather<openvdb::Vec3f>(leaves, offsets, index, frame.velocity, toVec3f);
            else gather<openvdb::Vec3d>(leaves, offsets, index, frame.velocity, toVec3f);
            continue;
        }
        if (name == "id" && (type == "int32" || type == "int64")) {
            frame.id.resize(count);
            const auto toInt64 = [](auto v, const openvdb::Coord&) { return static_cast<std::int64_t>(v); };
            if (type == "int32") gather<openvdb::Int32>(leaves, offsets, index, frame.id, toInt64);
            else gather<openvdb::Int64>(leaves, offsets, index, frame.id, toInt64);
            continue;
        }
        std::vector<double> values(count);
        if (!gatherScalar(type, leaves, offsets, index, values)) continue;  // vectors, strings, ...
        if (name == "pscale") {
            frame.particle_radius = medianOfPositiveFinite(values);
            // As the Houdini export: kept per particle only when it varies.
            if (std::all_of(values.begin(), values.end(), [&](double x) { return x == values.front(); })) continue;
        }
        if (name == "density" || name == "mass") {
            (name == "density" ? frame.density : frame.mass).assign(values.begin(), values.end());
            continue;
        }
        if (formats_internal::extraNameAllowed(name)) frame.extra[name] = std::move(values);
    }
    return frame;
}

}  // namespace

std::vector<std::string> vdbGridSummaries(const std::string& path) {
    openvdb::initialize();
    try {
        openvdb::io::File file(path);
        file.open(false);
        std::vector<std::string> out;
        for (const openvdb::GridBase::Ptr& g : *file.readAllGridMetadata()) out.push_back(gridSummary(*g));
        return out;
    } catch (const openvdb::Exception& e) {
        throw InputError(path + ": cannot read OpenVDB file: " + e.what());
    }
}

ParticleFrame readVdbPoints(const std::string& path, const ReadOptions& options) {
    openvdb::initialize();  // registers PointDataGrid and its attribute types; idempotent
    try {
        openvdb::io::File file(path);
        file.open(false);  // no delayed loading: the file is read once, not memory-mapped
        const openvdb::GridPtrVecPtr grids = file.readAllGridMetadata();
        std::vector<std::string> all, points;
        std::optional<std::string> chosen;
        for (const openvdb::GridBase::Ptr& g : *grids) {
            all.push_back(gridSummary(*g));
            if (!g->isType<PointDataGrid>()) continue;
            points.push_back("'" + g->getName() + "'");
            if (!chosen && (options.vdbPointsGrid.empty() || g->getName() == options.vdbPointsGrid))
                chosen = g->getName();
        }
        if (points.empty()) throw InputError(path + ": no PointDataGrid in the OpenVDB file (it has " + joined(all) + ")");
        if (!chosen)
            throw InputError(path + ": no PointDataGrid named '" + options.vdbPointsGrid + "' (PointDataGrids: " +
                             joined(points) + ")");
        const PointDataGrid::Ptr grid = openvdb::gridPtrCast<PointDataGrid>(file.readGrid(*chosen));
        if (!grid) throw InputError(path + ": grid '" + *chosen + "' could not be read as a PointDataGrid");
        ParticleFrame frame = framePoints(path, *grid);
        readFrameMetadata(path, *grid, *file.getMetadata(), frame);
        frame.particle_radius_stored = std::isfinite(frame.particle_radius);
        return frame;
    } catch (const openvdb::Exception& e) {
        throw InputError(path + ": cannot read OpenVDB file: " + e.what());
    } catch (const std::bad_alloc&) {
        throw InputError(path + ": the points do not fit in memory (corrupt file?)");
    }
}

void registerVdbPointsReader() {
    openvdb::initialize();
    registerParticleReader(ParticleFormat::VdbPoints, &readVdbPoints);
}

}  // namespace aniso
