// Format detection by content and dispatch to the per-format readers.
#include "formats/ParticleFileReader.h"

#include "cache/H5PartCache.h"
#include "cache/Hdf5Lock.h"
#include "core/Errors.h"
#include "core/FileProblem.h"
#include "formats/BgeoReader.h"
#include "formats/PySphReader.h"
#include "formats/ReaderRegistry.h"
#include "formats/VtkLegacyReader.h"

#include <hdf5.h>
#include <zlib.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>

namespace aniso {
namespace {

constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
/// OpenVDB's OPENVDB_MAGIC (0x56444220, " BDV") written as a little-endian int64 (io/Archive).
constexpr unsigned char kVdbMagic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};

std::string hexBytes(const unsigned char* p, std::size_t n) {
    std::string s;
    char buf[4];
    for (std::size_t i = 0; i < n; ++i) {
        std::snprintf(buf, sizeof buf, "%02x", p[i]);
        s += (i ? " " : "") + std::string(buf);
    }
    return s;
}

/// HDF5 files start with the signature at offset 0, or at 512, 1024, 2048, ... after a user block.
bool hasHdf5Signature(std::ifstream& in, std::uint64_t size) {
    for (std::uint64_t off = 0; off + 8 <= size; off = off ? off * 2 : 512) {
        unsigned char sig[8];
        in.clear();
        in.seekg(static_cast<std::streamoff>(off));
        if (!in.read(reinterpret_cast<char*>(sig), 8)) return false;
        if (std::memcmp(sig, kHdf5Signature, 8) == 0) return true;
    }
    return false;
}

/// H5Part if it has Step#0, PySPH if it has /particles. `why` explains Unknown.
ParticleFormat classifyHdf5(const std::string& path, std::string& why) {
    const Hdf5Lock lock;  // serial HDF5
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors come back as return codes
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) {
        why = "HDF5 signature, but the file cannot be opened by HDF5 (truncated or corrupt)";
        return ParticleFormat::Unknown;
    }
    ParticleFormat format = ParticleFormat::Unknown;
    if (H5Lexists(file, "Step#0", H5P_DEFAULT) > 0) format = ParticleFormat::H5Part;
    else if (H5Lexists(file, "particles", H5P_DEFAULT) > 0) format = ParticleFormat::PySph;
    else why = "HDF5 file with neither a Step#0 group (H5Part) nor /particles (PySPH)";
    H5Fclose(file);
    return format;
}

/// Detection with an explanation for Unknown. Throws InputError for missing file / directory.
ParticleFormat detect(const std::string& path, std::string& why) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (const std::string problem = missingFileProblem(path); !problem.empty()) throw InputError(path + ": " + problem);
    const fs::file_status st = fs::status(path, ec);
    if (ec) throw InputError(path + ": cannot access: " + ec.message());
    if (fs::is_directory(st)) throw InputError(path + ": is a directory, not a particle file");
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw InputError(path + ": cannot read: " + ec.message());
    if (size == 0) throw InputError(path + ": empty file");

    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
    unsigned char head[16] = {0};
    in.read(reinterpret_cast<char*>(head), sizeof head);
    const std::size_t got = static_cast<std::size_t>(in.gcount());

    if (hasHdf5Signature(in, size)) return classifyHdf5(path, why);
    if (got >= 2 && head[0] == 0x1f && head[1] == 0x8b) {
        // gzip: look at the first decompressed bytes.
        gzFile gz = gzopen(path.c_str(), "rb");
        unsigned char inner[4] = {0};
        const int n = gz ? gzread(gz, inner, 4) : -1;
        if (gz) gzclose(gz);
        if (n == 4 && std::memcmp(inner, "Bgeo", 4) == 0) return ParticleFormat::BgeoV5;
        if (n == 4 && std::memcmp(inner, "\x7fNSJ", 4) == 0)
            why = "gzip-compressed new-style (Houdini 12+) binary .bgeo; only classic BGEO V5 "
                  "(.bhclassic) is supported";
        else if (n < 4)
            why = "gzip file that does not decompress (truncated or corrupt)";
        else
            why = "gzip file whose content is not BGEO (first bytes " + hexBytes(inner, 4) + ")";
        return ParticleFormat::Unknown;
    }
    if (got >= 4 && std::memcmp(head, "Bgeo", 4) == 0) return ParticleFormat::BgeoV5;
    if (got >= 4 && std::memcmp(head, "\x7fNSJ", 4) == 0) {
        why = "new-style (Houdini 12+) binary .bgeo; only classic BGEO V5 (.bhclassic) is supported";
        return ParticleFormat::Unknown;
    }
    if (got >= 14 && std::memcmp(head, "# vtk DataFile", 14) == 0) return ParticleFormat::VtkLegacy;
    if (got >= 8 && std::memcmp(head, kVdbMagic, 8) == 0) return ParticleFormat::VdbPoints;
    why = "unknown format (first bytes " + hexBytes(head, std::min<std::size_t>(got, 8)) + ")";
    return ParticleFormat::Unknown;
}

}  // namespace

const char* formatName(ParticleFormat format) {
    switch (format) {
        case ParticleFormat::H5Part: return "H5Part";
        case ParticleFormat::PySph: return "PySPH HDF5";
        case ParticleFormat::BgeoV5: return "BGEO V5";
        case ParticleFormat::VtkLegacy: return "legacy VTK";
        case ParticleFormat::VdbPoints: return "OpenVDB points";
        case ParticleFormat::Unknown: break;
    }
    return "unknown";
}

ParticleFormat detectParticleFormat(const std::string& path) {
    std::string why;
    return detect(path, why);
}

namespace {

/// True when `path` is a readable regular file with the HDF5 signature (no HDF5 call).
bool looksLikeHdf5(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec || size == 0) return false;
    std::ifstream in(path, std::ios::binary);
    return in && hasHdf5Signature(in, size);
}

std::string signalName(int sig) {
    switch (sig) {
        case SIGSEGV: return "SIGSEGV";
        case SIGBUS: return "SIGBUS";
        case SIGABRT: return "SIGABRT";
        case SIGFPE: return "SIGFPE";
        case SIGILL: return "SIGILL";
        case SIGKILL: return "SIGKILL";
        default: return "signal " + std::to_string(sig);
    }
}

}  // namespace

void readHdf5InChildFirst(const std::string& path, const std::function<void()>& read, double timeoutSeconds) {
    if (inIsolatedChild() || !looksLikeHdf5(path)) return;
    const IsolatedResult r = runIsolated(read, timeoutSeconds);
    if (r.outcome == IsolatedOutcome::Crashed)
        throw InputError(path + ": corrupt HDF5 file: the HDF5 library crashed reading it (" +
                         (r.signal ? signalName(r.signal) : "exit code " + std::to_string(r.exitCode)) +
                         " in the checking child process)");
    if (r.outcome == IsolatedOutcome::TimedOut)
        throw InputError(path + ": corrupt HDF5 file? reading it took more than " + std::to_string(int(timeoutSeconds)) +
                         " s in the checking child process");
    // Ok, Threw (the read in this process throws the same InputError) or Unavailable.
}

ParticleFrame readParticleFile(const std::string& path, const ReadOptions& options) {
    if (options.isolateHdf5) {
        ReadOptions inner = options;
        inner.isolateHdf5 = false;
        readHdf5InChildFirst(path, [&] { (void)readParticleFile(path, inner); }, options.isolationTimeout);
    }
    std::string why;
    switch (detect(path, why)) {
        case ParticleFormat::H5Part:
            return options.frame == ParticleFrame::kNoFrame ? readH5PartStep(path, 0)
                                                            : readH5PartFrame(path, options.frame);
        case ParticleFormat::PySph: return readPySph(path, options.pysphArray);
        case ParticleFormat::BgeoV5: return readBgeo(path);
        case ParticleFormat::VtkLegacy: return readVtkLegacy(path);
        case ParticleFormat::VdbPoints:
            if (const ParticleReaderFunction reader = registeredParticleReader(ParticleFormat::VdbPoints))
                return reader(path, options);
            throw InputError(path + ": OpenVDB file, but this program has no OpenVDB points reader "
                                    "(it links no OpenVDB)");
        case ParticleFormat::Unknown: break;
    }
    throw InputError(path + ": " + why);
}

}  // namespace aniso
