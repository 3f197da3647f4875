#include "io/AtomicFile.h"
#include "core/Errors.h"
#include "io/MeshWriter.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

namespace aniso {

namespace {
// PLY binary_little_endian: this program's host byte order is checked below.
bool hostIsLittleEndian() {
    const std::uint16_t one = 1;
    std::uint8_t first;
    std::memcpy(&first, &one, 1);
    return first == 1;
}

constexpr std::size_t kChunk = 1 << 16;  // vertices or faces formatted and written at a time (~2 MB)

/// Whether x y z need double: the mesh has a local origin and float32 world coordinates, half an
/// ulp at the largest |coordinate| (2^-24 relative), could be off by more than `maxError`.
bool needsDoublePositions(const TriangleMesh& mesh, double maxError) {
    if (mesh.origin.isZero() || mesh.vertices.empty()) return false;  // the float vertices are exact
    const double farthest = tbb::parallel_reduce(  // a maximum: the same for any split
        tbb::blocked_range<std::size_t>(0, mesh.vertices.size(), kChunk), 0.0,
        [&](const tbb::blocked_range<std::size_t>& r, double m) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) m = std::max(m, mesh.worldVertex(i).cwiseAbs().maxCoeff());
            return m;
        },
        [](double a, double b) { return std::max(a, b); });
    return std::ldexp(1.0, std::ilogb(farthest) - 24) > maxError;
}

/// Writes records [0, count) of `bytes` bytes each, record i filled by fill(i, pointer), in
/// chunks of kChunk records formatted in parallel into one buffer at fixed offsets: the bytes
/// do not depend on the thread count.
template <class Fill>
void writeRecords(AtomicFile& out, std::size_t count, std::size_t bytes, const Fill& fill) {
    std::vector<unsigned char> buffer(std::min(count, kChunk) * bytes);
    for (std::size_t first = 0; first < count; first += kChunk) {
        const std::size_t n = std::min(kChunk, count - first);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) fill(first + i, buffer.data() + i * bytes);
        });
        out.write(buffer.data(), n * bytes);  // all of it, or OutputError (disk full, file size limit)
    }
}

/// The first triangle (in order) naming a vertex >= its vertex count, or SIZE_MAX.
std::size_t firstBadTriangle(const TriangleMesh& mesh) {
    const std::size_t nv = mesh.vertices.size();
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), kChunk), std::size_t(SIZE_MAX),
        [&](const tbb::blocked_range<std::size_t>& r, std::size_t bad) {
            for (std::size_t t = r.begin(); t != r.end() && t < bad; ++t)
                for (const std::uint32_t v : mesh.triangles[t])
                    if (v >= nv) return std::min(bad, t);
            return bad;
        },
        [](std::size_t a, std::size_t b) { return std::min(a, b); });
}
}  // namespace

void writePly(const TriangleMesh& mesh, const std::string& path, double maxVertexError) {
    ensureParentDirectory(path);
    AtomicFile out(path);
    writePly(mesh, out, maxVertexError);
    out.commit();
}

void writePly(const TriangleMesh& mesh, AtomicFile& out, double maxVertexError) {
    const std::string& path = out.finalPath();
    if (!hostIsLittleEndian()) throw OutputError(path + ": PLY output needs a little-endian host");
    const bool withNormals = mesh.normals.size() == mesh.vertices.size();
    const bool withVelocity = mesh.velocities.size() == mesh.vertices.size() && !mesh.vertices.empty();
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment vdb_aniso_mesh: world units, velocity in units/s\n";
    header += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
    const bool doublePositions = needsDoublePositions(mesh, maxVertexError);
    header += doublePositions ? "property double x\nproperty double y\nproperty double z\n"
                              : "property float x\nproperty float y\nproperty float z\n";
    if (withNormals) header += "property float nx\nproperty float ny\nproperty float nz\n";
    if (withVelocity) header += "property float vx\nproperty float vy\nproperty float vz\n";
    header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
    header += "property list uchar uint vertex_indices\nend_header\n";

    const std::size_t bad = firstBadTriangle(mesh);
    if (bad != SIZE_MAX) throw OutputError(path + ": triangle " + std::to_string(bad) + " names a vertex out of range");

    const std::size_t positionBytes = doublePositions ? 24 : 12;
    const std::size_t bytesPerVertex = positionBytes + (withNormals ? 12 : 0) + (withVelocity ? 12 : 0);
    out.write(header.data(), header.size());  // all of it, or OutputError (disk full, file size limit)
    writeRecords(out, mesh.vertices.size(), bytesPerVertex, [&](std::size_t i, unsigned char* p) {
        const Eigen::Vector3d world = mesh.worldVertex(i);
        if (doublePositions) {
            std::memcpy(p, world.data(), 24);
        } else {
            const float x[3] = {float(world[0]), float(world[1]), float(world[2])};
            std::memcpy(p, x, 12);
        }
        p += positionBytes;
        if (withNormals) std::memcpy(p, mesh.normals[i].data(), 12), p += 12;
        if (withVelocity) std::memcpy(p, mesh.velocities[i].data(), 12);
    });
    writeRecords(out, mesh.triangles.size(), 13, [&](std::size_t t, unsigned char* p) {
        p[0] = 3;
        std::memcpy(p + 1, mesh.triangles[t].data(), 12);
    });
}

}  // namespace aniso
