#include "sph/Simulation.h"

#include "io/AtomicFile.h"
#include "cache/FramePattern.h"
#include "cache/H5PartCache.h"
#include "core/Errors.h"
#include "sph/FrameWriter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <optional>
#include <set>
#include <sys/stat.h>

namespace aniso::sph {

namespace {
bool fileExists(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0;
}
bool nonEmptyFile(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}
}  // namespace

RunResult runSimulation(const SceneConfig& scene, const RunOptions& opt) {
    if (opt.frames.empty()) throw UsageError("no frames to simulate");
    const std::set<std::int64_t> wanted(opt.frames.begin(), opt.frames.end());
    if (*wanted.begin() < 1) throw UsageError("frames start at 1 (frame 1 is the initial state at t = 0)");
    if (opt.outPattern.empty()) throw UsageError("no output path");
    if (wanted.size() > 1 && !hasFramePattern(opt.outPattern))
        throw UsageError("output path '" + opt.outPattern + "' has no frame token ($F4, ####, %04d) for several frames");
    const std::int64_t last = *wanted.rbegin();
    const std::string checkpoint = opt.checkpointPath.empty() ? defaultCheckpointPath(opt.outPattern) : opt.checkpointPath;

    std::optional<WcsphSolver> solverState;
    WcsphSolver& solver = solverState.emplace(scene, opt.solver);
    const std::uint64_t fp = sceneFingerprint(scene, opt.solver);
    RunResult res;
    res.particles = solver.fluidCount();
    std::int64_t frame = 1;  // frame whose state the solver holds
    if (opt.resume && fileExists(checkpoint)) {
        frame = readCheckpoint(checkpoint, solver, fp);
        // A wanted frame up to the checkpoint's whose cache is gone would stay a hole: start
        // over at t = 0 instead (the frames are reproduced bit for bit).
        for (std::int64_t f : wanted) {
            if (f > frame) break;
            const std::string path = expandFramePattern(opt.outPattern, f);
            if (!nonEmptyFile(path) || (!solver.bodies().empty() && !nonEmptyFile(path + ".rigid.json"))) {
                res.missingFrame = f;
                res.missingPath = path;
                break;
            }
        }
        if (res.missingFrame != 0) {
            solverState.emplace(scene, opt.solver);
            frame = 1;
        } else {
            res.resumed = true;
            res.resumedFrom = frame;
            if (frame >= last) {
                res.firstFrame = res.lastFrame = frame;
                return res;  // nothing left to do
            }
        }
    }
    res.firstFrame = res.resumed ? frame + 1 : 1;
    res.lastFrame = last;

    // Temporaries of dead tasks in the output folders, once per folder (AtomicFile.h).
    const std::time_t startedAt = std::time(nullptr);
    std::set<std::string> cleanedFolders;
    auto prepareFolderOf = [&](const std::string& path) {
        ensureParentDirectory(path);
        const std::string folder = std::filesystem::path(path).parent_path().string();
        if (cleanedFolders.insert(folder).second) removeStaleTemporaries(folder, startedAt);
    };

    const auto wallStart = std::chrono::steady_clock::now();
    const std::int64_t stepsAtStart = solver.steps();
    auto emit = [&](std::int64_t f, std::size_t clamped) {
        const bool write = wanted.count(f) > 0;
        if (write) {
            const std::string path = expandFramePattern(opt.outPattern, f);
            prepareFolderOf(path);
            writeH5Part(path, makeCacheFrame(solver, f));
            if (!solver.bodies().empty()) writeRigidBodies(path + ".rigid.json", solver, f);
            ++res.framesWritten;
        }
        prepareFolderOf(checkpoint);
        writeCheckpoint(checkpoint, solver, f, fp);
        if (opt.progress) {
            Progress p;
            p.time = solver.time();
            p.frame = f;
            p.lastFrame = last;
            const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
            p.steps = solver.steps();
            p.stepsPerSecond = wall > 0 ? double(solver.steps() - stepsAtStart) / wall : 0;
            p.particles = solver.fluidCount();
            p.dt = solver.lastStats().dt;
            p.maxSpeed = solver.lastStats().maxSpeed;
            p.written = write;
            p.clamped = clamped;
            opt.progress(p);
        }
    };
    if (!res.resumed) emit(1, 0);
    for (std::int64_t f = frame + 1; f <= last; ++f) {
        const double tEnd = frameTime(f, scene.fps);
        std::size_t clamped = 0;
        solver.invalidateNeighbours();
        while (solver.time() < tEnd) {
            if (opt.interrupt && opt.interrupt->load())
                throw Interrupted("interrupted at t = " + std::to_string(solver.time()) + " s; frames up to " +
                                  std::to_string(f - 1) + " are complete (rerun with --resume to continue)");
            clamped += solver.step(tEnd).clamped;
        }
        emit(f, clamped);
    }
    res.steps = solver.steps() - stepsAtStart;
    res.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
    return res;
}

}  // namespace aniso::sph
