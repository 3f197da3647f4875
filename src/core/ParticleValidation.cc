// Checks of a frame before any stage runs: array lengths and finite per-particle values.
#include "core/ParticleValidation.h"

#include "core/Errors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace aniso {

namespace {

/// Keeps the elements of `v` whose `keep` flag is set (v may be empty: an absent array).
template <typename T>
void compact(std::vector<T>& v, const std::vector<char>& keep) {
    if (v.empty()) return;
    std::size_t out = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
        if (keep[i]) v[out++] = v[i];
    v.resize(out);
}

}  // namespace

bool NonFiniteParticles::add(std::size_t index, bool position, bool velocity, bool density, bool mass) {
    const bool finite[] = {position, velocity, density, mass};
    bool ok = true;
    for (int a = 0; a < 4; ++a) {
        if (finite[a]) continue;
        if (mArrays[a].count++ == 0) mArrays[a].first = index;
        ok = false;
    }
    if (!ok && mBad++ == 0) mFirst = index;
    return ok;
}

void NonFiniteParticles::fail(const std::string& where) const {
    std::string names, atFirst;
    for (const Bad& a : mArrays) {
        if (a.count == 0) continue;
        names += (names.empty() ? "" : " or ") + std::string(a.name);
        if (a.first == mFirst && atFirst.empty()) atFirst = a.name;
    }
    throw InputError(where + ": " + std::to_string(mBad) + " particles with non-finite " + names + ", first at index " +
                     std::to_string(mFirst) + " (" + atFirst + "; use --drop-invalid to drop them)");
}

std::string frameWhere(const ParticleFrame& frame, const std::string& path) {
    return path + (frame.frame == ParticleFrame::kNoFrame ? std::string() : ": frame " + std::to_string(frame.frame));
}

std::size_t validateFrame(ParticleFrame& frame, const std::string& path, bool dropInvalid) {
    const std::string where = frameWhere(frame, path);
    const std::size_t n = frame.size();
    auto checkLength = [&](const std::string& name, std::size_t size, bool optional) {
        if (size != n && !(optional && size == 0))
            throw InputError(where + ": " + name + " has " + std::to_string(size) + " values for " +
                             std::to_string(n) + " particles");
    };
    checkLength("id", frame.id.size(), true);
    checkLength("velocity", frame.velocity.size(), true);
    checkLength("density", frame.density.size(), true);
    checkLength("mass", frame.mass.size(), true);
    for (const auto& [name, values] : frame.extra) checkLength("array " + name, values.size(), false);

    // One pass over every per-particle float array the stages use (extra arrays are only
    // carried through, never meshed: not checked).
    std::vector<char> keep(n, 1);
    NonFiniteParticles bad;
    for (std::size_t i = 0; i < n; ++i)
        keep[i] = bad.add(i, frame.position[i].allFinite(), frame.velocity.empty() || frame.velocity[i].allFinite(),
                          frame.density.empty() || std::isfinite(frame.density[i]),
                          frame.mass.empty() || std::isfinite(frame.mass[i]));
    if (bad.count() == 0) return 0;
    if (!dropInvalid) bad.fail(where);
    compact(frame.position, keep);
    compact(frame.id, keep);
    compact(frame.velocity, keep);
    compact(frame.density, keep);
    compact(frame.mass, keep);
    for (auto& [name, values] : frame.extra) compact(values, keep);
    return bad.count();
}

void checkPositionPrecision(const ParticleFrame& frame, double radius, const std::string& path,
                            double maxUlpInRadii, const char* float32Output) {
    if ((frame.position_is_double && !float32Output) || frame.empty() || !(radius > 0) || !std::isfinite(radius))
        return;
    double maxAbs = 0;
    for (const Vec3d& p : frame.position)
        if (p.allFinite()) maxAbs = std::max(maxAbs, p.cwiseAbs().maxCoeff());
    int exponent = 0;
    std::frexp(maxAbs, &exponent);  // maxAbs = m 2^exponent, m in [0.5, 1)
    const double ulp = std::ldexp(1.0, exponent - 1 - 23);  // spacing of float32 values at maxAbs
    if (ulp <= maxUlpInRadii * radius) return;
    const std::string where =
        path + (frame.frame == ParticleFrame::kNoFrame ? std::string() : ": frame " + std::to_string(frame.frame));
    auto num = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.3g", v);
        return std::string(b);
    };
    // A radius below even float64's spacing is not a float32 problem: the radius is wrong.
    const double ulp64 = std::ldexp(1.0, exponent - 1 - 52);
    if (ulp64 > maxUlpInRadii * radius)
        throw InputError(where + ": particle radius " + num(radius) + " is smaller than the spacing of float64 "
                         "values at |x| = " + num(maxAbs) + " (" + num(ulp64) + "): not a radius for these "
                         "positions (wrong units?)");
    if (float32Output)
        throw InputError(where + ": " + float32Output + " has float32 coordinates, which at |x| = " + num(maxAbs) +
                         " are only " + num(ulp) + " apart, " + num(ulp / radius) + " particle radii (limit " +
                         num(maxUlpInRadii) + " r); move the scene nearer the origin");
    throw InputError(where + ": float32 positions up to |x| = " + num(maxAbs) + " are only " + num(ulp) +
                     " apart (float32 resolution), " + num(ulp / radius) + " particle radii (limit " +
                     num(maxUlpInRadii) + " r); write the cache with float64 positions or move the scene "
                     "nearer the origin");
}

}  // namespace aniso
