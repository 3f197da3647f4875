// Dynamic rigid boxes, two-way coupled with the fluid (Akinci et al. 2012): the fluid pushes on
// the body's boundary particles, the body's force and torque are the sums over its particles,
// and the body moves by rigid-body integration with a unit quaternion. Contacts with the
// container walls and between bodies are penalty springs (with damping) on boundary particles.
#pragma once

#include "sph/SceneConfig.h"

#include <Eigen/Geometry>

#include <vector>

namespace aniso::sph {

struct RigidBody {
    // --- constant -------------------------------------------------------
    double mass = 0;                          ///< kg
    Vec3d inertiaBody = Vec3d::Zero();        ///< principal moments (box axes), kg m^2
    Vec3d halfExtent = Vec3d::Zero();         ///< metres
    std::vector<Vec3d> localParticles;        ///< boundary particles relative to the centre, body frame
    std::vector<double> psi;                  ///< rho0 * Akinci volume of each particle, kg
    // --- state ------------------------------------------------------------
    Vec3d position = Vec3d::Zero();           ///< centre of mass, world
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    Vec3d velocity = Vec3d::Zero();
    Vec3d omega = Vec3d::Zero();              ///< angular velocity, world, rad/s

    Eigen::Matrix3d rotation() const { return orientation.toRotationMatrix(); }
    /// World inverse inertia tensor.
    Eigen::Matrix3d inverseInertiaWorld() const;
    /// Velocity of a world point attached to the body.
    Vec3d pointVelocity(const Vec3d& world) const { return velocity + omega.cross(world - position); }
    /// One step of symplectic Euler under total force and torque (about the centre).
    void integrate(const Vec3d& force, const Vec3d& torque, double dt);
};

/// Builds a body from its scene box: analytic mass and inertia, two layers of surface particles.
RigidBody makeRigidBox(const RigidBoxConfig& cfg, double particleRadius, double restDensity);

/// Penalty contact parameters chosen from the body mass and the expected time step.
struct ContactModel {
    double stiffnessPerMass = 0;  ///< k / m per particle contact, 1/s^2
    double dampingRatio = 0.5;
    double friction = 0.3;        ///< tangential damping relative to normal damping
};

}  // namespace aniso::sph
