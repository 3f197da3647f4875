// The per-splat part of a kernel splat's setup in the rasteriser (vdb/SplatRows.h): the numbers
// that depend on the splat and the voxel size only, computed once per splat instead of once per
// (splat, leaf) pair, and the slices' row ranges that use them. No OpenVDB.
#pragma once

#include "surface/FieldSplats.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace aniso::raster {

/// A kernel splat (Splat::constant false) at voxel size `voxel` (world units): 128 bytes.
/// With p(x, y, z) the centre of voxel (x, y, z) and r = G (p - centre) (dimensionless), a step
/// of one voxel along x, y, z changes r by gx, gy, gz; the splat's field is amp P(|r|).
struct KernelSetup {
    Vec3d centre = Vec3d::Zero();  ///< world units
    Eigen::Matrix3f g;             ///< G, 1 / world length
    Eigen::Vector3f gx, gy, gz;    ///< the columns of G times the voxel size (dimensionless)
    float gzz = 0;                 ///< |gz|^2 (> 0: G is invertible)
    float gyy = 0;                 ///< |gy|^2
    float db2 = 0;                 ///< 2 gy.gz
    float amp = 0;                 ///< the splat's amplitude
    // The Schur complement of the slices (sliceRowRanges): ay = |gy|^2 - (gy.gz)^2 / |gz|^2.
    float invGzz = 0;              ///< 1 / |gz|^2
    float ay = 0;                  ///< <= 0 only for a singular G (then every row of a slice)
    float invAy = 0;               ///< 1 / ay
    float k = 0;                   ///< gy.gz / |gz|^2
};

/// The setup of kernel splat `s` at voxel size `voxel` (world units): the same float arithmetic
/// as the per-pair setup it replaces, so the rows get the same bits.
KernelSetup kernelSetup(const Splat& s, double voxel);

/// The setups of a frame's kernel splats: splat i (not constant) has setup[index[i]]; index[i]
/// of a constant splat is unused. 128 bytes a kernel splat and 4 a splat.
struct KernelSetups {
    std::vector<KernelSetup> setup;
    std::vector<std::uint32_t> index;
};

/// The setups of the kernel splats of `fs` at voxel size `voxel` (world units), in parallel.
KernelSetups kernelSetups(const FieldSplats& fs, double voxel);

/// The rows [ylo[x], yhi[x]] of the slices x = 0 .. n - 1 (n <= 8) of a leaf whose lines along z
/// may meet the ellipsoid |r0 + x gx + Y gy + Z gz| < 1 (Y = y - yLeafLo, r0 = r at the leaf's
/// first voxel of the box), clipped to [yLeafLo, yLeafHi] (ylo > yhi: none). Slice x: the minimum
/// over Z of |u + Y gy + Z gz|^2 (u = r0 + x gx) is the quadratic ay Y^2 + 2 by Y + cy, with
/// by = u.gy - (u.gz) k, cy = |u|^2 - (u.gz)^2 / |gz|^2 - 1; its roots widened by one row (the
/// rows' own test is exact, so float rounding here cannot lose a voxel).
void sliceRowRanges(const KernelSetup& s, const Eigen::Vector3f& r0, int n, int yLeafLo, int yLeafHi, int* ylo,
                    int* yhi);

}  // namespace aniso::raster
