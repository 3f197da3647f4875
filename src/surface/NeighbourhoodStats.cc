#include "surface/NeighbourhoodStats.h"

#include "surface/CubicSpline.h"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

namespace aniso {

void symmetricEigen(const Eigen::Matrix3d& c, EigenSolver solver, Eigen::Vector3d& values,
                    Eigen::Matrix3d& vectors) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    if (solver == EigenSolver::Direct) es.computeDirect(c);
    else es.compute(c);
    // Eigen returns ascending order; we want s1 >= s2 >= s3.
    const Eigen::Vector3d ev = es.eigenvalues();
    const Eigen::Matrix3d evec = es.eigenvectors();
    for (int k = 0; k < 3; ++k) {
        values[k] = std::max(0.0, ev[2 - k]);
        vectors.col(k) = evec.col(2 - k);
    }
    if (!values.allFinite() || !vectors.allFinite()) {  // degenerate input: isotropic fallback
        values.setZero();
        vectors.setIdentity();
    }
}

std::vector<NeighbourhoodStats> computeNeighbourhoodStats(const std::vector<Vec3d>& positions,
                                                          const std::vector<double>& volumes,
                                                          const NeighbourGrid& grid,
                                                          const StatsOptions& o) {
    const std::size_t n = positions.size();
    std::vector<NeighbourhoodStats> out(n);
    const double l = o.neighbourRadius, h = o.kernelRadius;
    const double queryRadius = std::max(l, h);
    const double invL = 1.0 / l, invH = 1.0 / h;
    const double wIsoH = 8.0 / (kPi * h * h * h);
    const auto& order = grid.cellOrder();  // cache-friendly: neighbours of consecutive i overlap

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t s = r.begin(); s < r.end(); ++s) {
            const std::uint32_t i = order[s];
            const Vec3d xi = positions[i];
            double sumW = 0, colour = 0;
            Vec3d sumWy = Vec3d::Zero();
            Eigen::Matrix3d sumWyy = Eigen::Matrix3d::Zero();
            std::int32_t nl = 0, nh = 0;
            grid.forEachWithin(xi, queryRadius, [&](std::uint32_t j, const Vec3d& xj) {
                const Vec3d y = xj - xi;  // relative: exact for far-away scenes
                const double d = y.norm();
                if (d < l) {
                    const double w = splineShape(d * invL);  // W_iso(., l) up to its constant
                    sumW += w;
                    sumWy += w * y;
                    sumWyy.noalias() += w * (y * y.transpose());
                    if (j != i) ++nl;
                }
                if (d < h) {
                    colour += volumes[j] * wIsoH * splineShape(d * invH);
                    if (j != i) ++nh;
                }
            });
            NeighbourhoodStats& st = out[i];
            st.neighboursL = nl;
            st.neighboursH = nh;
            st.colourValue = colour;
            // sumW > 0 always: particle i itself has w = P(0) = 1.
            const Vec3d meanRel = sumWy / sumW;
            st.smoothedCentre = xi + o.lambda * meanRel;  // (1-lambda) x_i + lambda xw_i
            Eigen::Matrix3d cov = sumWyy / sumW - meanRel * meanRel.transpose();
            cov = 0.5 * (cov + cov.transpose());
            symmetricEigen(cov, o.eigenSolver, st.eigenvalues, st.eigenvectors);
        }
    });
    return out;
}

}  // namespace aniso
