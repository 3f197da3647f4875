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

namespace aniso {

namespace {
// PLY binary_little_endian: this program's host byte order is checked below.
bool hostIsLittleEndian() {
    const std::uint16_t one = 1;
    std::uint8_t first;
    std::memcpy(&first, &one, 1);
    return first == 1;
}

/// Whether x y z need double: the mesh has a local origin and float32 world coordinates, half an
/// ulp at the largest |coordinate| (2^-24 relative), could be off by more than `maxError`.
bool needsDoublePositions(const TriangleMesh& mesh, double maxError) {
    if (mesh.origin.isZero() || mesh.vertices.empty()) return false;  // the float vertices are exact
    double farthest = 0;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) farthest = std::max(farthest, mesh.worldVertex(i).cwiseAbs().maxCoeff());
    return std::ldexp(1.0, std::ilogb(farthest) - 24) > maxError;
}

template <class T>
void append(std::vector<unsigned char>& out, T value) {
    const std::size_t at = out.size();
    out.resize(at + sizeof value);
    std::memcpy(out.data() + at, &value, sizeof value);
}
}  // namespace

void writePly(const TriangleMesh& mesh, const std::string& path, double maxVertexError) {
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

    const std::size_t bytesPerVertex = (doublePositions ? 24 : 12) + (withNormals ? 12 : 0) + (withVelocity ? 12 : 0);
    std::vector<unsigned char> vertexData;
    vertexData.reserve(mesh.vertices.size() * bytesPerVertex);
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Eigen::Vector3d world = mesh.worldVertex(i);
        for (int a = 0; a < 3; ++a) {
            if (doublePositions) append(vertexData, world[a]);
            else append(vertexData, float(world[a]));
        }
        if (withNormals) for (int a = 0; a < 3; ++a) append(vertexData, mesh.normals[i][a]);
        if (withVelocity) for (int a = 0; a < 3; ++a) append(vertexData, mesh.velocities[i][a]);
    }
    std::vector<unsigned char> faceData(mesh.triangles.size() * 13);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        unsigned char* p = faceData.data() + 13 * t;
        p[0] = 3;
        for (int k = 0; k < 3; ++k) {
            if (mesh.triangles[t][k] >= mesh.vertices.size())
                throw OutputError(path + ": triangle " + std::to_string(t) + " names a vertex out of range");
            std::memcpy(p + 1 + 4 * k, &mesh.triangles[t][k], 4);
        }
    }

    ensureParentDirectory(path);
    AtomicFile out(path);
    out.write(header.data(), header.size());  // all of it, or OutputError (disk full, file size limit)
    out.write(vertexData.data(), vertexData.size());
    out.write(faceData.data(), faceData.size());
    out.commit();
}

}  // namespace aniso
