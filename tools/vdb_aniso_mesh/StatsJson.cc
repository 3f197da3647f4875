#include "StatsJson.h"

#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"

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
    JsonObject o(out, indent);
    o.str("method", methodName(s.method));
    o.str("voxel_size_given", g.voxelSize.str());
    o.str("kernel_radius_given", g.kernelRadius.str());
    o.str("neighbour_radius_given", g.neighbourRadius.str());
    o.num("particle_radius", s.particleRadius).num("particle_volume", s.particleVolume);
    o.num("voxel_size", s.voxelSize).num("kernel_radius", s.kernelRadius).num("neighbour_radius", s.neighbourRadius);
    o.num("iso", s.isoValue).num("kr", s.kr).num("kn", s.kn).count("neps", std::size_t(s.nEps));
    o.num("lambda", s.lambda).num("eta", s.eta).str("kernel_scale", kernelScaleName(s.scale)).num("ks", s.ks);
    o.str("eigen", eigenSolverName(s.eigenSolver)).num("adaptivity", s.adaptivity);
    o.num("half_width_voxels", s.halfWidthVoxels).num("max_voxels", s.maxVoxels);
    o.num("memory_limit_gib", s.memoryLimitBytes / kBytesPerGiB);
    o.count("mesh_smoothing_iters_given", std::size_t(g.meshSmoothingIterations));
    o.count("mesh_smoothing_iters", std::size_t(s.meshSmoothing.iterations));
    o.num("mesh_smoothing_pass_band", s.meshSmoothing.passBand);
    o.num("mesh_smoothing_feature_angle", s.meshSmoothing.featureAngle);
    o.count("sharpen_edges_iters", std::size_t(s.edgeSharpening.iterations));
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
