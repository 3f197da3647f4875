// Stage 1 of the method (docs/method.md, stage 1): per-particle neighbourhood statistics.
//
//   w_ij  = W_iso(x_j - x_i, l)                         (j over neighbours and i itself)
//   xw_i  = sum_j w_ij x_j / sum_j w_ij                  weighted mean
//   xs_i  = (1 - lambda) x_i + lambda xw_i               smoothed centre (Yu & Turk)
//   C_i   = sum_j w_ij (x_j - xw_i)(x_j - xw_i)^T / sum_j w_ij = R diag(s1,s2,s3) R^T
//   L_i   = sum_j V_j W_iso(x_i - x_j, h)                isotropic colour field at x_i (j incl. i)
//
// Sums are accumulated in double precision relative to x_i (exact for a scene far from the
// origin), cell by cell: the candidates of a grid cell (its CellStencil) are gathered once for
// all of its particles and summed in a fixed order (surface/NeighbourSums.h), so any thread
// count and any instruction set give the same bits.
#pragma once

#include "core/NeighbourGrid.h"
#include "core/ParticleFrame.h"
#include "surface/NeighbourSums.h"
#include "surface/SurfaceSettings.h"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <vector>

namespace aniso {

struct NeighbourhoodStats {
    Vec3d smoothedCentre = Vec3d::Zero();   ///< xs_i, world units
    Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< s1 >= s2 >= s3 >= 0, length^2
    Eigen::Matrix3d eigenvectors = Eigen::Matrix3d::Identity();  ///< R: column k for s_k
    std::int32_t neighboursL = 0;  ///< N_i: neighbours j != i with |x_j - x_i| < l
    std::int32_t neighboursH = 0;  ///< neighbours j != i with |x_j - x_i| < h
    double colourValue = 0;        ///< L_i (dimensionless)
};

/// Options of stage 1 (a subset of ResolvedSettings).
struct StatsOptions {
    double neighbourRadius = 0;  ///< l, world units
    double kernelRadius = 0;     ///< h, world units
    double lambda = 0.9;
    EigenSolver eigenSolver = EigenSolver::Iterative;
    SumsCode sumsCode = SumsCode::Fastest;  ///< instruction set of the sums (same bits from each)
};

/// Eigen-decomposition of a symmetric 3x3 matrix, eigenvalues descending, clamped >= 0.
void symmetricEigen(const Eigen::Matrix3d& c, EigenSolver solver, Eigen::Vector3d& values,
                    Eigen::Matrix3d& vectors);

/// The grid cell size for which computeNeighbourhoodStats is fastest: max(l, h) / 1.99, just
/// under half the radius, so a cell's stencil is its 5 x 5 x 5 block (core/CellStencil.h).
double statsCellSize(const StatsOptions& options);

/// Computes stage 1 for every particle of `grid` (parallel), in the particles' order: a grid built
/// with any cell size of at least max(l, h) / 64 (statsCellSize() is fastest). `volumes` are V_j
/// in world units^3 (one per particle). 136 bytes per particle: callers that need only what
/// follows from the statistics use forEachStatsBlock, which keeps none of them.
std::vector<NeighbourhoodStats> computeNeighbourhoodStats(const std::vector<double>& volumes,
                                                          const NeighbourGrid& grid,
                                                          const StatsOptions& options);

/// The statistics of one block: particles grid.cellOrder()[begin .. end) (at most 64, of one
/// cell), stats[k] for the particle in sorted place begin + k. Valid during the call only.
using StatsBlockVisitor =
    std::function<void(std::uint32_t begin, std::uint32_t end, const NeighbourhoodStats* stats)>;

/// The same statistics as computeNeighbourhoodStats (the same bits), handed to `visit` block by
/// block, from several threads at once and in no fixed order, and not kept: the memory is what
/// `visit` keeps (8 KiB of statistics per thread here). `sortedVolumes[s]` is V_j of particle
/// grid.cellOrder()[s], world units^3.
void forEachStatsBlock(const std::vector<double>& sortedVolumes, const NeighbourGrid& grid,
                       const StatsOptions& options, const StatsBlockVisitor& visit);

}  // namespace aniso
