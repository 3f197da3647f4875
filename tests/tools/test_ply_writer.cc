// PlyWriter.cc: the bytes of the parallel, chunked writer against a plain serial formatter of the
// PLY layout, for 1 and 2 threads, float and double positions, with and without normals and
// velocities, and more vertices and faces than one chunk.
#include "io/MeshWriter.h"

#include "core/Errors.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace aniso {
namespace {

namespace fs = std::filesystem;

std::string readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

template <class T>
void put(std::string& out, T value) {
    out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

/// The PLY of Mesh.h's writePly, one value after the other (a little-endian host).
std::string serialPly(const TriangleMesh& mesh, bool doublePositions) {
    const bool normals = mesh.normals.size() == mesh.vertices.size();
    const bool velocities = mesh.velocities.size() == mesh.vertices.size() && !mesh.vertices.empty();
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment vdb_aniso_mesh: world units, velocity in units/s\n";
    out += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
    for (const char* a : {"x", "y", "z"}) out += std::string("property ") + (doublePositions ? "double " : "float ") + a + "\n";
    if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
    if (velocities) out += "property float vx\nproperty float vy\nproperty float vz\n";
    out += "element face " + std::to_string(mesh.triangles.size()) + "\n";
    out += "property list uchar uint vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Eigen::Vector3d w = mesh.worldVertex(i);
        for (int a = 0; a < 3; ++a) doublePositions ? put(out, w[a]) : put(out, float(w[a]));
        if (normals) for (int a = 0; a < 3; ++a) put(out, mesh.normals[i][a]);
        if (velocities) for (int a = 0; a < 3; ++a) put(out, mesh.velocities[i][a]);
    }
    for (const auto& t : mesh.triangles) {
        put(out, std::uint8_t(3));
        for (const std::uint32_t v : t) put(out, v);
    }
    return out;
}

/// `n` vertices on a helix (more than one chunk of 65,536), a strip of triangles.
TriangleMesh helix(std::size_t n, bool withNormals, bool withVelocities) {
    TriangleMesh mesh;
    for (std::size_t i = 0; i < n; ++i) {
        const float t = float(i) * 0.001f;
        mesh.vertices.emplace_back(std::sin(t) * 3.f, std::cos(t) * 2.f, t);
        if (withNormals) mesh.normals.push_back(Eigen::Vector3f(std::sin(t), std::cos(t), 0.5f).normalized());
        if (withVelocities) mesh.velocities.emplace_back(t, -2 * t, 0.25f);
    }
    for (std::uint32_t i = 0; i + 2 < n; ++i) mesh.triangles.push_back({i, i + 1, i + 2});
    return mesh;
}

class PlyWriterTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        mDir = fs::temp_directory_path() / ("aniso_ply_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(mDir);
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }
    /// writePly's bytes with all threads and with one.
    std::pair<std::string, std::string> write(const TriangleMesh& mesh, double maxError) {
        const fs::path many = mDir / "many.ply", one = mDir / "one.ply";
        writePly(mesh, many.string(), maxError);
        {
            tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
            writePly(mesh, one.string(), maxError);
        }
        return {readBytes(many), readBytes(one)};
    }
    fs::path mDir;
};

TEST_F(PlyWriterTest, BytesAreThoseOfTheSerialLayoutForAnyThreadCount) {
    for (const bool n : {false, true})
        for (const bool v : {false, true}) {
            const TriangleMesh mesh = helix(150001, n, v);  // 3 chunks, a partial last one
            const auto [many, one] = write(mesh, 1e-3);
            const std::string expected = serialPly(mesh, false);
            EXPECT_EQ(many.size(), expected.size()) << "normals " << n << " velocities " << v;
            EXPECT_TRUE(many == expected) << "normals " << n << " velocities " << v;
            EXPECT_TRUE(one == expected) << "normals " << n << " velocities " << v;
        }
}

TEST_F(PlyWriterTest, FarFromTheOriginDoublePositionsAreTheWorldVertices) {
    TriangleMesh mesh = helix(70000, true, true);
    mesh.origin = Eigen::Vector3d(1e5, -3e4, 12.5);  // float32 world positions: 0.004 units apart
    const auto [many, one] = write(mesh, 1e-4);
    const std::string expected = serialPly(mesh, true);
    EXPECT_NE(many.find("property double x\n"), std::string::npos);
    EXPECT_TRUE(many == expected);
    EXPECT_TRUE(one == expected);
}

TEST_F(PlyWriterTest, OutOfRangeTriangleIsAnErrorNamingTheFirstAndWritesNothing) {
    TriangleMesh mesh = helix(100000, true, false);
    mesh.triangles[70000][1] = 100000;
    mesh.triangles[90000][2] = 200000;
    const fs::path path = mDir / "bad.ply";
    try {
        writePly(mesh, path.string());
        FAIL() << "no error";
    } catch (const OutputError& e) {
        EXPECT_NE(std::string(e.what()).find("triangle 70000 "), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace aniso
