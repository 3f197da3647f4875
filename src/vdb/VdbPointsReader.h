// OpenVDB points input: one frame of particles from a .vdb file holding a points::PointDataGrid
// (the open particle format of Houdini's VDB from Particles and of OpenVDB's own tools).
//
// Layering: aniso_formats (the readers and their detection by content) links no OpenVDB. It
// detects a .vdb file by OpenVDB's magic number and hands it to the reader registered for
// ParticleFormat::VdbPoints (formats/ReaderRegistry.h); this file, the only one that includes
// OpenVDB's points headers for reading, lives in the vdb layer (library aniso_vdb_points) and
// registers itself when a program calls registerVdbPointsReader() at start-up.
#pragma once

#include "core/ParticleFrame.h"
#include "formats/ParticleFileReader.h"

#include <string>
#include <vector>

namespace aniso {

/// Makes readParticleFile read .vdb files with readVdbPoints (and calls openvdb::initialize()).
/// Idempotent and thread-safe; call it in main() before reading particles.
void registerVdbPointsReader();

/// Reads the PointDataGrid named `options.vdbPointsGrid`, or when that is empty the first
/// PointDataGrid by name: OpenVDB's io::File lists a file's grids by name (as vdb_print shows
/// them) and keeps their byte positions private, so "first" is by name, not by position. Other
/// grids, and further PointDataGrids, are ignored.
///  - position: attribute `P` (Vec3f voxel-space offset, any codec) + the voxel's index, to
///    world space by the grid's transform, in double (`position_is_double` is set: the file
///    keeps more precision than float32 world coordinates far from the origin); particles in
///    the tree's order (leaf by leaf), not the writer's;
///  - velocity: `v` (vec3s or vec3d), world units per second;
///  - id: `id` (int32 or int64);
///  - particle_radius: the median of the positive finite `pscale` values (Houdini's rule, as
///    houdini_examples/aniso_houdini/cache_io.py), `pscale` itself kept in `extra`;
///  - density, mass: `density`, `mass` (float or double) when present; any other float, double
///    or integer scalar attribute goes to `extra`; other attribute types are skipped;
///  - frame, fps, time (seconds): number metadata `frame` (integral), `fps`, `time` of the grid,
///    else of the file.
/// Non-finite positions or velocities are returned as they are (validateFrame reports or drops
/// them). Throws InputError naming the file: unreadable or corrupt .vdb; no PointDataGrid (the
/// message lists the file's grids with their types); no grid of the requested name; a
/// PointDataGrid without `P`.
ParticleFrame readVdbPoints(const std::string& path, const ReadOptions& options = {});

/// Names and value types of the grids in a .vdb file, "name (type)". Throws InputError.
std::vector<std::string> vdbGridSummaries(const std::string& path);

}  // namespace aniso
