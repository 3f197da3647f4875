#include "io/MeshSpill.h"

#include "core/Errors.h"
#include "io/AtomicFile.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace aniso {

/// One scratch file: written through its AtomicFile (never committed), read with pread.
struct MeshSpill::Scratch {
    explicit Scratch(const std::string& path) : file(path) {
        readFd = ::open(file.tempPath().c_str(), O_RDONLY | O_CLOEXEC);
        if (readFd < 0) throw OutputError(path + ": cannot open the scratch file to read: " + std::strerror(errno));
    }
    ~Scratch() {
        if (readFd >= 0) ::close(readFd);
    }
    /// Reads `size` bytes at byte `offset` into `out`. Throws OutputError.
    void read(void* out, std::size_t size, std::size_t offset) const {
        char* p = static_cast<char*>(out);
        while (size > 0) {
            const ssize_t n = ::pread(readFd, p, size, off_t(offset));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0)
                throw OutputError(file.finalPath() + ": cannot read the scratch file back: " +
                                  (n < 0 ? std::strerror(errno) : "it is shorter than written"));
            p += n, size -= std::size_t(n), offset += std::size_t(n);
        }
    }
    AtomicFile file;
    int readFd = -1;
};

MeshSpill::MeshSpill(const std::string& besidePath)
    : mVertexFile(std::make_unique<Scratch>(besidePath + ".vertices.spill")),
      mNormalFile(std::make_unique<Scratch>(besidePath + ".normals.spill")),
      mTriangleFile(std::make_unique<Scratch>(besidePath + ".triangles.spill")) {}

MeshSpill::~MeshSpill() = default;

void MeshSpill::append(const TriangleMesh& piece) {
    if (mFinished) throw std::logic_error("MeshSpill::append after finish");
    if (!piece.normals.empty() && piece.normals.size() != piece.vertices.size())
        throw std::invalid_argument(mVertexFile->file.finalPath() + ": a piece with " + std::to_string(piece.normals.size()) +
                                    " normals for " + std::to_string(piece.vertices.size()) + " vertices");
    if (mVertices == 0 && !piece.vertices.empty()) mLowest = mHighest = piece.vertices[0];
    for (const Eigen::Vector3f& v : piece.vertices) mLowest = mLowest.cwiseMin(v), mHighest = mHighest.cwiseMax(v);
    mVertexFile->file.write(piece.vertices.data(), piece.vertices.size() * sizeof(Eigen::Vector3f));
    mNormalFile->file.write(piece.normals.data(), piece.normals.size() * sizeof(Eigen::Vector3f));
    mTriangleFile->file.write(piece.triangles.data(), piece.triangles.size() * sizeof(piece.triangles[0]));
    mVertices += piece.vertices.size();
    mNormals += piece.normals.size();
    mTriangles += piece.triangles.size();
}

void MeshSpill::finish(const Eigen::Vector3d& origin, ToWorld toWorld) {
    if (mNormals != 0 && mNormals != mVertices)
        throw std::invalid_argument(mVertexFile->file.finalPath() + ": " + std::to_string(mNormals) + " normals for " +
                                    std::to_string(mVertices) + " vertices");
    mOrigin = origin;
    mToWorld = std::move(toWorld);
    mFinished = true;
}

namespace {

template <class T>
const T* readRange(const MeshSpill* spill, std::size_t begin, std::size_t end, std::size_t count, std::vector<T>& buffer,
                   const std::function<void(T*, std::size_t, std::size_t)>& readAt) {
    if (!spill->finished()) throw std::logic_error("MeshSpill: read before finish");
    if (begin > end || end > count) throw std::out_of_range("MeshSpill: range past the end");
    buffer.resize(end - begin);
    if (end > begin) readAt(buffer.data(), end - begin, begin * sizeof(T));
    return buffer.data();
}

}  // namespace

const Eigen::Vector3f* MeshSpill::vertices(std::size_t begin, std::size_t end) const {
    const Eigen::Vector3f* v = readRange<Eigen::Vector3f>(this, begin, end, mVertices, mVertexBuffer,
                                                          [&](Eigen::Vector3f* out, std::size_t n, std::size_t at) {
                                                              mVertexFile->read(out, n * sizeof *out, at);
                                                          });
    if (mToWorld && end > begin) mToWorld(mVertexBuffer.data(), end - begin);
    return v;
}

const Eigen::Vector3f* MeshSpill::normals(std::size_t begin, std::size_t end) const {
    return readRange<Eigen::Vector3f>(this, begin, end, mNormals, mNormalBuffer, [&](Eigen::Vector3f* out, std::size_t n, std::size_t at) {
        mNormalFile->read(out, n * sizeof *out, at);
    });
}

const std::array<std::uint32_t, 3>* MeshSpill::triangles(std::size_t begin, std::size_t end) const {
    return readRange<std::array<std::uint32_t, 3>>(this, begin, end, mTriangles, mTriangleBuffer,
                                                   [&](std::array<std::uint32_t, 3>* out, std::size_t n, std::size_t at) {
                                                       mTriangleFile->read(out, n * sizeof *out, at);
                                                   });
}

}  // namespace aniso
