// Particle sets with known surfaces, for tests and benchmarks: lattices in analytic shapes.
#pragma once

#include "core/ParticleFrame.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace aniso::shapes {

/// Lattice points (spacing d = 2r, centred at the origin) for which `inside(p)` holds, shifted by
/// `offset`. Each particle stands for a d^3 cell, so the true surface is the shape's boundary
/// offset outwards by... exactly the cells' faces for boxes.
inline ParticleFrame latticeFrame(double radius, int halfCells, const std::function<bool(const Vec3d&)>& inside,
                                  const Vec3d& offset = Vec3d::Zero()) {
    ParticleFrame f;
    f.particle_radius = radius;
    const double d = 2 * radius;
    for (int i = -halfCells; i <= halfCells; ++i)
        for (int j = -halfCells; j <= halfCells; ++j)
            for (int k = -halfCells; k <= halfCells; ++k) {
                const Vec3d p(i * d, j * d, k * d);
                if (inside(p)) f.position.push_back(p + offset);
            }
    return f;
}

/// latticeFrame(radius, halfCells, inside) with every particle moved by up to 0.1 r along each
/// axis (uniform, seeded): lattice shapes without the lattice's exact ties.
inline ParticleFrame jitteredLatticeFrame(double radius, int halfCells, const std::function<bool(const Vec3d&)>& inside,
                                          unsigned seed) {
    ParticleFrame f = latticeFrame(radius, halfCells, inside);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> j(-0.1 * radius, 0.1 * radius);
    for (auto& p : f.position) p += Vec3d(j(rng), j(rng), j(rng));
    return f;
}

/// The signed distance to the box |x_i| <= b_i (world units, negative inside).
inline double boxSignedDistance(const Vec3d& p, const Vec3d& b) {
    const Vec3d q = p.cwiseAbs() - b;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

/// The outward normal of the face of the box |x_i| <= b_i nearest to p, or zero within `edgeMargin`
/// (world units) of that face's edges, where the normal is not the face's.
inline Vec3d boxFaceNormal(const Vec3d& p, const Vec3d& b, double edgeMargin) {
    const Vec3d q = p.cwiseAbs() - b;
    int axis = 0;
    q.maxCoeff(&axis);
    for (int k = 0; k < 3; ++k)
        if (k != axis && q[k] > -edgeMargin) return Vec3d::Zero();
    Vec3d n = Vec3d::Zero();
    n[axis] = p[axis] < 0 ? -1 : 1;
    return n;
}

/// The paper's 925-particle sphere: lattice points within 6 spacings of the centre.
inline ParticleFrame paperSphere(double radius, const Vec3d& offset = Vec3d::Zero()) {
    const double R = 6 * 2 * radius * (1 + 1e-9);
    return latticeFrame(radius, 7, [&](const Vec3d& p) { return p.norm() <= R; }, offset);
}

/// The paper's 1000-particle cube: 10 x 10 x 10 lattice points.
inline ParticleFrame paperCube(double radius, const Vec3d& offset = Vec3d::Zero()) {
    ParticleFrame f;
    f.particle_radius = radius;
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j)
            for (int k = 0; k < 10; ++k) f.position.push_back(offset + 2 * radius * Vec3d(i, j, k));
    return f;
}

/// True when a lattice particle (spacing d) lacks one of its 6 face neighbours in `f`:
/// a boundary particle by construction.
inline std::vector<bool> latticeBoundary(const ParticleFrame& f, double d) {
    std::vector<bool> boundary(f.size(), false);
    auto has = [&](const Vec3d& q) {
        for (const auto& p : f.position)
            if ((p - q).squaredNorm() < 1e-6 * d * d) return true;
        return false;
    };
    for (std::size_t i = 0; i < f.size(); ++i)
        for (int a = 0; a < 3 && !boundary[i]; ++a)
            for (int s : {-1, 1}) {
                Vec3d q = f.position[i];
                q[a] += s * d;
                if (!has(q)) { boundary[i] = true; break; }
            }
    return boundary;
}

/// `n` positions uniform in the cube [0, side)^3 (seeded): a dense clump when side is one spacing.
inline std::vector<Vec3d> uniformClump(int n, double side, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, side);
    std::vector<Vec3d> p;
    p.reserve(std::size_t(n));
    for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng));
    return p;
}

}  // namespace aniso::shapes
