// Stage 1's sums over the neighbours of one particle (surface/NeighbourhoodStats.h), from the
// candidates gathered once for its grid cell (core/CellStencil.h). With y = x_j - x_i (double,
// relative to x_i: exact far from the origin), d = |y| and R = max(l, h):
//
//   j is a neighbour of i when |y|^2 < R^2         (the test of NeighbourGrid::forEachWithin)
//   w      = sum_j [d < l] P(d / l)                 wy  = sum_j [d < l] P(d / l) y
//   wyy    = sum_j [d < l] P(d / l) y y^T           colour = sum_j [d < h] V_j P(d / h)
//   inL    = #{j : d < l},   inH = #{j : d < h}     (j over the neighbours, i itself included)
//
// Per particle, a single-precision prefilter over all candidates, |u_j - u_i|^2 < 1 + 1e-4 with
// u = (x - x_ref) / R (the margin is ~100 times its rounding error), compacts those that can be
// neighbours; the exact tests and the sums then run in double precision on these, four at a time
// (surface/SumsKernel.h: AVX2, SSE2 or scalar code, the same bits from each). Each sum is kept in
// four interleaved partial sums added in a fixed order, so its order is fixed by the order of
// the candidates alone, never by the thread count or the processor.
#pragma once

#include "core/CellStencil.h"
#include "core/NeighbourGrid.h"

#include <Eigen/Core>

#include <cstdint>
#include <utility>
#include <vector>

namespace aniso {

struct NeighbourSums {
    double w = 0;                                   ///< sum [d < l] P(d / l)
    Vec3d wy = Vec3d::Zero();                       ///< sum [d < l] P(d / l) y
    Eigen::Matrix3d wyy = Eigen::Matrix3d::Zero();  ///< sum [d < l] P(d / l) y y^T
    double colour = 0;                              ///< sum [d < h] V_j P(d / h)
    std::int32_t inL = 0, inH = 0;                  ///< #{d < l}, #{d < h}, i itself included
};

/// The radii l and h with the constants the sums use.
struct SumRadii {
    SumRadii(double l, double h);
    double l, h, R;          ///< R = max(l, h)
    double invL, invH, invR;
    /// d2 < limitL  <=>  d2 < R^2 and sqrt(d2) < l, exactly (likewise limitH for h).
    double limitL, limitH;
};

/// The instruction set of the sums' inner loops; all give the same bits.
enum class SumsCode { Fastest, Avx2, Sse2, Scalar };
/// The one Fastest stands for on this processor (Avx2 where built and supported, else Sse2).
SumsCode fastestSumsCode();
/// `requested`, or fastestSumsCode() for Fastest and for an Avx2 this processor cannot run.
SumsCode usableSumsCode(SumsCode requested);

/// The least t with sqrt(t) >= r in floating point: sqrt(d2) < r <=> d2 < t, exactly, since the
/// correctly rounded square root is monotonic. r > 0.
double sqrtLimit(double r);

/// The candidates of one cell, gathered once for all of its particles. One per thread: the
/// buffers are reused from cell to cell.
class CellCandidates {
public:
    /// Gathers the particles of the stencil of grid.cell(c). `sortedVolumes[s]` is the volume
    /// of particle grid.cellOrder()[s].
    void gather(const NeighbourGrid& grid, const CellStencil& stencil, std::size_t c,
                const std::vector<double>& sortedVolumes, const SumRadii& radii);

    /// The sums for the particle at `xi`, one of the particles of the gathered cell, computed
    /// with usableSumsCode(code).
    NeighbourSums sum(const Vec3d& xi, const SumRadii& radii, SumsCode code = SumsCode::Fastest);

private:
    Vec3d mRef = Vec3d::Zero();   ///< a particle of the cell: origin of the prefilter's u
    std::size_t mCount = 0;       ///< candidates; point mCount is a sentinel far from the cell
    std::vector<float> mU[3];     ///< (x - mRef) / R per candidate, padded to a multiple of 8
    std::vector<double> mPoint;   ///< x, y, z, volume per candidate, then the sentinel's
    std::vector<std::uint32_t> mHit;   ///< candidates passing the prefilter
    std::vector<std::uint32_t> mHitH;  ///< hits with d < h
    std::vector<std::pair<std::uint32_t, std::uint32_t>> mRuns;  ///< the stencil's runs
    CellStencil::Cursor mCursor;
};

}  // namespace aniso
