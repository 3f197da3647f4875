// The .usda writer's own rules (io/UsdaWriter.h); that the files are valid USD is tested
// with Pixar's usd-core in tests/usd/usd_test.py.
#include "../cache/TestDir.h"
#include "core/Errors.h"
#include "io/UsdaWriter.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

using namespace aniso;

namespace {

class UsdaWriter : public TestDir {};

TriangleMesh triangle() {
    TriangleMesh m;
    m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
    m.velocities = {{0.5f, 0, 0}, {0.5f, 0, 0}, {0.5f, 0, 0}};
    m.triangles = {{0, 1, 2}};
    return m;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

// Anchored relative paths ("./", "../"), never a bare name (USD would look it up on its search
// path too); a layer written in place (/dev/stdout) gets the absolute path.
TEST(UsdAssetPath, RelativeToTheLayersFolder) {
    EXPECT_EQ(usdAssetPath("/a/b/f.usda", "/a/b/f.vdb"), "./f.vdb");
    EXPECT_EQ(usdAssetPath("/a/b/f.usda", "/a/b/vdb/f.vdb"), "./vdb/f.vdb");
    EXPECT_EQ(usdAssetPath("/a/usd/f.usda", "/a/mesh/f.vdb"), "../mesh/f.vdb");
    EXPECT_EQ(usdAssetPath("/a/usd/./x/../f.usda", "/a/mesh//f.vdb"), "../mesh/f.vdb");
    EXPECT_EQ(usdAssetPath("/dev/stdout", "/a/mesh/f.vdb"), "/a/mesh/f.vdb");
    const std::string cwd = std::filesystem::current_path().generic_string();
    EXPECT_EQ(usdAssetPath("u/f.usda", "m/f.vdb"), "../m/f.vdb");
    EXPECT_EQ(usdAssetPath("/dev/stdout", "m/f.vdb"), cwd + "/m/f.vdb");
}

// A numbered frame's values are time samples at it (value clips need samples), with the
// matching start/end time codes; without a frame number they are default values.
TEST_F(UsdaWriter, TimeSamplesOnlyWithATimeCode) {
    UsdFrameOptions o;
    o.timeCode = 12;
    o.framesPerSecond = 25;
    writeUsda(triangle(), file("t.usda"), o);
    const std::string timed = slurp(file("t.usda"));
    EXPECT_NE(timed.find("point3f[] points.timeSamples = {\n            12: [(0, 0, 0), (1, 0, 0), (0, 1, 0)],"),
              std::string::npos) << timed;
    EXPECT_NE(timed.find("startTimeCode = 12\n"), std::string::npos);
    EXPECT_NE(timed.find("timeCodesPerSecond = 25\n"), std::string::npos);
    EXPECT_EQ(timed.find("points = "), std::string::npos);

    o.timeCode.reset();
    o.framesPerSecond = std::numeric_limits<double>::quiet_NaN();
    writeUsda(triangle(), file("d.usda"), o);
    const std::string plain = slurp(file("d.usda"));
    EXPECT_NE(plain.find("point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n"), std::string::npos) << plain;
    EXPECT_EQ(plain.find("timeSamples"), std::string::npos);
    EXPECT_EQ(plain.find("TimeCode"), std::string::npos);
    EXPECT_EQ(plain.find("timeCodesPerSecond"), std::string::npos);
}

// --skip-existing's test: a whole file, not a cut one or another program's.
TEST_F(UsdaWriter, CompleteFileIsRecognised) {
    writeUsda(triangle(), file("f.usda"), UsdFrameOptions{});
    EXPECT_TRUE(completeUsda(file("f.usda")));
    const std::string text = slurp(file("f.usda"));
    for (std::size_t cut : {text.size() - 1, text.size() / 2, std::size_t(4)}) {
        std::ofstream(file("cut.usda"), std::ios::binary) << text.substr(0, cut);
        EXPECT_FALSE(completeUsda(file("cut.usda"))) << cut;
    }
    std::ofstream(file("other.usda")) << "#usda 1.0\ndef Xform \"x\" {}\n";
    EXPECT_FALSE(completeUsda(file("other.usda")));
    EXPECT_FALSE(completeUsda(file("missing.usda")));
    EXPECT_EQ(listing(), (std::vector<std::string>{"cut.usda", "f.usda", "other.usda"}));  // no temporaries
}

TEST_F(UsdaWriter, RefusesWhatUsdCannotHold) {
    UsdFrameOptions o;
    o.upAxis = 'X';
    EXPECT_THROW(writeUsda(triangle(), file("a.usda"), o), UsageError);
    o = UsdFrameOptions{};
    o.metersPerUnit = 0;
    EXPECT_THROW(writeUsda(triangle(), file("a.usda"), o), UsageError);
    o = UsdFrameOptions{};
    o.vdbAssetPath = "./a.vdb";
    o.fields = {{"bad name", "float", "", ""}};
    EXPECT_THROW(writeUsda(triangle(), file("a.usda"), o), UsageError);
    o.fields = {{"surface", "float", "levelSet", ""}};
    o.vdbAssetPath = "./a@@@b.vdb";
    EXPECT_THROW(writeUsda(triangle(), file("a.usda"), o), UsageError);
    o.vdbAssetPath = "./a@b.vdb";  // one '@': quoted as @@@...@@@
    writeUsda(triangle(), file("a.usda"), o);
    EXPECT_NE(slurp(file("a.usda")).find("asset filePath = @@@./a@b.vdb@@@"), std::string::npos);
    EXPECT_THROW(writeUsda(triangle(), file("a.usda") + "/x.usda", UsdFrameOptions{}), OutputError);  // a file as folder
}

// The long arrays, formatted in parallel blocks (8,192 items, 2 blocks a thread a batch), are the text
// std::to_chars gives item by item: a mesh of 140,000 vertices (past one batch) with floats of
// many binades, signs and lengths, and indices of 1 to 6 digits.
TEST_F(UsdaWriter, LongArraysAreToCharsTextInOrder) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> mantissa(1, 2);
    std::uniform_int_distribution<int> exponent(-30, 20), sign(0, 1);
    const auto value = [&] {
        const float v = std::ldexp(mantissa(rng), exponent(rng));
        return sign(rng) ? -v : v;
    };
    TriangleMesh m;
    const std::size_t n = 140000;
    for (std::size_t i = 0; i < n; ++i) {
        m.vertices.emplace_back(value(), value(), i % 97 == 0 ? 0.0f : value());
        m.normals.emplace_back(value(), value(), value());
        m.velocities.emplace_back(value(), value(), value());
    }
    std::uniform_int_distribution<std::uint32_t> index(0, std::uint32_t(n - 1));
    for (std::size_t t = 0; t < n + 7; ++t) m.triangles.push_back({index(rng), std::uint32_t(t % 10), index(rng)});
    writeUsda(m, file("long.usda"), UsdFrameOptions());
    const std::string text = slurp(file("long.usda"));

    const auto number = [](auto v) {
        char buffer[32];
        return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, v).ptr);
    };
    const auto tuples = [&](const std::vector<Eigen::Vector3f>& values) {
        std::string s = "[";
        for (std::size_t i = 0; i < values.size(); ++i)
            s += (i ? ", (" : "(") + number(values[i][0]) + ", " + number(values[i][1]) + ", " + number(values[i][2]) + ")";
        return s + "]\n";
    };
    std::string counts = "[", indices = "[";
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        counts += t ? ", 3" : "3";
        indices += (t ? ", " : "") + number(m.triangles[t][0]) + ", " + number(m.triangles[t][1]) + ", " +
                   number(m.triangles[t][2]);
    }
    EXPECT_NE(text.find("int[] faceVertexCounts = " + counts + "]\n"), std::string::npos);
    EXPECT_NE(text.find("int[] faceVertexIndices = " + indices + "]\n"), std::string::npos);
    EXPECT_NE(text.find("normal3f[] normals = " + tuples(m.normals)), std::string::npos);
    EXPECT_NE(text.find("point3f[] points = " + tuples(m.vertices)), std::string::npos);
    EXPECT_NE(text.find("vector3f[] velocities = " + tuples(m.velocities)), std::string::npos);
}
