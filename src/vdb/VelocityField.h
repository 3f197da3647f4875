// Motion blur: particle velocities interpolated onto the surface's narrow band and the mesh.
//
//   v(x) = sum_j W_iso(x - x_j, h) v_j / sum_j W_iso(x - x_j, h)     (Shepard interpolation)
//
// over the particles within h of x; a constant velocity field is reproduced exactly. The band
// reaches about 2.5 r beyond the particle centres, inside h = 4 r: where no particle is within h
// (a wider band or a smaller h), the velocity is zero.
#pragma once

#include "core/ParticleFrame.h"
#include "surface/Mesh.h"

#include <openvdb/openvdb.h>

namespace aniso {

/// A `v` grid (Vec3f, world units per second) on the active voxels of `band`.
openvdb::Vec3SGrid::Ptr velocityOnBand(const ParticleFrame& frame, const openvdb::FloatGrid& band, double kernelRadius);

/// Per-vertex velocities of `mesh` (world units per second), into mesh.velocities.
void velocityOnMesh(const ParticleFrame& frame, TriangleMesh& mesh, double kernelRadius);

}  // namespace aniso
