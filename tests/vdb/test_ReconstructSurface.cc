// The library's entry points (issue 15, point 3): reconstructSurface over plain arrays, its
// interrupter, progress and timing callbacks, and the per-frame job meshFrame. Results are
// compared as the bytes of the .vdb and .obj files they give (one TU without OpenVDB's tools).
#include "io/MeshWriter.h"
#include "job/MeshFrame.h"
#include "support/Lattice.h"
#include "vdb/ReconstructSurface.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <unistd.h>

namespace aniso {
namespace {

namespace fs = std::filesystem;

/// A fresh folder, removed at the end of the test.
struct ScratchDir {
    explicit ScratchDir(const std::string& name)
        : dir(fs::temp_directory_path() / ("aniso_" + name + "_" + std::to_string(::getpid()))) {
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    ~ScratchDir() { fs::remove_all(dir); }
    std::string path() const { return dir.string(); }
    fs::path dir;
};

std::string bytesOf(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The .vdb (level set, density, v) and .obj bytes of a result.
std::pair<std::string, std::string> filesOf(const SurfaceResult& r, const std::string& folder, const std::string& name) {
    const std::string vdb = folder + "/" + name + ".vdb", obj = folder + "/" + name + ".obj";
    VdbWriteOptions o;
    o.withDensity = true;
    writeVdb(r, vdb, o);
    writeObj(r.mesh, obj);
    return {bytesOf(vdb), bytesOf(obj)};
}

/// A ball of jittered lattice particles with a swirl velocity (values exact in float32).
ParticleFrame ballFrame(double r) {
    ParticleFrame f = shapes::paperSphere(r, Vec3d(0.3, -0.2, 0.1));
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
    for (Vec3d& p : f.position) {
        for (int a = 0; a < 3; ++a) p[a] = double(float(p[a] + jitter(rng) * r));
        f.velocity.emplace_back(float(-p.y()), float(p.x()), 0.5f);
    }
    return f;
}

std::vector<float> floatsOf(const std::vector<Vec3d>& v) {
    std::vector<float> out;
    for (const Vec3d& p : v) out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z())});
    return out;
}
std::vector<double> doublesOf(const std::vector<Vec3d>& v) {
    std::vector<double> out;
    for (const Vec3d& p : v) out.insert(out.end(), {p.x(), p.y(), p.z()});
    return out;
}
std::vector<float> floatsOf(const std::vector<Vec3f>& v) {
    std::vector<float> out;
    for (const Vec3f& p : v) out.insert(out.end(), {p.x(), p.y(), p.z()});
    return out;
}

SurfaceSettings settingsFor(double r, SurfaceMethod method = SurfaceMethod::Wang) {
    SurfaceSettings s;
    s.method = method;
    s.particleRadius = r;
    return s;
}

/// Says stop on its `stopAt`-th question (0: never); counts the questions, from any thread.
struct CountingInterrupter : openvdb::util::NullInterrupter {
    explicit CountingInterrupter(long stopAt) : stopAt(stopAt) {}
    bool wasInterrupted(int = -1) override { return ++asked == stopAt || (stopAt > 0 && asked > stopAt); }
    long stopAt;
    std::atomic<long> asked{0};
};

TEST(ReconstructSurface, FloatAndDoublePositionsGiveTheSameFiles) {
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    const std::vector<float> xf = floatsOf(f.position), vf = floatsOf(f.velocity);
    const std::vector<double> xd = doublesOf(f.position);
    ScratchDir dir("reconstruct_precision");
    for (const SurfaceMethod method : {SurfaceMethod::Wang, SurfaceMethod::ZhuBridson}) {
        ParticleArrays single, twice;
        single.positions = Vec3ArrayView(xf.data(), f.size());
        twice.positions = Vec3ArrayView(xd.data(), f.size());
        single.velocities = twice.velocities = Vec3ArrayView(vf.data(), f.size());
        const SurfaceResult a = reconstructSurface(single, settingsFor(r, method));
        const SurfaceResult b = reconstructSurface(twice, settingsFor(r, method));
        ASSERT_GT(a.mesh.triangles.size(), 1000u) << methodName(method);
        ASSERT_EQ(a.mesh.velocities.size(), a.mesh.vertices.size());
        EXPECT_TRUE(filesOf(a, dir.path(), "single") == filesOf(b, dir.path(), "double")) << methodName(method);
    }
}

TEST(ReconstructSurface, ArraysGiveWhatTheParticleFrameGives) {
    const double r = 0.02;
    ParticleFrame f = ballFrame(r);
    f.particle_radius = r;
    const std::vector<double> x = doublesOf(f.position);
    const std::vector<float> v = floatsOf(f.velocity);
    ParticleArrays arrays;
    arrays.positions = Vec3ArrayView(x.data(), f.size());
    arrays.velocities = Vec3ArrayView(v.data(), f.size());
    const std::vector<double> radii(f.size(), r);
    arrays.radii = ScalarArrayView(radii.data(), radii.size());  // gives r
    SurfaceSettings s;
    s.meshSmoothingIterations = 7;
    ScratchDir dir("reconstruct_frame");
    StageTimer timer;
    const SurfaceResult fromFrame = reconstructSurface(f, resolveSettings(s, r), timer);
    const SurfaceResult fromArrays = reconstructSurface(arrays, s);
    ASSERT_GT(fromFrame.mesh.triangles.size(), 1000u);
    EXPECT_TRUE(filesOf(fromFrame, dir.path(), "frame") == filesOf(fromArrays, dir.path(), "arrays"));
}

TEST(ReconstructSurface, RadiiMustAgreeAndArraysMatchThePositions) {
    const std::vector<double> x = {0, 0, 0, 0.05, 0, 0};
    const std::vector<float> radii = {0.025f, 0.03f}, one = {0.025f};
    ParticleArrays p;
    p.positions = Vec3ArrayView(x.data(), 2);
    p.radii = ScalarArrayView(radii.data(), 2);
    SurfaceSettings s;  // no particleRadius: from the radii
    try {
        reconstructSurface(p, s);
        FAIL() << "differing radii accepted";
    } catch (const UsageError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("radii: per-particle radii from 0.0250000004 to 0.0299999993", 0), 0u)
            << e.what();
    }
    p.radii = ScalarArrayView(one.data(), 1);
    EXPECT_THROW(reconstructSurface(p, s), UsageError);
    p.radii = {};
    try {  // no radius at all: named by the settings field, not a CLI flag
        reconstructSurface(p, s);
        FAIL() << "no radius accepted";
    } catch (const SettingError& e) {
        EXPECT_EQ(e.setting, "particleRadius");
        EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos) << e.what();
    }
}

TEST(ReconstructSurface, ErrorsNameTheSettingsField) {
    const std::vector<double> x = {0, 0, 0};
    SurfaceSettings s = settingsFor(0.025);
    s.kr = 0.5;
    try {
        reconstructSurface(Vec3ArrayView(x.data(), 1), s);
        FAIL();
    } catch (const SettingError& e) {
        EXPECT_STREQ(e.what(), "kr 0.5: must be >= 1");
        EXPECT_EQ(e.named("--kr"), "--kr 0.5: must be >= 1");
    }
    const std::vector<double> bad = {0, 0, std::nan("")};
    EXPECT_THROW(reconstructSurface(Vec3ArrayView(bad.data(), 1), settingsFor(0.025)), InputError);
}

TEST(ReconstructSurface, ProgressAndTimingFollowTheStages) {
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    const std::vector<double> x = doublesOf(f.position);
    std::vector<std::pair<std::string, double>> progress, timing;
    StageTimer timer;
    ReconstructOptions o;
    o.timer = &timer;
    o.progress = [&](const std::string& stage, double fraction) { progress.emplace_back(stage, fraction); };
    o.timing = [&](const std::string& stage, double seconds) { timing.emplace_back(stage, seconds); };
    o.buildLevelSet = false;
    reconstructSurface(Vec3ArrayView(x.data(), f.size()), settingsFor(r), o);
    ASSERT_EQ(progress.size(), timing.size());
    double total = 0;
    for (std::size_t k = 0; k < progress.size(); ++k) {
        EXPECT_EQ(progress[k].first, timing[k].first);
        if (k) {
            EXPECT_GE(progress[k].second, progress[k - 1].second);
        }
        total += timing[k].second;
    }
    EXPECT_DOUBLE_EQ(progress.back().second, 1.0);
    EXPECT_EQ(timer.seconds("level set"), 0.0);  // not built
    EXPECT_NEAR(total, timer.total(), 1e-9);
    EXPECT_GT(timer.seconds("rasterise"), 0.0);
}

// An interrupter that says stop on its k-th question stops the run with Interrupted, for every k
// up to the number of questions an uninterrupted run asks; more questions than stages: the long
// loops ask too. On one thread, so that the number of questions (one per range of leaves) is
// the same in every run.
TEST(ReconstructSurface, InterrupterStopsAtEveryQuestion) {
    const tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    const std::vector<double> x = doublesOf(f.position);
    const std::vector<float> v = floatsOf(f.velocity);
    ParticleArrays p;
    p.positions = Vec3ArrayView(x.data(), f.size());
    p.velocities = Vec3ArrayView(v.data(), f.size());
    ReconstructOptions o;
    CountingInterrupter never(0);
    o.interrupter = &never;
    reconstructSurface(p, settingsFor(r), o);
    const long questions = never.asked;
    const std::size_t stages = plannedStages(resolveSettings(settingsFor(r), r), true).size();
    EXPECT_GT(questions, long(stages) + 4) << "the loops of rasterise, smoothing, level set ask";
    for (long k = 1; k <= questions; k += std::max(1L, questions / 12)) {
        CountingInterrupter stop(k);
        o.interrupter = &stop;
        EXPECT_THROW(reconstructSurface(p, settingsFor(r), o), Interrupted) << "question " << k;
    }
}

/// The frame's positions as a legacy VTK file (a reader without HDF5), doubles in full.
void writeVtkPoints(const ParticleFrame& f, const std::string& path) {
    std::ofstream out(path);
    out << "# vtk DataFile Version 3.0\nball\nASCII\nDATASET POLYDATA\nPOINTS " << f.size() << " double\n";
    out.precision(17);
    for (const Vec3d& q : f.position) out << q.x() << " " << q.y() << " " << q.z() << "\n";
}

// meshFrame: read, check, reconstruct, write; interrupted, it writes nothing.
TEST(MeshFrame, WritesTheFramesFilesAndNothingWhenInterrupted) {
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    ScratchDir dir("mesh_frame");
    const std::string input = dir.path() + "/ball.vtk";
    writeVtkPoints(f, input);
    MeshFrameJob job;
    job.input = input;
    job.objPath = dir.path() + "/ball.obj";
    job.vdbPath = dir.path() + "/ball.vdb";
    SurfaceSettings s = settingsFor(r);
    std::vector<std::string> written;
    MeshFrameHooks hooks;
    hooks.beforeWrite = [&](const std::string& path) { written.push_back(path); };
    const MeshFrameResult done = meshFrame(job, s, hooks);
    EXPECT_EQ(done.particles, f.size());
    // The .obj first: it is written while the level set is built.
    EXPECT_EQ(written, (std::vector<std::string>{job.objPath, job.vdbPath}));
    EXPECT_TRUE(fs::file_size(job.objPath) > 0 && fs::file_size(job.vdbPath) > 0);
    // The same surface as reconstructSurface on the arrays (the file stored the same doubles).
    const std::vector<double> x = doublesOf(f.position);
    ReconstructOptions o;
    o.buildVelocities = false;
    const SurfaceResult direct = reconstructSurface(Vec3ArrayView(x.data(), f.size()), s, o);
    writeObj(direct.mesh, dir.path() + "/direct.obj");
    EXPECT_EQ(bytesOf(job.objPath), bytesOf(dir.path() + "/direct.obj"));

    for (long k : {1L, 3L, 20L}) {
        CountingInterrupter stop(k);
        hooks.reconstruct.interrupter = &stop;
        MeshFrameJob other = job;
        other.objPath = dir.path() + "/stopped.obj";
        other.vdbPath = dir.path() + "/stopped.vdb";
        EXPECT_THROW(meshFrame(other, s, hooks), Interrupted);
        EXPECT_FALSE(fs::exists(other.objPath) || fs::exists(other.vdbPath)) << "stopped at question " << k;
    }
}

// Several outputs are written at once and renamed together: each has the bytes it has when
// written alone, and when one cannot be written (its target is a folder) the others keep their
// old contents and no temporary is left.
TEST(MeshFrame, WritesItsOutputsTogetherOrNotAtAll) {
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    ScratchDir dir("mesh_frame_together");
    const std::string input = dir.path() + "/ball.vtk";
    writeVtkPoints(f, input);
    const SurfaceSettings s = settingsFor(r);
    MeshFrameJob all;
    all.input = input;
    all.vdbPath = dir.path() + "/all.vdb";
    all.objPath = dir.path() + "/all.obj";
    all.plyPath = dir.path() + "/all.ply";
    StageTimer timer;
    MeshFrameHooks hooks;
    hooks.reconstruct.timer = &timer;
    meshFrame(all, s, hooks);
    // One stage for the .vdb and the .ply; the .obj was written during the level set, beside.
    EXPECT_GT(timer.seconds("write vdb+ply"), 0.0);
    EXPECT_GT(timer.seconds("write obj (overlapped)"), 0.0);
    EXPECT_TRUE(timer.overlapped("write obj (overlapped)"));
    EXPECT_FALSE(timer.overlapped("write vdb+ply"));
    for (const std::string kind : {"vdb", "obj", "ply"}) {
        MeshFrameJob one;
        one.input = input;
        const std::string path = dir.path() + "/one." + kind;
        (kind == "vdb" ? one.vdbPath : kind == "obj" ? one.objPath : one.plyPath) = path;
        meshFrame(one, s, MeshFrameHooks{});
        EXPECT_EQ(bytesOf(path), bytesOf(dir.path() + "/all." + kind)) << kind;
    }

    MeshFrameJob failing = all;
    failing.plyPath = dir.path() + "/a_folder";
    fs::create_directory(failing.plyPath);
    for (const std::string& path : {all.vdbPath, all.objPath}) std::ofstream(path) << "an older frame\n";
    EXPECT_THROW(meshFrame(failing, s, MeshFrameHooks{}), OutputError);
    EXPECT_EQ(bytesOf(all.vdbPath), "an older frame\n");
    EXPECT_EQ(bytesOf(all.objPath), "an older frame\n");
    for (const auto& entry : fs::directory_iterator(dir.path()))
        EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
}

// The .obj is written beside the level set, but renamed only with the .vdb: a frame interrupted
// after its .obj is whole on disk (under its temporary name) leaves neither file, nor temporary;
// written whole, its .obj has the bytes of the .obj written alone (no level set to overlap).
TEST(MeshFrame, AnObjWrittenBesideTheLevelSetAppearsOnlyWithTheVdb) {
    const double r = 0.025;
    const ParticleFrame f = ballFrame(r);
    ScratchDir dir("mesh_frame_beside");
    const std::string input = dir.path() + "/ball.vtk";
    writeVtkPoints(f, input);
    const SurfaceSettings s = settingsFor(r);
    MeshFrameJob alone;
    alone.input = input;
    alone.objPath = dir.path() + "/alone.obj";
    StageTimer aloneTimer;
    MeshFrameHooks aloneHooks;
    aloneHooks.reconstruct.timer = &aloneTimer;
    meshFrame(alone, s, aloneHooks);
    EXPECT_GT(aloneTimer.seconds("write obj"), 0.0);
    EXPECT_EQ(aloneTimer.seconds("write obj (overlapped)"), 0.0);
    const std::uintmax_t objBytes = fs::file_size(alone.objPath);

    MeshFrameJob both;
    both.input = input;
    both.objPath = dir.path() + "/both.obj";
    both.vdbPath = dir.path() + "/both.vdb";
    StageTimer timer;
    MeshFrameHooks hooks;
    hooks.reconstruct.timer = &timer;
    meshFrame(both, s, hooks);
    EXPECT_EQ(bytesOf(both.objPath), bytesOf(alone.objPath));
    EXPECT_GT(timer.seconds("write obj (overlapped)"), 0.0);
    EXPECT_LE(timer.total(), timer.seconds("read") + timer.seconds("validate") + timer.seconds("neighbours") +
                                 timer.seconds("statistics") + timer.seconds("classification") +
                                 timer.seconds("kernels") + timer.seconds("rasterise") + timer.seconds("mesh") +
                                 timer.seconds("smooth mesh") + timer.seconds("level set") + timer.seconds("velocity") +
                                 timer.seconds("write vdb") + 1e-9)
        << "the overlapped stage is not in the total";

    // Stopped once the .obj is being written (beforeWrite) and its temporary holds all its bytes.
    struct StopWhenObjIsWhole : openvdb::util::NullInterrupter {
        std::string folder;
        std::uintmax_t bytes = 0;
        std::atomic<bool> objStarted{false}, sawWholeObj{false};
        bool wasInterrupted(int = -1) override {
            if (!objStarted) return false;
            for (int wait = 0; wait < 2000 && !sawWholeObj; ++wait) {  // up to 20 s
                for (const auto& entry : fs::directory_iterator(folder)) {
                    const std::string name = entry.path().filename().string();
                    std::error_code error;
                    if (name.rfind(".stopped.obj.tmp.", 0) == 0 && fs::file_size(entry.path(), error) == bytes)
                        sawWholeObj = true;
                }
                if (!sawWholeObj) ::usleep(10000);
            }
            return true;
        }
    } stop;
    stop.folder = dir.path();
    stop.bytes = objBytes;
    MeshFrameJob stopped = both;
    stopped.objPath = dir.path() + "/stopped.obj";
    stopped.vdbPath = dir.path() + "/stopped.vdb";
    MeshFrameHooks stopHooks;
    stopHooks.reconstruct.interrupter = &stop;
    stopHooks.beforeWrite = [&](const std::string& path) {
        if (path == stopped.objPath) stop.objStarted = true;
    };
    EXPECT_THROW(meshFrame(stopped, s, stopHooks), Interrupted);
    EXPECT_TRUE(stop.sawWholeObj) << "the .obj was written whole before the level set ended";
    EXPECT_FALSE(fs::exists(stopped.objPath) || fs::exists(stopped.vdbPath));
    for (const auto& entry : fs::directory_iterator(dir.path()))
        EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
}

}  // namespace
}  // namespace aniso
