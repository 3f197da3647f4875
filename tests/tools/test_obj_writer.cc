// ObjWriter.cc: OBJ text read back, empty meshes, atomic replacement, deterministic bytes.
#include "io/MeshWriter.h"

#include "core/Errors.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace aniso {
namespace {

namespace fs = std::filesystem;

struct ParsedObj {
    TriangleMesh mesh;
    std::vector<std::array<std::uint32_t, 3>> normalIndex;  ///< the vn index of each corner, 0-based
    std::size_t comments = 0, otherLines = 0;
};

/// A strict reader of the subset writeObj writes: v, vn, f a//a b//b c//c or f a b c, # comments.
ParsedObj parseObj(const fs::path& path) {
    ParsedObj out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string tag;
        words >> tag;
        if (tag == "#") {
            ++out.comments;
        } else if (tag == "v" || tag == "vn") {
            std::string x, y, z, rest;
            words >> x >> y >> z;
            EXPECT_FALSE(words >> rest) << line;
            const Eigen::Vector3f p(std::strtof(x.c_str(), nullptr), std::strtof(y.c_str(), nullptr),
                                    std::strtof(z.c_str(), nullptr));
            (tag == "v" ? out.mesh.vertices : out.mesh.normals).push_back(p);
        } else if (tag == "f") {
            std::array<std::uint32_t, 3> v{}, n{};
            for (int k = 0; k < 3; ++k) {
                std::string corner;
                words >> corner;
                const auto slash = corner.find("//");
                v[k] = std::stoul(corner.substr(0, slash)) - 1;
                n[k] = slash == std::string::npos ? v[k] : std::stoul(corner.substr(slash + 2)) - 1;
            }
            std::string rest;
            EXPECT_FALSE(words >> rest) << "not a triangle: " << line;
            out.mesh.triangles.push_back(v);
            out.normalIndex.push_back(n);
        } else {
            ++out.otherLines;
        }
    }
    return out;
}

std::string readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

class ObjWriterTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        mDir = fs::temp_directory_path() /
               ("aniso_obj_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
        fs::remove_all(mDir);
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }
    /// Names of every file in the test folder, sorted.
    std::vector<std::string> files() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(mDir)) names.push_back(entry.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
    fs::path mDir;
};

TriangleMesh tetrahedron() {
    TriangleMesh mesh;
    mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    // Values that need every digit: the text must read back to the same float.
    mesh.vertices[0] = {0.1f, -123456.78f, 1.17549435e-38f};
    mesh.vertices[3] = {3.40282347e+38f, -0.0f, 1e-7f};
    for (const auto& v : mesh.vertices) mesh.normals.push_back(v.normalized());
    mesh.normals[1] = {1.0f / 3.0f, 2.0f / 3.0f, std::sqrt(1.0f - 5.0f / 9.0f)};
    mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return mesh;
}

/// A mesh of `n` vertices (more than one formatting block) with simple triangles.
TriangleMesh largeMesh(std::size_t n) {
    TriangleMesh mesh;
    for (std::size_t i = 0; i < n; ++i) {
        const float t = static_cast<float>(i) * 0.001f;
        mesh.vertices.emplace_back(std::sin(t) * 3.f, std::cos(t) * 2.f, t);
        mesh.normals.push_back(Eigen::Vector3f(std::sin(t), std::cos(t), 0.5f).normalized());
    }
    for (std::uint32_t i = 0; i + 2 < n; ++i) mesh.triangles.push_back({i, i + 1, i + 2});
    return mesh;
}

void expectSameMesh(const TriangleMesh& a, const ParsedObj& parsed) {
    const TriangleMesh& b = parsed.mesh;
    ASSERT_EQ(a.vertices.size(), b.vertices.size());
    ASSERT_EQ(a.normals.size(), b.normals.size());
    ASSERT_EQ(a.triangles.size(), b.triangles.size());
    for (std::size_t i = 0; i < a.vertices.size(); ++i)
        for (int k = 0; k < 3; ++k) ASSERT_EQ(a.vertices[i][k], b.vertices[i][k]) << "vertex " << i;
    for (std::size_t i = 0; i < a.normals.size(); ++i)
        for (int k = 0; k < 3; ++k)  // unit normals: 5 decimals, rounded to nearest
            ASSERT_NEAR(a.normals[i][k], b.normals[i][k], 5.1e-6f) << "normal " << i;
    for (std::size_t t = 0; t < a.triangles.size(); ++t) {
        ASSERT_EQ(a.triangles[t], b.triangles[t]) << "triangle " << t;
        ASSERT_EQ(a.triangles[t], parsed.normalIndex[t]) << "triangle " << t;
    }
}

TEST_F(ObjWriterTest, RoundTripIsExact) {
    const TriangleMesh mesh = tetrahedron();
    const fs::path path = mDir / "tet.obj";
    writeObj(mesh, path.string());
    const ParsedObj parsed = parseObj(path);
    expectSameMesh(mesh, parsed);
    EXPECT_EQ(parsed.otherLines, 0u);
    EXPECT_NE(readBytes(path).find("\nf 1//1 3//3 2//2\n"), std::string::npos);  // 1-based, v//vn
    EXPECT_EQ(std::signbit(parsed.mesh.vertices[3].y()), true);                 // -0 kept
    EXPECT_NE(readBytes(path).find("\nvn 0.33333 0.66667 0.66667\n"), std::string::npos);  // 5 decimals
}

TEST_F(ObjWriterTest, LargeMeshRoundTripsAndBytesDoNotDependOnThreads) {
    const TriangleMesh mesh = largeMesh(100003);  // several blocks, a partial last one
    const fs::path many = mDir / "many.obj", one = mDir / "one.obj";
    writeObj(mesh, many.string());
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        writeObj(mesh, one.string());
    }
    expectSameMesh(mesh, parseObj(many));
    EXPECT_EQ(readBytes(many), readBytes(one));
    writeObj(mesh, one.string());  // again: same bytes
    EXPECT_EQ(readBytes(many), readBytes(one));
}

TEST_F(ObjWriterTest, EmptyMeshIsAValidEmptyObj) {
    const fs::path path = mDir / "empty.obj";
    writeObj(TriangleMesh{}, path.string());
    ASSERT_TRUE(fs::exists(path));
    const ParsedObj parsed = parseObj(path);
    EXPECT_TRUE(parsed.mesh.vertices.empty());
    EXPECT_TRUE(parsed.mesh.triangles.empty());
    EXPECT_EQ(parsed.otherLines, 0u);
    EXPECT_GE(parsed.comments, 1u);  // says it is empty
    EXPECT_GT(fs::file_size(path), 0u);
}

TEST_F(ObjWriterTest, WithoutNormalsWritesPlainFaces) {
    TriangleMesh mesh = tetrahedron();
    mesh.normals.clear();
    const fs::path path = mDir / "plain.obj";
    writeObj(mesh, path.string());
    const std::string text = readBytes(path);
    EXPECT_EQ(text.find("vn "), std::string::npos);
    EXPECT_EQ(text.find("//"), std::string::npos);
    EXPECT_NE(text.find("\nf 1 3 2\n"), std::string::npos);
    expectSameMesh(mesh, parseObj(path));
}

TEST_F(ObjWriterTest, AtomicNoTemporaryFileLeft) {
    const fs::path path = mDir / "mesh.obj";
    {
        std::ofstream old(path);
        old << "old contents\n";
    }
    writeObj(tetrahedron(), path.string());
    EXPECT_EQ(files(), std::vector<std::string>{"mesh.obj"});
    EXPECT_EQ(parseObj(path).mesh.vertices.size(), 4u);  // replaced
}

TEST_F(ObjWriterTest, FailureThrowsOutputErrorAndLeavesNothing) {
    const fs::path path = mDir / "missing_folder" / "mesh.obj";
    EXPECT_THROW(writeObj(tetrahedron(), path.string()), OutputError);
    const fs::path blocker = mDir / "file";
    { std::ofstream(blocker) << "x"; }
    EXPECT_THROW(writeObj(tetrahedron(), (blocker / "mesh.obj").string()), OutputError);
    EXPECT_EQ(files(), std::vector<std::string>{"file"});
}

TEST_F(ObjWriterTest, InvalidMeshIsRejectedBeforeWriting) {
    TriangleMesh mesh = tetrahedron();
    mesh.triangles.push_back({0, 1, 4});
    const fs::path path = mDir / "bad.obj";
    EXPECT_THROW(writeObj(mesh, path.string()), std::invalid_argument);
    mesh = tetrahedron();
    mesh.normals.pop_back();
    EXPECT_THROW(writeObj(mesh, path.string()), std::invalid_argument);
    EXPECT_TRUE(files().empty());
}

// A mesh with a local origin far out: every "v" line reads back, as a double, as exactly
// origin + vertex (the world position the computation holds), not as a float of it.
TEST_F(ObjWriterTest, FarMeshWritesExactWorldVertices) {
    TriangleMesh mesh = tetrahedron();
    for (auto& v : mesh.vertices) v = v.cwiseMin(1e3f).cwiseMax(-1e3f);  // local coordinates
    mesh.origin = Eigen::Vector3d(1e5 + 0.0125, -1e5, 5e4 - 0.0125 * 3);
    const fs::path path = mDir / "far.obj";
    writeObj(mesh, path.string());
    std::ifstream in(path);
    std::size_t i = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("v ", 0) != 0) continue;
        std::istringstream words(line.substr(2));
        for (int k = 0; k < 3; ++k) {
            std::string text;
            words >> text;
            ASSERT_EQ(std::strtod(text.c_str(), nullptr), mesh.worldVertex(i)[k]) << line;
        }
        ++i;
    }
    EXPECT_EQ(i, mesh.vertices.size());
}

/// x y z of a binary PLY as written by writePly (the properties of its header), and its header.
std::pair<std::string, std::vector<Eigen::Vector3d>> readPlyPositions(const fs::path& path) {
    const std::string bytes = readBytes(path);
    const std::size_t body = bytes.find("end_header\n") + 11;
    const std::string header = bytes.substr(0, body);
    const bool isDouble = header.find("property double x") != std::string::npos;
    const std::size_t count = std::stoul(header.substr(header.find("element vertex ") + 15));
    std::size_t stride = isDouble ? 24 : 12;
    for (const char* p : {"property float nx", "property float vx"}) stride += header.find(p) != std::string::npos ? 12 : 0;
    std::vector<Eigen::Vector3d> out(count);
    for (std::size_t i = 0; i < count; ++i)
        for (int k = 0; k < 3; ++k) {
            if (isDouble) {
                std::memcpy(&out[i][k], bytes.data() + body + i * stride + 8 * k, 8);
            } else {
                float f;
                std::memcpy(&f, bytes.data() + body + i * stride + 4 * k, 4);
                out[i][k] = f;
            }
        }
    return {header, out};
}

// PLY x y z: float32 for a mesh at the origin (as before), double when float32 would round the
// world vertices by more than the limit; both read back to the world vertices within it.
TEST_F(ObjWriterTest, PlyPositionsAreDoubleOnlyWhenFloatLosesTooMuch) {
    TriangleMesh mesh = largeMesh(100);
    const double limit = 0.01 * 0.025;  // 0.01 r
    writePly(mesh, (mDir / "near.ply").string(), limit);
    auto [nearHeader, near] = readPlyPositions(mDir / "near.ply");
    EXPECT_NE(nearHeader.find("property float x"), std::string::npos);
    for (std::size_t i = 0; i < near.size(); ++i) ASSERT_EQ(near[i], mesh.worldVertex(i));
    mesh.origin = Eigen::Vector3d(1e4, 0, -1e5);  // float32 half-ulp at 1e5: 0.0039 > 0.00025
    writePly(mesh, (mDir / "far.ply").string(), limit);
    auto [farHeader, far] = readPlyPositions(mDir / "far.ply");
    EXPECT_NE(farHeader.find("property double x"), std::string::npos) << farHeader;
    for (std::size_t i = 0; i < far.size(); ++i) ASSERT_EQ(far[i], mesh.worldVertex(i));
    mesh.origin = Eigen::Vector3d(10, 0, 0);  // float32 half-ulp at 13: 5e-7 < 0.00025
    writePly(mesh, (mDir / "ten.ply").string(), limit);
    auto [tenHeader, ten] = readPlyPositions(mDir / "ten.ply");
    EXPECT_NE(tenHeader.find("property float x"), std::string::npos);
    for (std::size_t i = 0; i < ten.size(); ++i) ASSERT_LE((ten[i] - mesh.worldVertex(i)).norm(), limit);
}

}  // namespace
}  // namespace aniso
