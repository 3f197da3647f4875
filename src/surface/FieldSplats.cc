#include "surface/FieldSplats.h"

#include "core/NeighbourGrid.h"
#include "surface/AnisotropicKernel.h"
#include "surface/Classification.h"
#include "core/CubicSpline.h"
#include "surface/NeighbourhoodStats.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace aniso {

namespace {
/// V_i: m_i / rho_i where the frame has both (positive, finite), else `fallback`.
double particleVolume(const ParticleFrame& frame, std::size_t i, double fallback) {
    const double m = frame.mass[i], rho = frame.density[i];
    return std::isfinite(m) && std::isfinite(rho) && m > 0 && rho > 0 ? m / rho : fallback;
}
bool hasVolumes(const ParticleFrame& frame) {
    return frame.mass.size() == frame.size() && frame.density.size() == frame.size();
}
}  // namespace

std::vector<double> particleVolumes(const ParticleFrame& frame, const ResolvedSettings& s) {
    std::vector<double> v(frame.size(), s.particleVolume);
    if (hasVolumes(frame))
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = particleVolume(frame, i, s.particleVolume);
    return v;
}

std::vector<double> sortedParticleVolumes(const ParticleFrame& frame, const ResolvedSettings& s,
                                          const std::vector<std::uint32_t>& order) {
    std::vector<double> v(order.size(), s.particleVolume);
    if (hasVolumes(frame))
        for (std::size_t q = 0; q < v.size(); ++q) v[q] = particleVolume(frame, order[q], s.particleVolume);
    return v;
}

namespace {

Splat kernelSplat(const Vec3d& centre, const KernelMatrix& k, double volume) {
    Splat s;
    s.centre = centre;
    s.g = k.g.cast<float>();
    s.halfExtent = k.halfExtent.cast<float>();
    s.amplitude = float(volume * 8.0 / kPi * k.det);
    return s;
}

Splat constantSplat(const Vec3d& centre, double radius, double value) {
    Splat s;
    s.centre = centre;
    s.g = Eigen::Matrix3f::Identity() / float(radius);
    s.halfExtent = Eigen::Vector3f::Constant(float(radius));
    s.amplitude = float(value);
    s.constant = true;
    return s;
}

StatsOptions statsOptions(const ResolvedSettings& s) {
    StatsOptions o;
    o.neighbourRadius = s.neighbourRadius;
    o.kernelRadius = s.kernelRadius;
    o.lambda = s.lambda;
    o.eigenSolver = s.eigenSolver;
    return o;
}

/// The neighbour grid of the splats: cell size `cell` (or `fallback` for a scene too wide), or `lattice`.
NeighbourGrid splatGrid(const ParticleFrame& frame, double cell, double fallback, const SplatLattice* lattice) {
    if (lattice) return NeighbourGrid(frame.position, lattice->cellSize, lattice->origin);
    return NeighbourGrid(frame.position, cell, fallback);
}

}  // namespace

SplatLattice fieldSplatLattice(const std::vector<Vec3d>& positions, const ResolvedSettings& s) {
    SplatLattice l;
    if (positions.empty()) return l;
    const bool iso = s.method == SurfaceMethod::Isotropic;
    const double cell = iso ? s.kernelRadius : statsCellSize(statsOptions(s));
    const double fallback = iso ? 0.0 : std::max(s.neighbourRadius, s.kernelRadius);
    Vec3d lo = positions[0], hi = positions[0];
    for (const Vec3d& p : positions) {
        if (!p.allFinite()) throw std::invalid_argument("NeighbourGrid: non-finite particle position");
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    const double extent = (hi - lo).maxCoeff(), maxCells = double((std::int64_t(1) << 21) - 1);
    l.cellSize = extent / cell >= maxCells && fallback > cell ? fallback : cell;
    l.origin = lo;
    return l;
}

FieldSplats buildFieldSplats(const ParticleFrame& frame, const ResolvedSettings& s, StageTimer& timer,
                             const SplatLattice* lattice, const InterruptQuery* interrupt) {
    FieldSplats out;
    const std::size_t n = frame.size();
    if (n == 0) return out;

    if (s.method == SurfaceMethod::Isotropic) {
        // No neighbourhood needed: W_iso(., h) at every particle, in cell order for locality.
        auto t = timer.scope("kernels");
        const KernelMatrix k = isotropicKernelMatrix(s.kernelRadius);
        const NeighbourGrid grid = splatGrid(frame, s.kernelRadius, 0.0, lattice);
        const std::vector<double> volumes = sortedParticleVolumes(frame, s, grid.cellOrder());
        const auto& order = grid.cellOrder();
        out.splats.resize(n);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t q = r.begin(); q < r.end(); ++q)
                out.splats[q] = kernelSplat(frame.position[order[q]], k, volumes[q]);
        });
        out.nearSurface = n;
        return out;
    }

    const StatsOptions o = statsOptions(s);
    // 1. Neighbour search: cells of statsCellSize(), or of max(l, h) for a scene too wide for
    //    2^21 of those along an axis.
    NeighbourGrid grid;
    {
        auto t = timer.scope("neighbours");
        grid = splatGrid(frame, statsCellSize(o), std::max(s.neighbourRadius, s.kernelRadius), lattice);
    }
    throwIfInterrupted(interrupt, "neighbours");
    // 2-4. Statistics and eigen-analysis, classification (Wang only; Yu & Turk treat every
    //    particle as near-surface) and kernel matrices, block by block (forEachStatsBlock): each
    //    block's statistics become its splats (in cell order) at once, so no particle's
    //    statistics (136 bytes) are kept. All three are timed as "statistics"; the stages
    //    "classification" and "kernels" that follow hold only the counts.
    const auto& order = grid.cellOrder();
    out.splats.resize(n);
    std::vector<std::uint8_t> near(n);  // per sorted place, counted below
    {
        auto t = timer.scope("statistics");
        const std::vector<double> volumes = sortedParticleVolumes(frame, s, order);
        forEachStatsBlock(volumes, grid, o, [&](std::uint32_t begin, std::uint32_t end, const NeighbourhoodStats* stats) {
            for (std::uint32_t q = begin; q < end; ++q) {
                const std::uint32_t i = order[q];
                const NeighbourhoodStats& st = stats[q - begin];
                near[q] = s.method == SurfaceMethod::Wang ? std::uint8_t(isNearSurface(st, s.eta, s.nEps)) : 1;
                if (s.method == SurfaceMethod::YuTurk) {
                    out.splats[q] = kernelSplat(st.smoothedCentre, yuTurkKernel(st, s), volumes[q]);
                } else if (near[q] || !s.wang.interiorFill) {
                    const KernelMatrix k = s.wang.primeMatrix ? wangKernel(st, s) : yuTurkKernel(st, s);
                    out.splats[q] = kernelSplat(near[q] ? st.smoothedCentre : frame.position[i], k, volumes[q]);
                } else {
                    out.splats[q] = constantSplat(frame.position[i], s.kernelRadius,
                                                  st.colourValue / double(st.neighboursH));
                }
            }
        });
    }
    throwIfInterrupted(interrupt, "statistics");
    if (s.method == SurfaceMethod::Wang) {
        auto t = timer.scope("classification");
        out.nearSurface = std::size_t(std::count(near.begin(), near.end(), std::uint8_t(1)));
    } else {
        out.nearSurface = n;
    }
    {
        auto t = timer.scope("kernels");
        out.interior = n - out.nearSurface;
    }
    return out;
}

double evaluateField(const FieldSplats& fs, const Vec3d& x) {
    double sum = 0;
    for (const Splat& s : fs.splats) {
        const Eigen::Vector3d r = s.g.cast<double>() * (x - s.centre);
        const double q = r.norm();
        if (q >= 1) continue;
        sum += s.constant ? double(s.amplitude) : double(s.amplitude) * splineShape(q);
    }
    return sum;
}

}  // namespace aniso
