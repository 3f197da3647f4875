// H5Part cache: round trips, layout rules of docs/cache_format.md, errors, atomic writes.
#include "RawH5.h"
#include "TestDir.h"
#include "cache/H5PartCache.h"
#include "core/Errors.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <thread>
#include <sys/stat.h>

using namespace aniso;

namespace {

/// A frame with every array and attribute set; positions exactly representable in float32
/// unless `doublePrecision` (then they need float64).
ParticleFrame fullFrame(std::size_t n, bool doublePrecision, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-5.0f, 5.0f);
    ParticleFrame f;
    for (std::size_t i = 0; i < n; ++i) {
        Vec3d p(u(rng), u(rng), u(rng));
        if (doublePrecision) p += Vec3d(1e-12, 3e-13, -7e-11);
        f.position.push_back(p);
        f.id.push_back(static_cast<std::int64_t>(i) * 1000003 + (std::int64_t(1) << 40));
        f.velocity.emplace_back(u(rng), u(rng), u(rng));
        f.density.push_back(1000.0f + u(rng));
        f.mass.push_back(0.001f * (1 + u(rng) * 0.01f));
        f.extra["temperature"].push_back(300.0 + 1e-9 * static_cast<double>(i));
        f.extra["phase"].push_back(static_cast<double>(i % 3));
    }
    f.particle_radius = 0.0125;
    f.rest_density = 998.2;
    f.fps = 24.0;
    f.time = 12.0 / 24.0 + 1e-15;
    f.frame = 12;
    f.scene = "dam_break v2 (ünïcode)";
    f.position_is_double = doublePrecision;
    return f;
}

void expectSameFrame(const ParticleFrame& a, const ParticleFrame& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (a.position_is_double) {
            EXPECT_EQ(a.position[i], b.position[i]) << i;
        } else {
            EXPECT_EQ(a.position[i].cast<float>(), b.position[i].cast<float>()) << i;
        }
    }
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.velocity, b.velocity);
    EXPECT_EQ(a.density, b.density);
    EXPECT_EQ(a.mass, b.mass);
    EXPECT_EQ(a.extra, b.extra);
    auto same = [](double x, double y) { return (std::isnan(x) && std::isnan(y)) || x == y; };
    EXPECT_TRUE(same(a.particle_radius, b.particle_radius)) << a.particle_radius << " vs " << b.particle_radius;
    EXPECT_TRUE(same(a.rest_density, b.rest_density)) << a.rest_density << " vs " << b.rest_density;
    EXPECT_TRUE(same(a.fps, b.fps)) << a.fps << " vs " << b.fps;
    EXPECT_TRUE(same(a.time, b.time)) << a.time << " vs " << b.time;
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.scene, b.scene);
    EXPECT_EQ(a.position_is_double, b.position_is_double);
}

/// HDF5 type of attribute `attr` on `object` ("/" or "/Step#0"): class and size in bytes.
std::pair<H5T_class_t, std::size_t> attrType(const std::string& path, const std::string& object,
                                             const std::string& attr) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t a = H5Aopen_by_name(f, object.c_str(), attr.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    std::pair<H5T_class_t, std::size_t> result{H5T_NO_CLASS, 0};
    if (a >= 0) {
        const hid_t t = H5Aget_type(a);
        result = {H5Tget_class(t), H5Tget_size(t)};
        H5Tclose(t);
        H5Aclose(a);
    }
    H5Fclose(f);
    return result;
}

std::pair<H5T_class_t, std::size_t> datasetType(const std::string& path, const std::string& name) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    std::pair<H5T_class_t, std::size_t> result{H5T_NO_CLASS, 0};
    if (d >= 0) {
        const hid_t t = H5Dget_type(d);
        result = {H5Tget_class(t), H5Tget_size(t)};
        H5Tclose(t);
        H5Dclose(d);
    }
    H5Fclose(f);
    return result;
}

/// Names of the links in group `object`, and names of its attributes.
std::vector<std::string> names(const std::string& path, const std::string& object, bool attributes) {
    std::vector<std::string> out;
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t g = H5Oopen(f, object.c_str(), H5P_DEFAULT);
    auto linkCb = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
    };
    auto attrCb = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
    };
    if (attributes)
        H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, attrCb, &out);
    else
        H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, linkCb, &out);
    H5Oclose(g);
    H5Fclose(f);
    return out;
}

class H5Part : public TestDir {};

}  // namespace

// ---- round trips ---------------------------------------------------------------------------

TEST_F(H5Part, RoundTripFloat32KeepsEveryArrayAndAttribute) {
    const ParticleFrame f = fullFrame(500, false);
    const std::string path = file("f32.h5part");
    writeH5Part(path, f);
    const ParticleFrame back = readH5PartStep(path, 0);
    expectSameFrame(f, back);
    EXPECT_FALSE(back.position_is_double);
    EXPECT_EQ(datasetType(path, "/Step#0/x"), std::make_pair(H5T_FLOAT, std::size_t(4)));
}

TEST_F(H5Part, Float32CoordinatesAreRoundedToFloat) {
    ParticleFrame f;
    f.position = {Vec3d(0.1, 1.0 / 3.0, 1e-9)};
    const std::string path = file("round.h5part");
    writeH5Part(path, f);
    const ParticleFrame back = readH5PartStep(path);
    EXPECT_EQ(back.position[0], f.position[0].cast<float>().cast<double>());
    EXPECT_NE(back.position[0], f.position[0]);
}

TEST_F(H5Part, RoundTripFloat64KeepsFullPrecision) {
    const ParticleFrame f = fullFrame(300, true, 2);
    const std::string path = file("f64.h5part");
    writeH5Part(path, f);
    const ParticleFrame back = readH5PartStep(path, 0);
    expectSameFrame(f, back);
    EXPECT_TRUE(back.position_is_double);
    for (const char* axis : {"/Step#0/x", "/Step#0/y", "/Step#0/z"})
        EXPECT_EQ(datasetType(path, axis), std::make_pair(H5T_FLOAT, std::size_t(8))) << axis;
}

TEST_F(H5Part, AbsentArraysAndAttributesStayAbsent) {
    ParticleFrame f;
    f.position = {Vec3d(1, 2, 3), Vec3d(4, 5, 6)};
    const std::string path = file("minimal.h5part");
    writeH5Part(path, f);
    const ParticleFrame back = readH5PartStep(path);
    EXPECT_EQ(back.size(), 2u);
    EXPECT_TRUE(back.id.empty() && back.velocity.empty() && back.density.empty() && back.mass.empty());
    EXPECT_TRUE(back.extra.empty());
    EXPECT_TRUE(std::isnan(back.particle_radius) && std::isnan(back.rest_density) && std::isnan(back.fps));
    EXPECT_EQ(back.frame, ParticleFrame::kNoFrame);
    EXPECT_TRUE(back.scene.empty());
    // TimeValue is always written (ParaView animates by it): unknown time falls back to the step index.
    EXPECT_EQ(back.time, 0.0);
    EXPECT_EQ(names(path, "/", true), std::vector<std::string>{});
    EXPECT_EQ(names(path, "/Step#0", true), std::vector<std::string>{"TimeValue"});
}

TEST_F(H5Part, UnknownTimeIsHoudinisFrameToTime) {
    // (frame - 1) / fps, as aniso_sph and the Houdini export write it: frame 1 is t = 0.
    for (const auto& [frame, fps] : {std::pair<std::int64_t, double>{36, 24}, {1, 24}, {-11, 25}, {1001, 30}}) {
        ParticleFrame f;
        f.position = {Vec3d(1, 2, 3)};
        f.frame = frame;
        f.fps = fps;
        const std::string path = file("t.h5part");
        writeH5Part(path, f);
        EXPECT_EQ(readH5PartStep(path).time, double(frame - 1) / fps) << frame << " at " << fps;
    }
}

TEST_F(H5Part, ZeroParticlesIsAValidEmptyFrame) {
    ParticleFrame f;
    f.frame = 3;
    f.particle_radius = 0.5;
    f.position_is_double = true;
    const std::string path = file("empty.h5part");
    writeH5Part(path, f);
    const ParticleFrame back = readH5PartStep(path);
    EXPECT_TRUE(back.empty());
    EXPECT_EQ(back.frame, 3);
    EXPECT_EQ(back.particle_radius, 0.5);
    EXPECT_TRUE(back.position_is_double);

    // Also when another tool wrote it (0-length datasets).
    const std::string other = file("other_empty.h5part");
    {
        rawh5::File raw(other);
        rawh5::step(raw.id, "Step#0", 0);
    }
    EXPECT_TRUE(readH5PartStep(other).empty());
}

// ---- multi-step and per-frame layout -------------------------------------------------------

TEST_F(H5Part, MultiStepFileKeepsEachStep) {
    std::vector<ParticleFrame> frames;
    const std::size_t counts[3] = {17, 0, 40};
    for (int k = 0; k < 3; ++k) {
        ParticleFrame f = fullFrame(counts[k], k == 2, 10 + k);
        f.frame = 100 + k;
        f.time = (100 + k) / 24.0;
        frames.push_back(f);
    }
    frames[1].particle_radius = 0.02;  // per-step attribute differing from the root's
    frames[2].scene = "";
    frames[2].rest_density = std::numeric_limits<double>::quiet_NaN();
    const std::string path = file("multi.h5part");
    writeH5PartSteps(path, frames);

    EXPECT_EQ(h5partStepCount(path), 3);
    EXPECT_EQ(names(path, "/", false), (std::vector<std::string>{"Step#0", "Step#1", "Step#2"}));
    for (int k = 0; k < 3; ++k) {
        SCOPED_TRACE(k);
        expectSameFrame(frames[k], readH5PartStep(path, k));
        expectSameFrame(frames[k], readH5PartFrame(path, 100 + k));
        EXPECT_EQ(attrType(path, "/Step#" + std::to_string(k), "TimeValue"),
                  std::make_pair(H5T_FLOAT, std::size_t(8)));
    }
    const std::string msg = thrownMessage<InputError>([&] { readH5PartStep(path, 3); });
    EXPECT_CONTAINS(msg, path);
    EXPECT_CONTAINS(msg, "no such step");
    const std::string msg2 = thrownMessage<InputError>([&] { readH5PartFrame(path, 99); });
    EXPECT_CONTAINS(msg2, path);
    EXPECT_CONTAINS(msg2, "frame 99");
}

TEST_F(H5Part, PerFrameFileHasExactlyStep0AndParaViewAttributes) {
    const std::string path = file("cache.0012.h5part");
    writeH5Part(path, fullFrame(10, false));
    EXPECT_EQ(h5partStepCount(path), 1);
    EXPECT_EQ(names(path, "/", false), std::vector<std::string>{"Step#0"});
    EXPECT_EQ(attrType(path, "/Step#0", "TimeValue"), std::make_pair(H5T_FLOAT, std::size_t(8)));
    // The frame number is stored under `frame` (int64), never under a name VisIt takes as a time.
    EXPECT_EQ(attrType(path, "/Step#0", "frame"), std::make_pair(H5T_INTEGER, std::size_t(8)));
    for (const std::string& a : names(path, "/Step#0", true))
        if (a != "TimeValue") {
            EXPECT_FALSE(a.rfind("Time", 0) == 0 || a.rfind("time", 0) == 0) << a;
        }
    // Coordinates x y z, one 3-component velocity for ParaView, int64 ids.
    const auto datasets = names(path, "/Step#0", false);
    for (const char* n : {"x", "y", "z", "id", "velocity_0", "velocity_1", "velocity_2", "density", "mass"})
        EXPECT_NE(std::find(datasets.begin(), datasets.end(), n), datasets.end()) << n;
    EXPECT_EQ(datasetType(path, "/Step#0/id"), std::make_pair(H5T_INTEGER, std::size_t(8)));
    // Per-file attributes on the root group.
    EXPECT_EQ(names(path, "/", true), (std::vector<std::string>{"fps", "particle_radius", "rest_density", "scene"}));
    // HDF5 1.8 file format (superblock 2): checksummed metadata, so corruption is detected.
    const hid_t h = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    H5F_info2_t info;
    ASSERT_GE(H5Fget_info2(h, &info), 0);
    H5Fclose(h);
    EXPECT_EQ(info.super.version, 2u);
    // The frame is found by its attribute, not by the step index.
    EXPECT_EQ(readH5PartFrame(path, 12).frame, 12);
    EXPECT_THROW(readH5PartFrame(path, 0), InputError);
}

// Issue 17 item 10: frames of a multi-step file were found in O(steps^2) (--frames 1-20 of a
// 4,000-step file: minutes). The step index is built once per file: reading all K frames
// visits O(K) links and groups, counted by h5partIndexVisits (a count, not a time).
TEST_F(H5Part, ReadingEveryFrameOfAManyStepFileIsLinearInSteps) {
    const int steps = 4000;
    std::vector<ParticleFrame> frames(steps);
    for (int k = 0; k < steps; ++k) {
        frames[k].position = {Vec3d(k, 0, 0)};
        frames[k].frame = steps - k;  // frames in reverse: the step is found by its attribute
        frames[k].particle_radius = 0.1;
    }
    const std::string path = file("many.h5part");
    writeH5PartSteps(path, frames);
    const std::uint64_t before = h5partIndexVisits();
    EXPECT_EQ(h5partStepCount(path), steps);
    for (int f = 1; f <= steps; ++f) {
        const ParticleFrame read = readH5PartFrame(path, f);
        ASSERT_EQ(read.frame, f);
        ASSERT_EQ(read.position.at(0).x(), steps - f);
    }
    for (int k = 0; k < steps; k += 97) EXPECT_EQ(readH5PartStep(path, k).frame, steps - k);
    const std::uint64_t visits = h5partIndexVisits() - before;
    EXPECT_GE(visits, std::uint64_t(steps));      // the index was built (the counter counts)
    EXPECT_LE(visits, std::uint64_t(2 * steps));  // once: one root link and one group per step
    // A file written over the same path is another file: indexed again.
    frames.resize(3);
    frames[2].frame = 77777;
    writeH5PartSteps(path, frames);
    EXPECT_EQ(h5partStepCount(path), 3);
    EXPECT_EQ(readH5PartFrame(path, 77777).position.at(0).x(), 2);
    EXPECT_THROW(readH5PartFrame(path, 1), InputError);
}

// Issue 17 item 12: two steps with the same frame attribute silently gave the first.
TEST_F(H5Part, TwoStepsWithTheSameFrameAreAnInputError) {
    std::vector<ParticleFrame> frames(4);
    for (int k = 0; k < 4; ++k) frames[k].position = {Vec3d(k, 0, 0)}, frames[k].frame = 10 + k;
    frames[3].frame = 11;  // Step#1 and Step#3
    const std::string path = file("twice.h5part");
    writeH5PartSteps(path, frames);
    const std::string msg = thrownMessage<InputError>([&] { readH5PartFrame(path, 11); });
    EXPECT_CONTAINS(msg, path);
    EXPECT_CONTAINS(msg, "frame 11: steps Step#1 and Step#3 both have frame attribute 11");
    EXPECT_EQ(readH5PartFrame(path, 12).position.at(0).x(), 2);  // the other frames are unambiguous
}

TEST_F(H5Part, FrameWithoutFrameAttributesIsTheStepIndex) {
    const std::string path = file("noframes.h5part");
    {
        rawh5::File raw(path);
        rawh5::step(raw.id, "Step#0", 2);
        rawh5::step(raw.id, "Step#1", 5);
    }
    EXPECT_EQ(readH5PartFrame(path, 1).size(), 5u);
    EXPECT_THROW(readH5PartFrame(path, 2), InputError);
}

TEST_F(H5Part, ReadsCoordsNamesAndOtherToolsTypes) {
    const std::string path = file("coords.h5part");
    {
        rawh5::File raw(path);
        rawh5::Group g(raw.id, "Step#0");
        rawh5::attribute(g.id, "TimeValue", H5T_IEEE_F32LE, 0.25);  // tolerated on read
        rawh5::attribute(g.id, "frame", H5T_STD_I32LE, 7);
        for (const char* n : {"coords_0", "coords_1", "coords_2"}) rawh5::dataset(g.id, n, H5T_IEEE_F64LE, {1, 2, 3});
        rawh5::dataset(g.id, "id", H5T_STD_I32LE, {5, 6, 7});
        rawh5::dataset(g.id, "h", H5T_IEEE_F32LE, {0.5, 0.5, 0.5});
        rawh5::dataset(g.id, "matrix", H5T_IEEE_F32LE, {1, 2, 3, 4, 5, 6}, {3, 2});  // not per-particle: skipped
        rawh5::dataset(g.id, "scalar", H5T_IEEE_F32LE, {1});                        // length 1 != 3: skipped
    }
    const ParticleFrame f = readH5PartStep(path);
    ASSERT_EQ(f.size(), 3u);
    EXPECT_EQ(f.position[2], Vec3d(3, 3, 3));
    EXPECT_TRUE(f.position_is_double);
    EXPECT_EQ(f.id, (std::vector<std::int64_t>{5, 6, 7}));
    EXPECT_EQ(f.time, 0.25);
    EXPECT_EQ(f.frame, 7);
    EXPECT_EQ(f.extra.size(), 1u);
    EXPECT_EQ(f.extra.at("h"), (std::vector<double>{0.5, 0.5, 0.5}));
}

// ---- errors: every one an InputError naming the file and the problem -------------------------

namespace {
void expectInputError(const std::string& path, const std::string& problem) {
    const std::string msg = thrownMessage<InputError>([&] { readH5PartStep(path, 0); });
    EXPECT_CONTAINS(msg, path);
    EXPECT_CONTAINS(msg, problem);
    const std::string msg2 = thrownMessage<InputError>([&] { h5partStepCount(path); readH5PartFrame(path, 0); });
    EXPECT_CONTAINS(msg2, path);
}
}  // namespace

TEST_F(H5Part, MissingFile) { expectInputError(file("nope.h5part"), "no such file"); }

TEST_F(H5Part, Directory) { expectInputError(dir.string(), "is a directory"); }

TEST_F(H5Part, EmptyFile) {
    writeText(file("empty.h5part"), "");
    expectInputError(file("empty.h5part"), "empty file");
}

TEST_F(H5Part, TextFile) {
    writeText(file("notes.h5part"), "x y z\n1 2 3\n");
    expectInputError(file("notes.h5part"), "not an HDF5 file");
}

TEST_F(H5Part, TruncatedFileAtManyLengths) {
    const std::string good = file("good.h5part");
    writeH5Part(good, fullFrame(2000, false));
    const std::string bytes = readBytes(good);
    const std::string path = file("cut.h5part");
    writeText(path, bytes.substr(0, bytes.size() / 2));
    expectInputError(path, "truncated");
    for (std::size_t k = 1; k < 32; ++k) {  // never a crash, always an InputError
        writeText(path, bytes.substr(0, bytes.size() * k / 32));
        const std::string msg = thrownMessage<InputError>([&] { readH5PartStep(path); });
        EXPECT_CONTAINS(msg, path) << k;
    }
}

TEST_F(H5Part, GarbageAfterTheHdf5Signature) {
    const std::string good = file("good.h5part");
    writeH5Part(good, fullFrame(100, false));
    std::string bytes = readBytes(good);
    std::mt19937 rng(5);
    for (int trial = 0; trial < 20; ++trial) {
        std::string bad = bytes;
        for (std::size_t i = 96 + trial * 37; i < bad.size(); i += 61) bad[i] = static_cast<char>(rng());
        const std::string path = file("bad" + std::to_string(trial) + ".h5part");
        writeText(path, bad);
        try {  // may read (corrupted numbers) or throw InputError; must not crash or throw else
            readH5PartStep(path);
        } catch (const InputError& e) {
            EXPECT_CONTAINS(std::string(e.what()), path);
        }
    }
}

TEST_F(H5Part, MissingY) {
    const std::string path = file("noy.h5part");
    {
        rawh5::File raw(path);
        rawh5::Group g(raw.id, "Step#0");
        rawh5::dataset(g.id, "x", H5T_IEEE_F32LE, {1, 2});
        rawh5::dataset(g.id, "z", H5T_IEEE_F32LE, {1, 2});
    }
    expectInputError(path, "step 0: missing dataset y");
}

TEST_F(H5Part, DifferentLengths) {
    const std::string path = file("len.h5part");
    {
        rawh5::File raw(path);
        rawh5::Group g(raw.id, "Step#0");
        rawh5::dataset(g.id, "x", H5T_IEEE_F32LE, {1, 2, 3});
        rawh5::dataset(g.id, "y", H5T_IEEE_F32LE, {1, 2, 3});
        rawh5::dataset(g.id, "z", H5T_IEEE_F32LE, {1, 2});
    }
    expectInputError(path, "dataset z has 2 values but x has 3");
}

TEST_F(H5Part, OptionalArrayOfWrongLength) {
    const std::string path = file("vel.h5part");
    {
        rawh5::File raw(path);
        rawh5::step(raw.id, "Step#0", 3);
        const hid_t g = H5Gopen2(raw.id, "Step#0", H5P_DEFAULT);
        rawh5::dataset(g, "density", H5T_IEEE_F32LE, {1, 2});
        H5Gclose(g);
    }
    expectInputError(path, "dataset density has 2 values");
}

TEST_F(H5Part, IntegerCoordinates) {
    const std::string path = file("int.h5part");
    {
        rawh5::File raw(path);
        rawh5::step(raw.id, "Step#0", 4, H5T_STD_I32LE);
    }
    expectInputError(path, "coordinates must be float32 or float64");
}

TEST_F(H5Part, TwoDimensionalCoordinates) {
    const std::string path = file("2d.h5part");
    {
        rawh5::File raw(path);
        rawh5::Group g(raw.id, "Step#0");
        for (const char* n : {"x", "y", "z"}) rawh5::dataset(g.id, n, H5T_IEEE_F32LE, {1, 2, 3, 4, 5, 6}, {2, 3});
    }
    expectInputError(path, "dataset x is 2x3 (2-D)");
}

TEST_F(H5Part, NotAnH5PartLayout) {
    const std::string none = file("none.h5");
    { rawh5::File raw(none); }
    expectInputError(none, "no Step#0");

    const std::string padded = file("padded.h5part");
    {
        rawh5::File raw(padded);
        rawh5::step(raw.id, "Step#0000", 3);
    }
    expectInputError(padded, "zero-padded");

    const std::string gap = file("gap.h5part");
    {
        rawh5::File raw(gap);
        rawh5::step(raw.id, "Step#1", 3);
        rawh5::step(raw.id, "Step#2", 3);
    }
    expectInputError(gap, "not contiguous");
}

// ---- writing: atomic, and refusing what could not be read back -----------------------------

TEST_F(H5Part, WriteLeavesNoTemporaryFileAndReplacesAtomically) {
    const std::string path = file("out.h5part");
    writeH5Part(path, fullFrame(10, false));
    EXPECT_EQ(listing(), std::vector<std::string>{"out.h5part"});
    writeH5PartSteps(path, {fullFrame(3, true), fullFrame(4, true)});  // overwrite
    EXPECT_EQ(listing(), std::vector<std::string>{"out.h5part"});
    EXPECT_EQ(h5partStepCount(path), 2);
}

TEST_F(H5Part, FailedWriteKeepsTheExistingFile) {
    const std::string path = file("keep.h5part");
    const ParticleFrame original = fullFrame(20, false);
    writeH5Part(path, original);
    const std::string before = readBytes(path);

    ParticleFrame bad = fullFrame(20, false);
    bad.density.pop_back();  // 19 densities for 20 particles
    const std::string msg = thrownMessage<OutputError>([&] { writeH5Part(path, bad); });
    EXPECT_CONTAINS(msg, path);
    EXPECT_CONTAINS(msg, "density has 19 values for 20 particles");

    ParticleFrame reserved = fullFrame(20, false);
    reserved.extra["x"] = std::vector<double>(20, 0.0);
    EXPECT_THROW(writeH5Part(path, reserved), OutputError);
    EXPECT_THROW(writeH5PartSteps(path, {}), OutputError);

    EXPECT_EQ(readBytes(path), before);
    EXPECT_EQ(listing(), std::vector<std::string>{"keep.h5part"});
    expectSameFrame(original, readH5PartStep(path));
}

TEST_F(H5Part, WriteIntoAMissingOrImpossibleFolderFails) {
    // A missing folder is not created (callers use ensureParentDirectory).
    const std::string missing = file("no/such/folder/out.h5part");
    EXPECT_CONTAINS(thrownMessage<OutputError>([&] { writeH5Part(missing, fullFrame(3, false)); }), missing);
    // A parent that is a regular file fails even as root.
    writeText(file("plain"), "not a folder");
    const std::string underFile = file("plain/out.h5part");
    EXPECT_CONTAINS(thrownMessage<OutputError>([&] { writeH5Part(underFile, fullFrame(3, false)); }), underFile);
    // Writing over a directory fails and keeps it.
    std::filesystem::create_directory(file("adir"));
    EXPECT_THROW(writeH5Part(file("adir"), fullFrame(3, false)), OutputError);
    EXPECT_TRUE(std::filesystem::is_directory(file("adir")));
    EXPECT_EQ(listing(), (std::vector<std::string>{"adir", "plain"}));
}

namespace {

/// A one-step file whose step holds 1-D float64 datasets `names` (values 1 2 3 times k + 1 for
/// the k-th name).
void writeNamedDatasets(const std::string& path, const std::vector<std::string>& names) {
    rawh5::File raw(path);
    rawh5::Group g(raw.id, "Step#0");
    rawh5::attribute(g.id, "TimeValue", H5T_IEEE_F64LE, 0.0);
    for (std::size_t k = 0; k < names.size(); ++k) {
        const double m = double(k + 1);
        rawh5::dataset(g.id, names[k], H5T_IEEE_F64LE, {m, 2 * m, 3 * m});
    }
}

}  // namespace

TEST_F(H5Part, CoordinateNamesIgnoreCaseAsVtkH5PartReader) {
    // vtkH5PartReader: per axis, the first dataset in name order equal to x, coords_0 or coords0
    // (y: _1 / 1, z: _2 / 2) ignoring case.
    const std::vector<std::vector<std::string>> spellings = {
        {"X", "Y", "Z"}, {"Coords_0", "Coords_1", "Coords_2"}, {"COORDS_0", "coords_1", "Coords_2"},
        {"coords0", "coords1", "coords2"}, {"Coords0", "COORDS1", "coords2"}, {"x", "Y", "coords_2"}};
    for (const auto& n : spellings) {
        const std::string path = file("case.h5part");
        writeNamedDatasets(path, {n[0], n[1], n[2], "h"});
        const ParticleFrame f = readH5PartStep(path);
        ASSERT_EQ(f.size(), 3u) << n[0];
        EXPECT_EQ(f.position[1], Vec3d(2, 4, 6)) << n[0] << " " << n[1] << " " << n[2];
        EXPECT_EQ(f.extra.size(), 1u) << "only h is an extra array";
        EXPECT_EQ(f.extra.count("h"), 1u);
    }
}

TEST_F(H5Part, SeveralCoordinateSpellingsTakeTheFirstInNameOrder) {
    // Byte order: "Coords_0" < "X" < "coords_0" < "x". The others are not extra arrays (the
    // writer reserves those names, so aniso_convert would fail writing them back).
    const std::string path = file("several.h5part");
    writeNamedDatasets(path, {"x", "y", "z", "X", "Y", "Z", "coords_0", "coords_1", "coords_2"});
    ParticleFrame f = readH5PartStep(path);
    EXPECT_EQ(f.position[0], Vec3d(4, 5, 6));  // X Y Z (written 4th to 6th)
    EXPECT_TRUE(f.extra.empty());
    writeNamedDatasets(path, {"x", "y", "z", "Coords_0", "Coords_1", "Coords_2"});
    f = readH5PartStep(path);
    EXPECT_EQ(f.position[0], Vec3d(4, 5, 6));
    writeH5Part(file("back.h5part"), f);  // no reserved extra name
}

TEST_F(H5Part, MissingCoordinateNamesTheAcceptedSpellings) {
    const std::string path = file("noz.h5part");
    writeNamedDatasets(path, {"X", "Y", "zz"});
    expectInputError(path, "step 0: missing dataset z (coordinates are x, y, z or coords_0..2 or coords0..2, in any case)");
}

TEST_F(H5Part, SameFrameWrittenLaterGivesTheSameBytes) {
    // HDF5 stamps object headers with the second of writing unless told not to: the same frame
    // written again (aniso_sph --resume, a farm re-run) must give the same file.
    ParticleFrame f;
    f.position = {Vec3d(1, 2, 3), Vec3d(4, 5, 6)};
    f.id = {7, 8};
    f.frame = 3;
    f.fps = 24;
    f.particle_radius = 0.01;
    const std::string a = file("first.h5part"), b = file("second.h5part");
    writeH5Part(a, f);
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // into the next second
    writeH5Part(b, f);
    EXPECT_TRUE(readBytes(a) == readBytes(b)) << "the files differ";
}
