// Whether a frame's job reads its particles tile by tile (issue 14, point 2): an H5Part cache
// that will be tiled, by the job's tiles or by a memory limit the frame whole may exceed, is
// read through cache/H5PartTileReader.h instead of whole, so its arrays are never held whole.
// Farm tile tasks (--tiles with --tile I/N, and the merge) read the same way: a tile task reads
// only its tile and halo. Other formats and frames done whole keep the whole read (job/MeshFrame.h).
#pragma once

#include "cache/H5PartTileReader.h"
#include "job/MeshFrame.h"

#include <memory>

namespace aniso {

/// The job's frame opened for reading tile by tile (its attributes and count, not validated
/// yet), or null: read it whole. `settings` are the job's settings as resolved against the
/// frame's attributes (what meshFrame resolves), `options` its reconstruction's. Any problem
/// opening (a missing file, another format, a corrupt one) gives null: the whole read then
/// reports it as it always has. With job.isolateHdf5Reads the opening is tried first in a
/// child process (formats/ParticleFileReader.h readHdf5InChildFirst).
std::unique_ptr<H5PartTileReader> openTileByTile(const MeshFrameJob& job, const SurfaceSettings& given,
                                                 const MeshFrameHooks& hooks);

/// Validates the frame (H5PartTileReader::validate), first in a child process with
/// job.isolateHdf5Reads. Returns how many particles were dropped.
std::size_t validateTileByTile(H5PartTileReader& reader, const MeshFrameJob& job);

/// The frame's attributes with two positions, the corners of its bounding box: what the
/// precision checks of a frame (checkPositionPrecision, the mesh's) read of its positions, their
/// largest |coordinate| and extent, the same from the corners as from all the positions.
ParticleFrame boundingCornerFrame(const TileParticleSource& particles);

}  // namespace aniso
