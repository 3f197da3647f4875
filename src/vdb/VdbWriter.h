// Writing a frame's grids as a .vdb file (OpenVDB's format, as vdb_print, Houdini and renderers
// read it), atomically and byte-identically for the same grids.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace aniso {

class AtomicFile;

struct SurfaceResult;

/// How the grids' voxel buffers are compressed on disk (OpenVDB's io::COMPRESS_* flags; every
/// choice also stores only the active voxels' values where inactive ones are the background).
enum class VdbCompression {
    Blosc,  ///< Blosc LZ4 (fast; OpenVDB >= 3 and Houdini >= 15 read it)
    Zip,    ///< zlib deflate (smaller, slower; every OpenVDB reads it)
    None,   ///< no compression (largest, fastest to write)
};

using VdbMetadataValue = std::variant<std::string, double, std::int64_t>;

struct VdbWriteOptions {
    /// Also write `density`, the colour field as a fog volume in [0, 1] (vdb/DensityFog.h:
    /// clamp(phi / (2 densityIso), 0, 1), 0.5 on the surface), GRID_FOG_VOLUME.
    bool withDensity = false;
    double densityIso = 0.5;  ///< the iso value c of the colour field, in (0, 1): density 0.5 there
    /// Store float values as IEEE half (Houdini's "Save to 16-bit"): relative error <= 2^-11
    /// (a level set of half width 3 voxels keeps its zero within 0.0015 voxel).
    bool halfFloat = false;
    VdbCompression compression = VdbCompression::Blosc;
    /// Metadata put on every grid (vdb_print -m, Houdini's primitive intrinsics): creator,
    /// frame, the resolved settings. Names must not start with "__" (OpenVDB's own).
    std::vector<std::pair<std::string, VdbMetadataValue>> metadata;
};

/// One grid of the file, as other formats (USD's UsdVolOpenVDBAsset) name it.
struct VdbGridInfo {
    std::string name;       ///< "surface", "density", "v"
    std::string valueType;  ///< "float" or "vec3s" (OpenVDB's type names)
    std::string gridClass;  ///< "level set", "fog volume", or "" (none)
};

/// The grids writeVdb(result, path, options) writes, in the file's order.
std::vector<VdbGridInfo> vdbGrids(const SurfaceResult& result, const VdbWriteOptions& options);

/// Writes the grids: `surface` (narrow-band SDF, GRID_LEVEL_SET, negative inside), with
/// options.withDensity `density` (the colour field as a fog volume in [0, 1]), and `v` (Vec3f velocity
/// on the surface's band, world units per second) when the particles had velocities. Written
/// atomically (AtomicFile): a regular file is streamed (a 1 MiB buffer and one grid's leaf
/// buffers in memory, then the file read back for its UUID), a device or FIFO gets the bytes
/// built in memory. The same bytes either way. Throws OutputError.
void writeVdb(const SurfaceResult& result, const std::string& path, const VdbWriteOptions& options);
/// The same bytes into an open AtomicFile, without committing it (the caller commits: several
/// outputs of a frame are written at once and renamed together). Messages name out.finalPath().
void writeVdb(const SurfaceResult& result, AtomicFile& out, const VdbWriteOptions& options);

/// Whether the file is byte for byte a .vdb as writeVdb left it: writeVdb replaces OpenVDB's
/// random UUID in the header by a hash of every byte after it, so any truncation or damage
/// (or a file some other program wrote) is found without parsing, before OpenVDB reads it
/// (OpenVDB 10 aborts on some damaged Blosc blocks).
bool vdbMatchesItsUuid(const std::string& path);

}  // namespace aniso
