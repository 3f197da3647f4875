#include "io/AtomicFile.h"
#include "io/AtomicFileBuffer.h"
#include "core/Errors.h"
#include "vdb/DensityFog.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"
#include "vdb/ParallelBuffersGrid.h"
#include "vdb/SinglePassArchive.h"
#include "vdb/VdbWriter.h"

#include <openvdb/io/File.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace aniso {

namespace _internal {

// A .vdb header is: magic (8 bytes), file version (4), library major (4) and minor (4),
// has-grid-offsets flag (1), then the file's UUID as 36 ASCII characters. OpenVDB draws a
// random UUID on every write; we replace it by one hashed from the rest of the file, so the
// same grids give the same bytes (farm re-runs and thread counts compare byte for byte).
constexpr std::size_t kUuidOffset = 21, kUuidLength = 36;

constexpr std::uint64_t kPrime = 1099511628211ull;
constexpr std::size_t kBlock = std::size_t(1) << 20;

/// One block's two FNV-1a lanes over 64-bit little-endian words (the tail bytewise).
void hashBlock(const char* data, std::size_t size, std::uint64_t& h1, std::uint64_t& h2) {
    h1 = 1469598103934665603ull, h2 = kPrime * 31u;
    std::size_t i = 0;
    for (; i + 8 <= size; i += 8) {
        std::uint64_t word;
        std::memcpy(&word, data + i, 8);
        h1 = (h1 ^ word) * kPrime;
        h2 = (h2 ^ word) * kPrime + 0x9e3779b97f4a7c15ull;
    }
    for (; i < size; ++i) {
        h1 = (h1 ^ std::uint8_t(data[i])) * kPrime;
        h2 = (h2 ^ std::uint8_t(data[i])) * kPrime + 0x9e3779b97f4a7c15ull;
    }
}

/// The blocks' hashes (two a block, in order) of `hashedBytes` bytes, combined and printed as a UUID.
std::string uuidOfBlockHashes(const std::vector<std::uint64_t>& hashes, std::size_t hashedBytes) {
    std::uint64_t h1 = 1469598103934665603ull ^ hashedBytes, h2 = kPrime * 31u;
    for (std::size_t b = 0; 2 * b < hashes.size(); ++b) {
        h1 = (h1 ^ hashes[2 * b]) * kPrime;
        h2 = (h2 ^ hashes[2 * b + 1]) * kPrime + 0x9e3779b97f4a7c15ull;
    }
    char uuid[kUuidLength + 1];
    std::snprintf(uuid, sizeof uuid, "%08x-%04x-%04x-%04x-%012llx", unsigned(h1 >> 32), unsigned((h1 >> 16) & 0xffff),
                  unsigned(h1 & 0xffff), unsigned(h2 >> 48), (unsigned long long)(h2 & 0xffffffffffffull));
    return std::string(uuid, kUuidLength);
}

/// The UUID hashed from the bytes after it: FNV-1a over 64-bit little-endian words in two
/// lanes, per 1 MiB block in parallel, then over the blocks' hashes in order (the same value
/// for any thread count), printed as a UUID.
std::string contentUuid(const std::vector<char>& bytes) {
    const std::size_t begin = std::min(bytes.size(), kUuidOffset + kUuidLength);
    const std::size_t blocks = (bytes.size() - begin + kBlock - 1) / kBlock;
    std::vector<std::uint64_t> hashes(2 * blocks);
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
        const std::size_t from = begin + b * kBlock, to = std::min(bytes.size(), from + kBlock);
        hashBlock(bytes.data() + from, to - from, hashes[2 * b], hashes[2 * b + 1]);
    });
    return uuidOfBlockHashes(hashes, bytes.size() - begin);
}

bool hasUuidLayout(const std::vector<char>& bytes) {
    return bytes.size() >= kUuidOffset + kUuidLength && bytes[kUuidOffset + 8] == '-';
}

/// contentUuid of the first `size` bytes of the file at `path`, read back 16 blocks at a time
/// (the same value as contentUuid of its bytes in memory); none when the file has no UUID
/// where OpenVDB's header puts it.
std::optional<std::string> fileContentUuid(const std::string& path, std::size_t size) {
    std::vector<char> header(kUuidOffset + kUuidLength);
    if (size < header.size()) return std::nullopt;
    std::ifstream in(path, std::ios::binary);
    if (!in.read(header.data(), std::streamsize(header.size()))) throw std::runtime_error("cannot read the file back");
    if (!hasUuidLayout(header)) return std::nullopt;
    const std::size_t begin = header.size(), blocks = (size - begin + kBlock - 1) / kBlock;
    constexpr std::size_t kBlocksPerRead = 16;
    std::vector<char> chunk(std::min(kBlocksPerRead * kBlock, size - begin));  // no more than the file
    std::vector<std::uint64_t> hashes(2 * blocks);
    for (std::size_t first = 0; first < blocks; first += kBlocksPerRead) {
        const std::size_t from = begin + first * kBlock, to = std::min(size, from + kBlocksPerRead * kBlock);
        if (!in.read(chunk.data(), std::streamsize(to - from)))
            throw std::runtime_error("cannot read the file back to hash it");
        const std::size_t count = std::min(kBlocksPerRead, blocks - first);
        tbb::parallel_for(std::size_t(0), count, [&](std::size_t k) {
            const std::size_t a = k * kBlock, b = std::min(to - from, a + kBlock);
            hashBlock(chunk.data() + a, b - a, hashes[2 * (first + k)], hashes[2 * (first + k) + 1]);
        });
    }
    return uuidOfBlockHashes(hashes, size - begin);
}


std::uint32_t compressionFlags(VdbCompression c) {
    switch (c) {
        case VdbCompression::Blosc: return openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
        case VdbCompression::Zip: return openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
        case VdbCompression::None: return openvdb::io::COMPRESS_ACTIVE_MASK;
    }
    return openvdb::io::COMPRESS_ACTIVE_MASK;
}

void insertMetadata(openvdb::MetaMap& map, const std::string& name, const VdbMetadataValue& value) {
    if (const auto* text = std::get_if<std::string>(&value)) map.insertMeta(name, openvdb::StringMetadata(*text));
    else if (const auto* number = std::get_if<double>(&value)) map.insertMeta(name, openvdb::DoubleMetadata(*number));
    else map.insertMeta(name, openvdb::Int64Metadata(std::get<std::int64_t>(value)));
}

openvdb::MetaMap fileMetadata(const VdbWriteOptions& o) {
    openvdb::MetaMap fileMeta;
    for (const auto& [name, value] : o.metadata)
        if (name == "creator") insertMetadata(fileMeta, name, value);  // the file's too (vdb_print -m)
    return fileMeta;
}

/// The .vdb file of `grids` with the options' compression and file metadata, into `os`
/// (seekable), its UUID still OpenVDB's random one: io::File::write's own call (Archive::write on
/// a seekable stream, File.cc), with each leaf buffer compressed once (vdb/SinglePassArchive.h).
void writeArchive(std::ostream& os, const openvdb::GridPtrVec& grids, const VdbWriteOptions& o) {
    SinglePassArchive writer;
    writer.setCompression(compressionFlags(o.compression));
    writer.writeTo(os, grids, fileMetadata(o));
}

/// The bytes of a .vdb file holding `grids`, its UUID the hash of the rest.
std::vector<char> vdbBytes(const openvdb::GridPtrVec& grids, const VdbWriteOptions& o) {
    ByteBuffer buffer;
    std::ostream os(&buffer);
    writeArchive(os, grids, o);
    if (!os) throw std::runtime_error("writing the grids into memory failed");
    std::vector<char>& bytes = buffer.bytes();
    if (hasUuidLayout(bytes)) {
        const std::string uuid = contentUuid(bytes);
        std::memcpy(bytes.data() + kUuidOffset, uuid.data(), kUuidLength);
    }
    return std::move(bytes);
}

/// vdbBytes' bytes streamed into `out` (seekable, from byte 0) through a 1 MiB buffer instead of
/// held whole, then its UUID computed from the file read back and written in place.
void streamVdb(const openvdb::GridPtrVec& grids, const VdbWriteOptions& o, AtomicFile& out) {
    AtomicFileBuffer buffer(out);
    std::ostream os(&buffer);
    try {
        writeArchive(os, grids, o);
    } catch (...) {
        buffer.finish();  // the file's own error (disk full), when that was the cause
        throw;
    }
    buffer.finish();
    if (!os) throw std::runtime_error("writing the grids failed");
    if (const std::optional<std::string> uuid = fileContentUuid(out.tempPath(), buffer.size()))
        out.writeAt(kUuidOffset, uuid->data(), kUuidLength);
}

}  // namespace _internal

bool vdbMatchesItsUuid(const std::string& path) {
    // The file read back in blocks, as a streamed .vdb is hashed (not held whole).
    std::error_code error;
    const std::uintmax_t size = std::filesystem::file_size(path, error);
    std::ifstream f(path, std::ios::binary);
    std::string stored(_internal::kUuidLength, '\0');
    if (error || !f.seekg(std::streamoff(_internal::kUuidOffset)) || !f.read(stored.data(), std::streamsize(stored.size())))
        return false;
    try {
        const std::optional<std::string> uuid = _internal::fileContentUuid(path, std::size_t(size));
        return uuid && *uuid == stored;
    } catch (const std::runtime_error&) {  // unreadable: not a file of ours
        return false;
    }
}

namespace _internal {

/// The grids of the file, in vdbGrids' order: surface, density (the fog mapping, withDensity), v.
openvdb::GridPtrVec gridsToWrite(const SurfaceResult& result, const VdbWriteOptions& options) {
    openvdb::GridPtrVec grids;
    if (!result.grids) return grids;
    if (result.grids->surface) grids.push_back(result.grids->surface);
    if (options.withDensity && result.grids->density)
        grids.push_back(densityFog(*result.grids->density, options.densityIso));
    if (result.grids->velocity) grids.push_back(result.grids->velocity);
    return grids;
}

}  // namespace _internal

std::vector<VdbGridInfo> vdbGrids(const SurfaceResult& result, const VdbWriteOptions& options) {
    std::vector<VdbGridInfo> out;
    if (!result.grids) return out;
    if (result.grids->surface) out.push_back({"surface", "float", "level set"});
    if (options.withDensity && result.grids->density) out.push_back({"density", "float", "fog volume"});
    if (result.grids->velocity) out.push_back({"v", "vec3s", ""});
    return out;
}

void writeVdb(const SurfaceResult& result, const std::string& path, const VdbWriteOptions& options) {
    ensureParentDirectory(path);
    AtomicFile out(path);
    writeVdb(result, out, options);
    out.commit();
}

void writeVdb(const SurfaceResult& result, AtomicFile& out, const VdbWriteOptions& options) {
    const std::string& path = out.finalPath();
    if (result.grids && result.grids->density && !result.grids->surface)
        throw std::logic_error(path + ": writeVdb needs the level set: reconstruct with buildLevelSet");
    for (const auto& entry : options.metadata)
        if (entry.first.rfind("__", 0) == 0 || entry.first.empty())
            throw std::invalid_argument(path + ": metadata name '" + entry.first + "' is reserved by OpenVDB");
    // Shallow copies (the trees shared): the metadata and the half-float flag are the file's,
    // not the caller's grids'.
    openvdb::GridPtrVec grids;
    auto add = [&](const auto& grid) {
        using GridT = typename std::decay_t<decltype(*grid)>;
        auto copy = std::make_shared<_internal::ParallelBuffersGrid<GridT>>(*grid);
        for (const auto& [name, value] : options.metadata) _internal::insertMetadata(*copy, name, value);
        copy->setSaveFloatAsHalf(options.halfFloat);
        grids.push_back(copy);
    };
    for (const openvdb::GridBase::Ptr& grid : _internal::gridsToWrite(result, options)) {
        if (const auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) add(f);
        else add(openvdb::gridPtrCast<openvdb::Vec3SGrid>(grid));
    }
    if (!out.direct()) {  // a regular file: streamed, not held (its bytes would add to the frame's peak)
        try {
            _internal::streamVdb(grids, options, out);
        } catch (const OutputError&) {
            throw;
        } catch (const std::exception& e) {  // openvdb::Exception, a failed read back
            throw OutputError(path + ": cannot write: " + e.what());
        }
        return;
    }
    std::vector<char> bytes;
    try {
        bytes = _internal::vdbBytes(grids, options);
    } catch (const openvdb::Exception& e) {
        throw OutputError(path + ": cannot write: " + e.what());
    }
    out.write(bytes.data(), bytes.size());  // all of it, or OutputError (disk full, file size limit)
}

}  // namespace aniso
