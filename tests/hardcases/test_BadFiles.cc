// Hard cases of reading (no OpenVDB): reads isolated in a child process (a corrupt file that
// crashes HDF5 is an InputError, not a dead process), what that costs per frame, the regression
// files found by fuzzing, and the float32 precision limit far from the origin.
#include "cache/H5PartCache.h"
#include "cache/Hdf5Lock.h"
#include "cache/ParticleValidation.h"
#include "core/Errors.h"
#include "formats/ParticleFileReader.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <thread>

#include <unistd.h>

using namespace aniso;
namespace fs = std::filesystem;

namespace {

/// A scratch folder for this test program, removed when the program ends.
struct Scratch {
    fs::path dir = fs::temp_directory_path() / ("aniso_hardcases_" + std::to_string(::getpid()));
    Scratch() { fs::create_directories(dir); }
    ~Scratch() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

fs::path scratch() {
    static Scratch s;
    return s.dir;
}

double secondsOf(const std::function<void()>& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// ---- isolation in a child process ---------------------------------------------------------

TEST(HardIsolation, ChildOutcomes) {
    EXPECT_EQ(runIsolated([] {}, 10).outcome, IsolatedOutcome::Ok);
    EXPECT_EQ(runIsolated([] { throw InputError("bad"); }, 10).outcome, IsolatedOutcome::Threw);
    EXPECT_EQ(runIsolated([] { throw std::runtime_error("bug"); }, 10).outcome, IsolatedOutcome::Threw);
    const IsolatedResult crash = runIsolated([] { std::raise(SIGSEGV); }, 10);
    EXPECT_EQ(crash.outcome, IsolatedOutcome::Crashed);
    EXPECT_EQ(crash.signal, SIGSEGV);
    EXPECT_EQ(runIsolated([] { std::abort(); }, 10).outcome, IsolatedOutcome::Crashed);
    EXPECT_EQ(runIsolated([] { _exit(9); }, 10).outcome, IsolatedOutcome::Crashed);
    const auto t = secondsOf([] {
        EXPECT_EQ(runIsolated([] { for (;;) std::this_thread::sleep_for(std::chrono::seconds(1)); }, 0.3).outcome,
                  IsolatedOutcome::TimedOut);
    });
    EXPECT_LT(t, 5.0);
    EXPECT_FALSE(inIsolatedChild());
    // The lock is usable again afterwards (it was held across the fork, then released).
    { Hdf5Lock lock; }
}

// The isolated read gives the same frame, and the same InputError for a bad file.
TEST(HardIsolation, IsolatedReadEqualsDirectRead) {
    ParticleFrame f;
    f.particle_radius = 0.025;
    for (int i = 0; i < 100; ++i) f.position.emplace_back(i * 0.05, 0.0, 1.0);
    const std::string path = (scratch() / "iso.h5part").string();
    writeH5Part(path, f);
    ReadOptions direct;
    direct.isolateHdf5 = false;
    const ParticleFrame a = readParticleFile(path), b = readParticleFile(path, direct);
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.particle_radius, b.particle_radius);
    const std::string cut = (scratch() / "cut.h5part").string();
    fs::copy_file(path, cut);
    fs::resize_file(cut, fs::file_size(path) / 2);
    std::string m1, m2;
    try { readParticleFile(cut); } catch (const InputError& e) { m1 = e.what(); }
    try { readParticleFile(cut, direct); } catch (const InputError& e) { m2 = e.what(); }
    EXPECT_FALSE(m1.empty());
    EXPECT_EQ(m1, m2);
}

// Cost of the isolation per frame: one fork and a second read. Printed; bounded loosely.
TEST(HardIsolation, IsolatedReadCost) {
    ParticleFrame f;
    f.particle_radius = 0.01;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 200000; ++i) f.position.emplace_back(u(rng), u(rng), u(rng));
    f.density.assign(f.size(), 1000.0f);
    f.velocity.assign(f.size(), Vec3f::Zero());
    const std::string path = (scratch() / "cost.h5part").string();
    writeH5Part(path, f);
    ReadOptions direct;
    direct.isolateHdf5 = false;
    const int reps = 5;
    const double tDirect = secondsOf([&] { for (int i = 0; i < reps; ++i) readParticleFile(path, direct); }) / reps;
    const double tIso = secondsOf([&] { for (int i = 0; i < reps; ++i) readParticleFile(path); }) / reps;
    const double tFork = secondsOf([&] { for (int i = 0; i < reps; ++i) runIsolated([] {}, 10); }) / reps;
    std::printf("[ isolation ] 200,000 particles (%.1f MB): direct read %.1f ms, isolated %.1f ms "
                "(+%.1f ms per frame), empty fork %.2f ms\n",
                double(fs::file_size(path)) / 1e6, tDirect * 1e3, tIso * 1e3, (tIso - tDirect) * 1e3, tFork * 1e3);
    EXPECT_LT(tIso, 3 * tDirect + 0.5);
}

// ---- regression files: every one reads or throws InputError, never crashes -------------------

TEST(HardRegressions, FilesFoundByFuzzingNeverCrash) {
    const fs::path dir = fs::path(ANISO_SOURCE_DIR) / "tests" / "hardcases" / "regressions";
    int files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
        ++files;
        for (bool isolate : {true, false}) {
            if (!isolate && entry.path().filename().string().rfind("hdf5lib-", 0) == 0) continue;  // crashes HDF5 itself
            ReadOptions o;
            o.isolateHdf5 = isolate;
            o.isolationTimeout = 5;  // each file reads in milliseconds, or hangs HDF5
            try {
                const ParticleFrame f = readParticleFile(entry.path().string(), o);
                SUCCEED() << entry.path() << ": read " << f.size() << " particles";
            } catch (const InputError& e) {
                EXPECT_NE(std::string(e.what()).find(entry.path().string()), std::string::npos) << e.what();
            } catch (const std::exception& e) {
                ADD_FAILURE() << entry.path() << ": not an InputError: " << e.what();
            }
        }
    }
    std::printf("[ regressions ] %d files\n", files);
}

// ---- float32 positions far from the origin ------------------------------------------------------

TEST(HardPrecision, Float32FarFromTheOriginNamesTheLimit) {
    ParticleFrame f;
    f.frame = 7;
    for (int i = 0; i < 10; ++i) f.position.emplace_back(1e5 + i * 0.05, 0.0, 0.0);
    EXPECT_NO_THROW(checkPositionPrecision(f, 0.025, "a.h5part"));  // ulp 0.0078 < 0.0125
    for (auto& p : f.position) p.x() += 1e7;
    try {
        checkPositionPrecision(f, 0.025, "a.h5part");
        ADD_FAILURE() << "no error at 1e7";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("a.h5part: frame 7"), std::string::npos) << m;
        EXPECT_NE(m.find("float32"), std::string::npos) << m;
        EXPECT_NE(m.find("limit 0.5 r"), std::string::npos) << m;
        EXPECT_NE(m.find("float64"), std::string::npos) << m;
    }
    f.position_is_double = true;
    EXPECT_NO_THROW(checkPositionPrecision(f, 0.025, "a.h5part"));
    f.position_is_double = false;
    EXPECT_NO_THROW(checkPositionPrecision(f, 100.0, "a.h5part"));  // coarse particles: fine
    EXPECT_NO_THROW(checkPositionPrecision(ParticleFrame{}, 0.025, "a.h5part"));
}
