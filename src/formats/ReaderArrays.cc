#include "formats/ReaderArrays.h"

#include <cmath>

namespace aniso::formats_internal {

/// Names the H5Part writer keeps for its fixed arrays; an `extra` array may not use them.
bool extraNameAllowed(const std::string& name) {
    static const char* const kReserved[] = {"x", "y", "z", "id", "velocity_0", "velocity_1", "velocity_2",
                                            "density", "mass", "coords_0", "coords_1", "coords_2"};
    if (name.empty() || name == "." || name.find('/') != std::string::npos) return false;
    for (const char* r : kReserved)
        if (name == r) return false;
    return true;
}

/// Ids arrive as doubles; only exact integers in int64 range are ids (else the array is dropped).
bool idsFromDoubles(const std::vector<double>& v, std::vector<std::int64_t>& out) {
    out.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (!(std::abs(v[i]) < 9.2e18) || v[i] != std::floor(v[i])) {
            out.clear();
            return false;
        }
        out[i] = static_cast<std::int64_t>(v[i]);
    }
    return true;
}

}  // namespace aniso::formats_internal
