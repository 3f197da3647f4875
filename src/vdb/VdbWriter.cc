#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "vdb/SurfaceGrids.h"
#include "vdb/SurfacePipeline.h"

#include <openvdb/io/File.h>

#include <cstdint>
#include <stdexcept>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace aniso {

namespace _internal {

// A .vdb header is: magic (8 bytes), file version (4), library major (4) and minor (4),
// has-grid-offsets flag (1), then the file's UUID as 36 ASCII characters. OpenVDB draws a
// random UUID on every write; we replace it by one hashed from the rest of the file, so the
// same grids give the same bytes (farm re-runs and thread counts compare byte for byte).
constexpr std::size_t kUuidOffset = 21, kUuidLength = 36;

std::vector<char> readAll(std::istream& in) {
    return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The UUID hashed from the bytes after it (FNV-1a with two seeds, printed as a UUID).
std::string contentUuid(const std::vector<char>& bytes) {
    std::uint64_t h1 = 1469598103934665603ull, h2 = 1099511628211ull * 31u;
    for (std::size_t i = kUuidOffset + kUuidLength; i < bytes.size(); ++i) {
        h1 = (h1 ^ std::uint8_t(bytes[i])) * 1099511628211ull;
        h2 = (h2 ^ std::uint8_t(bytes[i])) * 1099511628211ull + 0x9e3779b97f4a7c15ull;
    }
    char uuid[kUuidLength + 1];
    std::snprintf(uuid, sizeof uuid, "%08x-%04x-%04x-%04x-%012llx", unsigned(h1 >> 32), unsigned((h1 >> 16) & 0xffff),
                  unsigned(h1 & 0xffff), unsigned(h2 >> 48), (unsigned long long)(h2 & 0xffffffffffffull));
    return std::string(uuid, kUuidLength);
}

bool hasUuidLayout(const std::vector<char>& bytes) {
    return bytes.size() >= kUuidOffset + kUuidLength && bytes[kUuidOffset + 8] == '-';
}

void makeUuidDeterministic(const std::string& path) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    if (!f) throw OutputError(path + ": cannot reopen the written .vdb file");
    const std::vector<char> bytes = readAll(f);
    if (!hasUuidLayout(bytes)) return;  // unknown layout: leave it
    const std::string uuid = contentUuid(bytes);
    f.clear();
    f.seekp(std::streamoff(kUuidOffset));
    f.write(uuid.data(), std::streamsize(kUuidLength));
    if (!f) throw OutputError(path + ": cannot finish the .vdb header");
}

}  // namespace _internal

bool vdbMatchesItsUuid(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    const std::vector<char> bytes = _internal::readAll(f);
    return _internal::hasUuidLayout(bytes) &&
           _internal::contentUuid(bytes) == std::string(bytes.data() + _internal::kUuidOffset, _internal::kUuidLength);
}

void writeVdb(const SurfaceResult& result, const std::string& path, bool withDensity) {
    if (result.grids && result.grids->density && !result.grids->surface)
        throw std::logic_error(path + ": writeVdb needs the level set: reconstruct with buildLevelSet");
    openvdb::GridPtrVec grids;
    if (result.grids && result.grids->surface) grids.push_back(result.grids->surface);
    if (withDensity && result.grids && result.grids->density) grids.push_back(result.grids->density);
    if (result.grids && result.grids->velocity) grids.push_back(result.grids->velocity);
    ensureParentDirectory(path);
    AtomicFile out(path);
    try {
        openvdb::io::File file(out.tempPath());
        file.write(grids);
        file.close();
    } catch (const openvdb::Exception& e) {
        throw OutputError(path + ": cannot write: " + e.what());
    }
    _internal::makeUuidDeterministic(out.tempPath());
    out.commit();
}

}  // namespace aniso
