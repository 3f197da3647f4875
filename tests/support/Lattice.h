// Particle sets with known surfaces, for tests and benchmarks: lattices in analytic shapes.
#pragma once

#include "core/ParticleFrame.h"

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
