#include "FrameLoop.h"

#include "Interrupt.h"
#include "OutputCheck.h"
#include "ProgressFormat.h"
#include "StatsJson.h"
#include "TileRun.h"
#include "UsdOutput.h"

#include "cache/AtomicFile.h"
#include "cache/FramePattern.h"
#include "cache/ParticleValidation.h"
#include "core/Errors.h"
#include "core/FileProblem.h"
#include "core/ResourceUsage.h"
#include "formats/ParticleFileReader.h"
#include "surface/Mesh.h"
#include "surface/UsdaWriter.h"
#include "vdb/MergeTiles.h"
#include "vdb/SurfacePipeline.h"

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

/// PLY x y z are written as double when float32 would round the world vertices by more than this
/// many particle radii (a mesh far from the origin); the OBJ's text is exact anyway.
constexpr double kMaxPlyVertexErrorInRadii = 0.01;

/// What to do about a frame refused for its memory (exit 4).
constexpr const char* kMemoryAdvice =
    "; use a larger --voxel-size, run on a machine with more memory or raise --memory-limit "
    "(default: the cgroup limit or the physical memory)";

/// The mesh's vertices are float32 relative to a local origin near the fluid's centre (or to the
/// world origin when the fluid reaches within twice its extent of it: MeshField.cc), so however
/// far out the fluid is, they are 2^-24 of at most twice its extent apart. Throws InputError when
/// that spacing exceeds kMaxFloatUlpInRadii particle radii (a fluid spread over ~1e5 radii).
void checkMeshPrecision(const ParticleFrame& frame, double radius, const std::string& input) {
    if (frame.empty() || !(radius > 0) || !std::isfinite(radius)) return;
    Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3d& p : frame.position) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double extent = (hi - lo).maxCoeff(), farthest = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
    const double local = std::min(farthest, 2 * extent);
    if (!(local > 0)) return;
    const double ulp = std::ldexp(1.0, std::ilogb(local) - 23);
    if (ulp <= kMaxFloatUlpInRadii * radius) return;
    char text[256];
    std::snprintf(text, sizeof text,
                  "the fluid spans %.3g world units: the mesh's float32 vertices (relative to its centre) are "
                  "%.3g apart at that size, %.3g particle radii (limit %.3g r); mesh its pieces separately",
                  extent, ulp, ulp / radius, kMaxFloatUlpInRadii);
    throw InputError(input + (frame.frame == ParticleFrame::kNoFrame ? "" : ": frame " + std::to_string(frame.frame)) +
                     ": " + text);
}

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
    void doFrame(FrameRecord& record, const FramePaths& paths);
    ParticleFrame read(FrameRecord& record, const FramePaths& paths);
    ResolvedSettings resolve(const ParticleFrame& frame);
    void write(FrameRecord& record, const FramePaths& paths, const SurfaceResult& result,
               const ResolvedSettings& settings, double framesPerSecond);
    void checkInterrupt() const {
        if (interruptRequested()) throw Interrupted("interrupted by signal " + std::to_string(interruptSignal()));
    }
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

ParticleFrame FrameRunner::read(FrameRecord& record, const FramePaths& paths) {
    auto scope = record.timer.scope("read");
    if (const std::string problem = missingFileProblem(paths.input); !problem.empty())
        throw InputError(withContext(problem, record));
    ReadOptions readOptions;
    if (record.frame && !hasFramePattern(mOptions.input)) readOptions.frame = *record.frame;
    return readParticleFile(paths.input, readOptions);
}

ResolvedSettings FrameRunner::resolve(const ParticleFrame& frame) {
    double cacheRadius = frame.particle_radius;
    // An empty frame without a radius still writes valid (empty) grids: borrow the last radius
    // (or 1), and do not report those settings as the run's.
    const bool borrowed = frame.empty() && !frame.hasRadius() && std::isnan(mOptions.settings.particleRadius);
    if (borrowed) cacheRadius = std::isnan(mLastRadius) ? 1.0 : mLastRadius;
    ResolvedSettings resolved = resolveSettings(mOptions.settings, cacheRadius, frame.particle_radius_stored);
    resolved.buildLevelSet = !mOptions.vdbPath.empty();  // only the .vdb holds the level set
    resolved.buildVelocities = !mOptions.vdbPath.empty() || !mOptions.plyPath.empty() || !mOptions.usdPath.empty();  // OBJ has no v
    resolved.keepColourField = !mOptions.vdbPath.empty();  // the .vdb's `density`; a mesh run frees it early
    if (borrowed) return resolved;
    mLastRadius = resolved.particleRadius;
    if (!mReport.resolved) mReport.resolved = resolved;
    return resolved;
}

void FrameRunner::write(FrameRecord& record, const FramePaths& paths, const SurfaceResult& result,
                        const ResolvedSettings& settings, double framesPerSecond) {
    VdbWriteOptions o;
    o.withDensity = mOptions.density;
    o.densityIso = settings.isoValue;
    if (!paths.vdb.empty()) {
        auto scope = record.timer.scope("write vdb");
        prepareFolderOf(paths.vdb);
        o.halfFloat = mOptions.vdbHalf;
        o.compression = mOptions.vdbCompression;
        o.metadata = {{"creator", std::string("vdb_aniso_mesh " ANISO_VERSION)},
                      {"aniso_method", std::string(methodName(settings.method))},
                      {"aniso_particle_radius", settings.particleRadius},
                      {"aniso_voxel_size", settings.voxelSize},
                      {"aniso_iso", settings.isoValue},
                      {"aniso_settings", settingsJson(mOptions.settings, settings)}};
        if (record.frame) o.metadata.emplace_back("frame", std::int64_t(*record.frame));
        writeVdb(result, paths.vdb, o);
    }
    if (!paths.obj.empty()) {
        auto scope = record.timer.scope("write obj");
        prepareFolderOf(paths.obj);
        writeObj(result.mesh, paths.obj);
    }
    if (!paths.ply.empty()) {
        auto scope = record.timer.scope("write ply");
        prepareFolderOf(paths.ply);
        writePly(result.mesh, paths.ply, kMaxPlyVertexErrorInRadii * record.particleRadius);
    }
    if (!paths.usd.empty()) {
        auto scope = record.timer.scope("write usd");
        prepareFolderOf(paths.usd);
        UsdOutput usd{paths.usd, paths.vdb, std::nullopt, framesPerSecond, mOptions.usdMetersPerUnit, mOptions.usdUpAxis};
        if (record.frame) usd.timeCode = double(*record.frame);
        writeFrameUsd(result, o, usd);
    }
}

void FrameRunner::doFrame(FrameRecord& record, const FramePaths& paths) {
    ParticleFrame frame = read(record, paths);
    progress(0.1);  // the share of a frame's time reading and surfacing take, roughly
    {
        auto scope = record.timer.scope("validate");
        record.dropped = validateFrame(frame, paths.input, mOptions.dropInvalid);
    }
    record.particles = frame.size();
    const ResolvedSettings settings = resolve(frame);
    checkPositionPrecision(frame, settings.particleRadius, paths.input);  // float32 far from the origin
    if (!paths.obj.empty() || !paths.ply.empty() || !paths.usd.empty())  // mesh vertices: float32 relative to a local origin
        checkMeshPrecision(frame, settings.particleRadius, paths.input);
    record.particleRadius = settings.particleRadius;
    record.voxelSize = settings.voxelSize;
    if (frame.empty() && !quiet())
        std::cerr << "vdb_aniso_mesh: " << frameLabel(record) << ": no particles: writing empty outputs\n";
    checkInterrupt();

    // Farm tiles (TileRun.h): one tile's partial, or the frame from every tile's partial.
    TileCounts counts;
    counts.n = mOptions.tiles;
    const std::string beside = partialOutput(paths.vdb, paths.obj, paths.ply);
    const std::uint64_t tileHash = tileRunHash(mOptions, settings, paths.input, frame.frame);
    if (mOptions.tileIndex >= 0) {
        const TilePartialPaths partial = tilePartialPaths(beside, mOptions.tileIndex, counts.total());
        prepareFolderOf(partial.vdb);
        record.tiles = {writeTilePartial(frame, settings, counts, {mOptions.tileIndex, counts.total(), tileHash}, partial,
                                         record.timer)};
        return;
    }
    const SurfaceResult result = [&] {
        try {
            if (mOptions.mergeTiles)
                return mergeTilePartials(tilePartials(beside, counts.total()), tileHash, frameLabel(record), record.timer);
            if (mOptions.tiles != std::array<int, 3>{1, 1, 1}) {
                return reconstructSurfaceTiled(frame, settings, counts, record.timer, &record.tiles);
            }
            return reconstructSurfaceWithinMemory(frame, settings, record.timer, record.tiles);
        } catch (const MemoryLimitError& e) {  // name the frame of a file read without --frame
            if (record.frame || frame.frame == ParticleFrame::kNoFrame) throw;
            throw MemoryLimitError("frame " + std::to_string(frame.frame) + ": not enough memory: " + e.what());
        }
    }();
    record.nearSurfaceParticles = result.nearSurfaceParticles;
    record.activeVoxels = result.activeVoxels;
    record.leafNodes = result.leafNodes;
    record.leafVisits = result.size.leafVisits;
    record.allocatedVoxels = result.size.allocatedVoxels;
    record.kernelVoxels = result.size.kernelVoxels;
    record.estimatedMemoryMiB = result.estimatedBytes / (1024.0 * 1024.0);
    record.vertices = result.mesh.vertices.size();
    record.triangles = result.mesh.triangles.size();
    progress(0.9);
    checkInterrupt();

    write(record, paths, result, settings, frame.fps);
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
                record.error = e.what();
            } catch (const InputError& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(e.what(), record);
                if (!mOptions.continueOnError) stop(start, kExitInput);
            } catch (const UsageError& e) {
                record.status = FrameStatus::Failed;
                record.error = withContext(e.what(), record);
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
