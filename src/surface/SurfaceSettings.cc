#include "surface/SurfaceSettings.h"

#include "core/Errors.h"
#include "core/MemoryBudget.h"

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

/// Shortest text that reads back as the same double ("0.5", "1e-05", "2000000000").
std::string formatNumber(double value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

std::string optionText(const char* option, const std::string& value) {
    return std::string(option) + " " + value;
}

// Range checks. Written as !(in range) so that NaN fails every check.
void requirePositive(const char* option, double value) {
    if (!(value > 0) || !std::isfinite(value))
        throw UsageError(optionText(option, formatNumber(value)) + ": must be > 0");
}
void requireAtLeast(const char* option, double value, double low) {
    if (!(value >= low) || !std::isfinite(value))
        throw UsageError(optionText(option, formatNumber(value)) + ": must be >= " + formatNumber(low));
}
void requireClosed(const char* option, double value, double low, double high) {
    if (!(value >= low && value <= high))
        throw UsageError(optionText(option, formatNumber(value)) + ": must be in [" + formatNumber(low) + ", " +
                         formatNumber(high) + "]");
}
void requireOpen(const char* option, double value, double low, double high) {
    if (!(value > low && value < high))
        throw UsageError(optionText(option, formatNumber(value)) + ": must be in (" + formatNumber(low) + ", " +
                         formatNumber(high) + ")");
}
void requirePositiveLength(const char* option, const Length& length) {
    if (!(length.value > 0) || !std::isfinite(length.value))
        throw UsageError(optionText(option, length.str()) + ": must be > 0 (world units, or radii with a trailing 'r')");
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
    if (!std::isnan(s.particleRadius)) requirePositive("--radius", s.particleRadius);
    requirePositiveLength("--voxel-size", s.voxelSize);
    requirePositiveLength("--kernel-radius", s.kernelRadius);
    requirePositiveLength("--neighbour-radius", s.neighbourRadius);
    if (!std::isnan(s.isoValue)) requireOpen("--iso", s.isoValue, 0.0, 1.0);
    requireAtLeast("--kr", s.kr, 1.0);
    requirePositive("--kn", s.kn);
    if (s.nEps < 0) throw UsageError(optionText("--neps", std::to_string(s.nEps)) + ": must be >= 0");
    requireClosed("--lambda", s.lambda, 0.0, 1.0);
    requireAtLeast("--eta", s.eta, 1.0);
    requirePositive("--ks", s.ks);
    requireClosed("--adaptivity", s.adaptivity, 0.0, 1.0);
    requireAtLeast("--half-width", s.halfWidthVoxels, 1.0);
    requirePositive("--max-voxels", s.maxVoxels);
    if (!(s.memoryLimitGiB > 0))  // infinite is allowed: no limit
        throw UsageError(optionText("--memory-limit", formatNumber(s.memoryLimitGiB)) + ": must be > 0 (GiB)");
    if (s.meshSmoothingIterations < 0 || s.meshSmoothingIterations > 1000)
        throw UsageError(optionText("--mesh-smoothing-iters", std::to_string(s.meshSmoothingIterations)) +
                         ": must be in [0, 1000]");
    requireClosed("--mesh-smoothing-feature-angle", s.meshSmoothingFeatureAngle, 0.0, 180.0);
    if (s.sharpenEdgesIterations < 0 || s.sharpenEdgesIterations > 1000)
        throw UsageError(optionText("--sharpen-edges", std::to_string(s.sharpenEdgesIterations)) +
                         ": must be in [0, 1000]");
}

ResolvedSettings resolveSettings(const SurfaceSettings& s, double cacheRadius, bool cacheRadiusStored) {
    validateSettings(s);
    const bool cacheHasRadius = std::isfinite(cacheRadius) && cacheRadius > 0;
    double r = s.particleRadius;
    if (std::isnan(r)) {
        if (!cacheHasRadius)
            throw UsageError(std::string("no particle radius: ") +
                             (std::isnan(cacheRadius) && !cacheRadiusStored ? "the cache has no particle_radius attribute"
                                                      : "the cache's particle_radius is " + formatNumber(cacheRadius)) +
                             "; give --radius in world units");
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
    const auto checkResolved = [](const char* option, const Length& given, double world) {
        if (!(world > 0) || !std::isfinite(world))
            throw UsageError(optionText(option, given.str()) + ": resolves to " + formatNumber(world) +
                             " world units; must be > 0 and finite");
    };
    checkResolved("--voxel-size", s.voxelSize, out.voxelSize);
    checkResolved("--kernel-radius", s.kernelRadius, out.kernelRadius);
    checkResolved("--neighbour-radius", s.neighbourRadius, out.neighbourRadius);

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
    return out;
}

}  // namespace aniso
