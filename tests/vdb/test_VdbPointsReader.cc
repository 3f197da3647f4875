// OpenVDB points input (vdb/VdbPointsReader): .vdb files written by OpenVDB's own
// points::createPointDataGrid (tests/vdb/VdbPointsSample) read back through readParticleFile.
#include "VdbPointsSample.h"

#include "cache/ParticleValidation.h"
#include "core/Errors.h"
#include "formats/ParticleFileReader.h"
#include "vdb/VdbPointsReader.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

namespace aniso {
namespace {

namespace fs = std::filesystem;
using test::latticeSample;
using test::VdbPointsSample;
using test::writeVdbPointsSample;

std::string file(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / "aniso_test_vdb_points";
    fs::create_directories(dir);
    return (dir / name).string();
}

std::string written(const std::string& name, const VdbPointsSample& s) {
    const std::string path = file(name);
    writeVdbPointsSample(path, s);
    return path;
}

ParticleFrame read(const std::string& path, const std::string& grid = {}) {
    registerVdbPointsReader();
    ReadOptions options;
    options.vdbPointsGrid = grid;
    return readParticleFile(path, options);
}

template <typename F>
std::string inputErrorOf(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no InputError";
    return {};
}

/// Index of each id in `f` (the reader returns the tree's order, not the writer's).
std::map<std::int64_t, std::size_t> byId(const ParticleFrame& f) {
    std::map<std::int64_t, std::size_t> m;
    for (std::size_t i = 0; i < f.id.size(); ++i) m[f.id[i]] = i;
    return m;
}

/// Positions, velocities and extra pscale of `f` match the sample's, particle by particle (by id).
void expectMatches(const ParticleFrame& f, const VdbPointsSample& s, double positionTolerance) {
    ASSERT_EQ(f.size(), s.position.size());
    ASSERT_EQ(f.id.size(), s.id.size());
    const auto index = byId(f);
    ASSERT_EQ(index.size(), s.id.size()) << "ids are not unique";
    double worst = 0;
    for (std::size_t k = 0; k < s.id.size(); ++k) {
        const auto it = index.find(s.id[k]);
        ASSERT_NE(it, index.end()) << "id " << s.id[k] << " missing";
        const std::size_t i = it->second;
        worst = std::max(worst, (f.position[i] - s.position[k]).cwiseAbs().maxCoeff());
        if (!s.velocity.empty()) {
            EXPECT_EQ(f.velocity[i], s.velocity[k]) << "id " << s.id[k];
        }
    }
    EXPECT_LE(worst, positionTolerance);
}

TEST(VdbPointsReader, FloatAttributesRoundTripThroughTheTransform) {
    VdbPointsSample s = latticeSample(6, 0.05, Vec3d(0.3, -0.2, 1.1), 1);
    s.translation = Vec3d(0.01, -0.02, 0.03);  // index-to-world is more than a scale
    s.frameMetadata = 7;
    s.fpsMetadata = 24;
    const std::string path = written("float.vdb", s);
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::VdbPoints);
    const ParticleFrame f = read(path);
    // NullCodec float voxel offsets: world error about voxel * 2^-24, well below float32 of world.
    expectMatches(f, s, 1e-7);
    EXPECT_TRUE(f.position_is_double);
    EXPECT_DOUBLE_EQ(f.particle_radius, double(float(0.025)));  // pscale stored as float
    EXPECT_TRUE(f.particle_radius_stored);
    EXPECT_EQ(f.extra.count("pscale"), 0u) << "a uniform pscale is the radius, not an array";
    EXPECT_EQ(f.frame, 7);
    EXPECT_EQ(f.fps, 24);
    EXPECT_TRUE(std::isnan(f.time));
}

TEST(VdbPointsReader, DoubleAttributesInt64IdsAndVaryingPscale) {
    VdbPointsSample s = latticeSample(5, 0.02, Vec3d(-1, 2, 0.5), 2, /*varyingPscale=*/true);
    s.doubleAttributes = true;
    for (auto& id : s.id) id += 10'000'000'000;  // beyond int32
    for (auto& v : s.velocity) v *= 3.0f;
    const ParticleFrame f = read(written("double.vdb", s));
    expectMatches(f, s, 1e-7);
    ASSERT_EQ(f.extra.count("pscale"), 1u);
    const auto index = byId(f);
    std::vector<double> sorted = s.pscale;
    for (std::size_t k = 0; k < s.id.size(); ++k) EXPECT_EQ(f.extra.at("pscale")[index.at(s.id[k])], s.pscale[k]);
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    EXPECT_EQ(f.particle_radius, sorted[sorted.size() / 2]);  // 125 values: the middle one
    EXPECT_EQ(f.frame, ParticleFrame::kNoFrame);
}

TEST(VdbPointsReader, FarFromTheOriginKeepsDoublePrecision) {
    // At 1e5 a float32 world coordinate is 0.0078 off (0.16 spacing); voxel offsets keep ~1e-9.
    const VdbPointsSample s = latticeSample(4, 0.05, Vec3d(1e5, -2e5, 3e5), 3);
    expectMatches(read(written("far.vdb", s)), s, 1e-6);
}

TEST(VdbPointsReader, FixedPointPositionsWithinTheirQuantisation) {
    VdbPointsSample s = latticeSample(4, 0.05, Vec3d(0, 0, 0), 4);
    s.fixedPointPositions = true;  // 16-bit offsets in the voxel: step voxel / 65535
    expectMatches(read(written("fixed.vdb", s)), s, s.voxelSize / 65535.0);
}

TEST(VdbPointsReader, FirstPointDataGridByNameOrTheNamedOne) {
    VdbPointsSample s = latticeSample(3, 0.05, Vec3d(0, 0, 0), 5);
    s.leadingFogGrid = true;    // a FloatGrid first: skipped
    s.secondPointsGrid = true;  // "other", written after "points": the same points moved by +1 in x
    const std::string path = written("two.vdb", s);
    VdbPointsSample shifted = s;
    for (auto& p : shifted.position) p.x() += 1;
    expectMatches(read(path), shifted, 1e-7);  // "other" < "points" by name
    expectMatches(read(path, "points"), s, 1e-7);
    expectMatches(read(path, "other"), shifted, 1e-7);
    const std::string msg = inputErrorOf([&] { read(path, "fluid"); });
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("no PointDataGrid named 'fluid'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'other', 'points'"), std::string::npos) << msg;
}

TEST(VdbPointsReader, NoPointDataGridNamesTheGridsItHas) {
    VdbPointsSample s = latticeSample(2, 0.05, Vec3d(0, 0, 0), 6);
    s.withoutPoints = true;
    s.leadingFogGrid = true;
    const std::string path = written("fog_only.vdb", s);
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::VdbPoints);
    const std::string msg = inputErrorOf([&] { read(path); });
    EXPECT_NE(msg.find(path + ": no PointDataGrid"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'density' (float)"), std::string::npos) << msg;
}

TEST(VdbPointsReader, PointDataGridWithoutPositions) {
    VdbPointsSample s = latticeSample(2, 0.05, Vec3d(0, 0, 0), 7);
    s.renamePositions = true;
    const std::string path = written("no_p.vdb", s);
    const std::string msg = inputErrorOf([&] { read(path); });
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("no position attribute 'P'"), std::string::npos) << msg;
}

TEST(VdbPointsReader, NaNPositionsAreReportedOrDroppedByValidation) {
    VdbPointsSample s = latticeSample(3, 0.05, Vec3d(0, 0, 0), 8);
    s.nanPositions = 2;
    const std::string path = written("nan.vdb", s);
    ParticleFrame f = read(path);
    ASSERT_EQ(f.size(), s.position.size());
    const std::string msg = inputErrorOf([&] { ParticleFrame g = f; validateFrame(g, path, false); });
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
    EXPECT_EQ(validateFrame(f, path, true), 2u);
    EXPECT_EQ(f.size(), s.position.size() - 2);
}

TEST(VdbPointsReader, TruncatedFileIsAnInputError) {
    const std::string good = written("whole.vdb", latticeSample(6, 0.05, Vec3d(0, 0, 0), 9));
    std::ifstream in(good, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const std::size_t keep : {std::size_t(8), std::size_t(40), bytes.size() / 2, bytes.size() - 10}) {
        const std::string cut = file("cut_" + std::to_string(keep) + ".vdb");
        std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(keep));
        const std::string msg = inputErrorOf([&] { read(cut); });
        EXPECT_NE(msg.find(cut), std::string::npos) << keep << ": " << msg;
    }
}

TEST(VdbPointsReader, SameFrameForOneAndTwoThreads) {
    const std::string path = written("threads.vdb", latticeSample(12, 0.05, Vec3d(0.5, 0, 0), 10, true));
    ParticleFrame one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = read(path);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = read(path);
    }
    EXPECT_EQ(one.position, two.position);
    EXPECT_EQ(one.velocity, two.velocity);
    EXPECT_EQ(one.id, two.id);
    EXPECT_EQ(one.extra, two.extra);
}

}  // namespace
}  // namespace aniso
