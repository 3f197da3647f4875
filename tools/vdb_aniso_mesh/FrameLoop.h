// The frame loop of vdb_aniso_mesh: read, validate, surface, write, report, frame by frame.
#pragma once

#include "Options.h"

#include "core/StageTimer.h"
#include "surface/SurfaceSettings.h"
#include "vdb/TiledSurface.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace aniso::tool {

enum class FrameStatus { Done, Skipped, Failed, Interrupted };
const char* statusName(FrameStatus status);  ///< "done", "skipped", "failed", "interrupted"

struct FrameRecord {
    std::optional<std::int64_t> frame;  ///< none: a single run without --frame
    std::string input;
    FrameStatus status = FrameStatus::Failed;
    std::string error;  ///< why it failed
    std::size_t particles = 0;  ///< after dropping invalid ones
    std::size_t dropped = 0;
    std::size_t nearSurfaceParticles = 0;
    std::size_t activeVoxels = 0;
    std::size_t leafNodes = 0;
    std::size_t vertices = 0;
    std::size_t triangles = 0;
    double particleRadius = std::numeric_limits<double>::quiet_NaN();  ///< world units
    double voxelSize = std::numeric_limits<double>::quiet_NaN();       ///< world units
    StageTimer timer;
    double seconds = 0;
    double peakMemoryMiB = 0;
    double leafVisits = 0, allocatedVoxels = 0, kernelVoxels = 0;  ///< the counts of the memory estimate
    double estimatedMemoryMiB = 0;               ///< the memory model's estimate of the peak
    std::vector<TileReport> tiles;               ///< one per tile of a frame done tile by tile; empty: whole
};

struct RunReport {
    SurfaceSettings given;                   ///< as on the command line
    std::optional<ResolvedSettings> resolved;  ///< of the first frame resolved, world units
    std::vector<FrameRecord> frames;         ///< in the order done, one per requested frame reached
    std::size_t framesRequested = 0;
    StageTimer stages;  ///< summed over frames
    double seconds = 0;
    bool interrupted = false;
    int exitCode = 0;
};

/// Does every frame of `options`. Returns the exit code (kExitOk, kExitInput after
/// --continue-on-error failures, kExitInterrupted). Throws UsageError / InputError /
/// OutputError for a failure that stops the run; the message names the file and the frame.
/// The --stats file is rewritten after every frame and before any throw.
int runFrames(const Options& options);

}  // namespace aniso::tool
