#include "surface/NeighbourhoodStats.h"

#include "core/CellStencil.h"
#include "core/CubicSpline.h"
#include "surface/NeighbourSums.h"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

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

double statsCellSize(const StatsOptions& o) {
    return std::max(o.neighbourRadius, o.kernelRadius) / 1.99;
}

namespace {

constexpr std::uint32_t kChunk = 64;  // particles per work item: a crowded cell is split

/// A work item: particles grid.cellOrder()[begin .. end) of occupied cell `cell`.
struct WorkItem {
    std::uint32_t cell, begin, end;
};

}  // namespace

void forEachStatsBlock(const std::vector<double>& sortedVolumes, const NeighbourGrid& grid, const StatsOptions& o,
                       const StatsBlockVisitor& visit) {
    if (grid.size() == 0) return;
    const SumRadii radii(o.neighbourRadius, o.kernelRadius);
    const double h = o.kernelRadius;
    const double wIsoH = 8.0 / (kPi * h * h * h);
    const CellStencil stencil(grid.cellSize(), radii.R);
    const SumsCode code = usableSumsCode(o.sumsCode);
    const auto& pos = grid.sortedPositions();

    std::vector<WorkItem> items;
    for (std::size_t c = 0; c < grid.occupiedCells(); ++c) {
        const NeighbourGrid::Cell cell = grid.cell(c);
        for (std::uint32_t b = cell.begin; b < cell.end; b += kChunk)
            items.push_back({std::uint32_t(c), b, std::min(cell.end, b + kChunk)});
    }

    // Parallel over work items; a thread gathers the candidates of an item's cell once, then sums
    // them for each particle of the item.
    struct Local {
        CellCandidates candidates;
        NeighbourhoodStats block[kChunk];
    };
    tbb::enumerable_thread_specific<Local> locals;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, items.size(), 4), [&](const tbb::blocked_range<std::size_t>& r) {
        Local& local = locals.local();
        for (std::size_t it = r.begin(); it < r.end(); ++it) {
            const WorkItem& item = items[it];
            local.candidates.gather(grid, stencil, item.cell, sortedVolumes, radii);
            for (std::uint32_t self = item.begin; self < item.end; ++self) {
                const Vec3d& xi = pos[self];
                const NeighbourSums sum = local.candidates.sum(xi, radii, code);
                NeighbourhoodStats& st = local.block[self - item.begin];
                st.neighboursL = sum.inL - 1;  // minus i itself
                st.neighboursH = sum.inH - 1;
                st.colourValue = wIsoH * sum.colour;
                // sum.w > 0 always: particle i itself has w = P(0) = 1.
                const Vec3d meanRel = sum.wy / sum.w;
                st.smoothedCentre = xi + o.lambda * meanRel;  // (1-lambda) x_i + lambda xw_i
                Eigen::Matrix3d cov = sum.wyy / sum.w - meanRel * meanRel.transpose();
                cov = 0.5 * (cov + cov.transpose());
                symmetricEigen(cov, o.eigenSolver, st.eigenvalues, st.eigenvectors);
            }
            visit(item.begin, item.end, local.block);
        }
    });
}

std::vector<NeighbourhoodStats> computeNeighbourhoodStats(const std::vector<double>& volumes,
                                                          const NeighbourGrid& grid,
                                                          const StatsOptions& o) {
    const std::size_t n = grid.size();
    std::vector<NeighbourhoodStats> out(n);
    const auto& order = grid.cellOrder();
    std::vector<double> sortedVolumes(n);
    for (std::size_t s = 0; s < n; ++s) sortedVolumes[s] = volumes[order[s]];
    forEachStatsBlock(sortedVolumes, grid, o, [&](std::uint32_t begin, std::uint32_t end, const NeighbourhoodStats* st) {
        for (std::uint32_t s = begin; s < end; ++s) out[order[s]] = st[s - begin];
    });
    return out;
}

}  // namespace aniso
