// Wavefront OBJ output. Lines are formatted in parallel, block by block, and written in order,
// so the bytes do not depend on the thread count. Positions use std::to_chars (shortest text
// that reads back as the same float, or for a mesh with a local origin as the same double
// origin + vertex: exact far from the world origin); unit normals are written with 5 decimals (error <= 5e-6,
// under 1e-5 radians: a third of the formatting time of a round-trip float).
#include "io/MeshWriter.h"

#include "io/AtomicFile.h"
#include "core/Errors.h"

#include <tbb/parallel_for.h>

#include <fcntl.h>  // sync_file_range (Linux)

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace aniso {

namespace {

constexpr std::size_t kLinesPerBlock = 1 << 15;  // lines formatted by one task
constexpr std::size_t kBlocksPerBatch = 8;       // blocks per batch; two batches in memory: ~42 MB
/// Longest line: "f a//a b//b c//c\n" with 10-digit indices is 71 bytes; "vn x y z\n" with
/// 15-character floats ("-1.17549435e-38") is 51; "v x y z\n" with 24-character doubles 77.
constexpr std::size_t kMaxLine = 80;

/// Appends to a preallocated block (not zero-filled); each line needs at most kMaxLine bytes.
class LineBuffer {
public:
    explicit LineBuffer(std::size_t lines) : mData(new char[lines * kMaxLine + 64]) {}
    void clear() { mSize = 0; }
    void put(const char* text, std::size_t n) {
        std::memcpy(mData.get() + mSize, text, n);
        mSize += n;
    }
    void put(char c) { mData[mSize++] = c; }
    void putFloat(float x) { advance(std::to_chars(end(), end() + 32, x).ptr); }
    void putDouble(double x) { advance(std::to_chars(end(), end() + 32, x).ptr); }
    /// x in [-1.5, 1.5] as [-]d.ddddd (rounded to nearest); anything else as putFloat.
    void putUnit(float x) {
        const float a = std::fabs(x);
        if (!(a <= 1.5f)) return putFloat(x);
        const std::uint32_t k = std::uint32_t(double(a) * 1e5 + 0.5);
        if (k == 0) return put('0');
        char* p = end();
        if (x < 0) *p++ = '-';
        *p++ = char('0' + k / 100000);
        *p++ = '.';
        for (std::uint32_t d = 10000, r = k % 100000; d > 0; d /= 10) *p++ = char('0' + (r / d) % 10);
        advance(p);
    }
    void putIndex(std::uint64_t i) { advance(std::to_chars(end(), end() + 24, i).ptr); }
    char* end() { return mData.get() + mSize; }
    const char* data() const { return mData.get(); }
    std::size_t size() const { return mSize; }

private:
    void advance(const char* newEnd) { mSize = static_cast<std::size_t>(newEnd - mData.get()); }
    std::unique_ptr<char[]> mData;
    std::size_t mSize = 0;
};

/// The OBJ's bytes into its AtomicFile. On a regular file each write also starts its write-back
/// to disk without waiting (Linux sync_file_range), so that the fsync of AtomicFile::commit
/// finds little left to do: 31 ms -> 3 ms for the 65 MB of the hilbert frame.
class ObjFile {
public:
    explicit ObjFile(AtomicFile& file) : mFile(file) {}

    void write(const char* data, std::size_t n) {
        if (!n) return;
        mFile.write(data, n);  // all of it, or OutputError (disk full, file size limit)
#if defined(__linux__)
        if (!mFile.direct())
            ::sync_file_range(mFile.fd(), off64_t(mWritten), off64_t(n), SYNC_FILE_RANGE_WRITE);  // a hint only
#endif
        mWritten += n;
    }
    void write(const std::string& text) { write(text.data(), text.size()); }

private:
    AtomicFile& mFile;
    std::size_t mWritten = 0;  ///< bytes written so far
};

/// Formats lines [0, count) with `formatLine(buffer, i)` in parallel blocks and writes them in
/// order. Two sets of buffers: batch k + 1 is formatted while a second thread writes batch k.
template <class FormatLine>
void writeLines(ObjFile& file, std::size_t count, const FormatLine& formatLine) {
    const std::size_t blocks = (count + kLinesPerBlock - 1) / kLinesPerBlock;
    std::vector<std::unique_ptr<LineBuffer>> buffers[2];
    for (auto& set : buffers) set.resize(std::min(kBlocksPerBatch, blocks));
    std::future<void> writer;  // writes the previous batch
    for (std::size_t first = 0, k = 0; first < blocks; first += kBlocksPerBatch, ++k) {
        const std::size_t batch = std::min(kBlocksPerBatch, blocks - first);
        auto& set = buffers[k % 2];  // its last writer (batch k - 2) has finished
        tbb::parallel_for(std::size_t(0), batch, [&](std::size_t b) {
            const std::size_t begin = (first + b) * kLinesPerBlock;
            const std::size_t end = std::min(count, begin + kLinesPerBlock);
            if (!set[b]) set[b] = std::make_unique<LineBuffer>(kLinesPerBlock);
            set[b]->clear();
            for (std::size_t i = begin; i < end; ++i) formatLine(*set[b], i);
        });
        if (writer.valid()) writer.get();  // in order; rethrows an OutputError
        writer = std::async(std::launch::async, [&file, &set, batch] {
            for (std::size_t b = 0; b < batch; ++b) file.write(set[b]->data(), set[b]->size());
        });
    }
    if (writer.valid()) writer.get();
}

/// "prefix x y z": positions as round-trip floats, unit normals with 5 decimals (putUnit).
void putVector(LineBuffer& out, const char* prefix, std::size_t prefixLength, const Eigen::Vector3f& v, bool unit) {
    out.put(prefix, prefixLength);
    for (int k = 0; k < 3; ++k) {
        if (k) out.put(' ');
        if (unit) out.putUnit(v[k]);
        else out.putFloat(v[k]);
    }
    out.put('\n');
}

/// "v x y z": origin + v as round-trip doubles.
void putWorldVertex(LineBuffer& out, const Eigen::Vector3d& origin, const Eigen::Vector3f& v) {
    out.put("v ", 2);
    for (int k = 0; k < 3; ++k) {
        if (k) out.put(' ');
        out.putDouble(origin[k] + double(v[k]));
    }
    out.put('\n');
}

void checkMesh(const TriangleMesh& mesh, const std::string& path) {
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
        throw std::invalid_argument(path + ": mesh has " + std::to_string(mesh.normals.size()) + " normals for " +
                                    std::to_string(mesh.vertices.size()) + " vertices");
    const std::size_t n = mesh.vertices.size();
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        for (std::uint32_t i : mesh.triangles[t])
            if (i >= n)
                throw std::invalid_argument(path + ": triangle " + std::to_string(t) + " refers to vertex " +
                                            std::to_string(i) + " of " + std::to_string(n));
}

}  // namespace

void writeObj(const TriangleMesh& mesh, const std::string& path) {
    checkMesh(mesh, path);
    AtomicFile atomic(path);
    writeObj(mesh, atomic);
    atomic.commit();
}

void writeObj(const TriangleMesh& mesh, AtomicFile& atomic) {
    checkMesh(mesh, atomic.finalPath());
    {
        ObjFile file(atomic);
        const bool withNormals = !mesh.normals.empty();
        if (mesh.triangles.empty() && mesh.vertices.empty()) {
            file.write("# vdb_aniso_mesh: empty mesh (0 vertices, 0 triangles)\n");
        } else {
            file.write("# vdb_aniso_mesh: " + std::to_string(mesh.vertices.size()) + " vertices, " +
                       std::to_string(mesh.triangles.size()) + " triangles\n");
        }
        if (mesh.origin.isZero())  // the float vertices are world positions: as they always were
            writeLines(file, mesh.vertices.size(),
                       [&](LineBuffer& out, std::size_t i) { putVector(out, "v ", 2, mesh.vertices[i], false); });
        else
            writeLines(file, mesh.vertices.size(),
                       [&](LineBuffer& out, std::size_t i) { putWorldVertex(out, mesh.origin, mesh.vertices[i]); });
        if (withNormals)
            writeLines(file, mesh.normals.size(),
                       [&](LineBuffer& out, std::size_t i) { putVector(out, "vn ", 3, mesh.normals[i], true); });
        writeLines(file, mesh.triangles.size(), [&](LineBuffer& out, std::size_t t) {
            out.put('f');
            for (std::uint32_t i : mesh.triangles[t]) {
                out.put(' ');
                char* index = out.end();
                out.putIndex(std::uint64_t(i) + 1);  // OBJ indices are 1-based
                if (withNormals) {
                    const std::size_t digits = static_cast<std::size_t>(out.end() - index);
                    out.put("//", 2);
                    out.put(index, digits);
                }
            }
            out.put('\n');
        });
    }
}

}  // namespace aniso
