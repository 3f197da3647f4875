// One frame's job, file in, files out: read, check, resolve the settings, check the precision,
// reconstruct, write. vdb_aniso_mesh runs it for each frame (its frame loop keeps the
// iteration, --skip-existing and the reporting); a host can run it for a frame of its own.
#pragma once

#include "core/ParticleFrame.h"
#include "core/TileParticleSource.h"
#include "surface/SurfaceSettings.h"
#include "job/UsdOutput.h"
#include "vdb/ReconstructSurface.h"
#include "vdb/VdbWriter.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace aniso {

/// What to read and what to write for one frame.
struct MeshFrameJob {
    std::string input;                  ///< a particle file of any supported format
    std::optional<std::int64_t> frame;  ///< which frame of a multi-step file (else its first)
    /// The frame's number in messages about a missing input (a file per frame); default `frame`.
    std::optional<std::int64_t> frameNumber;
    std::string vdbPath, objPath, plyPath;  ///< outputs; empty: not written (at least one)
    /// A .usda layer of the frame (job/UsdOutput.h): the mesh, and the .vdb's grids as a volume
    /// when vdbPath is written too; empty: not written. usd.path and usd.vdbPath are set from
    /// usdPath and vdbPath, usd.timeCode from frameNumber, usd.framesPerSecond from the cache.
    std::string usdPath;
    UsdOutput usd;
    /// The .vdb: density, half floats, compression and metadata; `vdbMetadata` (optional) adds
    /// metadata that depend on the resolved settings.
    VdbWriteOptions vdb;
    std::function<std::vector<std::pair<std::string, VdbMetadataValue>>(const ResolvedSettings&)> vdbMetadata;
    bool dropInvalid = false;  ///< drop particles with NaN / Inf values instead of failing
    /// The radius of an empty frame that stores none (its outputs are empty anyway), world units.
    double emptyFrameRadius = 1.0;
    /// PLY x y z are written as double when float32 would round a vertex by more than this many
    /// particle radii (a mesh far from the origin).
    double maxPlyVertexErrorInRadii = 0.01;
    bool isolateHdf5Reads = true;  ///< ReadOptions::isolateHdf5 (a fork per HDF5 read)
    /// Keep the colour field `density` in the result (a .vdb writes it) even for a mesh-only job,
    /// which otherwise frees it after meshing (lower peak memory).
    bool keepColourField = false;
};

struct MeshFrameResult;

/// Callbacks of the job (all optional): the reconstruction's (interrupter, progress, timing,
/// tiles; its timer also gets "read", "validate", "write vdb", "write obj", "write ply",
/// "write usd", and "write obj (overlapped)", StageTimer::addOverlapped, when the .obj was written
/// beside the level set), and one called
/// with each output's path before it is written (a program creates its folder there). A regular
/// .obj written with other outputs is written while the level set and the velocities are built:
/// beforeWrite is then called for it first, from that writer's thread (never two calls at once).
struct MeshFrameHooks {
    ReconstructOptions reconstruct;
    std::function<void(const std::string& path)> beforeWrite;
    /// Called as the result fills, before the surface (a program's report of a frame that fails
    /// later still has what was known): after the read and validation (particles, dropped), after
    /// resolving the settings (settings, radiusBorrowed), after the precision checks, and once
    /// the surface is built, before the outputs are written (surface, tiles).
    enum class Step { Read, Resolved, Checked, Surfaced };
    std::function<void(Step step, const MeshFrameResult& sofar)> progressed;
    /// Replaces the reconstruction (optional): called with the checked frame's particles, the
    /// resolved settings and the job's timer, returns the surface to write, or nothing when the job
    /// ends there without writing its outputs (a farm tile that wrote its own partial:
    /// vdb/TilePartial.h). With reconstruct.tiles set, an H5Part frame's particles are read tile by
    /// tile (job/TileByTileRead.h): a farm tile task then reads only its tile and halo.
    std::function<std::optional<SurfaceResult>(const TileParticleSource& particles, const ResolvedSettings& settings,
                                               StageTimer& timer)>
        surface;
};

struct MeshFrameResult {
    std::size_t particles = 0;  ///< after dropping invalid ones
    std::size_t dropped = 0;
    ResolvedSettings settings;  ///< as the frame used them
    bool radiusBorrowed = false;  ///< an empty frame without a radius: emptyFrameRadius was used
    SurfaceResult surface;
    std::vector<TileReport> tiles;  ///< one a tile when the frame was tiled, else empty
    /// The mesh's vertices and triangles. A tiled frame whose only mesh output is the .obj has
    /// its mesh written there tile by tile (io/MeshSpill.h), not held: surface.mesh is then empty.
    std::size_t meshVertices = 0, meshTriangles = 0;
};

/// Does the job. An H5Part frame that will be tiled (ReconstructOptions::tiles, or a memory limit
/// the frame whole may exceed) is read tile by tile, never whole (job/TileByTileRead.h): the same
/// outputs, checks and errors. Throws InputError (missing, unreadable or invalid input; names the file and
/// the frame), SettingError / UsageError, MemoryLimitError (names the frame), OutputError
/// (names the output file), Interrupted (nothing written after it).
MeshFrameResult meshFrame(const MeshFrameJob& job, const SurfaceSettings& settings, const MeshFrameHooks& hooks = {});

}  // namespace aniso
