// Checks of a frame before any stage runs: array lengths and finite positions.
#include "cache/ParticleValidation.h"

#include "core/Errors.h"

#include <cmath>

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

std::size_t validateFrame(ParticleFrame& frame, const std::string& path, bool dropInvalid) {
    const std::string where =
        path + (frame.frame == ParticleFrame::kNoFrame ? std::string() : ": frame " + std::to_string(frame.frame));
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

    std::vector<char> keep(n, 1);
    std::size_t bad = 0, first = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (frame.position[i].allFinite()) continue;
        if (bad++ == 0) first = i;
        keep[i] = 0;
    }
    if (bad == 0) return 0;
    if (!dropInvalid)
        throw InputError(where + ": " + std::to_string(bad) + " particles with non-finite positions, first at index " +
                         std::to_string(first) + " (use --drop-invalid to drop them)");
    compact(frame.position, keep);
    compact(frame.id, keep);
    compact(frame.velocity, keep);
    compact(frame.density, keep);
    compact(frame.mass, keep);
    for (auto& [name, values] : frame.extra) compact(values, keep);
    return bad;
}

}  // namespace aniso
