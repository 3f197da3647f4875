#include "StatsJson.h"

#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "surface/SettingsTable.h"

#include <algorithm>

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

/// The process's peak resident memory at the end of each stage's first run or of a later run that
/// raised it, MiB (StageTimer::peakMiB): the first stage at the run's peak is the one that set it.
Json stagePeaksJson(const StageTimer& timer) {
    Json out = Json::object();
    for (const auto& stage : timer.stages()) out[stage.first] = timer.peakMiB(stage.first);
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
        s.edgeSharpening.iterations = g.sharpenEdgesIterations;
        s.decimation.maxError = g.decimationErrorVoxels;  // no voxel size yet: as given, in voxels
    }
    // One pair a row of the settings table (surface/SettingsTable.h), in the groups the JSON
    // has always had: the choices before the lengths, the lengths as given, the radius and
    // volume, the lengths resolved, then the rest in the table's order.
    Json o = Json::object();
    const std::vector<SettingDescriptor>& table = settingsTable();
    const auto isLength = [](const SettingDescriptor& d) { return d.type == SettingType::Length; };
    const auto firstLength = std::find_if(table.begin(), table.end(), isLength);
    const auto afterLengths = std::find_if_not(firstLength, table.end(), isLength);
    const auto emit = [&](const SettingDescriptor& d) {
        const double value = d.resolved(s);
        if (d.type == SettingType::Choice) {
            o[d.jsonKey] = d.choices.names.at(std::size_t(value));
        } else if (d.integer == &SurfaceSettings::meshSmoothingIterations) {  // scaled with the voxel
            o[d.jsonKey + std::string("_given")] = std::size_t(g.*d.integer);
            o[d.jsonKey] = std::size_t(value);
            o["mesh_smoothing_pass_band"] = s.meshSmoothing.passBand;
        } else if (d.type == SettingType::Integer) {
            o[d.jsonKey] = std::size_t(value);
        } else {
            o[d.jsonKey] = value;
        }
    };
    for (auto d = table.begin(); d != firstLength; ++d)
        if (d->type == SettingType::Choice) emit(*d);
    for (auto d = firstLength; d != afterLengths; ++d) o[d->jsonKey + std::string("_given")] = (g.*d->length).str();
    for (auto d = table.begin(); d != firstLength; ++d)
        if (d->type != SettingType::Choice) emit(*d);
    o["particle_volume"] = s.particleVolume;
    for (auto d = firstLength; d != afterLengths; ++d) emit(*d);
    for (auto d = afterLengths; d != table.end(); ++d) emit(*d);
    return o;
}

/// One object per tile (vdb/TiledSurface.h: TileReport).
Json tilesJson(const std::vector<TileReport>& tiles) {
    Json out = Json::array();
    for (const TileReport& t : tiles) {
        Json o = Json::object();
        o["index"] = t.index;
        o["box_voxels"] = t.box;
        o["field_particles"] = t.fieldParticles, o["own_particles"] = t.ownParticles;
        o["velocity_particles"] = t.velocityParticles, o["field_leaves"] = t.fieldLeaves;
        o["read_particles"] = t.readParticles;
        o["own_leaves"] = t.ownLeaves, o["estimated_memory_mib"] = t.estimatedBytes / (1024.0 * 1024.0);
        o["rss_mib"] = t.rssMiB, o["peak_mib"] = t.peakMiB, o["seconds"] = t.seconds;
        out.push_back(std::move(o));
    }
    return out;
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
    o["stage_peak_memory_mib"] = stagePeaksJson(r.timer);
    o["total_seconds"] = r.seconds, o["peak_memory_mib"] = r.peakMemoryMiB;
    o["leaf_visits"] = r.leafVisits, o["allocated_voxels"] = r.allocatedVoxels, o["kernel_voxels"] = r.kernelVoxels;
    o["estimated_memory_mib"] = r.estimatedMemoryMiB;
    if (!r.tiles.empty()) o["tiles"] = tilesJson(r.tiles);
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
    o["stage_peak_memory_mib"] = stagePeaksJson(report.stages);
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
