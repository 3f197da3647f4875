// Stages 1-4 of every method, up to what the rasteriser needs: one splat per particle.
//
// A splat is either a kernel,   value(x) = amplitude * P(|G (x - centre)|)
//                  or a constant, value(x) = amplitude   where |G (x - centre)| < 1
// with amplitude = V_i (8/pi) det G for a kernel (Yu & Turk / Wang near-surface / isotropic)
// and L_i / N_i for a constant (Wang's interior fill). The colour field is the sum of all
// splats (docs/method.md, stage 4). This file has no OpenVDB, so it is testable alone.
#pragma once

#include "core/Interruption.h"
#include "core/ParticleFrame.h"
#include "core/StageTimer.h"
#include "surface/SurfaceSettings.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace aniso {

struct Splat {
    Vec3d centre = Vec3d::Zero();                       ///< world units
    Eigen::Matrix3f g = Eigen::Matrix3f::Identity();    ///< 1 / length
    Eigen::Vector3f halfExtent = Eigen::Vector3f::Zero();  ///< bounding box half size, world units
    float amplitude = 0;                                ///< dimensionless field units
    bool constant = false;                              ///< interior fill (no kernel shape)
};

struct FieldSplats {
    std::vector<Splat> splats;         ///< in a spatially coherent order (neighbour-grid cells)
    std::size_t nearSurface = 0;       ///< splats with a kernel shape
    std::size_t interior = 0;          ///< constant splats
};

/// Per-particle volumes V_j: m_j / rho_j where the frame has both (positive, finite), else
/// settings.particleVolume = (2r)^3.
std::vector<double> particleVolumes(const ParticleFrame& frame, const ResolvedSettings& settings);
/// The same volumes in the order `order` (a neighbour grid's cellOrder()): element q is V of
/// particle order[q].
std::vector<double> sortedParticleVolumes(const ParticleFrame& frame, const ResolvedSettings& settings,
                                          const std::vector<std::uint32_t>& order);

/// The lattice of the neighbour grid: cells of `cellSize` world units from `origin`.
struct SplatLattice {
    double cellSize = 0;
    Vec3d origin = Vec3d::Zero();
};

/// The lattice buildFieldSplats picks for these positions (origin: their lowest corner).
/// Throws std::invalid_argument like core/NeighbourGrid for non-finite or too widely spread positions.
SplatLattice fieldSplatLattice(const std::vector<Vec3d>& positions, const ResolvedSettings& settings);

/// Runs the neighbour search, statistics, kernels and classification of settings.method
/// (not ZhuBridson) and returns the splats. Stages are timed in `timer`.
/// With `lattice`, the neighbour grid uses it (a tile of a frame, vdb/TiledSurface.h: the
/// whole frame's lattice, so that every sum over neighbours runs in the untiled order and the
/// splats are those of the untiled frame, in the same relative order). `interrupt` (optional)
/// is asked between the stages (throws Interrupted).
FieldSplats buildFieldSplats(const ParticleFrame& frame, const ResolvedSettings& settings, StageTimer& timer,
                             const SplatLattice* lattice = nullptr, const InterruptQuery* interrupt = nullptr);

/// The field at a point by brute force over all splats: the naive reference of the rasteriser.
double evaluateField(const FieldSplats& splats, const Vec3d& x);

}  // namespace aniso
