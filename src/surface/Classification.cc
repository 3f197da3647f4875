#include "surface/Classification.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <limits>

namespace aniso {

double eigenvalueRatio(const NeighbourhoodStats& st) {
    const double s1 = st.eigenvalues[0], s3 = st.eigenvalues[2];
    if (!(s3 > 0)) return std::numeric_limits<double>::infinity();
    return s1 / s3;
}

bool isNearSurface(const NeighbourhoodStats& st, double eta, int nEps) {
    return st.neighboursL < nEps || st.neighboursH == 0 || eigenvalueRatio(st) > eta;
}

std::vector<std::uint8_t> classifyParticles(const std::vector<NeighbourhoodStats>& stats, double eta, int nEps) {
    std::vector<std::uint8_t> near(stats.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, stats.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) near[i] = isNearSurface(stats[i], eta, nEps) ? 1 : 0;
    });
    return near;
}

}  // namespace aniso
