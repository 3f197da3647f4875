// The leaf buffers written without a stream (vdb/LeafBufferBytes.h, vdb/ParallelBuffersGrid.h)
// against OpenVDB's own LeafNode::writeBuffers and Grid::writeBuffers: the same bytes for
// every mask-compression case, Blosc and none, with and without half floats, and whole files.
#include "vdb/LeafBufferBytes.h"
#include "vdb/ParallelBuffersGrid.h"
#include "vdb/SinglePassArchive.h"

#include <gtest/gtest.h>
#include <openvdb/io/io.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace aniso::_internal;

namespace {

std::vector<std::uint32_t> compressions() {
    using namespace openvdb::io;
    std::vector<std::uint32_t> c = {COMPRESS_ACTIVE_MASK, COMPRESS_NONE};
#ifdef ANISO_HAVE_BLOSC
    c.push_back(COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK);
    c.push_back(COMPRESS_BLOSC);
#endif
    return c;
}

/// OpenVDB's bytes of leaf.writeBuffers on a stream with `compression` and `background`.
template <typename LeafT>
std::string openVdbLeafBytes(const LeafT& leaf, const typename LeafT::ValueType& background,
                             std::uint32_t compression, bool half) {
    std::ostringstream os(std::ios::binary);
    openvdb::io::setDataCompression(os, compression);
    openvdb::io::setGridBackgroundValuePtr(os, &background);
    leaf.writeBuffers(os, half);
    return os.str();
}

template <typename LeafT>
std::string ourLeafBytes(const LeafT& leaf, const typename LeafT::ValueType& background, std::uint32_t compression,
                         bool half) {
    std::vector<char> out = {'x'};  // appended after what is there
    LeafBufferScratch scratch;
    appendLeafBuffers(out, leaf, background, compression, half, scratch);
    EXPECT_EQ(out[0], 'x');
    return std::string(out.begin() + 1, out.end());
}

/// Leaves of every io::MaskCompress case (by their inactive values), with smooth and random
/// active values, none active and all active.
template <typename ValueT>
std::vector<openvdb::tree::LeafNode<ValueT, 3>> leafCases(const ValueT& bg, const ValueT& c, const ValueT& d,
                                                          const ValueT& e) {
    using LeafT = openvdb::tree::LeafNode<ValueT, 3>;
    std::mt19937 random(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    std::vector<LeafT> leaves;
    const ValueT minusBg = openvdb::math::negative(bg);
    const std::vector<std::vector<ValueT>> inactiveSets = {{bg}, {minusBg}, {c}, {bg, minusBg}, {minusBg, bg},
                                                           {bg, c}, {c, bg}, {c, d}, {c, d, e}};
    for (const auto& inactive : inactiveSets) {
        for (int fill : {0, 3, 40, 300, 512}) {  // active voxels (3: fewer bytes than Blosc compresses)
            for (bool smooth : {true, false}) {
                LeafT leaf(openvdb::Coord(8 * int(leaves.size()), 0, 0), bg, false);
                for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) {
                    const bool active = int((i * 37) % LeafT::SIZE) < fill;
                    const float s = smooth ? 0.01f * float(i % 64) : u(random);
                    if (active) leaf.setValueOn(i, ValueT(c * s));
                    else leaf.setValueOff(i, inactive[(i / 7) % inactive.size()]);
                }
                leaves.push_back(leaf);
            }
        }
    }
    return leaves;
}

template <typename ValueT>
void expectSameLeafBytes(const std::vector<openvdb::tree::LeafNode<ValueT, 3>>& leaves, const ValueT& bg) {
    for (std::uint32_t compression : compressions()) {
        for (bool half : {false, true}) {
            std::size_t blosced = 0;
            for (const auto& leaf : leaves) {
                const std::string reference = openVdbLeafBytes(leaf, bg, compression, half);
                ASSERT_EQ(ourLeafBytes(leaf, bg, compression, half), reference)
                    << "compression " << compression << " half " << half << " leaf " << leaf.origin();
                blosced += reference.size();
            }
            EXPECT_GT(blosced, 0u);
        }
    }
}

/// A level set with active tiles inside and a velocity-like Vec3 grid on its band.
openvdb::GridPtrVec gridsWithTiles() {
    openvdb::initialize();
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(3.0f, openvdb::Vec3f(0.2f), 0.05f);
    sphere->setName("surface");
    sphere->tree().addTile(1, openvdb::Coord(0), -sphere->background(), true);  // an active 16^3 tile
    sphere->tree().addTile(2, openvdb::Coord(4096), 0.5f, true);                // an active 128^3 tile
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    v->setName("v");
    v->setTransform(sphere->transform().copy());
    v->tree().topologyUnion(sphere->tree());
    for (auto it = v->tree().beginValueOn(); it; ++it) {
        const openvdb::Coord p = it.getCoord();
        it.setValue(openvdb::Vec3s(float(-p.y()), float(p.x()), 0.1f));
    }
    return {sphere, v};
}

std::string archiveBytes(const openvdb::GridPtrVec& grids, std::uint32_t compression) {
    std::ostringstream os(std::ios::binary);
    SinglePassArchive archive;
    archive.setCompression(compression);
    archive.writeTo(os, grids, openvdb::MetaMap());
    std::string bytes = os.str();
    bytes.replace(21, 36, 36, '-');  // OpenVDB's random UUID
    return bytes;
}

}  // namespace

TEST(LeafBufferBytes, FloatLeavesAsOpenVdbWritesThemForEveryMaskCase) {
    const float bg = 0.15f;
    expectSameLeafBytes<float>(leafCases<float>(bg, 0.25f, -0.5f, 2.0f), bg);
}

TEST(LeafBufferBytes, Vec3LeavesAsOpenVdbWritesThemForEveryMaskCase) {
    using V = openvdb::Vec3s;
    const V bg(0.f), c(1.f, 2.f, 3.f), d(-1.f, 0.f, 0.5f), e(0.f, 0.f, 7.f);
    const V nonzero(0.1f, -0.2f, 0.3f);  // a non-zero background has a distinct negative
    expectSameLeafBytes<V>(leafCases<V>(bg, c, d, e), bg);
    expectSameLeafBytes<V>(leafCases<V>(nonzero, c, d, e), nonzero);
}

TEST(LeafBufferBytes, FilesWithParallelBuffersEqualOpenVdbsForFloatHalfAndTiles) {
    // The whole file of SinglePassArchive with the grids as they are (OpenVDB's writeBuffers)
    // and as ParallelBuffersGrid (blocks of leaves in parallel, each written without a stream):
    // byte for byte, also with more leaves than one block, Zip (OpenVDB's path) included.
    const openvdb::GridPtrVec plain = gridsWithTiles();
    ASSERT_GT(openvdb::gridPtrCast<openvdb::FloatGrid>(plain[0])->tree().leafCount(), 2 * 512u);
    ASSERT_GT(openvdb::gridPtrCast<openvdb::FloatGrid>(plain[0])->tree().activeTileCount(), 1u);
    std::vector<std::uint32_t> cases = compressions();
    cases.push_back(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
    for (std::uint32_t compression : cases) {
        for (bool half : {false, true}) {
            openvdb::GridPtrVec reference, ours;
            for (const auto& g : plain) {
                openvdb::GridBase::Ptr copy = g->copyGrid();
                copy->setSaveFloatAsHalf(half);
                reference.push_back(copy);
            }
            auto f = std::make_shared<ParallelBuffersGrid<openvdb::FloatGrid>>(
                *openvdb::gridPtrCast<openvdb::FloatGrid>(plain[0]));
            auto v = std::make_shared<ParallelBuffersGrid<openvdb::Vec3SGrid>>(
                *openvdb::gridPtrCast<openvdb::Vec3SGrid>(plain[1]));
            f->setSaveFloatAsHalf(half);
            v->setSaveFloatAsHalf(half);
            ours = {f, v};
            const std::string a = archiveBytes(ours, compression), b = archiveBytes(reference, compression);
            EXPECT_GT(b.size(), 100000u);
            EXPECT_TRUE(a == b) << "compression " << compression << " half " << half << ": " << a.size() << " vs "
                                << b.size() << " bytes";
        }
    }
}
