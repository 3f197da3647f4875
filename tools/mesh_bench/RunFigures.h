// What the stage tools (smooth_stage, decimate_stage, obj_stage) print of their runs: the
// median of the seconds, and a hash of the result so that two builds or thread counts can be
// checked for identical output.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace mesh_bench {

/// The middle value of the runs' seconds (the upper of the two middle ones for an even count).
inline double median(std::vector<double> seconds) {
    std::sort(seconds.begin(), seconds.end());
    return seconds[seconds.size() / 2];
}

/// FNV-1a's 64-bit offset basis: the hash of nothing, where a chain of fnv1a calls starts.
constexpr std::uint64_t kFnv1aStart = 14695981039346656037ull;

/// FNV-1a, 64 bits, over the bytes of `values`, continuing from `h`.
template <typename T>
std::uint64_t fnv1a(const std::vector<T>& values, std::uint64_t h = kFnv1aStart) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
    for (std::size_t i = 0; i < values.size() * sizeof(T); ++i) h = (h ^ bytes[i]) * 1099511628211ull;
    return h;
}

}  // namespace mesh_bench
