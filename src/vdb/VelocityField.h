// Motion blur: particle velocities on the surface's narrow band (`v`) and on the mesh vertices.
//
// One field defines both. Shepard sums with the isotropic cubic spline P of radius h are taken on
// a lattice of nodes every s voxels (node n at x_n = n s voxel, n integer) and interpolated
// trilinearly in between; the velocity is their ratio:
//
//   W_n = sum_j P(|x_n - x_j| / h),      S_n = sum_j P(|x_n - x_j| / h) v_j
//   v(x) = sum_n l_n(x) S_n / sum_n l_n(x) W_n       (l_n: trilinear weights of the 8 nodes around x)
//
// s is the largest power of two <= h / (4 voxels), at least 1: 2 voxels (= r) at the defaults
// (h = 4 r, voxel 0.5 r). That is a Shepard interpolation with the kernel
// K(x, x_j) = sum_n l_n(x) P(|x_n - x_j| / h), the spline blurred over one node cell, so:
// - v(x) is a convex combination of particle velocities (|v| <= max |v_j|, finite for finite v_j);
//   a constant velocity is reproduced exactly (S_n = v W_n to double rounding);
// - a linear field v_j = A x_j + b gives A xbar(x) + b, xbar the K-weighted mean of the positions
//   within reach: a rigid rotation w x (x - c) gives w x (xbar - c), off by |w| |xbar - x| (on a
//   sphere of particles at most 1.34 |w| r at the mesh, 2.44 |w| r at the band's outer edge: as
//   with a node at every voxel, 1.32 and 2.45; tests/vdb/test_Velocity.cc);
// - v is zero where no particle is within h of any of the 8 nodes around x (so only where none is
//   within h - sqrt(3) s voxels of x), and nonzero wherever one is within h of a node: the reach
//   lies between h - sqrt(3) s and h + sqrt(3) s voxels (the per-voxel Shepard sum before: h);
// - the band and the vertices sample the same function: a vertex at a voxel centre gets that
//   voxel's `v` (to rounding); node sums depend on the node's position only, not on which points are sampled.
// Cost: leaf by leaf of the node lattice (8^3 nodes), each particle of the leaf's and the
// neighbouring buckets (particles bucketed by leaf) adds its kernel to the active nodes within h:
// one kernel per particle and node, the nodes about a fifth of the band's voxels at s = 2 (rows of
// 8 nodes, 4 at a time in AVX2 where the processor has it, else 2 in SSE2: the same bits,
// vdb/ShepardRow.h); then 8 nodes per sample, interpolated along z, y, x. Within a bucket the particles are sorted by the
// bits of their position and velocity, so every sum runs in a fixed order: byte-identical across
// thread counts and across any reordering of the particles. Distances are taken in node units
// relative to the leaf (x_j / (s voxel) - leaf origin, in double): exact far from the origin.
#pragma once

#include "core/ParticleFrame.h"

#include <openvdb/openvdb.h>

#include <vector>

namespace aniso {

struct VelocitySampling {
    double kernelRadius = 0;  ///< h, world units
    double voxelSize = 0;     ///< world units: the band's voxel, and the unit of the node spacing
    int nodeSpacingVoxels = 0;  ///< s, a power of two; 0 picks the largest power of two <= h / (4 voxels), >= 1
};

struct SurfaceVelocity {
    openvdb::Vec3SGrid::Ptr band;   ///< `v` (Vec3f, world units / s) on the band's active voxels; null without a band
    std::vector<Vec3f> vertices;    ///< one per vertex, world units / s
};

/// The node spacing s (voxels) that `sampling` resolves to. Throws UsageError for a spacing
/// that is not a power of two in 1..2^20 or a non-positive h or voxel.
int velocityNodeSpacing(const VelocitySampling& sampling);

/// v (see above) on the active voxels of `band` (may be null) and at `vertices` (world units).
/// The frame must have one velocity per particle (else UsageError); `band`'s voxel must be
/// sampling.voxelSize, its index (i, j, k) centred at (i, j, k) voxel (surfaceTransform).
/// `vertices` lie at world positions vertexOrigin + vertices[i] (TriangleMesh::origin).
SurfaceVelocity interpolateVelocities(const ParticleFrame& frame, const VelocitySampling& sampling,
                                      const openvdb::FloatGrid* band, const std::vector<Vec3f>& vertices,
                                      const Eigen::Vector3d& vertexOrigin = Eigen::Vector3d::Zero());

}  // namespace aniso
