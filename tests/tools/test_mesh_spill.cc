// MeshSpill.cc and writeObj(MeshSource): a mesh appended in pieces and written from disk gives the
// bytes writeObj(TriangleMesh) writes for the whole mesh, whatever the pieces.
#include "io/MeshSpill.h"
#include "io/MeshWriter.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace aniso {
namespace {

namespace fs = std::filesystem;

std::string bytesOf(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path scratchFolder(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("aniso_mesh_spill_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

/// `vertices` random vertices (index-space-like, up to `scale`), unit normals, triangles over them.
TriangleMesh randomMesh(std::size_t vertices, std::size_t triangles, float scale, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-scale, scale), n(-1.0f, 1.0f);
    std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(vertices - 1));
    TriangleMesh m;
    for (std::size_t i = 0; i < vertices; ++i) {
        m.vertices.emplace_back(u(rng), u(rng), u(rng));
        m.normals.push_back(Eigen::Vector3f(n(rng), n(rng), n(rng)).normalized());
    }
    for (std::size_t t = 0; t < triangles; ++t) m.triangles.push_back({pick(rng), pick(rng), pick(rng)});
    return m;
}

/// Appends `whole` to `spill` in pieces of the given vertex counts (triangles split alike).
void appendInPieces(const TriangleMesh& whole, const std::vector<std::size_t>& pieceVertices, MeshSpill& spill) {
    std::size_t v0 = 0, t0 = 0;
    for (std::size_t k = 0; k < pieceVertices.size(); ++k) {
        const bool last = k + 1 == pieceVertices.size();
        const std::size_t v1 = last ? whole.vertices.size() : v0 + pieceVertices[k];
        const std::size_t t1 = last ? whole.triangles.size() : whole.triangles.size() * v1 / whole.vertices.size();
        TriangleMesh piece;
        piece.vertices.assign(whole.vertices.begin() + long(v0), whole.vertices.begin() + long(v1));
        piece.normals.assign(whole.normals.begin() + long(v0), whole.normals.begin() + long(v1));
        piece.triangles.assign(whole.triangles.begin() + long(t0), whole.triangles.begin() + long(t1));
        spill.append(piece);
        v0 = v1, t0 = t1;
    }
}

TEST(MeshSpill, PiecesWriteTheWholeMeshBytes) {
    const fs::path dir = scratchFolder("pieces");
    // More vertices and triangles than one range of the spill (2^18), pieces of uneven sizes
    // (an empty one too), both the world-origin and the local-origin forms of the OBJ.
    const TriangleMesh base = randomMesh(300000, 600001, 50.0f, 7);
    for (const Eigen::Vector3d origin : {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(1e5, -3.25, 2e4)}) {
        TriangleMesh whole = base;
        whole.origin = origin;
        writeObj(whole, (dir / "whole.obj").string());
        for (const std::vector<std::size_t>& pieces :
             std::vector<std::vector<std::size_t>>{{300000}, {1, 0, 262144, 37854}, {70000, 70000, 70000, 70000}}) {
            MeshSpill spill((dir / "spilled.obj").string());
            appendInPieces(whole, pieces, spill);
            Eigen::Vector3f lo = whole.vertices[0], hi = lo;
            for (const auto& v : whole.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
            EXPECT_EQ(spill.lowest(), lo);
            EXPECT_EQ(spill.highest(), hi);
            spill.finish(origin, nullptr);
            writeObj(spill, (dir / "spilled.obj").string());
            EXPECT_TRUE(bytesOf(dir / "whole.obj") == bytesOf(dir / "spilled.obj")) << pieces.size() << " pieces";
        }
        // The scratch files are gone with the spill: only the two outputs remain.
        EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
    }
    fs::remove_all(dir);
}

TEST(MeshSpill, ConvertsVerticesAsTheyAreRead) {
    const fs::path dir = scratchFolder("convert");
    const TriangleMesh index = randomMesh(1000, 1500, 100.0f, 3);
    TriangleMesh world = index;
    for (auto& v : world.vertices) v = v * 0.5f + Eigen::Vector3f(1, 2, 3);
    writeObj(world, (dir / "world.obj").string());
    MeshSpill spill((dir / "spilled.obj").string());
    spill.append(index);
    spill.finish(Eigen::Vector3d::Zero(), [](Eigen::Vector3f* v, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) v[i] = v[i] * 0.5f + Eigen::Vector3f(1, 2, 3);
    });
    writeObj(spill, (dir / "spilled.obj").string());
    EXPECT_TRUE(bytesOf(dir / "world.obj") == bytesOf(dir / "spilled.obj"));
    fs::remove_all(dir);
}

TEST(MeshSpill, RefusesATriangleBeyondTheVertices) {
    const fs::path dir = scratchFolder("refuse");
    TriangleMesh m = randomMesh(10, 5, 1.0f, 1);
    m.triangles.push_back({0, 1, 10});
    MeshSpill spill((dir / "bad.obj").string());
    spill.append(m);
    spill.finish(Eigen::Vector3d::Zero(), nullptr);
    EXPECT_THROW(writeObj(spill, (dir / "bad.obj").string()), std::invalid_argument);
    EXPECT_FALSE(fs::exists(dir / "bad.obj"));
    fs::remove_all(dir);
}

}  // namespace
}  // namespace aniso
