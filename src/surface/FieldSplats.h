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

/// Runs the neighbour search, statistics, kernels and classification of settings.method
/// (not ZhuBridson) and returns the splats. Stages are timed in `timer`; `interrupt` (optional)
/// is asked between them (throws Interrupted).
FieldSplats buildFieldSplats(const ParticleFrame& frame, const ResolvedSettings& settings, StageTimer& timer,
                             const InterruptQuery* interrupt = nullptr);

/// The field at a point by brute force over all splats: the naive reference of the rasteriser.
double evaluateField(const FieldSplats& splats, const Vec3d& x);

}  // namespace aniso
