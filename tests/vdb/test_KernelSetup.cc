// The kernel splats' per-splat setup (vdb/KernelSetup.h): the slices' row ranges against the
// ellipsoid tested voxel by voxel in double precision (every voxel inside lies in its slice's
// range; every row of a range is within one row of a line that meets the ellipsoid), on random
// anisotropic splats near and far from the origin; and the setups' index.
#include "vdb/KernelSetup.h"
#include "vdb/LeafBins.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace aniso;
using namespace aniso::raster;

namespace {

/// A kernel splat at `centre` with random axes of 1 to 8 voxels (thin discs to long needles) in
/// a random orientation (a normalised Gaussian quaternion, from `rng`).
Splat randomEllipsoid(std::mt19937& rng, const Vec3d& centre, double voxel) {
    std::normal_distribution<double> gauss;
    std::uniform_real_distribution<double> axis(1.0, 8.0);
    const Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    const Eigen::Matrix3d rot = q.normalized().toRotationMatrix();
    const Eigen::Vector3d radii(axis(rng) * voxel, axis(rng) * voxel, axis(rng) * voxel);
    const Eigen::Matrix3d g = radii.cwiseInverse().asDiagonal() * rot.transpose();  // |G r| < 1 inside
    Splat s;
    s.centre = centre;
    s.g = g.cast<float>();
    const Eigen::Matrix3d ginv = g.inverse();
    for (int a = 0; a < 3; ++a) s.halfExtent[a] = float(ginv.row(a).norm());
    s.amplitude = 1.0f;
    return s;
}

/// min over real Z of |G (p(x, y, Z) - centre)|^2 in double (p(x, y, Z) = (x, y, Z) voxel,
/// `voxel` world units, y real): below 1 where the line along z at (x, y) meets the ellipsoid.
double lineMinimum(const Splat& s, double voxel, std::int64_t x, double y) {
    const Eigen::Matrix3d g = s.g.cast<double>();
    const Eigen::Vector3d u = g * (Eigen::Vector3d(double(x), y, 0.0) * voxel - s.centre);
    const Eigen::Vector3d gz = g.col(2) * voxel;
    const double t = -u.dot(gz) / gz.squaredNorm();
    return (u + t * gz).squaredNorm();
}

}  // namespace

TEST(KernelSetup, SliceRowRangesHoldTheEllipsoidAndNoMore) {
    std::mt19937 rng(29);
    const double voxel = 0.005;
    std::uniform_real_distribution<double> jitter(-1.0, 1.0);
    std::size_t inside = 0, rowsInRanges = 0;
    for (int trial = 0; trial < 300; ++trial) {
        // near the origin, then 2e3 world units away (4e5 voxels: the float r0 is relative)
        const double far = trial % 2 ? 2.0e3 : 0.0;
        const Vec3d centre(far + 0.1 * jitter(rng), -far + 0.1 * jitter(rng), 0.5 * far + 0.1 * jitter(rng));
        const Splat s = randomEllipsoid(rng, centre, voxel);
        const KernelSetup setup = kernelSetup(s, voxel);
        const IndexBox box = splatBox(s, 1.0 / voxel);
        forEachLeafOf(box, [&](std::int64_t lx, std::int64_t ly, std::int64_t lz) {
            const std::int64_t origin[3] = {lx * 8, ly * 8, lz * 8};
            int lo[3], hi[3];  // the box inside the leaf, leaf-relative
            for (int a = 0; a < 3; ++a) {
                lo[a] = int(std::max<std::int64_t>(box.lo[a], origin[a]) - origin[a]);
                hi[a] = int(std::min<std::int64_t>(box.hi[a], origin[a] + 7) - origin[a]);
            }
            // r at the leaf's first voxel of the box, as the rasteriser forms it
            const Eigen::Vector3d d0(double(origin[0] + lo[0]) * voxel - centre[0],
                                     double(origin[1] + lo[1]) * voxel - centre[1],
                                     double(origin[2]) * voxel - centre[2]);
            const Eigen::Vector3f r0 = s.g * d0.cast<float>();
            int ylo[8], yhi[8];
            sliceRowRanges(setup, r0, hi[0] - lo[0] + 1, lo[1], hi[1], ylo, yhi);
            for (int x = lo[0]; x <= hi[0]; ++x) {
                const int slice = x - lo[0];
                if (ylo[slice] <= yhi[slice]) {
                    ASSERT_GE(ylo[slice], lo[1]);
                    ASSERT_LE(yhi[slice], hi[1]);
                }
                for (int y = lo[1]; y <= hi[1]; ++y) {
                    const bool inRange = y >= ylo[slice] && y <= yhi[slice];
                    rowsInRanges += inRange;
                    if (inRange) {  // within one row of a line (real y) that meets the ellipsoid
                        double nearest = 1e300;
                        for (int k = -100; k <= 100; ++k)
                            nearest = std::min(nearest, lineMinimum(s, voxel, origin[0] + x, double(origin[1] + y) + 0.01 * k));
                        ASSERT_LT(nearest, 1.0 + 1e-3) << "trial " << trial << " row " << x << ", " << y;
                    }
                    for (int z = lo[2]; z <= hi[2]; ++z) {
                        const Vec3d p = Vec3d(double(origin[0] + x), double(origin[1] + y), double(origin[2] + z)) * voxel;
                        const double q2 = (s.g.cast<double>() * (p - centre)).squaredNorm();
                        if (!(q2 < 1.0 - 1e-4)) continue;  // float rounding decides the edge
                        ++inside;
                        ASSERT_TRUE(inRange) << "trial " << trial << " voxel " << x << ", " << y << ", " << z
                                             << " q^2 " << q2 << " range " << ylo[slice] << ".." << yhi[slice];
                    }
                }
            }
        });
    }
    // 300 ellipsoids of mean axes 4.5 voxels: about 300 * 4/3 pi 4.5^3 = 1.1e5 voxels inside
    EXPECT_GT(inside, std::size_t(50000));
    EXPECT_GT(rowsInRanges, std::size_t(10000));
}

TEST(KernelSetup, IndexPointsEachKernelSplatAtItsSetup) {
    std::mt19937 rng(5);
    const double voxel = 0.01;
    FieldSplats fs;
    for (int i = 0; i < 5000; ++i) {
        Splat s = randomEllipsoid(rng, Vec3d(0.001 * i, 0.5, -0.25), voxel);
        s.constant = i % 3 == 1;
        s.amplitude = float(i);
        fs.splats.push_back(s);
    }
    const KernelSetups k = kernelSetups(fs, voxel);
    std::size_t kernels = 0;
    for (std::size_t i = 0; i < fs.splats.size(); ++i) {
        if (fs.splats[i].constant) continue;
        ++kernels;
        const KernelSetup& s = k.setup.at(k.index[i]);
        EXPECT_EQ(s.amp, fs.splats[i].amplitude);
        EXPECT_EQ(s.centre, fs.splats[i].centre);
        EXPECT_EQ(s.gz, fs.splats[i].g.col(2) * float(voxel));
    }
    EXPECT_EQ(k.setup.size(), kernels);
}
