#include "surface/SettingsTable.h"

#include "core/MemoryBudget.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

namespace aniso {

namespace {

using Kind = SettingRange::Kind;

SettingRange greater(double low) { return {Kind::Greater, low, 0, false}; }
SettingRange atLeast(double low) { return {Kind::AtLeast, low, 0, false}; }
SettingRange closed(double low, double high) { return {Kind::Closed, low, high, false}; }
SettingRange open(double low, double high) { return {Kind::Open, low, high, false}; }

SettingDescriptor real(const char* field, const char* name, const char* symbol, const char* unit, SettingRange range,
                       const char* description, const char* cost, double SurfaceSettings::*member,
                       const char* unset = nullptr) {
    SettingDescriptor d{field, name, symbol, SettingType::Real, unit, range, unset, description, cost};
    d.real = member;
    return d;
}
SettingDescriptor integer(const char* field, const char* name, const char* symbol, const char* unit,
                          SettingRange range, const char* description, const char* cost, int SurfaceSettings::*member) {
    SettingDescriptor d{field, name, symbol, SettingType::Integer, unit, range, nullptr, description, cost};
    d.integer = member;
    return d;
}
SettingDescriptor length(const char* field, const char* name, const char* symbol, const char* description,
                         const char* cost, Length SurfaceSettings::*member) {
    SettingDescriptor d{field, name, symbol, SettingType::Length, "world units", greater(0), nullptr, description, cost};
    d.length = member;
    return d;
}
template <typename Enum, Enum SurfaceSettings::*member>
SettingDescriptor choice(const char* field, const char* name, const char* description, std::vector<const char*> names) {
    SettingDescriptor d{field, name, "", SettingType::Choice, "", {}, nullptr, description, ""};
    d.choices.names = std::move(names);
    d.choices.get = [](const SurfaceSettings& s) { return static_cast<int>(s.*member); };
    d.choices.set = [](SurfaceSettings& s, int value) { s.*member = static_cast<Enum>(value); };
    return d;
}

/// `d` with its key in the settings JSON and its resolved value.
SettingDescriptor json(SettingDescriptor d, const char* key, double (*resolved)(const ResolvedSettings&)) {
    d.jsonKey = key;
    d.resolved = resolved;
    return d;
}

std::vector<SettingDescriptor> makeTable() {
    using S = SurfaceSettings;
    using R = ResolvedSettings;
    static const std::string isoDefault = formatNumber(defaultIsoValue(SurfaceMethod::Isotropic)) +
                                          " for isotropic and zhu-bridson, " +
                                          formatNumber(defaultIsoValue(SurfaceMethod::Wang)) + " for yu-turk and wang";
    SettingDescriptor memoryLimit =
        real("memoryLimitGiB", "memoryLimit", "", "GiB", greater(0),
             "refuse, before the big allocations, a frame whose estimated peak memory "
             "exceeds this",
             "", &S::memoryLimitGiB);
    memoryLimit.range.infiniteAllowed = true;
    memoryLimit = json(memoryLimit, "memory_limit_gib", [](const R& r) { return r.memoryLimitBytes / kBytesPerGiB; });
    return {
        json(choice<SurfaceMethod, &S::method>("method", "method",
                                               "surfacing method: isotropic, zhu-bridson, yu-turk or wang",
                                               {"isotropic", "zhu-bridson", "yu-turk", "wang"}),
             "method", [](const R& r) { return double(int(r.method)); }),
        json(real("particleRadius", "particleRadius", "r", "world units", greater(0), "particle radius", "",
             &S::particleRadius, "the cache's particle_radius"),
             "particle_radius", [](const R& r) { return r.particleRadius; }),
        json(length("voxelSize", "voxelSize", "", "voxel edge",
               "cost and memory grow as 1/voxel^3 (volume) or 1/voxel^2 (surface)", &S::voxelSize),
             "voxel_size", [](const R& r) { return r.voxelSize; }),
        json(length("kernelRadius", "kernelRadius", "h", "support radius of the isotropic kernel", "", &S::kernelRadius),
             "kernel_radius", [](const R& r) { return r.kernelRadius; }),
        json(length("neighbourRadius", "neighbourRadius", "l", "neighbourhood radius for smoothing and covariance",
               "cost grows as l^3", &S::neighbourRadius),
             "neighbour_radius", [](const R& r) { return r.neighbourRadius; }),
        json(real("isoValue", "isoValue", "c", "", open(0, 1), "iso value of the colour field", "lower is fatter",
             &S::isoValue, isoDefault.c_str()),
             "iso", [](const R& r) { return r.isoValue; }),
        json(real("kr", "allowedAnisotropyRatio", "k_r", "", atLeast(1), "largest ratio of kernel axes", "", &S::kr),
             "kr", [](const R& r) { return r.kr; }),
        json(real("kn", "isolatedKernelScale", "k_n", "", greater(0),
             "isotropic kernel scale of particles with few neighbours", "", &S::kn),
             "kn", [](const R& r) { return r.kn; }),
        json(integer("nEps", "neighbourThreshold", "N_eps", "", atLeast(0),
                "fewer neighbours than this gives an isotropic kernel", "", &S::nEps),
             "neps", [](const R& r) { return double(r.nEps); }),
        json(real("lambda", "smoothingWeight", "lambda", "", closed(0, 1), "smoothing weight of particle centres", "",
             &S::lambda),
             "lambda", [](const R& r) { return r.lambda; }),
        json(real("eta", "surfaceEigenRatio", "eta", "", atLeast(1),
             "eigenvalue ratio s1/s3 above which a particle is near-surface (wang)", "", &S::eta),
             "eta", [](const R& r) { return r.eta; }),
        json(choice<KernelScale, &S::scale>("scale", "kernelScale",
                                       "kernel scale: volume (det T = 1) or ks (Yu & Turk's constant k_s)",
                                       {"volume", "ks"}),
             "kernel_scale", [](const R& r) { return double(int(r.scale)); }),
        json(real("ks", "yuTurkKernelScale", "k_s", "", greater(0), "Yu & Turk's kernel scale, with kernel scale ks", "",
             &S::ks),
             "ks", [](const R& r) { return r.ks; }),
        json(choice<EigenSolver, &S::eigenSolver>("eigenSolver", "eigenSolver",
                                             "eigen solver: iterative (robust) or direct (closed form, faster)",
                                             {"iterative", "direct"}),
             "eigen", [](const R& r) { return double(int(r.eigenSolver)); }),
        json(real("adaptivity", "adaptivity", "", "", closed(0, 1), "mesh adaptivity",
             "0: uniform triangles, higher: fewer", &S::adaptivity),
             "adaptivity", [](const R& r) { return r.adaptivity; }),
        json(real("halfWidthVoxels", "halfWidth", "", "voxels", closed(1, 29), "narrow-band half width of the level set", "",
             &S::halfWidthVoxels),
             "half_width_voxels", [](const R& r) { return r.halfWidthVoxels; }),
        json(real("maxVoxels", "maxVoxels", "", "", greater(0),
             "refuse a frame whose colour field would allocate more voxels than this (the voxels of every leaf "
             "some particle touches)",
             "", &S::maxVoxels),
             "max_voxels", [](const R& r) { return r.maxVoxels; }),
        memoryLimit,
        json(integer("meshSmoothingIterations", "meshSmoothingIterations", "", "", closed(0, 1000),
                "smoothing of the mesh (non-shrinking), and with it of the level set 'surface' (built from the "
                "smoothed mesh; the 'density' fog is not smoothed): iterations at voxel 0.5r, scaled as 1/voxel "
                "(the same smoothing in radii)",
                "0: off; cost linear in vertices x iterations", &S::meshSmoothingIterations),
             "mesh_smoothing_iters", [](const R& r) { return double(r.meshSmoothing.iterations); }),
        json(real("meshSmoothingFeatureAngle", "meshSmoothingFeatureAngle", "theta", "degrees", closed(0, 180),
             "normal angle between neighbouring vertices from which the mesh smoothing spares an edge (sharp "
             "features)",
             "0: smooth everything alike", &S::meshSmoothingFeatureAngle),
             "mesh_smoothing_feature_angle", [](const R& r) { return r.meshSmoothing.featureAngle; }),
        json(integer("sharpenEdgesIterations", "edgeSharpeningIterations", "", "", closed(0, 1000),
                "edge-aware steps after the mesh smoothing (surface/EdgeSharpening.h): vertices within 4 rings of "
                "a crease move towards their neighbours' tangent planes, at most 0.25 voxel a step; parts under "
                "2000 vertices never move. 2 brings a box edge of the .vdb surface from 0.97 r to 0.77 r "
                "(bench/edge_sharpening.md)",
                "0: off; ~70 % of the smoothing's cost at 2", &S::sharpenEdgesIterations),
             "sharpen_edges_iters", [](const R& r) { return double(r.edgeSharpening.iterations); }),
        json(real("decimationErrorVoxels", "decimationError", "", "voxels", closed(0, 100),
             "decimation of the finished mesh (after the smoothing; the .vdb is unchanged): edge collapses onto "
             "surviving vertices while the quadric error stays below this; fewer triangles where the surface is flat",
             "0: off", &S::decimationErrorVoxels),
             "decimation_error_voxels",  // before a voxel size is resolved (NaN), maxError holds the voxels given
             [](const R& r) { return r.voxelSize > 0 ? r.decimation.maxError / r.voxelSize : r.decimation.maxError; }),
    };
}

[[noreturn]] void refuse(const SettingDescriptor& setting, const std::string& value, const std::string& problem) {
    throw SettingError(setting.field, "", " " + value + ": " + problem);
}

double parseNumber(const SettingDescriptor& setting, const std::string& text) {
    double value = 0;
    const char* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (result.ec != std::errc() || result.ptr != end || text.empty()) refuse(setting, text, "not a number");
    return value;
}

}  // namespace

std::string formatNumber(double value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

bool SettingRange::contains(double v) const {
    if (std::isnan(v) || (std::isinf(v) && !infiniteAllowed)) return false;
    switch (kind) {
        case Kind::Any: return true;
        case Kind::Greater: return v > low;
        case Kind::AtLeast: return v >= low;
        case Kind::Closed: return v >= low && v <= high;
        case Kind::Open: return v > low && v < high;
    }
    return false;
}

std::string SettingRange::text() const {
    switch (kind) {
        case Kind::Any: return "";
        case Kind::Greater: return "> " + formatNumber(low);
        case Kind::AtLeast: return ">= " + formatNumber(low);
        case Kind::Closed: return "in [" + formatNumber(low) + ", " + formatNumber(high) + "]";
        case Kind::Open: return "in (" + formatNumber(low) + ", " + formatNumber(high) + ")";
    }
    return "";
}

const std::vector<SettingDescriptor>& settingsTable() {
    static const std::vector<SettingDescriptor> table = makeTable();
    return table;
}

const SettingDescriptor* findSetting(const std::string& name) {
    for (const SettingDescriptor& d : settingsTable())
        if (name == d.field || name == d.name) return &d;
    return nullptr;
}

std::string settingValueText(const SettingDescriptor& d, const SurfaceSettings& s) {
    switch (d.type) {
        case SettingType::Real: return formatNumber(s.*d.real);
        case SettingType::Integer: return std::to_string(s.*d.integer);
        case SettingType::Length: return (s.*d.length).str();
        case SettingType::Choice: {
            const int index = d.choices.get(s);
            return index >= 0 && index < int(d.choices.names.size()) ? d.choices.names[index] : "unknown";
        }
    }
    return "";
}

std::string settingDefaultText(const SettingDescriptor& d) {
    const SurfaceSettings defaults;
    if (d.type == SettingType::Real) {
        const double value = defaults.*d.real;
        if (std::isnan(value) && d.unset) return d.unset;
        if (std::isinf(value) && d.range.infiniteAllowed) return "no limit";
    }
    return settingValueText(d, defaults);
}

void setSettingFromText(const SettingDescriptor& d, SurfaceSettings& s, const std::string& text) {
    switch (d.type) {
        case SettingType::Real: s.*d.real = parseNumber(d, text); return;
        case SettingType::Integer: setSettingFromNumber(d, s, parseNumber(d, text)); return;
        case SettingType::Length:
            try {
                s.*d.length = Length::parse(text);
            } catch (const SettingError&) {
                throw;
            } catch (const UsageError& e) {
                throw SettingError(d.field, "", ": " + std::string(e.what()));
            }
            return;
        case SettingType::Choice: {
            std::string expected;
            for (std::size_t i = 0; i < d.choices.names.size(); ++i) {
                if (text == d.choices.names[i]) return d.choices.set(s, int(i));
                expected += std::string(i == 0 ? "" : i + 1 == d.choices.names.size() ? " or " : ", ") +
                            d.choices.names[i];
            }
            refuse(d, text, "expected " + expected);
        }
    }
}

void setSettingFromNumber(const SettingDescriptor& d, SurfaceSettings& s, double value) {
    switch (d.type) {
        case SettingType::Real: s.*d.real = value; return;
        case SettingType::Integer:
            if (!(std::nearbyint(value) == value) || std::fabs(value) > std::numeric_limits<int>::max())
                refuse(d, formatNumber(value), "must be a whole number");
            s.*d.integer = int(value);
            return;
        case SettingType::Length: s.*d.length = Length{value, false}; return;
        case SettingType::Choice: break;
    }
    refuse(d, formatNumber(value), "expected a name, not a number");
}

void validateSetting(const SettingDescriptor& d, const SurfaceSettings& s) {
    const std::string range = d.range.text();
    switch (d.type) {
        case SettingType::Real: {
            const double value = s.*d.real;
            if (std::isnan(value) && d.unset) return;  // not given: the cache's, or per method
            if (!d.range.contains(value)) refuse(d, formatNumber(value), "must be " + range);
            return;
        }
        case SettingType::Integer:
            if (!d.range.contains(s.*d.integer)) refuse(d, std::to_string(s.*d.integer), "must be " + range);
            return;
        case SettingType::Length:
            if (!d.range.contains((s.*d.length).value))
                refuse(d, (s.*d.length).str(), "must be " + range + " (world units, or radii with a trailing 'r')");
            return;
        case SettingType::Choice: {
            const int index = d.choices.get(s);
            if (index < 0 || index >= int(d.choices.names.size())) refuse(d, std::to_string(index), "unknown value");
            return;
        }
    }
}

std::string settingHelp(const SettingDescriptor& d) {
    std::string text = *d.symbol ? std::string(d.symbol) + ": " + d.description : std::string(d.description);
    if (!*d.symbol && !text.empty()) text[0] = char(std::toupper(static_cast<unsigned char>(text[0])));
    if (*d.unit && d.type != SettingType::Length) text += std::string(", ") + d.unit;
    if (!d.range.text().empty()) text += ", " + d.range.text();
    if (*d.cost) text += std::string("; ") + d.cost;
    return text + ". Default: " + settingDefaultText(d) + ".";
}

}  // namespace aniso
