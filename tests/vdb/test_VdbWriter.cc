// writeVdb (issue 12, point 4): the file of OpenVDB's own io::File::write for every compression
// (its UUID aside) with each buffer compressed once (no delayed-load sizes), half floats within
// their stated error, metadata a pipeline reads, a UUID that detects damage, and the same bytes
// for any thread count.
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"
#include "vdb/VdbWriter.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>
#include <vector>

using namespace aniso;

namespace {

constexpr std::size_t kUuidBegin = 21, kUuidEnd = 21 + 36;

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The files the tests wrote, removed when the test program ends (none is left in /tmp).
struct WrittenFiles {
    std::vector<std::string> paths;
    ~WrittenFiles() {
        std::error_code ignored;
        for (const std::string& p : paths) std::filesystem::remove(p, ignored);
    }
};

std::string tempPath(const std::string& name) {
    static WrittenFiles written;
    std::string path =
        (std::filesystem::temp_directory_path() / ("aniso_vdbwriter_" + std::to_string(::getpid()) + "_" + name))
            .string();
    written.paths.push_back(path);
    return path;
}

/// A sphere level set (radius 2, voxel 0.05: ~25,000 band voxels over many leaves) with a
/// rotational velocity on its band.
SurfaceResult sphereResult() {
    openvdb::initialize();
    SurfaceResult r;
    r.grids = std::make_shared<SurfaceGrids>();
    r.grids->surface = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(2.0f, openvdb::Vec3f(0.3f), 0.05f);
    r.grids->surface->setName("surface");
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    v->setTransform(r.grids->surface->transform().copy());
    v->setName("v");
    v->tree().topologyUnion(r.grids->surface->tree());
    for (auto it = v->tree().beginValueOn(); it; ++it) {
        const openvdb::Vec3d p = v->indexToWorld(it.getCoord());
        it.setValue(openvdb::Vec3s(float(-p.y()), float(p.x()), 0.1f));
    }
    r.grids->velocity = v;
    return r;
}

/// What OpenVDB's io::File writes for the same grids and settings.
std::string openVdbBytes(const SurfaceResult& r, std::uint32_t compression, bool half, const std::string& path) {
    openvdb::GridPtrVec grids;
    for (const openvdb::GridBase::Ptr& g : {openvdb::GridBase::Ptr(r.grids->surface), openvdb::GridBase::Ptr(r.grids->velocity)}) {
        openvdb::GridBase::Ptr copy = g->copyGrid();
        copy->setSaveFloatAsHalf(half);
        grids.push_back(copy);
    }
    openvdb::io::File file(path);
    file.setCompression(compression);
    file.write(grids);
    return slurp(path);
}

std::string withoutUuid(std::string bytes) {
    if (bytes.size() >= kUuidEnd) bytes.replace(kUuidBegin, kUuidEnd - kUuidBegin, kUuidEnd - kUuidBegin, '-');
    return bytes;
}

}  // namespace

/// Whether grids a and b (read from files) hold the same name, type, class, metadata (names
/// and printed values), transform, topology and bits.
template <typename GridT>
void expectSameGrid(const openvdb::GridBase& a, const openvdb::GridBase& b) {
    ASSERT_EQ(a.getName(), b.getName());
    ASSERT_EQ(a.type(), b.type());
    EXPECT_EQ(a.getGridClass(), b.getGridClass());
    EXPECT_EQ(a.transform(), b.transform());
    ASSERT_EQ(a.metaCount(), b.metaCount()) << a.getName();
    for (auto it = a.beginMeta(); it != a.endMeta(); ++it) {
        ASSERT_TRUE(b[it->first]) << it->first;
        EXPECT_EQ(it->second->str(), b[it->first]->str()) << it->first;
    }
    const auto& ta = static_cast<const GridT&>(a).tree();
    const auto& tb = static_cast<const GridT&>(b).tree();
    ASSERT_EQ(ta.leafCount(), tb.leafCount());
    EXPECT_EQ(ta.background(), tb.background());
    for (auto leaf = ta.cbeginLeaf(); leaf; ++leaf) {
        const auto* other = tb.probeConstLeaf(leaf->origin());
        ASSERT_TRUE(other);
        ASSERT_EQ(leaf->valueMask(), other->valueMask());
        for (openvdb::Index i = 0; i < GridT::TreeType::LeafNodeType::SIZE; ++i)
            ASSERT_EQ(leaf->getValue(i), other->getValue(i)) << a.getName() << " leaf " << leaf->origin() << " " << i;
    }
}

void expectSameGrids(const std::string& mine, const std::string& reference) {
    openvdb::io::File a(mine), b(reference);
    a.open();
    b.open();
    const openvdb::GridPtrVecPtr ga = a.getGrids(), gb = b.getGrids();
    ASSERT_EQ(ga->size(), gb->size());
    for (std::size_t k = 0; k < ga->size(); ++k) {
        if ((*ga)[k]->isType<openvdb::FloatGrid>()) expectSameGrid<openvdb::FloatGrid>(*(*ga)[k], *(*gb)[k]);
        else expectSameGrid<openvdb::Vec3SGrid>(*(*ga)[k], *(*gb)[k]);
        // Each grid found alone by its descriptor's offsets (File::readGrid seeks to them).
        const openvdb::GridBase::Ptr alone = a.readGrid((*gb)[k]->getName());
        if (alone->isType<openvdb::FloatGrid>()) expectSameGrid<openvdb::FloatGrid>(*alone, *(*gb)[k]);
        else expectSameGrid<openvdb::Vec3SGrid>(*alone, *(*gb)[k]);
    }
}

TEST(VdbWriter, OpenVdbsFileWithEachBufferCompressedOnceForEveryCompression) {
    // OpenVDB's io::File compresses every leaf buffer twice (once to store its compressed size
    // for delayed loading, once to write it); ours writes the same file without that metadata
    // (vdb/SinglePassArchive.h): the same grids, metadata and bits, read back by OpenVDB.
    const SurfaceResult r = sphereResult();
    const std::pair<VdbCompression, std::uint32_t> cases[] = {
        {VdbCompression::Blosc, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK},
        {VdbCompression::Zip, openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK},
        {VdbCompression::None, openvdb::io::COMPRESS_ACTIVE_MASK}};
    for (const auto& [ours, flags] : cases) {
        for (bool half : {false, true}) {
            SCOPED_TRACE("compression " + std::to_string(int(ours)) + " half " + std::to_string(half));
            VdbWriteOptions o;
            o.compression = ours;
            o.halfFloat = half;
            writeVdb(r, tempPath("ours.vdb"), o);
            const std::string mine = slurp(tempPath("ours.vdb"));
            const std::string reference = openVdbBytes(r, flags, half, tempPath("ref.vdb"));
            EXPECT_GT(mine.size(), 10000u);
            EXPECT_EQ(mine.find("file_delayed_load"), std::string::npos);
            EXPECT_NE(reference.find("file_delayed_load"), std::string::npos);
            EXPECT_LT(mine.size(), reference.size());
            // The header, the file's metadata, the grid count and the first grid's name and type.
            EXPECT_EQ(withoutUuid(mine).substr(0, kUuidEnd + 40), withoutUuid(reference).substr(0, kUuidEnd + 40));
            expectSameGrids(tempPath("ours.vdb"), tempPath("ref.vdb"));
            EXPECT_TRUE(vdbMatchesItsUuid(tempPath("ours.vdb")));
        }
    }
}

TEST(VdbWriter, SameBytesForAnyThreadCount) {
    const SurfaceResult r = sphereResult();
    std::string bytes[2];
    for (int k = 0; k < 2; ++k) {
        tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(k + 1));
        writeVdb(r, tempPath("t.vdb"), VdbWriteOptions{});
        bytes[k] = slurp(tempPath("t.vdb"));
    }
    EXPECT_EQ(bytes[0], bytes[1]);
}

TEST(VdbWriter, HalfFloatsWithinTheirStatedError) {
    const SurfaceResult r = sphereResult();
    VdbWriteOptions o;
    o.halfFloat = true;
    writeVdb(r, tempPath("half.vdb"), o);
    openvdb::io::File file(tempPath("half.vdb"));
    file.open();
    auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
    auto velocity = openvdb::gridPtrCast<openvdb::Vec3SGrid>(file.readGrid("v"));
    file.close();
    ASSERT_TRUE(surface && velocity);
    const float voxel = float(r.grids->surface->voxelSize()[0]);
    double worstVoxels = 0;
    auto full = r.grids->surface->getConstAccessor();
    for (auto it = surface->cbeginValueOn(); it; ++it) {
        const float exact = full.getValue(it.getCoord());
        // IEEE half: relative 2^-11 for normal values; absolute 2^-25 below 2^-14 (subnormal).
        EXPECT_LE(std::fabs(*it - exact), std::ldexp(std::fabs(exact), -11) + std::ldexp(1.0f, -25));
        worstVoxels = std::max(worstVoxels, double(std::fabs(*it - exact)) / voxel);
    }
    EXPECT_LE(worstVoxels, 0.0015) << "the stated bound for a 3-voxel band (README, --help)";
    auto fullV = r.grids->velocity->getConstAccessor();
    for (auto it = velocity->cbeginValueOn(); it; ++it)
        for (int a = 0; a < 3; ++a)
            EXPECT_LE(std::fabs((*it)[a] - fullV.getValue(it.getCoord())[a]),
                      std::ldexp(std::fabs(fullV.getValue(it.getCoord())[a]), -11) + std::ldexp(1.0f, -25));
}

TEST(VdbWriter, MetadataOnEveryGridAndTheFile) {
    const SurfaceResult r = sphereResult();
    VdbWriteOptions o;
    o.metadata = {{"creator", std::string("vdb_aniso_mesh test")}, {"frame", std::int64_t(42)}, {"aniso_iso", 0.3}};
    writeVdb(r, tempPath("meta.vdb"), o);
    openvdb::io::File file(tempPath("meta.vdb"));
    file.open();
    EXPECT_EQ(file.getMetadata()->metaValue<std::string>("creator"), "vdb_aniso_mesh test");
    for (const char* name : {"surface", "v"}) {
        openvdb::GridBase::Ptr grid = file.readGridMetadata(name);
        EXPECT_EQ(grid->metaValue<std::string>("creator"), "vdb_aniso_mesh test") << name;
        EXPECT_EQ(grid->metaValue<std::int64_t>("frame"), 42) << name;
        EXPECT_EQ(grid->metaValue<double>("aniso_iso"), 0.3) << name;
    }
    file.close();
    // The caller's grids are not changed by what the file carries.
    EXPECT_FALSE((*r.grids->surface)["frame"]);
    o.metadata = {{"__reserved", std::string("x")}};
    EXPECT_THROW(writeVdb(r, tempPath("bad.vdb"), o), std::invalid_argument);
}

TEST(VdbWriter, TheUuidDetectsAnyDamage) {
    const SurfaceResult r = sphereResult();
    writeVdb(r, tempPath("d.vdb"), VdbWriteOptions{});
    const std::string good = slurp(tempPath("d.vdb"));
    for (std::size_t at : {std::size_t(kUuidEnd), good.size() / 3, good.size() / 2 + 7, good.size() - 1}) {
        std::string bad = good;
        bad[at] = char(bad[at] ^ 0x01);
        std::ofstream(tempPath("d2.vdb"), std::ios::binary) << bad;
        EXPECT_FALSE(vdbMatchesItsUuid(tempPath("d2.vdb"))) << "flipped bit at " << at;
    }
    std::ofstream(tempPath("d3.vdb"), std::ios::binary) << good.substr(0, good.size() - 1);
    EXPECT_FALSE(vdbMatchesItsUuid(tempPath("d3.vdb"))) << "cut by one byte";
}

// A regular file is streamed (AtomicFileBuffer, leaf buffers a group at a time, the UUID from
// the file read back 16 MiB at a time); a FIFO gets the bytes built in memory as before. The
// same bytes either way, on grids big enough for several groups of 8,192 leaves, many 1 MiB
// flushes and more than one 16 MiB read-back chunk.
TEST(VdbWriter, StreamedFileHasTheBytesBuiltInMemory) {
    openvdb::initialize();
    SurfaceResult r;
    r.grids = std::make_shared<SurfaceGrids>();
    r.grids->surface = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(12.0f, openvdb::Vec3f(0.3f), 0.05f);
    r.grids->surface->setName("surface");
    ASSERT_GT(r.grids->surface->tree().leafCount(), 2u * 8192u);
    for (VdbCompression c : {VdbCompression::None, VdbCompression::Blosc}) {
        VdbWriteOptions o;
        o.compression = c;
        writeVdb(r, tempPath("streamed.vdb"), o);
        const std::string streamed = slurp(tempPath("streamed.vdb"));
        const std::string fifo = tempPath("fifo.vdb");
        std::filesystem::remove(fifo);
        ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
        std::string inMemory;
        std::thread reader([&] { inMemory = slurp(fifo); });
        writeVdb(r, fifo, o);
        reader.join();
        if (c == VdbCompression::None) EXPECT_GT(streamed.size(), std::size_t(17) << 20);
        EXPECT_EQ(streamed.size(), inMemory.size()) << "compression " << int(c);
        EXPECT_TRUE(streamed == inMemory) << "compression " << int(c);
        EXPECT_TRUE(vdbMatchesItsUuid(tempPath("streamed.vdb")));
    }
}
