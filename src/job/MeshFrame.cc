#include "job/MeshFrame.h"

#include "core/Errors.h"
#include "core/FileProblem.h"
#include "core/FreedMemory.h"
#include "core/ParticleValidation.h"
#include "core/ResourceUsage.h"
#include "formats/ParticleFileReader.h"
#include "io/AtomicFile.h"
#include "io/MeshSource.h"
#include "io/MeshSpill.h"
#include "io/MeshWriter.h"
#include "job/TileByTileRead.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

#include <tbb/task_group.h>

namespace aniso {

namespace {

/// "<input>: frame <n>" (the frame where the file names one), for messages.
std::string where(const ParticleFrame& frame, const std::string& input) {
    return input + (frame.frame == ParticleFrame::kNoFrame ? "" : ": frame " + std::to_string(frame.frame));
}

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
    throw InputError(where(frame, input) + ": " + text);
}

ParticleFrame read(const MeshFrameJob& job, StageTimer& timer) {
    auto scope = timer.scope("read");
    if (const std::string problem = missingFileProblem(job.input); !problem.empty()) {
        const std::optional<std::int64_t> number = job.frameNumber ? job.frameNumber : job.frame;
        throw InputError(job.input + ": " + (number ? "frame " + std::to_string(*number) + ": " : "") + problem);
    }
    ReadOptions options;
    if (job.frame) options.frame = *job.frame;
    options.isolateHdf5 = job.isolateHdf5Reads;
    return readParticleFile(job.input, options);
}

/// One output file of the frame: its path, its name in the stage table and what fills it.
struct Output {
    std::string path;
    std::string kind;  ///< "vdb", "obj", "ply": the stage "write <kind>"
    std::function<void(AtomicFile&)> fill;
    /// Already filled and flushed (the .obj written while the level set was built): only renamed.
    std::unique_ptr<AtomicFile> written;
};

/// Writes the outputs. Several regular files are written at once (the .vdb's serial encoding
/// and flush beside the OBJ's formatting), each flushed to disk (fsync) as soon as it is whole,
/// then all renamed into place in order (with those already `written`): the frame's files
/// appear together, and one that fails leaves none of them written. One stage, "write vdb+obj"
/// (the kinds filled here joined by "+"), times that. Outputs written in place (a device, a
/// FIFO, stdout) are written one after the other, in order, as they may share a descriptor,
/// each its own stage (the `written` ones renamed after them).
void writeOutputs(std::vector<Output>& outputs, const std::function<void(const std::string&)>& before,
                  StageTimer& timer) {
    const bool together = outputs.size() > 1 && std::none_of(outputs.begin(), outputs.end(), [](const Output& o) {
                              return isWrittenInPlace(o.path);
                          });
    const auto open = [&](const Output& output) {
        before(output.path);
        ensureParentDirectory(output.path);
        return std::make_unique<AtomicFile>(output.path);
    };
    if (!together) {
        for (const Output& output : outputs) {
            if (output.written) continue;
            auto scope = timer.scope("write " + output.kind);
            const std::unique_ptr<AtomicFile> file = open(output);
            output.fill(*file);
            file->commit();
        }
        for (Output& output : outputs) if (output.written) output.written->commit();
        return;
    }
    std::vector<std::size_t> filled;  // the outputs written here
    for (std::size_t k = 0; k < outputs.size(); ++k) if (!outputs[k].written) filled.push_back(k);
    std::string stage = "write ";
    for (std::size_t k : filled) stage += (k == filled.front() ? "" : "+") + outputs[k].kind;
    std::optional<StageTimer::Scope> scope;
    if (!filled.empty()) scope.emplace(timer, stage);
    std::vector<std::unique_ptr<AtomicFile>> files;
    for (Output& output : outputs) files.push_back(output.written ? std::move(output.written) : open(output));
    tbb::task_group group;  // the filled outputs but the first as tasks, the first on this thread
    for (std::size_t i = 1; i < filled.size(); ++i)
        group.run([&outputs, &files, k = filled[i]] {
            outputs[k].fill(*files[k]);
            files[k]->sync();
        });
    try {
        if (!filled.empty()) {
            outputs[filled[0]].fill(*files[filled[0]]);
            files[filled[0]]->sync();
        }
    } catch (...) {
        try {
            group.wait();
        } catch (...) {  // the first error is the one reported
        }
        throw;
    }
    group.wait();  // rethrows a task's error: nothing is renamed, the temporaries go
    // All renamed, then each folder flushed once (the .vdb and .obj usually share one).
    std::vector<std::string> folders;
    for (auto& file : files) {
        file->commit(AtomicFile::FolderSync::Later);
        const std::string folder = file->targetFolder();
        if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
    }
    for (const std::string& folder : folders) syncFolder(folder);
}

/// The .obj written on the reconstruction's thread beside the level set (ReconstructOptions::meshReady).
struct OverlappedObj {
    std::unique_ptr<AtomicFile> file;  ///< filled and flushed, to rename with the other outputs
    double seconds = 0;                ///< wall-clock, from its start to its flush
    double peakMiB = 0;                ///< the process's high-water mark then
    void write(const std::string& path, const MeshSource& mesh) {
        const auto start = std::chrono::steady_clock::now();
        ensureParentDirectory(path);
        auto out = std::make_unique<AtomicFile>(path);
        writeObj(mesh, *out);
        out->sync();
        file = std::move(out);
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        peakMiB = peakMemoryMiB();
    }
};

/// The scratch files for the merged mesh of a tiled frame (io/MeshSpill.h) beside the .obj, when
/// the frame may be tiled and only the .obj holds the mesh (the PLY's and USD's need it whole,
/// with velocities), the .obj is a file written through a temporary and its folder exists.
std::unique_ptr<MeshSpill> meshSpill(const MeshFrameJob& job, const MeshFrameHooks& hooks, const ReconstructOptions& options,
                                     const ResolvedSettings& settings) {
    const bool mayTile = options.tiles != std::array<int, 3>{1, 1, 1} ||
                         (options.tileWhenOverMemory && std::isfinite(settings.memoryLimitBytes));
    // The decimation needs the whole mesh in memory.
    if (!mayTile || settings.decimation.maxError > 0 || hooks.surface || job.objPath.empty() || !job.plyPath.empty() || !job.usdPath.empty() ||
        isWrittenInPlace(job.objPath))
        return nullptr;
    const std::filesystem::path folder = std::filesystem::path(job.objPath).parent_path();
    std::error_code error;
    if (!std::filesystem::is_directory(folder.empty() ? "." : folder, error)) return nullptr;
    return std::make_unique<MeshSpill>(job.objPath);
}

/// Writes the frame's outputs; `streamedMesh` (optional): the mesh was not held but spilled
/// tile by tile (finished), and the .obj is written from it; `writtenObj` (optional): the .obj
/// written already (during the level set), renamed with the others.
void write(const MeshFrameJob& job, const MeshFrameHooks& hooks, const MeshFrameResult& r, const MeshSpill* streamedMesh,
           std::unique_ptr<AtomicFile> writtenObj, double framesPerSecond, StageTimer& timer) {
    const auto before = [&](const std::string& path) {
        if (hooks.beforeWrite) hooks.beforeWrite(path);
    };
    VdbWriteOptions o = job.vdb;
    o.densityIso = r.settings.isoValue;
    if (!job.vdbPath.empty() && job.vdbMetadata)
        for (auto& entry : job.vdbMetadata(r.settings)) o.metadata.push_back(std::move(entry));
    std::vector<Output> outputs;
    if (!job.vdbPath.empty())
        outputs.push_back({job.vdbPath, "vdb", [&](AtomicFile& file) { writeVdb(r.surface, file, o); }, nullptr});
    if (!job.objPath.empty() && writtenObj)
        outputs.push_back({job.objPath, "obj", {}, std::move(writtenObj)});
    else if (!job.objPath.empty())
        outputs.push_back({job.objPath, "obj", [&](AtomicFile& file) {
                               if (streamedMesh) writeObj(*streamedMesh, file);
                               else writeObj(r.surface.mesh, file);
                           }, nullptr});
    if (!job.plyPath.empty())
        outputs.push_back({job.plyPath, "ply", [&](AtomicFile& file) {
                               writePly(r.surface.mesh, file, job.maxPlyVertexErrorInRadii * r.settings.particleRadius);
                           }, nullptr});
    writeOutputs(outputs, before, timer);
    if (!job.usdPath.empty()) {
        auto scope = timer.scope("write usd");
        before(job.usdPath);
        UsdOutput usd = job.usd;
        usd.path = job.usdPath;
        usd.vdbPath = job.vdbPath;
        usd.framesPerSecond = framesPerSecond;
        if (job.frameNumber) usd.timeCode = double(*job.frameNumber);
        writeFrameUsd(r.surface, o, usd);
    }
}

}  // namespace

MeshFrameResult meshFrame(const MeshFrameJob& job, const SurfaceSettings& given, const MeshFrameHooks& hooks) {
    StageTimer ownTimer;
    StageTimer& timer = hooks.reconstruct.timer ? *hooks.reconstruct.timer : ownTimer;
    MeshFrameResult r;
    // An H5Part frame that will be tiled is read tile by tile (job/TileByTileRead.h): `frame`
    // then holds its attributes and the corners of its bounds, what the checks below read.
    std::unique_ptr<H5PartTileReader> tiled;
    ParticleFrame frame;
    {
        auto scope = timer.scope("read");
        tiled = openTileByTile(job, given, hooks);
    }
    if (!tiled) frame = read(job, timer);
    {
        auto scope = timer.scope("validate");
        r.dropped = tiled ? validateTileByTile(*tiled, job) : validateFrame(frame, job.input, job.dropInvalid);
    }
    if (tiled) frame = boundingCornerFrame(*tiled);
    r.particles = tiled ? tiled->size() : frame.size();
    const auto progressed = [&](MeshFrameHooks::Step step) {
        if (hooks.progressed) hooks.progressed(step, r);
    };
    progressed(MeshFrameHooks::Step::Read);
    // An empty frame without a radius still writes valid (empty) outputs with a borrowed radius.
    double cacheRadius = frame.particle_radius;
    r.radiusBorrowed = frame.empty() && !frame.hasRadius() && std::isnan(given.particleRadius);
    if (r.radiusBorrowed) cacheRadius = job.emptyFrameRadius;
    r.settings = resolveSettings(given, cacheRadius, frame.particle_radius_stored);
    r.settings.buildLevelSet = !job.vdbPath.empty();                          // only the .vdb holds the level set
    r.settings.buildVelocities = !job.vdbPath.empty() || !job.plyPath.empty() || !job.usdPath.empty();  // OBJ has no v
    r.settings.keepColourField = job.keepColourField || !job.vdbPath.empty();  // the .vdb's `density`
    progressed(MeshFrameHooks::Step::Resolved);
    checkPositionPrecision(frame, r.settings.particleRadius, job.input);  // float32 far from the origin
    if (!job.objPath.empty() || !job.plyPath.empty() || !job.usdPath.empty())  // mesh vertices: float32 relative to a local origin
        checkMeshPrecision(frame, r.settings.particleRadius, job.input);
    progressed(MeshFrameHooks::Step::Checked);

    ReconstructOptions options = hooks.reconstruct;
    options.timer = &timer;
    options.buildLevelSet = r.settings.buildLevelSet;
    options.buildVelocities = r.settings.buildVelocities;
    options.tileReports = &r.tiles;
    const std::unique_ptr<MeshSpill> spill = meshSpill(job, hooks, options, r.settings);
    options.meshSpill = spill.get();
    // The .obj (it has no velocities) is written and flushed while the level set and the
    // velocities are built, when other outputs follow (renamed with them, or not at all).
    OverlappedObj overlapped;
    if (!job.objPath.empty() && !isWrittenInPlace(job.objPath) && !hooks.surface &&
        (!job.vdbPath.empty() || !job.plyPath.empty() || !job.usdPath.empty()))
        options.meshReady = [&](const MeshSource& mesh) {
            if (hooks.beforeWrite) hooks.beforeWrite(job.objPath);
            overlapped.write(job.objPath, mesh);
        };
    if (options.interrupter && options.interrupter->wasInterrupted()) throw Interrupted("interrupted before reconstruct");
    try {
        if (hooks.surface) {
            std::optional<SurfaceResult> surface =
                tiled ? hooks.surface(*tiled, r.settings, timer) : hooks.surface(FrameParticles(frame), r.settings, timer);
            if (!surface) return r;
            r.surface = std::move(*surface);
        } else {
            r.surface = tiled ? reconstructSurface(*tiled, r.settings, options) : reconstructSurface(frame, r.settings, options);
        }
    } catch (const MemoryLimitError& e) {  // name the frame of a file read without a frame number
        if (job.frame || frame.frame == ParticleFrame::kNoFrame) throw;
        throw MemoryLimitError("frame " + std::to_string(frame.frame) + ": not enough memory: " + e.what());
    }
    // The particles are not needed past the surface: free them (~24-52 B a particle) before the
    // outputs are built, so they do not add to the write's peak (the .vdb's bytes, the merged grids).
    const double framesPerSecond = frame.fps;
    frame = ParticleFrame();
    tiled.reset();
    returnFreedMemory();
    progressed(MeshFrameHooks::Step::Surfaced);
    if (options.interrupter && options.interrupter->wasInterrupted()) throw Interrupted("interrupted before writing");
    const MeshSpill* streamed = spill && spill->finished() ? spill.get() : nullptr;  // the frame was tiled
    r.meshVertices = streamed ? streamed->vertexCount() : r.surface.mesh.vertices.size();
    r.meshTriangles = streamed ? streamed->triangleCount() : r.surface.mesh.triangles.size();
    if (r.surface.meshConsumed) timer.addOverlapped("write obj (overlapped)", overlapped.seconds, overlapped.peakMiB);
    write(job, hooks, r, streamed, r.surface.meshConsumed ? std::move(overlapped.file) : nullptr, framesPerSecond, timer);
    return r;
}

}  // namespace aniso
