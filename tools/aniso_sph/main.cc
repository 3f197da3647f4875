// aniso_sph: weakly compressible SPH simulator writing per-frame H5Part caches.
#include "cache/FramePattern.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "sph/FrameWriter.h"
#include "sph/SceneConfig.h"
#include "sph/SceneSize.h"
#include "sph/Simulation.h"
#include "sph/SphErrors.h"

#include "../common/ExitCodes.h"
#include "../common/InterruptHandler.h"
#include "../common/MemoryLimit.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <unistd.h>

using namespace aniso;
using namespace aniso::sph;

int main(int argc, char** argv) {
    std::signal(SIGXFSZ, SIG_IGN);  // past RLIMIT_FSIZE a write fails (EFBIG, exit 4) instead of killing us
    CLI::App app{
        "aniso_sph: weakly compressible SPH (Becker & Teschner 2007) with Akinci et al. 2012 boundaries and\n"
        "two-way coupled rigid boxes. Writes one H5Part cache per frame (x y z float32, id int64,\n"
        "velocity_0..2, density; attributes particle_radius, rest_density, fps, scene, TimeValue, frame).\n"
        "Frame f is the state at time (f - 1) / fps; frame 1 is the initial state.\n"
        "Scene keys: scenes/README.md. Progress (stderr, one line per frame): simulated time, frame,\n"
        "steps per second, fluid particles; -v adds time step, top speed and wall clamps.\n"
        "Precision: double throughout; caches store positions as float32.\n\n"
        "Exit codes: 0 all frames written; 1 internal error or the simulation blew up (frames written so far\n"
        "are kept); 2 bad command line; 3 bad scene file or checkpoint; 4 output not writable, or not enough\n"
        "memory (the scene's estimated need above --memory-limit, refused before allocating, or an allocation failed);\n"
        "5 interrupted by SIGINT/SIGTERM (finished frames kept; continue with --resume)."};
    std::string scenePath, outPattern, framesText, checkpoint;
    double radius = 0, memoryLimitGiB = 0;
    int threads = 0, resortInterval = 32;
    bool resume = false, verbose = false, quiet = false;
    app.add_option("scene", scenePath, "Scene file (JSON, SI units)")->required();
    app.add_option("-o,--out", outPattern,
                   "Output cache path with a frame token ($F4, $F, ####, %04d); default cache/<scene name>.$F4.h5part");
    app.add_option("-f,--frames", framesText,
                   "Frames to write, e.g. 1-100, 1-100x2, 1,5,10 (default: 1 to 1 + end_time * fps). "
                   "The simulation always starts at t = 0 (or at the checkpoint with --resume)");
    app.add_option("-r,--particle-radius", radius,
                   "Override the scene's particle_radius, metres (coarser = faster; the scene's boxes stay)")
        ->check(CLI::PositiveNumber);
    app.add_option("-j,--threads", threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
    app.add_flag("--resume", resume,
                 "Continue from the checkpoint of the last complete frame (written after every frame beside the "
                 "caches); without a checkpoint, or when the cache of a requested frame before it is missing "
                 "(said so), start at t = 0");
    app.add_option("--checkpoint", checkpoint, "Checkpoint file (default: <out folder>/.<out file name>.resume)");
    app.add_option("--resort-interval", resortInterval, "Steps between Z-order re-sorts of the particles (default 32)")
        ->check(CLI::PositiveNumber);
    app.add_option("--memory-limit", memoryLimitGiB,
                   "Refuse (exit 4), before allocating, a scene whose estimated peak memory exceeds this, GiB. "
                   "The estimate (measured, bench/memory_model.md): " + std::to_string(int(kSimBaseBytes / 1e6)) +
                       " MB + " + std::to_string(int(kSimBytesPerFluidParticle)) + " bytes a fluid particle + " +
                       std::to_string(int(kSimBytesPerBoundaryParticle)) +
                       " a boundary particle. Default: the memory the process may use, the smaller of its cgroup "
                       "limit and the physical memory")
        ->check(CLI::PositiveNumber);
    app.add_flag("-v,--verbose", verbose, "Print a line per frame with time step and top speed");
    app.add_flag("-q,--quiet", quiet, "Print errors only");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return e.get_exit_code() == 0 ? kExitOk : (rc == 0 ? kExitOk : kExitUsage);
    }
    if (verbose && quiet) {
        std::cerr << "aniso_sph: -v and -q exclude each other\n";
        return kExitUsage;
    }
    try {
        std::unique_ptr<tbb::global_control> tc;
        if (threads > 0) tc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
        SceneConfig scene = loadScene(scenePath);
        if (radius > 0) {
            scene.particleRadius = radius;
            validateScene(scene);
        }
        checkSimulationMemory(scene, memoryLimitGiB > 0 ? memoryLimitGiB * kBytesPerGiB : tool::processMemoryLimitBytes());
        RunOptions opt;
        opt.outPattern = outPattern.empty() ? "cache/" + scene.name + ".$F4.h5part" : outPattern;
        opt.frames = parseFrameRange(framesText.empty() ? "1-" + std::to_string(scene.lastFrame()) : framesText);
        opt.resume = resume;
        opt.checkpointPath = checkpoint;
        opt.solver.resortInterval = resortInterval;
        opt.interrupt = &tool::interruptFlag();
        const bool tty = isatty(STDERR_FILENO);
        opt.progress = [&](const Progress& p) {
            if (quiet) return;
            char line[256];
            std::snprintf(line, sizeof line, "t %.4f s  frame %lld/%lld  %.0f steps/s  %zu particles", p.time,
                          (long long)p.frame, (long long)p.lastFrame, p.stepsPerSecond, p.particles);
            if (verbose) {
                std::fprintf(stderr, "%s  dt %.3g s  vmax %.3g m/s  steps %lld%s%s\n", line, p.dt, p.maxSpeed,
                             (long long)p.steps, p.written ? "" : "  (not written)",
                             p.clamped ? ("  clamped " + std::to_string(p.clamped)).c_str() : "");
            } else if (tty) {
                std::fprintf(stderr, "\r%s   ", line);
                if (p.frame == p.lastFrame) std::fprintf(stderr, "\n");
            } else {
                std::fprintf(stderr, "%s\n", line);
            }
        };
        tool::installInterruptHandlers();
        if (!quiet) {
            std::fprintf(stderr, "aniso_sph: scene %s (%s), particle radius %g m, output %s\n", scene.name.c_str(),
                         scenePath.c_str(), scene.particleRadius, opt.outPattern.c_str());
        }
        const RunResult r = runSimulation(scene, opt);
        if (!quiet) {
            if (r.resumed) std::fprintf(stderr, "aniso_sph: resumed from frame %lld\n", (long long)r.resumedFrom);
            if (r.missingFrame)
                std::fprintf(stderr, "aniso_sph: --resume: frame %lld (%s) is missing: simulated again from t = 0\n",
                             (long long)r.missingFrame, r.missingPath.c_str());
            std::fprintf(stderr, "aniso_sph: %lld frames written, %lld steps, %.1f s, %zu particles, %.3g particle-steps/s\n",
                         (long long)r.framesWritten, (long long)r.steps, r.wallSeconds, r.particles,
                         r.wallSeconds > 0 ? double(r.steps) * double(r.particles) / r.wallSeconds : 0.0);
        }
        return kExitOk;
    } catch (const SimulationError& e) {
        std::cerr << "\naniso_sph: error: " << e.what() << "; frames written before are kept\n";
        return kExitFailure;
    } catch (...) {
        const tool::ExitStatus status = tool::currentExitStatus();
        switch (status.kind) {
            case tool::ExitKind::Interrupted: std::cerr << "\naniso_sph: " << status.message << "\n"; break;
            case tool::ExitKind::MemoryLimit:
                std::cerr << "\naniso_sph: error: not enough memory: " << status.message
                          << "; use a larger --particle-radius, a machine with more memory or raise --memory-limit\n";
                break;
            case tool::ExitKind::OutOfMemory:
                std::cerr << "\naniso_sph: error: out of memory: " << status.message << "; frames written before are kept\n";
                break;
            case tool::ExitKind::Internal: std::cerr << "\naniso_sph: internal error: " << status.message << "\n"; break;
            default: std::cerr << "\naniso_sph: error: " << status.message << "\n";
        }
        return status.code;
    }
}
