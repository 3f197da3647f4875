#include "vdb/ReconstructSurface.h"

#include "core/Errors.h"
#include "core/ParticleValidation.h"
#include "surface/MeshDecimation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace aniso {

namespace {

/// Throws UsageError when an optional array has neither 0 nor `n` values.
void checkLength(const char* name, std::size_t size, std::size_t n) {
    if (size != 0 && size != n)
        throw UsageError(std::string(name) + ": " + std::to_string(size) + " values for " + std::to_string(n) +
                         " positions (give one a particle, or none)");
}

/// The one radius of per-particle `radii`: NaN when there are none; UsageError when they are
/// not positive finite numbers or differ by more than 1e-6 relative.
double commonRadius(const ScalarArrayView& radii) {
    if (radii.empty()) return std::numeric_limits<double>::quiet_NaN();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < radii.size(); ++i) {
        const double r = radii[i];
        if (!(r > 0) || !std::isfinite(r))
            throw UsageError("radii: radius " + std::to_string(r) + " at index " + std::to_string(i) +
                             ": must be > 0 and finite (world units)");
        lo = std::min(lo, r);
        hi = std::max(hi, r);
    }
    if (hi - lo > 1e-6 * hi) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "radii: per-particle radii from %.9g to %.9g; the method takes one particle radius: give equal "
                      "radii or set particleRadius",
                      lo, hi);
        throw UsageError(text);
    }
    return radii[0];
}

/// Calls options.progress / options.timing after each stage the timer records.
class StageReporter {
public:
    StageReporter(const ReconstructOptions& o, const ResolvedSettings& s, bool hasVelocities)
        : mOptions(o), mPlan(plannedStages(s, hasVelocities)) {}

    void stageDone(const std::string& stage, double seconds) {
        if (mOptions.timing) mOptions.timing(stage, seconds);
        if (!mOptions.progress) return;
        const auto it = std::find(mPlan.begin() + std::ptrdiff_t(mDone), mPlan.end(), stage);
        if (it != mPlan.end()) mDone = std::size_t(it - mPlan.begin()) + 1;
        mOptions.progress(stage, mPlan.empty() ? 1.0 : double(std::max<std::size_t>(mDone, 1)) / double(mPlan.size()));
    }

private:
    const ReconstructOptions& mOptions;
    std::vector<std::string> mPlan;
    std::size_t mDone = 0;
};

}  // namespace

std::vector<std::string> plannedStages(const ResolvedSettings& s, bool hasVelocities) {
    std::vector<std::string> stages;
    if (s.method == SurfaceMethod::Isotropic) stages = {"kernels"};
    else if (s.method != SurfaceMethod::ZhuBridson) stages = {"neighbours", "statistics"};
    if (s.method == SurfaceMethod::Wang) stages.push_back("classification");
    if (s.method == SurfaceMethod::YuTurk || s.method == SurfaceMethod::Wang) stages.push_back("kernels");
    for (const char* stage : {"rasterise", "mesh", "smooth mesh"}) stages.push_back(stage);
    if (s.buildLevelSet) stages.push_back("level set");
    stages.push_back("mesh");
    if (s.buildVelocities && hasVelocities) stages.push_back("velocity");
    if (s.decimation.maxError > 0) stages.push_back("decimate");
    return stages;
}

ParticleFrame toParticleFrame(const ParticleArrays& p) {
    ParticleFrame frame;
    const std::size_t n = p.positions.size();
    frame.position.resize(n);
    for (std::size_t i = 0; i < n; ++i) frame.position[i] = p.positions[i];
    frame.position_is_double = p.positions.isDouble();
    frame.velocity.resize(p.velocities.size());
    for (std::size_t i = 0; i < p.velocities.size(); ++i) frame.velocity[i] = p.velocities[i].cast<float>();
    frame.mass.resize(p.masses.size());
    for (std::size_t i = 0; i < p.masses.size(); ++i) frame.mass[i] = float(p.masses[i]);
    frame.density.resize(p.densities.size());
    for (std::size_t i = 0; i < p.densities.size(); ++i) frame.density[i] = float(p.densities[i]);
    return frame;
}

namespace {

/// The stages on `particles` (a ParticleFrame or a TileParticleSource): whole, tiled or within
/// memory as `options` say, with their reporting and decimation. `whole` does the frame whole.
template <typename Particles, typename Whole>
SurfaceResult reconstructWith(const Particles& particles, bool hasVelocities, Whole&& whole, ResolvedSettings s,
                              const ReconstructOptions& options) {
    s.buildLevelSet = options.buildLevelSet;
    s.buildVelocities = options.buildVelocities;
    StageTimer ownTimer;
    StageTimer& timer = options.timer ? *options.timer : ownTimer;
    StageReporter reporter(options, s, hasVelocities);
    StageTimer::Listener previous = timer.setListener(
        options.progress || options.timing
            ? StageTimer::Listener([&reporter](const std::string& stage, double seconds) { reporter.stageDone(stage, seconds); })
            : StageTimer::Listener());
    openvdb::util::NullInterrupter* interrupter = options.interrupter;
    const InterruptQuery query = [interrupter] { return interrupter->wasInterrupted(); };
    if (interrupter) interrupter->start("reconstruct surface");
    try {
        const InterruptQuery* interrupt = interrupter ? &query : nullptr;
        std::vector<TileReport> reports;
        MeshSpill* const spill = s.decimation.maxError > 0 ? nullptr : options.meshSpill;  // decimation: mesh held
        const MeshConsumer meshReady = s.decimation.maxError > 0 ? MeshConsumer() : options.meshReady;  // likewise
        SurfaceResult result =
            options.tiles != std::array<int, 3>{1, 1, 1}
                ? reconstructSurfaceTiled(particles, s, TileCounts{options.tiles}, timer, &reports, interrupt, spill)
            : options.tileWhenOverMemory
                ? reconstructSurfaceWithinMemory(particles, s, timer, reports, 8, interrupt, spill,
                                                 std::numeric_limits<double>::quiet_NaN(), meshReady)
                : whole(s, timer, interrupt, meshReady);
        // After the level set and the velocities: the .vdb is unchanged, the survivors keep theirs.
        decimateMesh(result.mesh, s.decimation, timer);
        if (options.tileReports) *options.tileReports = std::move(reports);
        if (interrupter) interrupter->end();
        timer.setListener(std::move(previous));
        return result;
    } catch (...) {
        if (interrupter) interrupter->end();
        timer.setListener(std::move(previous));
        throw;
    }
}

}  // namespace

SurfaceResult reconstructSurface(const ParticleFrame& frame, ResolvedSettings s, const ReconstructOptions& options) {
    const auto whole = [&frame](const ResolvedSettings& settings, StageTimer& timer, const InterruptQuery* interrupt,
                                const MeshConsumer& meshReady) {
        return reconstructSurface(frame, settings, timer, interrupt, meshReady);
    };
    return reconstructWith(frame, !frame.velocity.empty(), whole, std::move(s), options);
}

SurfaceResult reconstructSurface(const TileParticleSource& particles, ResolvedSettings s, const ReconstructOptions& options) {
    const auto whole = [&particles](const ResolvedSettings& settings, StageTimer& timer, const InterruptQuery* interrupt,
                                    const MeshConsumer& meshReady) {
        return reconstructSurface(particles.particlesNear([](const Vec3d&) { return true; }), settings, timer, interrupt,
                                  meshReady);
    };
    return reconstructWith(particles, particles.hasVelocity(), whole, std::move(s), options);
}

SurfaceResult reconstructSurface(const ParticleArrays& particles, const SurfaceSettings& settings,
                                 const ReconstructOptions& options, std::size_t* dropped) {
    const std::size_t n = particles.positions.size();
    checkLength("velocities", particles.velocities.size(), n);
    checkLength("masses", particles.masses.size(), n);
    checkLength("densities", particles.densities.size(), n);
    checkLength("radii", particles.radii.size(), n);
    const double radius = commonRadius(particles.radii);
    ResolvedSettings resolved = resolveSettings(settings, radius, !particles.radii.empty());
    ParticleFrame frame = toParticleFrame(particles);
    frame.particle_radius = radius;
    const std::size_t bad = validateFrame(frame, options.source, options.dropInvalid);
    if (dropped) *dropped = bad;
    checkPositionPrecision(frame, resolved.particleRadius, options.source);
    return reconstructSurface(frame, std::move(resolved), options);
}

SurfaceResult reconstructSurface(const Vec3ArrayView& positions, const SurfaceSettings& settings,
                                 const ReconstructOptions& options) {
    ParticleArrays particles;
    particles.positions = positions;
    return reconstructSurface(particles, settings, options);
}

}  // namespace aniso
