#include "sph/RigidBody.h"

#include "sph/BoundaryParticles.h"

namespace aniso::sph {

Eigen::Matrix3d RigidBody::inverseInertiaWorld() const {
    const Eigen::Matrix3d R = rotation();
    return R * inertiaBody.cwiseInverse().asDiagonal() * R.transpose();
}

void RigidBody::integrate(const Vec3d& force, const Vec3d& torque, double dt) {
    velocity += dt * force / mass;
    const Eigen::Matrix3d R = rotation();
    const Eigen::Matrix3d I = R * inertiaBody.asDiagonal() * R.transpose();
    // Euler's equations in the world frame: I dw/dt = tau - w x (I w).
    omega += dt * inverseInertiaWorld() * (torque - omega.cross(I * omega));
    position += dt * velocity;
    const Eigen::Quaterniond w(0, omega.x(), omega.y(), omega.z());
    Eigen::Quaterniond dq = w * orientation;
    orientation.coeffs() += 0.5 * dt * dq.coeffs();
    orientation.normalize();
}

RigidBody makeRigidBox(const RigidBoxConfig& cfg, double r, double rho0) {
    RigidBody b;
    const Vec3d size = cfg.box.size();
    b.halfExtent = 0.5 * size;
    b.mass = cfg.density * size.prod();
    b.inertiaBody = Vec3d(size.y() * size.y() + size.z() * size.z(), size.x() * size.x() + size.z() * size.z(),
                          size.x() * size.x() + size.y() * size.y()) *
                    (b.mass / 12.0);
    const Vec3d centre = 0.5 * (cfg.box.min + cfg.box.max);
    const std::vector<Vec3d> world = sampleSolidBox(cfg.box, r, 2);
    const CubicKernel kernel(4 * r);
    const std::vector<double> vol = akinciVolumes(world, kernel);
    b.localParticles.reserve(world.size());
    for (const Vec3d& x : world) b.localParticles.push_back(x - centre);
    b.psi.resize(vol.size());
    for (std::size_t i = 0; i < vol.size(); ++i) b.psi[i] = rho0 * vol[i];
    b.position = centre;
    const Vec3d a = cfg.rotationDeg * (M_PI / 180.0);
    b.orientation = Eigen::AngleAxisd(a.z(), Vec3d::UnitZ()) * Eigen::AngleAxisd(a.y(), Vec3d::UnitY()) *
                    Eigen::AngleAxisd(a.x(), Vec3d::UnitX());
    b.velocity = cfg.velocity;
    return b;
}

}  // namespace aniso::sph
