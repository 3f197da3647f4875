// Wavefront OBJ output. Lines are formatted in parallel, block by block, and written in order,
// so the bytes do not depend on the thread count. Positions are the bytes of std::to_chars
// (io/ShortestFloat: the shortest text that reads back as the same float, or for a mesh with a
// local origin std::to_chars of the double origin + vertex: exact far from the world origin);
// unit normals are written with 5 decimals (error <= 5e-6, under 1e-5 radians: a third of the
// formatting time of a round-trip float); indices with io/DecimalDigits.
#include "io/MeshWriter.h"

#include "io/AtomicFile.h"
#include "io/DecimalDigits.h"
#include "io/MeshSource.h"
#include "io/ShortestFloat.h"
#include "core/Errors.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <future>
#include <limits>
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
    /// The bytes of std::to_chars; writes up to kShortestFloatRoom bytes from end() (a line's 80
    /// bytes and the block's slack of 64 hold them).
    void putFloat(float x) { advance(writeShortestFloat(end(), x)); }
    void putDouble(double x) { advance(std::to_chars(end(), end() + 32, x).ptr); }
    /// x in [-1.5, 1.5] as [-]d.ddddd (rounded to nearest); anything else as putFloat.
    void putUnit(float x) {
        const float a = std::fabs(x);
        if (!(a <= 1.5f)) return putFloat(x);
        const std::uint32_t k = std::uint32_t(double(a) * 1e5 + 0.5);
        if (k == 0) return put('0');
        char* p = end();
        if (x < 0) *p++ = '-';
        p[0] = char('0' + k / 100000);
        p[1] = '.';
        writeZeroPaddedDigits8(p + 2, k % 100000, 5);  // 8 bytes: within the line's room
        advance(p + 7);
    }
    /// " i" (withNormals: " i//i") for an OBJ index i (1 .. 2^32): the digits once, copied.
    /// Writes up to 16 bytes past the line's end (within the block's slack of 64).
    void putFaceCorner(std::uint64_t i, bool withNormals) {
        char* p = end();
        *p++ = ' ';
        const std::size_t n = std::size_t(decimalDigitCount(i));
        writeDecimalDigits(p, i, int(n));
        if (withNormals) {
            char copy[16];
            std::memcpy(copy, p, sizeof copy);
            p[n] = '/', p[n + 1] = '/';
            std::memcpy(p + n + 2, copy, sizeof copy);
            return advance(p + 2 * n + 2);
        }
        advance(p + n);
    }
    char* end() { return mData.get() + mSize; }
    const char* data() const { return mData.get(); }
    std::size_t size() const { return mSize; }

private:
    void advance(const char* newEnd) { mSize = static_cast<std::size_t>(newEnd - mData.get()); }
    std::unique_ptr<char[]> mData;
    std::size_t mSize = 0;
};

/// The OBJ's bytes into its AtomicFile. On a regular file each write also starts its write-back
/// to disk without waiting (AtomicFile::startWriteBack), so that the fsync of AtomicFile::commit
/// finds little left to do: 31 ms -> 3 ms for the 65 MB of the hilbert frame.
class ObjFile {
public:
    explicit ObjFile(AtomicFile& file) : mFile(file) {}

    void write(const char* data, std::size_t n) {
        if (!n) return;
        mFile.write(data, n);  // all of it, or OutputError (disk full, file size limit)
        mFile.startWriteBack(mWritten, n);
        mWritten += n;
    }
    void write(const std::string& text) { write(text.data(), text.size()); }

private:
    AtomicFile& mFile;
    std::size_t mWritten = 0;  ///< bytes written so far
};

/// The blocks lines are formatted into: two batches of up to kBlocksPerBatch, allocated as first
/// needed and kept for the whole file (the vertices, the normals and the faces reuse the pages
/// the first of them touched instead of faulting in fresh ones; violent_splash's run: median
/// page faults 59.1 k -> 54.1 k over 7 runs, from 51 k to 61 k run to run).
struct LineBlocks {
    std::vector<std::unique_ptr<LineBuffer>> batch[2];
};

/// Formats lines [0, count) with `formatLine(buffer, i)` in parallel blocks and writes them in
/// order. Two sets of buffers: batch k + 1 is formatted while a second thread writes batch k.
template <class FormatLine>
void writeLines(ObjFile& file, LineBlocks& blocks, std::size_t count, const FormatLine& formatLine) {
    const std::size_t blockCount = (count + kLinesPerBlock - 1) / kLinesPerBlock;
    for (auto& set : blocks.batch)
        if (set.size() < std::min(kBlocksPerBatch, blockCount)) set.resize(std::min(kBlocksPerBatch, blockCount));
    std::future<void> writer;  // writes the previous batch
    for (std::size_t first = 0, k = 0; first < blockCount; first += kBlocksPerBatch, ++k) {
        const std::size_t batch = std::min(kBlocksPerBatch, blockCount - first);
        auto& set = blocks.batch[k % 2];  // its last writer (batch k - 2) has finished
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

/// Writes the lines of `count` elements in ranges of at most `maxRange` (writeLines each) of
/// [0, count): `get(begin, end)` gives the range, `format(out, element)` a line of each element.
template <class T, class Get, class Format>
void writeRanges(ObjFile& file, LineBlocks& blocks, std::size_t count, std::size_t maxRange, const Get& get,
                 const Format& format) {
    for (std::size_t begin = 0; begin < count;) {
        const std::size_t end = begin + std::min(maxRange, count - begin);
        const T* first = get(begin, end);
        writeLines(file, blocks, end - begin, [&](LineBuffer& out, std::size_t i) { format(out, first[i]); });
        begin = end;
    }
}

void checkTriangles(const std::array<std::uint32_t, 3>* triangles, std::size_t begin, std::size_t end, std::size_t vertices,
                    const std::string& path) {
    for (std::size_t t = begin; t < end; ++t)
        for (std::uint32_t i : triangles[t - begin])
            if (i >= vertices)
                throw std::invalid_argument(path + ": triangle " + std::to_string(t) + " refers to vertex " +
                                            std::to_string(i) + " of " + std::to_string(vertices));
}

/// The checks of a whole mesh before it is written: one normal a vertex (or none), and
/// triangles naming vertices of the mesh (a MeshSource's ranges are checked as they are read).
void checkWholeMesh(const TriangleMesh& mesh, const std::string& path) {
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
        throw std::invalid_argument(path + ": mesh has " + std::to_string(mesh.normals.size()) + " normals for " +
                                    std::to_string(mesh.vertices.size()) + " vertices");
    checkTriangles(mesh.triangles.data(), 0, mesh.triangles.size(), mesh.vertices.size(), path);
}

}  // namespace

void writeObj(const TriangleMesh& mesh, const std::string& path) {
    checkWholeMesh(mesh, path);
    writeObj(TriangleMeshSource(mesh), path);
}

void writeObj(const MeshSource& mesh, const std::string& path) {
    AtomicFile atomic(path);
    writeObj(mesh, atomic);
    atomic.commit();
}

void writeObj(const TriangleMesh& mesh, AtomicFile& atomic) {
    checkWholeMesh(mesh, atomic.finalPath());
    writeObj(TriangleMeshSource(mesh), atomic);
}

void writeObj(const MeshSource& mesh, AtomicFile& atomic) {
    const std::string& path = atomic.finalPath();
    const std::size_t vertices = mesh.vertexCount(), triangles = mesh.triangleCount(), range = mesh.maxRange();
    {
        ObjFile file(atomic);
        LineBlocks blocks;
        const bool withNormals = mesh.hasNormals();
        if (triangles == 0 && vertices == 0) {
            file.write("# vdb_aniso_mesh: empty mesh (0 vertices, 0 triangles)\n");
        } else {
            file.write("# vdb_aniso_mesh: " + std::to_string(vertices) + " vertices, " + std::to_string(triangles) +
                       " triangles\n");
        }
        const auto getVertices = [&](std::size_t b, std::size_t e) { return mesh.vertices(b, e); };
        const Eigen::Vector3d origin = mesh.origin();
        if (origin.isZero())  // the float vertices are world positions: as they always were
            writeRanges<Eigen::Vector3f>(file, blocks, vertices, range, getVertices, [](LineBuffer& out, const Eigen::Vector3f& v) {
                putVector(out, "v ", 2, v, false);
            });
        else
            writeRanges<Eigen::Vector3f>(file, blocks, vertices, range, getVertices, [&](LineBuffer& out, const Eigen::Vector3f& v) {
                putWorldVertex(out, origin, v);
            });
        if (withNormals)
            writeRanges<Eigen::Vector3f>(
                file, blocks, vertices, range, [&](std::size_t b, std::size_t e) { return mesh.normals(b, e); },
                [](LineBuffer& out, const Eigen::Vector3f& n) { putVector(out, "vn ", 3, n, true); });
        using Triangle = std::array<std::uint32_t, 3>;
        writeRanges<Triangle>(
            file, blocks, triangles, range,
            [&](std::size_t b, std::size_t e) {
                const Triangle* t = mesh.triangles(b, e);
                if (range != std::numeric_limits<std::size_t>::max()) checkTriangles(t, b, e, vertices, path);
                return t;
            },
            [&](LineBuffer& out, const Triangle& tri) {
                out.put('f');
                for (std::uint32_t i : tri) out.putFaceCorner(std::uint64_t(i) + 1, withNormals);  // OBJ indices are 1-based
                out.put('\n');
            });
    }
}

}  // namespace aniso
