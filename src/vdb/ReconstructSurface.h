// The library's entry point: particles as plain arrays in, grids and a mesh out.
//
//   std::vector<float> xyz = ...;                         // n particles: x0 y0 z0 x1 y1 z1 ...
//   aniso::SurfaceSettings settings;                      // the method's parameters, defaults
//   settings.particleRadius = 0.025;                      // world units
//   aniso::ParticleArrays particles;
//   particles.positions = aniso::Vec3ArrayView(xyz.data(), xyz.size() / 3);
//   aniso::SurfaceResult surface = aniso::reconstructSurface(particles, settings);
//   surface.mesh.triangles ...;  surface.grids (vdb/SurfaceGrids.h: openvdb::FloatGrid) ...
//
// The stages, their timings and the grids are those of vdb/SurfacePipeline.h, run on a copy of
// the arrays: the result is bit for bit the one of reconstructSurface(ParticleFrame, ...) on
// the same values, whether positions come as float or double.
#pragma once

#include "core/StageTimer.h"
#include "surface/SurfaceSettings.h"
#include "vdb/SurfacePipeline.h"
#include "vdb/TiledSurface.h"

#include <openvdb/util/NullInterrupter.h>  // a small header: the interrupter's interface

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace aniso {

/// A read-only view of `count` 3-vectors stored contiguously (x0 y0 z0 x1 y1 z1 ...), float32 or
/// float64 (a numpy array of shape (n, 3), C order). Not owned: the data must outlive the call.
class Vec3ArrayView {
public:
    Vec3ArrayView() = default;
    Vec3ArrayView(const float* xyz, std::size_t count) : mFloat(xyz), mCount(count) {}
    Vec3ArrayView(const double* xyz, std::size_t count) : mDouble(xyz), mCount(count) {}
    std::size_t size() const { return mCount; }
    bool empty() const { return mCount == 0; }
    bool isDouble() const { return mDouble != nullptr; }
    Vec3d operator[](std::size_t i) const {
        return mDouble ? Vec3d(mDouble[3 * i], mDouble[3 * i + 1], mDouble[3 * i + 2])
                       : Vec3d(mFloat[3 * i], mFloat[3 * i + 1], mFloat[3 * i + 2]);
    }

private:
    const float* mFloat = nullptr;
    const double* mDouble = nullptr;
    std::size_t mCount = 0;
};

/// A read-only view of `count` numbers, float32 or float64. Not owned.
class ScalarArrayView {
public:
    ScalarArrayView() = default;
    ScalarArrayView(const float* values, std::size_t count) : mFloat(values), mCount(count) {}
    ScalarArrayView(const double* values, std::size_t count) : mDouble(values), mCount(count) {}
    std::size_t size() const { return mCount; }
    bool empty() const { return mCount == 0; }
    double operator[](std::size_t i) const { return mDouble ? mDouble[i] : double(mFloat[i]); }

private:
    const float* mFloat = nullptr;
    const double* mDouble = nullptr;
    std::size_t mCount = 0;
};

/// One frame of particles as arrays; every optional array is empty or has one value a particle.
struct ParticleArrays {
    Vec3ArrayView positions;   ///< world units; required
    Vec3ArrayView velocities;  ///< world units per second; optional (motion blur: `v`, PLY vx vy vz)
    ScalarArrayView masses;     ///< kg; optional: with densities, particle volumes m / rho
    ScalarArrayView densities;  ///< kg / m^3; optional
    /// Per-particle radii, world units (Houdini's pscale); optional. The method has one radius r:
    /// equal radii give r when SurfaceSettings::particleRadius is NaN; radii that differ by more
    /// than 1e-6 relative are refused (UsageError naming `radii`).
    ScalarArrayView radii;
};

/// How to run a reconstruction: cancellation, progress, timing, which outputs to build.
struct ReconstructOptions {
    /// Asked between the stages and inside the long loops (rasterise, level set, smoothing),
    /// from worker threads too: wasInterrupted() true stops the work with Interrupted. Optional.
    openvdb::util::NullInterrupter* interrupter = nullptr;
    /// Called after each stage with its name ("neighbours", ..., "velocity": vdb/SurfacePipeline.h)
    /// and the fraction of the planned stages done, (0, 1]. Optional.
    std::function<void(const std::string& stage, double fraction)> progress;
    /// Called after each stage with its wall-clock seconds. Optional.
    std::function<void(const std::string& stage, double seconds)> timing;
    /// Where the stages' seconds add up (also with `timing`). Optional.
    StageTimer* timer = nullptr;
    bool buildLevelSet = true;    ///< the narrow-band level set `surface` (what a .vdb holds)
    bool buildVelocities = true;  ///< `v` and the mesh's velocities, when there are velocities
    /// Drop particles with a NaN / Inf value (counted in `dropped`) instead of throwing InputError.
    bool dropInvalid = false;
    /// How errors name the particles ("<source>: 3 particles with non-finite positions ...").
    std::string source = "particles";
    /// Tiles along x, y, z (vdb/TiledSurface.h: the same grids and mesh in less memory);
    /// {1, 1, 1}: the frame whole. Each >= 1.
    std::array<int, 3> tiles{1, 1, 1};
    /// With tiles {1, 1, 1}: when the memory guard (SurfaceSettings::memoryLimitGiB) refuses the
    /// frame whole, do it in 2^3, 3^3, ... 8^3 tiles, the first that fits, instead of throwing.
    bool tileWhenOverMemory = true;
    /// One report per tile when the frame was tiled (emptied when it was not). Optional.
    std::vector<TileReport>* tileReports = nullptr;
    /// When the frame is tiled, its merged mesh goes here tile by tile instead of into the
    /// result (vdb/TiledSurface.h, io/MeshSpill.h: finished() then). Optional; not used when the
    /// settings decimate the mesh (which needs it whole).
    MeshSpill* meshSpill = nullptr;
    /// Called on a thread of its own with the finished mesh (world units, smoothed, without
    /// velocities) as soon as it exists, while the level set and the velocities are built (a
    /// program writes its .obj there); waited for before the reconstruction returns or throws.
    /// Only for a frame done whole and not decimated: result.meshConsumed says it was called. Optional.
    MeshConsumer meshReady;
};

/// The stages' names in the order they run for `settings` (what `progress` counts).
std::vector<std::string> plannedStages(const ResolvedSettings& settings, bool hasVelocities);

/// Reconstructs the surface of `particles` with `settings` (lengths resolved against
/// settings.particleRadius, else the radii): returns the mesh, the grids (level set `surface`,
/// colour field `density`, velocity `v`: vdb/SurfaceGrids.h) and counts. Throws UsageError for
/// settings out of range (naming the SurfaceSettings field, e.g. "kr 0.5: must be >= 1") or
/// arrays of the wrong length, InputError for non-finite values (without dropInvalid) and float32
/// positions too coarse for the radius, MemoryLimitError, Interrupted.
SurfaceResult reconstructSurface(const ParticleArrays& particles, const SurfaceSettings& settings,
                                 const ReconstructOptions& options = {}, std::size_t* dropped = nullptr);

/// The same with positions only.
SurfaceResult reconstructSurface(const Vec3ArrayView& positions, const SurfaceSettings& settings,
                                 const ReconstructOptions& options = {});

/// The frame as the stages read it (a copy; float32 positions widened exactly), unchecked.
ParticleFrame toParticleFrame(const ParticleArrays& particles);

/// Runs the stages on a checked frame with resolved settings (options.buildLevelSet and
/// buildVelocities override the settings' own; options.tiles and tileWhenOverMemory choose
/// whole or tiled): what the two above and meshFrame (job/) share.
SurfaceResult reconstructSurface(const ParticleFrame& frame, ResolvedSettings settings,
                                 const ReconstructOptions& options);

/// The same from a source of particles (core/TileParticleSource.h): an H5Part cache read tile by
/// tile (cache/H5PartTileReader.h) when the frame is tiled; a frame done whole reads them all.
/// The same grids and mesh as from the frame read whole.
SurfaceResult reconstructSurface(const TileParticleSource& particles, ResolvedSettings settings,
                                 const ReconstructOptions& options);

}  // namespace aniso
