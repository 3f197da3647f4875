// The mesh files: Wavefront OBJ and binary PLY, written atomically (io/AtomicFile.h).
#pragma once

#include "surface/Mesh.h"

#include <limits>
#include <string>

namespace aniso {

class AtomicFile;
class MeshSource;

/// Writes Wavefront OBJ (v, vn, f v//vn), atomically (temporary name, then rename). Vertices are
/// the shortest text that reads back as the same number: of the float vertex for a mesh whose
/// origin is zero, of the double worldVertex otherwise (exact to the computation far out).
/// An empty mesh writes a valid empty OBJ with a comment. Throws OutputError.
void writeObj(const TriangleMesh& mesh, const std::string& path);

/// The same for a mesh read a range at a time (io/MeshSource.h, io/MeshSpill.h): the bytes
/// writeObj writes for the TriangleMesh of the same arrays, holding at most a range in memory.
void writeObj(const MeshSource& mesh, const std::string& path);

/// Writes binary little-endian PLY: vertex x y z nx ny nz (and vx vy vz when the mesh has
/// velocities, world units per second), face vertex_indices (uchar count, uint indices),
/// atomically. x y z are float32 (world vertices rounded to float), or double when that rounding
/// could exceed `maxVertexError` world units (a mesh far from the origin); the rest float32.
/// Throws OutputError.
void writePly(const TriangleMesh& mesh, const std::string& path,
              double maxVertexError = std::numeric_limits<double>::infinity());

/// The same bytes into an open AtomicFile, without committing it (the caller commits: several
/// outputs of a frame are written at once and renamed together). Messages name out.finalPath().
void writeObj(const TriangleMesh& mesh, AtomicFile& out);
void writeObj(const MeshSource& mesh, AtomicFile& out);
void writePly(const TriangleMesh& mesh, AtomicFile& out,
              double maxVertexError = std::numeric_limits<double>::infinity());

}  // namespace aniso
