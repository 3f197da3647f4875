// Output of the simulator: per-frame H5Part caches (through the shared cache library) and the
// checkpoint that --resume continues from.
//
// Frame f is the state at time (f - 1) / fps: frame 1 is the initial state.
// After every frame the full solver state (double precision, current particle order, clock,
// rigid bodies) is written atomically to one checkpoint file, after the frame's cache file,
// so a killed run restarts from its last complete frame and reproduces the frames an
// uninterrupted run writes, bit for bit.
#pragma once

#include "core/ParticleFrame.h"
#include "sph/WcsphSolver.h"

#include <cstdint>
#include <string>

namespace aniso::sph {

/// Time of frame `frame` (frames start at 1): core/FrameTime.h's frameToTime, (frame - 1) / fps.
double frameTime(std::int64_t frame, double fps);

/// The cache frame of the current state: x y z (float32), id, velocity_0..2, density, and the
/// attributes particle_radius, rest_density, fps, scene, TimeValue, frame. Updates densities.
ParticleFrame makeCacheFrame(WcsphSolver& solver, std::int64_t frame);

/// Rigid-body transforms of a frame as JSON beside the cache file (`<cache>.rigid.json`):
/// {"frame": f, "time": t, "bodies": [{"index", "position" (centre, m), "orientation" (quaternion
/// w x y z), "velocity" (m/s), "angular_velocity" (rad/s), "size" (box edges, m), "density"}]}.
/// Written atomically. Throws OutputError.
void writeRigidBodies(const std::string& path, const WcsphSolver& solver, std::int64_t frame);

/// Fingerprint of everything that changes the simulated motion (scene values, radius, solver options).
std::uint64_t sceneFingerprint(const SceneConfig& scene, const SolverOptions& options);

/// Default checkpoint path beside the cache files: `<dir>/.<pattern file name>.resume`, with
/// frame tokens ($ # %) replaced by '_'.
std::string defaultCheckpointPath(const std::string& outPattern);

/// Writes the checkpoint of `frame` atomically. Throws OutputError.
void writeCheckpoint(const std::string& path, const WcsphSolver& solver, std::int64_t frame, std::uint64_t fingerprint);

/// Restores a checkpoint into `solver` and returns its frame. The file carries a 64-bit FNV-1a
/// checksum of everything between its start and end marks, checked before any value is used.
/// Throws InputError when the file is unreadable, `checkpoint is corrupt` (checksum mismatch,
/// truncated, lengths that do not match its size), or was written for another scene
/// (fingerprint mismatch) or by another version.
std::int64_t readCheckpoint(const std::string& path, WcsphSolver& solver, std::uint64_t fingerprint);

}  // namespace aniso::sph
