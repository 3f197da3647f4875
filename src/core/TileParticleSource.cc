#include "core/TileParticleSource.h"

#include <cstdint>

namespace aniso {

ParticleFrame frameAttributes(const ParticleFrame& frame) {
    ParticleFrame a;
    a.particle_radius = frame.particle_radius;
    a.rest_density = frame.rest_density;
    a.time = frame.time;
    a.fps = frame.fps;
    a.frame = frame.frame;
    a.scene = frame.scene;
    a.particle_radius_stored = frame.particle_radius_stored;
    a.position_is_double = frame.position_is_double;
    return a;
}

FrameParticles::FrameParticles(const ParticleFrame& frame) : mFrame(frame) {
    mLowest = mHighest = frame.empty() ? Vec3d::Zero() : frame.position[0];
    for (const Vec3d& p : frame.position) mLowest = mLowest.cwiseMin(p), mHighest = mHighest.cwiseMax(p);
}

void FrameParticles::forEachPositionRun(const std::function<void(const Vec3d*, std::size_t)>& visit) const {
    if (!mFrame.empty()) visit(mFrame.position.data(), mFrame.size());
}

ParticleFrame FrameParticles::particlesNear(const std::function<bool(const Vec3d&)>& near) const {
    ParticleFrame sub = frameAttributes(mFrame);
    sub.scene.clear();
    const std::size_t n = mFrame.size();
    const bool vel = mFrame.velocity.size() == n, mass = mFrame.mass.size() == n, rho = mFrame.density.size() == n;
    for (std::size_t i = 0; i < n; ++i) {
        if (!near(mFrame.position[i])) continue;
        sub.position.push_back(mFrame.position[i]);
        if (vel) sub.velocity.push_back(mFrame.velocity[i]);
        if (mass) sub.mass.push_back(mFrame.mass[i]);
        if (rho) sub.density.push_back(mFrame.density[i]);
    }
    return sub;
}

double FrameParticles::residentBytes() const {
    const ParticleFrame& f = mFrame;
    return double(f.position.size()) * sizeof(Vec3d) + double(f.velocity.size()) * sizeof(Vec3f) +
           double(f.mass.size() + f.density.size()) * sizeof(float) + double(f.id.size()) * sizeof(std::int64_t);
}

}  // namespace aniso
