#include "surface/SurfaceSettings.h"

#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "surface/SettingsTable.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace aniso {

namespace {

struct MethodEntry {
    SurfaceMethod method;
    const char* name;
};
constexpr MethodEntry kMethods[] = {
    {SurfaceMethod::Isotropic, "isotropic"},
    {SurfaceMethod::ZhuBridson, "zhu-bridson"},
    {SurfaceMethod::YuTurk, "yu-turk"},
    {SurfaceMethod::Wang, "wang"},
};

[[noreturn]] void refuse(const char* setting, const std::string& value, const std::string& problem) {
    throw SettingError(setting, "", " " + value + ": " + problem);
}

}  // namespace

const char* methodName(SurfaceMethod m) {
    for (const MethodEntry& entry : kMethods)
        if (entry.method == m) return entry.name;
    return "unknown";
}

SurfaceMethod parseMethod(const std::string& name) {
    for (const MethodEntry& entry : kMethods)
        if (name == entry.name) return entry.method;
    std::string names;
    for (const MethodEntry& entry : kMethods) names += std::string(names.empty() ? "" : ", ") + entry.name;
    throw UsageError("unknown method '" + name + "': expected one of " + names);
}

Length Length::parse(const std::string& text) {
    const auto bad = [&text](const char* why) {
        return UsageError("invalid length '" + text + "': " + why +
                          " (expected a number in world units, e.g. 0.0125, or radii, e.g. 0.5r)");
    };
    Length length;
    std::string number = text;
    length.inRadii = !number.empty() && (number.back() == 'r' || number.back() == 'R');
    if (length.inRadii) number.pop_back();
    if (number.empty()) throw bad("no number");
    // from_chars accepts no leading '+' and no spaces: both are rejected here as garbage.
    const char* begin = number.data();
    const char* end = begin + number.size();
    const auto result = std::from_chars(begin, end, length.value);
    if (result.ec == std::errc::result_out_of_range) throw bad("out of range");
    if (result.ec != std::errc() || result.ptr != end) throw bad("not a number");
    if (!std::isfinite(length.value)) throw bad("not finite");
    if (length.value < 0 || std::signbit(length.value)) throw bad("negative");
    return length;
}

std::string Length::str() const { return formatNumber(value) + (inRadii ? "r" : ""); }

double defaultIsoValue(SurfaceMethod m) {
    return (m == SurfaceMethod::YuTurk || m == SurfaceMethod::Wang) ? 0.3 : 0.5;
}

void validateSettings(const SurfaceSettings& s) {
    for (const SettingDescriptor& setting : settingsTable()) validateSetting(setting, s);  // ranges: SettingsTable.cc
}

ResolvedSettings resolveSettings(const SurfaceSettings& s, double cacheRadius, bool cacheRadiusStored) {
    validateSettings(s);
    const bool cacheHasRadius = std::isfinite(cacheRadius) && cacheRadius > 0;
    double r = s.particleRadius;
    if (std::isnan(r)) {
        if (!cacheHasRadius)
            throw SettingError("particleRadius",
                               std::string("no particle radius: ") +
                                   (std::isnan(cacheRadius) && !cacheRadiusStored
                                        ? "the cache has no particle_radius attribute"
                                        : "the cache's particle_radius is " + formatNumber(cacheRadius)) +
                                   "; give ",
                               " in world units");
        r = cacheRadius;
    }

    ResolvedSettings out;
    out.method = s.method;
    out.particleRadius = r;
    out.particleVolume = (2 * r) * (2 * r) * (2 * r);
    out.voxelSize = s.voxelSize.resolve(r);
    out.kernelRadius = s.kernelRadius.resolve(r);
    out.neighbourRadius = s.neighbourRadius.resolve(r);
    out.isoValue = std::isnan(s.isoValue) ? defaultIsoValue(s.method) : s.isoValue;
    out.kr = s.kr;
    out.kn = s.kn;
    out.nEps = s.nEps;
    out.lambda = s.lambda;
    out.eta = s.eta;
    out.scale = s.scale;
    out.ks = s.ks;
    out.eigenSolver = s.eigenSolver;
    out.adaptivity = s.adaptivity;
    out.halfWidthVoxels = s.halfWidthVoxels;
    out.maxVoxels = s.maxVoxels;
    out.memoryLimitBytes = s.memoryLimitGiB * kBytesPerGiB;

    // A tiny radius times a tiny multiple can underflow to 0; a huge one overflow.
    const auto checkResolved = [](const char* setting, const Length& given, double world) {
        if (!(world > 0) || !std::isfinite(world))
            refuse(setting, given.str(), "resolves to " + formatNumber(world) + " world units; must be > 0 and finite");
    };
    checkResolved("voxelSize", s.voxelSize, out.voxelSize);
    checkResolved("kernelRadius", s.kernelRadius, out.kernelRadius);
    checkResolved("neighbourRadius", s.neighbourRadius, out.neighbourRadius);

    // Mesh smoothing: the filter works in mesh edges (voxels); scaled so that it damps the same
    // wavelengths in particle radii at any voxel size (eigenvalues of the umbrella operator go
    // as the edge length squared, the Chebyshev stop band's damping as n sqrt(k_c)).
    out.meshSmoothing.featureAngle = s.meshSmoothingFeatureAngle;
    out.meshSmoothing.iterations = 0;
    if (s.meshSmoothingIterations > 0) {
        const double q = out.voxelSize / (kMeshSmoothingVoxelRadii * r);
        const MeshSmoothingSettings d;
        const auto scaled = [q](int n, long most) { return int(std::clamp(std::lround(n / q), 1L, most)); };
        out.meshSmoothing.iterations = scaled(s.meshSmoothingIterations, 1000);
        out.meshSmoothing.featurePreSmoothing = scaled(d.featurePreSmoothing, 100);
        out.meshSmoothing.passBand = std::min(0.5, d.passBand * q * q);
    }
    out.edgeSharpening.iterations = s.sharpenEdgesIterations;
    out.decimation.maxError = s.decimationErrorVoxels * out.voxelSize;
    return out;
}

}  // namespace aniso
