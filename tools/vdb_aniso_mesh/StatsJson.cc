#include "StatsJson.h"

#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "surface/SettingsTable.h"

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>

namespace aniso::tool {

namespace {

std::string quoted(const std::string& text) {
    std::string out = "\"";
    for (const char c : text) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            case '\r': out += "\\r"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    char escape[8];
                    std::snprintf(escape, sizeof escape, "\\u%04x", c);
                    out += escape;
                } else {
                    out += c;
                }
        }
    }
    return out + "\"";
}

std::string number(double value) { return std::isfinite(value) ? formatNumber(value) : "null"; }

/// Writes `"key": value` pairs, separated by commas, at one indentation.
class JsonObject {
public:
    JsonObject(std::ostringstream& out, int indent) : mOut(out), mIndent(indent) { mOut << "{"; }
    JsonObject& raw(const char* key, const std::string& json) {
        mOut << (mFirst ? "\n" : ",\n") << std::string(mIndent + 2, ' ') << quoted(key) << ": " << json;
        mFirst = false;
        return *this;
    }
    JsonObject& str(const char* key, const std::string& value) { return raw(key, quoted(value)); }
    JsonObject& num(const char* key, double value) { return raw(key, number(value)); }
    JsonObject& count(const char* key, std::size_t value) { return raw(key, std::to_string(value)); }
    void close() { mOut << (mFirst ? "}" : "\n" + std::string(mIndent, ' ') + "}"); }

private:
    std::ostringstream& mOut;
    int mIndent;
    bool mFirst = true;
};

std::string stagesJson(const StageTimer& timer) {
    std::string out = "{";
    for (const auto& [name, seconds] : timer.stages())
        out += (out.size() > 1 ? ", " : "") + quoted(name) + ": " + number(seconds);
    return out + "}";
}

/// The process's peak resident memory at the end of each stage, MiB (StageTimer::peakMiB).
std::string stagePeaksJson(const StageTimer& timer) {
    std::string out = "{";
    for (const auto& stage : timer.stages())
        out += (out.size() > 1 ? ", " : "") + quoted(stage.first) + ": " + number(timer.peakMiB(stage.first));
    return out + "}";
}

void writeSettings(std::ostringstream& out, const SurfaceSettings& g, const std::optional<ResolvedSettings>& resolved,
                   int indent) {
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
    }
    // One pair a row of the settings table (surface/SettingsTable.h), in the groups the JSON
    // has always had: the choices before the lengths, the lengths as given, the radius and
    // volume, the lengths resolved, then the rest in the table's order.
    JsonObject o(out, indent);
    const std::vector<SettingDescriptor>& table = settingsTable();
    const auto isLength = [](const SettingDescriptor& d) { return d.type == SettingType::Length; };
    const auto firstLength = std::find_if(table.begin(), table.end(), isLength);
    const auto afterLengths = std::find_if_not(firstLength, table.end(), isLength);
    const auto emit = [&](const SettingDescriptor& d) {
        const double value = d.resolved(s);
        if (d.type == SettingType::Choice) {
            o.str(d.jsonKey, d.choices.names.at(std::size_t(value)));
        } else if (d.integer == &SurfaceSettings::meshSmoothingIterations) {  // scaled with the voxel
            o.count((d.jsonKey + std::string("_given")).c_str(), std::size_t(g.*d.integer));
            o.count(d.jsonKey, std::size_t(value));
            o.num("mesh_smoothing_pass_band", s.meshSmoothing.passBand);
        } else if (d.type == SettingType::Integer) {
            o.count(d.jsonKey, std::size_t(value));
        } else {
            o.num(d.jsonKey, value);
        }
    };
    for (auto d = table.begin(); d != firstLength; ++d)
        if (d->type == SettingType::Choice) emit(*d);
    for (auto d = firstLength; d != afterLengths; ++d)
        o.str((d->jsonKey + std::string("_given")).c_str(), (g.*d->length).str());
    for (auto d = table.begin(); d != firstLength; ++d)
        if (d->type != SettingType::Choice) emit(*d);
    o.num("particle_volume", s.particleVolume);
    for (auto d = firstLength; d != afterLengths; ++d) emit(*d);
    for (auto d = afterLengths; d != table.end(); ++d) emit(*d);
    o.close();
}

/// One object per tile (vdb/TiledSurface.h: TileReport), on one line each.
std::string tilesJson(const std::vector<TileReport>& tiles) {
    std::ostringstream out;
    out << "[";
    for (std::size_t i = 0; i < tiles.size(); ++i) {
        const TileReport& t = tiles[i];
        out << (i ? ",\n" : "\n") << "      {\"index\": " << t.index << ", \"box_voxels\": [";
        for (int k = 0; k < 6; ++k) out << (k ? ", " : "") << t.box[k];
        out << "], \"field_particles\": " << t.fieldParticles << ", \"own_particles\": " << t.ownParticles
            << ", \"velocity_particles\": " << t.velocityParticles << ", \"field_leaves\": " << t.fieldLeaves
            << ", \"own_leaves\": " << t.ownLeaves << ", \"estimated_memory_mib\": "
            << number(t.estimatedBytes / (1024.0 * 1024.0)) << ", \"rss_mib\": " << number(t.rssMiB)
            << ", \"seconds\": " << number(t.seconds) << "}";
    }
    out << "\n    ]";
    return out.str();
}

void writeFrame(std::ostringstream& out, const FrameRecord& r) {
    out << "    ";
    JsonObject o(out, 4);
    o.raw("frame", r.frame ? std::to_string(*r.frame) : "null");
    o.str("input", r.input).str("status", statusName(r.status));
    if (!r.error.empty()) o.str("error", r.error);
    o.count("particles", r.particles).count("dropped", r.dropped);
    o.count("near_surface_particles", r.nearSurfaceParticles);
    o.count("active_voxels", r.activeVoxels).count("leaf_nodes", r.leafNodes);
    o.count("vertices", r.vertices).count("triangles", r.triangles);
    o.num("particle_radius", r.particleRadius).num("voxel_size", r.voxelSize);
    o.raw("stage_seconds", stagesJson(r.timer));
    o.raw("stage_peak_memory_mib", stagePeaksJson(r.timer));
    o.num("total_seconds", r.seconds).num("peak_memory_mib", r.peakMemoryMiB);
    o.num("leaf_visits", r.leafVisits).num("allocated_voxels", r.allocatedVoxels).num("kernel_voxels", r.kernelVoxels);
    o.num("estimated_memory_mib", r.estimatedMemoryMiB);
    if (!r.tiles.empty()) o.raw("tiles", tilesJson(r.tiles));
    o.close();
}

}  // namespace

std::string statsJson(const RunReport& report) {
    std::ostringstream out;
    JsonObject o(out, 0);
    o.str("program", "vdb_aniso_mesh").str("version", ANISO_VERSION);
    o.raw("settings", "");
    writeSettings(out, report.given, report.resolved, 2);
    o.count("frames_requested", report.framesRequested);
    std::size_t counts[4] = {0, 0, 0, 0};
    for (const FrameRecord& r : report.frames) ++counts[static_cast<int>(r.status)];
    o.count("frames_done", counts[static_cast<int>(FrameStatus::Done)]);
    o.count("frames_skipped", counts[static_cast<int>(FrameStatus::Skipped)]);
    o.count("frames_failed", counts[static_cast<int>(FrameStatus::Failed)]);
    o.raw("frames", "[");
    for (std::size_t i = 0; i < report.frames.size(); ++i) {
        out << (i ? ",\n" : "\n");
        writeFrame(out, report.frames[i]);
    }
    out << (report.frames.empty() ? "]" : "\n  ]");
    o.raw("stage_seconds", stagesJson(report.stages));
    o.raw("stage_peak_memory_mib", stagePeaksJson(report.stages));
    o.num("total_seconds", report.seconds);
    o.raw("interrupted", report.interrupted ? "true" : "false");
    o.count("exit_code", std::size_t(report.exitCode));
    o.close();
    out << "\n";
    return out.str();
}

std::string settingsJson(const SurfaceSettings& given, const ResolvedSettings& resolved) {
    std::ostringstream out;
    writeSettings(out, given, resolved, 0);
    return out.str();
}

void writeStatsJson(const std::string& path, const RunReport& report) {
    const std::string text = statsJson(report);
    ensureParentDirectory(path);
    AtomicFile atomic(path);
    atomic.write(text.data(), text.size());
    atomic.commit();
}

}  // namespace aniso::tool
