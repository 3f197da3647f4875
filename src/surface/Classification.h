// Stage 3 of the method (Wang et al. 2016, section 3.4): near-surface or interior.
//
//   rho_i = s1 / s3 (s3 == 0 counts as infinite)
//   near-surface  if rho_i > eta  or  N_i < N_eps;  interior otherwise
//
// Interior particles are neither smoothed nor evaluated: each adds the constant L_i / N_i
// (N_i counted within h) to every voxel within h of x_i.
#pragma once

#include "surface/NeighbourhoodStats.h"
#include "surface/SurfaceSettings.h"

#include <cstdint>
#include <vector>

namespace aniso {

/// rho_i = s1 / s3, +inf when s3 == 0.
double eigenvalueRatio(const NeighbourhoodStats& stats);

/// True for a near-surface particle. A particle with no neighbour within h is near-surface
/// too (it has no L_i / N_i to give).
bool isNearSurface(const NeighbourhoodStats& stats, double eta, int nEps);

/// 1 for near-surface, 0 for interior, per particle.
std::vector<std::uint8_t> classifyParticles(const std::vector<NeighbourhoodStats>& stats, double eta, int nEps);

}  // namespace aniso
