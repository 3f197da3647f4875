// Z-order (Morton) sorting of particles, so that neighbours in space are neighbours in memory.
#pragma once

#include "core/ParticleFrame.h"

#include <cstdint>
#include <vector>

namespace aniso::sph {

/// 63-bit Morton code of integer cell coordinates (21 bits each, clamped).
std::uint64_t mortonCode(std::int64_t i, std::int64_t j, std::int64_t k);

/// Permutation `perm` such that particle perm[s] comes s-th in Z-order of cells of size
/// `cellSize` (ties by index: deterministic). Parallel.
std::vector<std::uint32_t> zOrderPermutation(const std::vector<Vec3d>& x, double cellSize);

/// out[s] = in[perm[s]].
template <class T>
void applyPermutation(std::vector<T>& v, const std::vector<std::uint32_t>& perm) {
    if (v.empty()) return;
    std::vector<T> out(v.size());
    for (std::size_t s = 0; s < perm.size(); ++s) out[s] = v[perm[s]];
    v.swap(out);
}

}  // namespace aniso::sph
