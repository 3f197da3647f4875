#include "FrameLoop.h"

#include "SignalInterrupter.h"
#include "OutputCheck.h"
#include "ProgressFormat.h"
#include "StatsJson.h"
#include "TileRun.h"

#include "../common/ReadIsolation.h"

#include "cache/FramePattern.h"
#include "core/Errors.h"
#include "core/ResourceUsage.h"
#include "formats/ParticleFileReader.h"
#include "io/AtomicFile.h"
#include "io/UsdaWriter.h"
#include "job/MeshFrame.h"
#include "vdb/MergeTiles.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <set>
#include <new>
#include <sstream>

namespace aniso::tool {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string formatDuration(double seconds) {
    char text[32];
    if (seconds < 60) {
        std::snprintf(text, sizeof text, "%.2f s", seconds);
    } else if (seconds < 3600) {
        const long s = std::lround(seconds);
        std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
    } else {
        const long m = std::lround(seconds / 60);
        std::snprintf(text, sizeof text, "%ldh%02ldm", m / 60, m % 60);
    }
    return text;
}

std::string frameLabel(const FrameRecord& record) {
    return record.frame ? "frame " + std::to_string(*record.frame) : record.input;
}

/// Prefixes `message` with the frame and (for input problems) the input file, unless it names
/// them already. Output errors name their output file themselves.
std::string withContext(const std::string& message, const FrameRecord& record, bool nameInput = true) {
    std::string out = message;
    if (record.frame && out.find("frame " + std::to_string(*record.frame)) == std::string::npos)
        out = "frame " + std::to_string(*record.frame) + ": " + out;
    if (nameInput && out.find(record.input) == std::string::npos) out = record.input + ": " + out;
    return out;
}

/// What to do about a frame refused for its memory (exit 4).
constexpr const char* kMemoryAdvice =
    "; use a larger --voxel-size, run on a machine with more memory or raise --memory-limit "
    "(default: the cgroup limit or the physical memory)";

struct FramePaths {
    std::string input, vdb, obj, ply, usd;
};

bool nonEmptyFile(const std::string& path) {
    std::error_code ec;
    return fs::is_regular_file(path, ec) && fs::file_size(path, ec) > 0 && !ec;
}

enum class OutputKind { Vdb, Obj, Ply, Usd };

/// --skip-existing: only an output that exists and is complete counts as done.
bool completeOutput(const std::string& path, OutputKind kind) {
    if (!nonEmptyFile(path)) return false;
    switch (kind) {
        case OutputKind::Vdb: return completeVdb(path);
        case OutputKind::Obj: return completeObj(path);
        case OutputKind::Ply: return completePly(path);
        case OutputKind::Usd: return completeUsda(path);
    }
    return false;
}

class FrameRunner {
public:
    explicit FrameRunner(const Options& options) : mOptions(options) {
        mReport.given = options.settings;
        mReport.framesRequested = options.frames.empty() ? 1 : options.frames.size();
        if (!options.statsPath.empty() && !options.frames.empty())
            mStatsPath = expandFramePattern(options.statsPath, options.frames.front());
        else
            mStatsPath = options.statsPath;
    }

    int run();

private:
    FramePaths pathsOf(const std::optional<std::int64_t>& frame) const;
    /// The frame's job (job/MeshFrame.h), its figures into `record`.
    void doFrame(FrameRecord& record, const FramePaths& paths);
    void reportFrame(std::size_t k, const FrameRecord& record, double elapsed, std::size_t worked) const;
    void reportSummary() const;
    /// Creates the folder of `path` and, once per folder and run, removes the temporaries that
    /// dead tasks of this host left there (removeStaleTemporaries).
    void prepareFolderOf(const std::string& path);
    /// The statistics, after every frame (a killed run keeps those of its finished frames); a
    /// device or stream (--stats /dev/stdout) gets them once, at the end.
    void writeStats(bool final) {
        if (mStatsPath.empty() || (!final && isWrittenInPlace(mStatsPath))) return;
        writeStatsJson(mStatsPath, mReport);
    }
    bool quiet() const { return mOptions.quiet; }
    /// --progress-format: frames done plus `ofFrame` (0-1) of frame mFrameIndex, of all frames.
    void progress(double ofFrame) const {
        reportProgress(mOptions.progressFormat, 100.0 * (mFrameIndex + ofFrame) / mReport.framesRequested);
    }
    /// Ends the run on the last frame's error: writes the stats, throws the matching error type.
    [[noreturn]] void stop(Clock::time_point start, int exitCode);

    const Options& mOptions;
    RunReport mReport;
    std::string mStatsPath;
    double mLastRadius = std::numeric_limits<double>::quiet_NaN();
    const std::time_t mStartedAt = std::time(nullptr);
    std::set<std::string> mPreparedFolders;
    std::size_t mFrameIndex = 0;  ///< of the frame being done, from 0
};

void FrameRunner::prepareFolderOf(const std::string& path) {
    ensureParentDirectory(path);
    const std::string folder = fs::path(path).parent_path().string();
    if (!mPreparedFolders.insert(folder).second) return;
    const std::size_t removed = removeStaleTemporaries(folder, mStartedAt);
    if (removed && !quiet())
        std::cerr << "vdb_aniso_mesh: removed " << removed << " temporary file" << (removed == 1 ? "" : "s")
                  << " of dead tasks in " << (folder.empty() ? "." : folder) << "\n";
}

FramePaths FrameRunner::pathsOf(const std::optional<std::int64_t>& frame) const {
    if (!frame) return {mOptions.input, mOptions.vdbPath, mOptions.objPath, mOptions.plyPath, mOptions.usdPath};
    return {expandFramePattern(mOptions.input, *frame), expandFramePattern(mOptions.vdbPath, *frame),
            expandFramePattern(mOptions.objPath, *frame), expandFramePattern(mOptions.plyPath, *frame),
            expandFramePattern(mOptions.usdPath, *frame)};
}

void FrameRunner::doFrame(FrameRecord& record, const FramePaths& paths) {
    MeshFrameJob job;
    job.input = paths.input;
    if (record.frame && !hasFramePattern(mOptions.input)) job.frame = *record.frame;
    job.frameNumber = record.frame;
    job.vdbPath = paths.vdb;
    job.objPath = paths.obj;
    job.plyPath = paths.ply;
    job.usdPath = paths.usd;
    job.usd.metersPerUnit = mOptions.usdMetersPerUnit;
    job.usd.upAxis = mOptions.usdUpAxis;
    job.usd.doc = "vdb_aniso_mesh " ANISO_VERSION;
    job.vdb.withDensity = mOptions.density;
    job.vdb.halfFloat = mOptions.vdbHalf;
    job.vdb.compression = mOptions.vdbCompression;
    job.vdbMetadata = [this, &record](const ResolvedSettings& settings) {
        std::vector<std::pair<std::string, VdbMetadataValue>> m = {
            {"creator", std::string("vdb_aniso_mesh " ANISO_VERSION)},
            {"aniso_method", std::string(methodName(settings.method))},
            {"aniso_particle_radius", settings.particleRadius},
            {"aniso_voxel_size", settings.voxelSize},
            {"aniso_iso", settings.isoValue},
            {"aniso_settings", settingsJson(mOptions.settings, settings)}};
        if (record.frame) m.emplace_back("frame", std::int64_t(*record.frame));
        return m;
    };
    job.dropInvalid = mOptions.dropInvalid;
    // An empty frame without a radius still writes valid (empty) outputs: it borrows the last
    // radius (or 1), and those settings are not reported as the run's.
    job.emptyFrameRadius = std::isnan(mLastRadius) ? 1.0 : mLastRadius;
    job.isolateHdf5Reads = isolatedReadsFromEnvironment();

    SignalInterrupter interrupter;
    MeshFrameHooks hooks;
    hooks.reconstruct.timer = &record.timer;
    hooks.reconstruct.interrupter = &interrupter;
    hooks.reconstruct.tiles = mOptions.tiles;  // {1, 1, 1}: whole, or tiled when over --memory-limit
    if (mOptions.tileIndex >= 0 || mOptions.mergeTiles) {
        // Farm tiles (TileRun.h): one tile's partial (no outputs), or the frame from every tile's partial.
        hooks.surface = [&](const TileParticleSource& particles, const ResolvedSettings& settings,
                            StageTimer& timer) -> std::optional<SurfaceResult> {
            TileCounts counts;
            counts.n = mOptions.tiles;
            const std::string beside = partialOutput(paths.vdb, paths.obj, paths.ply);
            const std::uint64_t tileHash = tileRunHash(mOptions, settings, paths.input, particles.attributes().frame);
            if (mOptions.mergeTiles)
                return mergeTilePartials(tilePartials(beside, counts.total()), tileHash, frameLabel(record), timer);
            const TilePartialPaths partial = tilePartialPaths(beside, mOptions.tileIndex, counts.total());
            prepareFolderOf(partial.vdb);
            record.tiles = {writeTilePartial(particles, settings, counts, {mOptions.tileIndex, counts.total(), tileHash},
                                             partial, timer)};
            return std::nullopt;
        };
    }
    hooks.beforeWrite = [this](const std::string& path) { prepareFolderOf(path); };
    hooks.progressed = [&](MeshFrameHooks::Step step, const MeshFrameResult& sofar) {
        switch (step) {
            case MeshFrameHooks::Step::Read:
                record.dropped = sofar.dropped;
                record.particles = sofar.particles;
                progress(0.1);  // the share of a frame's time reading takes, roughly
                break;
            case MeshFrameHooks::Step::Resolved:
                if (sofar.radiusBorrowed) break;
                mLastRadius = sofar.settings.particleRadius;
                if (!mReport.resolved) mReport.resolved = sofar.settings;
                break;
            case MeshFrameHooks::Step::Checked:
                record.particleRadius = sofar.settings.particleRadius;
                record.voxelSize = sofar.settings.voxelSize;
                if (sofar.particles == 0 && !quiet())
                    std::cerr << "vdb_aniso_mesh: " << frameLabel(record) << ": no particles: writing empty outputs\n";
                break;
            case MeshFrameHooks::Step::Surfaced:
                record.tiles = sofar.tiles;
                progress(0.9);  // the share reading and surfacing take, roughly
                break;
        }
    };
    const MeshFrameResult r = meshFrame(job, mOptions.settings, hooks);
    const SurfaceResult& result = r.surface;
    record.nearSurfaceParticles = result.nearSurfaceParticles;
    record.activeVoxels = result.activeVoxels;
    record.leafNodes = result.leafNodes;
    record.leafVisits = result.size.leafVisits;
    record.allocatedVoxels = result.size.allocatedVoxels;
    record.kernelVoxels = result.size.kernelVoxels;
    record.estimatedMemoryMiB = result.estimatedBytes / (1024.0 * 1024.0);
    record.vertices = r.meshVertices;
    record.triangles = r.meshTriangles;
}

void FrameRunner::reportFrame(std::size_t k, const FrameRecord& record, double elapsed, std::size_t worked) const {
    if (quiet()) return;
    std::ostringstream line;
    line << "vdb_aniso_mesh: [" << k << "/" << mReport.framesRequested << "] " << frameLabel(record) << ": ";
    switch (record.status) {
        case FrameStatus::Skipped: line << "skipped (outputs exist)"; break;
        case FrameStatus::Failed: line << "FAILED: " << record.error; break;
        case FrameStatus::Interrupted: line << "abandoned (interrupted)"; break;
        case FrameStatus::Done:
            line << record.particles << " particles";
            if (record.dropped) line << " (" << record.dropped << " invalid dropped)";
            line << ", " << record.triangles << " triangles, " << formatDuration(record.seconds);
            if (!record.tiles.empty()) line << " (" << record.tiles.size() << " tiles)";
            break;
    }
    const std::size_t remaining = mReport.framesRequested - k;
    if (remaining > 0 && worked > 0) line << ", ETA " << formatDuration(elapsed / worked * remaining);
    std::cerr << line.str() << "\n";
    if (mOptions.verbose && record.status == FrameStatus::Done && mReport.framesRequested > 1)
        std::cerr << record.timer.table();
}

void FrameRunner::reportSummary() const {
    if (quiet()) return;
    std::size_t done = 0, skipped = 0, failed = 0;
    std::string failedList;
    for (const FrameRecord& r : mReport.frames) {
        done += r.status == FrameStatus::Done;
        skipped += r.status == FrameStatus::Skipped;
        if (r.status == FrameStatus::Failed) {
            ++failed;
            failedList += (failedList.empty() ? "" : ", ") + (r.frame ? std::to_string(*r.frame) : r.input);
        }
    }
    std::cerr << "vdb_aniso_mesh: " << mReport.framesRequested << (mReport.framesRequested == 1 ? " frame: " : " frames: ")
              << done << " done, " << skipped << " skipped, " << failed << " failed";
    if (failed) std::cerr << " (" << failedList << ")";
    if (mReport.interrupted) std::cerr << ", interrupted";
    std::cerr << ", " << formatDuration(mReport.seconds) << " in total\n";
    if (!mReport.stages.stages().empty()) std::cerr << mReport.stages.table();
}

void FrameRunner::stop(Clock::time_point start, int exitCode) {
    FrameRecord& record = mReport.frames.back();
    record.seconds = record.timer.total();
    record.peakMemoryMiB = peakMemoryMiB();
    mReport.stages.merge(record.timer);
    mReport.seconds = secondsSince(start);
    mReport.exitCode = exitCode;
    try {
        writeStats(true);
    } catch (const OutputError& e) {  // the frame's error stays the one reported (a full disk: both)
        record.error += "; and " + std::string(e.what());
    }
    switch (exitCode) {
        case kExitInput: throw InputError(record.error);
        case kExitUsage: throw UsageError(record.error);
        case kExitOutput: throw OutputError(record.error);
        default: throw std::runtime_error(record.error);
    }
}

int FrameRunner::run() {
    const auto start = Clock::now();
    std::vector<std::optional<std::int64_t>> frames;
    if (mOptions.frames.empty()) frames.push_back(std::nullopt);
    for (std::int64_t f : mOptions.frames) frames.push_back(f);

    std::size_t worked = 0;  // frames not skipped: the basis of the ETA
    double workSeconds = 0;
    progress(0);
    for (std::size_t k = 0; k < frames.size() && !interruptRequested(); ++k) {
        mFrameIndex = k;
        const FramePaths paths = pathsOf(frames[k]);
        FrameRecord& record = mReport.frames.emplace_back();
        record.frame = frames[k];
        record.input = paths.input;
        const auto frameStart = Clock::now();
        if (mOptions.skipExisting && (paths.vdb.empty() || completeOutput(paths.vdb, OutputKind::Vdb)) &&
            (paths.obj.empty() || completeOutput(paths.obj, OutputKind::Obj)) &&
            (paths.ply.empty() || completeOutput(paths.ply, OutputKind::Ply)) &&
            (paths.usd.empty() || completeOutput(paths.usd, OutputKind::Usd))) {
            record.status = FrameStatus::Skipped;
        } else {
            try {
                doFrame(record, paths);
                record.status = FrameStatus::Done;
            } catch (const Interrupted& e) {
                record.status = FrameStatus::Interrupted;
                record.error = "interrupted by signal " + std::to_string(interruptSignal()) + " (" + e.what() + ")";
            } catch (const InputError& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(e.what(), record);
                if (!mOptions.continueOnError) stop(start, kExitInput);
            } catch (const UsageError& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(usageMessage(e), record);
                stop(start, kExitUsage);
            } catch (const OutputError& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(e.what(), record, false);
                stop(start, kExitOutput);
            } catch (const MemoryLimitError& e) {
                record.status = FrameStatus::Failed;
                const std::string what = e.what();
                record.error = withContext((what.find("not enough memory") == std::string::npos ? "not enough memory: " : "") +
                                               what + kMemoryAdvice, record);
                stop(start, kExitOutput);
            } catch (const std::bad_alloc&) {
                record.status = FrameStatus::Failed;
                record.error = withContext(std::string("out of memory: an allocation failed (std::bad_alloc)") +
                                               kMemoryAdvice, record);
                stop(start, kExitOutput);
            } catch (const std::exception& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(e.what(), record);
                stop(start, kExitFailure);
            }
            ++worked;
            record.seconds = secondsSince(frameStart);
            workSeconds += record.seconds;
            mReport.stages.merge(record.timer);
        }
        record.peakMemoryMiB = peakMemoryMiB();
        mReport.seconds = secondsSince(start);
        reportFrame(k + 1, record, workSeconds, worked);
        progress(1);
        writeStats(false);
    }

    mReport.interrupted = interruptRequested();
    bool anyFailed = false;
    for (const FrameRecord& r : mReport.frames) anyFailed |= r.status == FrameStatus::Failed;
    mReport.exitCode = mReport.interrupted ? kExitInterrupted : anyFailed ? kExitInput : kExitOk;
    mReport.seconds = secondsSince(start);
    writeStats(true);
    reportSummary();
    return mReport.exitCode;
}

}  // namespace

const char* statusName(FrameStatus status) {
    switch (status) {
        case FrameStatus::Done: return "done";
        case FrameStatus::Skipped: return "skipped";
        case FrameStatus::Failed: return "failed";
        case FrameStatus::Interrupted: return "interrupted";
    }
    return "unknown";
}

int runFrames(const Options& options) {
    FrameRunner runner(options);
    return runner.run();
}

}  // namespace aniso::tool
