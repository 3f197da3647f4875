#include "StatsJson.h"

#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"

#include <nlohmann/json.hpp>

#include <limits>
#include <utility>

namespace aniso::tool {

namespace {

using Json = nlohmann::ordered_json;  // keys in insertion order: the document's order

Json stagesJson(const StageTimer& timer) {
    Json out = Json::object();
    for (const auto& [name, seconds] : timer.stages()) out[name] = seconds;
    return out;
}

Json settingsObject(const SurfaceSettings& g, const std::optional<ResolvedSettings>& resolved) {
    // The resolved values (world units, per-method defaults filled in) once a frame was
    // resolved; before that, the values as given.
    ResolvedSettings s;
    if (resolved) {
        s = *resolved;
    } else {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        s.method = g.method;
        s.particleRadius = s.particleVolume = s.voxelSize = s.kernelRadius = s.neighbourRadius = nan;
        s.isoValue = std::isnan(g.isoValue) ? defaultIsoValue(g.method) : g.isoValue;
        s.kr = g.kr, s.kn = g.kn, s.nEps = g.nEps, s.lambda = g.lambda, s.eta = g.eta;
        s.scale = g.scale, s.ks = g.ks, s.eigenSolver = g.eigenSolver;
        s.adaptivity = g.adaptivity, s.halfWidthVoxels = g.halfWidthVoxels, s.maxVoxels = g.maxVoxels;
        s.memoryLimitBytes = g.memoryLimitGiB * kBytesPerGiB;
        s.meshSmoothing.iterations = g.meshSmoothingIterations;  // as given: scaled with the voxel
        s.meshSmoothing.passBand = nan;
        s.meshSmoothing.featureAngle = g.meshSmoothingFeatureAngle;
    }
    Json o = Json::object();
    o["method"] = methodName(s.method);
    o["voxel_size_given"] = g.voxelSize.str();
    o["kernel_radius_given"] = g.kernelRadius.str();
    o["neighbour_radius_given"] = g.neighbourRadius.str();
    o["particle_radius"] = s.particleRadius, o["particle_volume"] = s.particleVolume;
    o["voxel_size"] = s.voxelSize, o["kernel_radius"] = s.kernelRadius, o["neighbour_radius"] = s.neighbourRadius;
    o["iso"] = s.isoValue, o["kr"] = s.kr, o["kn"] = s.kn, o["neps"] = std::size_t(s.nEps);
    o["lambda"] = s.lambda, o["eta"] = s.eta, o["kernel_scale"] = kernelScaleName(s.scale), o["ks"] = s.ks;
    o["eigen"] = eigenSolverName(s.eigenSolver), o["adaptivity"] = s.adaptivity;
    o["half_width_voxels"] = s.halfWidthVoxels, o["max_voxels"] = s.maxVoxels;
    o["memory_limit_gib"] = s.memoryLimitBytes / kBytesPerGiB;
    o["mesh_smoothing_iters_given"] = std::size_t(g.meshSmoothingIterations);
    o["mesh_smoothing_iters"] = std::size_t(s.meshSmoothing.iterations);
    o["mesh_smoothing_pass_band"] = s.meshSmoothing.passBand;
    o["mesh_smoothing_feature_angle"] = s.meshSmoothing.featureAngle;
    return o;
}

Json frameObject(const FrameRecord& r) {
    Json o = Json::object();
    o["frame"] = r.frame ? Json(*r.frame) : Json(nullptr);
    o["input"] = r.input, o["status"] = statusName(r.status);
    if (!r.error.empty()) o["error"] = r.error;
    o["particles"] = r.particles, o["dropped"] = r.dropped;
    o["near_surface_particles"] = r.nearSurfaceParticles;
    o["active_voxels"] = r.activeVoxels, o["leaf_nodes"] = r.leafNodes;
    o["vertices"] = r.vertices, o["triangles"] = r.triangles;
    o["particle_radius"] = r.particleRadius, o["voxel_size"] = r.voxelSize;
    o["stage_seconds"] = stagesJson(r.timer);
    o["total_seconds"] = r.seconds, o["peak_memory_mib"] = r.peakMemoryMiB;
    o["leaf_visits"] = r.leafVisits, o["allocated_voxels"] = r.allocatedVoxels, o["kernel_voxels"] = r.kernelVoxels;
    o["estimated_memory_mib"] = r.estimatedMemoryMiB;
    return o;
}

/// 2-space indentation; NaN and Inf as null (nlohmann's rule); bytes that are not UTF-8 (a path)
/// replaced by U+FFFD rather than refused.
std::string text(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace); }

}  // namespace

std::string statsJson(const RunReport& report) {
    Json o = Json::object();
    o["program"] = "vdb_aniso_mesh", o["version"] = ANISO_VERSION;
    o["settings"] = settingsObject(report.given, report.resolved);
    o["frames_requested"] = report.framesRequested;
    std::size_t counts[4] = {0, 0, 0, 0};
    for (const FrameRecord& r : report.frames) ++counts[static_cast<int>(r.status)];
    o["frames_done"] = counts[static_cast<int>(FrameStatus::Done)];
    o["frames_skipped"] = counts[static_cast<int>(FrameStatus::Skipped)];
    o["frames_failed"] = counts[static_cast<int>(FrameStatus::Failed)];
    Json frames = Json::array();
    for (const FrameRecord& r : report.frames) frames.push_back(frameObject(r));
    o["frames"] = std::move(frames);
    o["stage_seconds"] = stagesJson(report.stages);
    o["total_seconds"] = report.seconds;
    o["interrupted"] = report.interrupted;
    o["exit_code"] = report.exitCode;
    return text(o) + "\n";
}

std::string settingsJson(const SurfaceSettings& given, const ResolvedSettings& resolved) {
    return text(settingsObject(given, resolved));
}

void writeStatsJson(const std::string& path, const RunReport& report) {
    const std::string text = statsJson(report);
    ensureParentDirectory(path);
    AtomicFile atomic(path);
    atomic.write(text.data(), text.size());
    atomic.commit();
}

}  // namespace aniso::tool
