#include "cache/AtomicFile.h"

#include "core/Errors.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace aniso {

namespace {
std::atomic<unsigned> gCounter{0};
}

AtomicFile::AtomicFile(std::string finalPath) : mFinalPath(std::move(finalPath)) {
    const std::filesystem::path p(mFinalPath);
    const std::string name = ".tmp." + p.filename().string() + "." + std::to_string(::getpid()) + "." +
                             std::to_string(gCounter.fetch_add(1));
    mTempPath = (p.parent_path() / name).string();
}

AtomicFile::~AtomicFile() {
    if (!mCommitted) std::remove(mTempPath.c_str());
}

void AtomicFile::commit() {
    const int fd = ::open(mTempPath.c_str(), O_RDONLY);
    if (fd < 0)
        throw OutputError(mFinalPath + ": temporary file " + mTempPath + " is missing: " + std::strerror(errno));
    const int syncResult = ::fsync(fd);
    const int syncErrno = errno;
    ::close(fd);
    if (syncResult != 0) throw OutputError(mFinalPath + ": cannot flush to disk: " + std::strerror(syncErrno));
    if (std::rename(mTempPath.c_str(), mFinalPath.c_str()) != 0)
        throw OutputError(mFinalPath + ": cannot rename the temporary file into place: " + std::strerror(errno));
    mCommitted = true;
}

void ensureParentDirectory(const std::string& path) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw OutputError(path + ": cannot create folder " + parent.string() + ": " + ec.message());
}

}  // namespace aniso
