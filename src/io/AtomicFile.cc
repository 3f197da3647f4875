#include "io/AtomicFile.h"

#include "core/Errors.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace aniso {

namespace {

namespace fs = std::filesystem;

std::string errorText(int error) { return std::strerror(error); }

/// The descriptors of this process under /dev and /proc: written in place and appended to,
/// since a rename would leave the stream that the shell opened pointing at an unlinked file.
bool isProcessDescriptorPath(const std::string& path) {
    for (const char* prefix : {"/dev/stdout", "/dev/stderr", "/dev/fd/", "/proc/"})
        if (path.rfind(prefix, 0) == 0) return true;
    return false;
}

/// `path` with every symbolic link of its last component followed (up to 40, as the kernel).
/// A dangling link resolves to the path it names, which is then created.
std::string resolveLinks(const std::string& path) {
    std::string p = path;
    for (int hops = 0; hops < 40; ++hops) {
        struct stat st;
        if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
        std::vector<char> buffer(PATH_MAX + 1);
        const ssize_t n = ::readlink(p.c_str(), buffer.data(), buffer.size() - 1);
        if (n < 0) throw OutputError(path + ": cannot read the symbolic link " + p + ": " + errorText(errno));
        const fs::path target(std::string(buffer.data(), std::size_t(n)));
        p = target.is_absolute() ? target.string() : (fs::path(p).parent_path() / target).string();
    }
    throw OutputError(path + ": cannot write: too many levels of symbolic links (a loop?)");
}

/// Letters, digits and '-' only, so that the fields of a temporary name split at '.'.
std::string hostField() {
    char name[256] = {0};
    if (::gethostname(name, sizeof name - 1) != 0 || !name[0]) return "host";
    std::string out;
    for (const char* c = name; *c && out.size() < 64; ++c)
        out += (std::isalnum(static_cast<unsigned char>(*c)) || *c == '-') ? *c : '-';
    return out;
}

/// The inode of this process's PID namespace ("pid:[4026531836]" -> "4026531836"), or "0".
std::string pidNamespaceField() {
    char link[64] = {0};
    const ssize_t n = ::readlink("/proc/self/ns/pid", link, sizeof link - 1);
    std::string digits;
    for (ssize_t i = 0; i < n; ++i)
        if (link[i] >= '0' && link[i] <= '9') digits += link[i];
    return digits.empty() ? "0" : digits;
}

std::string randomField() {
    unsigned char bytes[8];
    if (::getrandom(bytes, sizeof bytes, 0) != ssize_t(sizeof bytes)) {
        std::random_device device;
        for (unsigned char& b : bytes) b = static_cast<unsigned char>(device());
    }
    char hex[17];
    for (int i = 0; i < 8; ++i) std::snprintf(hex + 2 * i, 3, "%02x", bytes[i]);
    return std::string(hex, 16);
}

constexpr const char* kTempMarker = ".tmp.";

/// `.<name>.tmp.<host>.<pid namespace>.<pid>.<random>`; the name is cut to keep within NAME_MAX.
std::string temporaryName(const std::string& finalName) {
    return "." + finalName.substr(0, 96) + kTempMarker + hostField() + "." + pidNamespaceField() + "." +
           std::to_string(::getpid()) + "." + randomField();
}

/// The fields of a temporary name after its last ".tmp.": host, namespace, pid, random.
bool parseTemporaryName(const std::string& name, std::string& host, std::string& ns, long& pid) {
    if (name.empty() || name[0] != '.') return false;
    const std::size_t marker = name.rfind(kTempMarker);
    if (marker == std::string::npos) return false;
    std::vector<std::string> fields(1);
    for (char c : name.substr(marker + std::strlen(kTempMarker))) {
        if (c == '.') fields.emplace_back();
        else fields.back() += c;
    }
    if (fields.size() != 4 || fields[0].empty() || fields[1].empty() || fields[2].empty() || fields[3].size() != 16)
        return false;
    for (const std::string* digits : {&fields[1], &fields[2]})
        for (char c : *digits)
            if (c < '0' || c > '9') return false;
    for (char c : fields[3])
        if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
    host = fields[0];
    ns = fields[1];
    pid = std::strtol(fields[2].c_str(), nullptr, 10);
    return pid > 0;
}

/// Whether an existing target (stat `st`, following links) is written in place.
bool inPlace(const std::string& path, const struct stat& st) {
    return !S_ISDIR(st.st_mode) && !S_ISSOCK(st.st_mode) && (!S_ISREG(st.st_mode) || isProcessDescriptorPath(path));
}

}  // namespace

bool isWrittenInPlace(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0 && inPlace(path, st);
}

AtomicFile::AtomicFile(std::string finalPath) : mFinalPath(std::move(finalPath)) {
    if (mFinalPath.empty()) throw OutputError("an output path is empty");
    struct stat st;
    const bool exists = ::stat(mFinalPath.c_str(), &st) == 0;  // follows links
    if (!exists && errno == ELOOP)
        throw OutputError(mFinalPath + ": cannot write: too many levels of symbolic links (a loop?)");
    if (exists && S_ISDIR(st.st_mode)) throw OutputError(mFinalPath + ": cannot write: is a folder");
    if (exists && S_ISSOCK(st.st_mode)) throw OutputError(mFinalPath + ": cannot write: is a socket");
    if (exists && inPlace(mFinalPath, st)) {
        mDirect = true;
        mTargetPath = mTempPath = mFinalPath;
        const int appendFlag = S_ISREG(st.st_mode) ? O_APPEND : 0;  // a redirected stream: after what it holds
        mFd = ::open(mFinalPath.c_str(), O_WRONLY | O_CLOEXEC | appendFlag);
        if (mFd < 0) throw OutputError(mFinalPath + ": cannot open for writing: " + errorText(errno));
        return;
    }
    mTargetPath = resolveLinks(mFinalPath);
    const fs::path target(mTargetPath);
    const fs::path folder = target.parent_path();
    for (int attempt = 0; attempt < 16 && mFd < 0; ++attempt) {
        mTempPath = (folder / temporaryName(target.filename().string())).string();
        mFd = ::open(mTempPath.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (mFd < 0 && errno != EEXIST)
            throw OutputError(mFinalPath + ": cannot create a temporary file in " +
                              (folder.empty() ? std::string(".") : folder.string()) + ": " + errorText(errno));
    }
    if (mFd < 0) throw OutputError(mFinalPath + ": cannot create a temporary file with a unique name");
}

AtomicFile::~AtomicFile() {
    if (mFd >= 0) ::close(mFd);
    if (!mCommitted && !mDirect) ::unlink(mTempPath.c_str());
}

void AtomicFile::write(const void* data, std::size_t size) {
    mSynced = false;
    const char* p = static_cast<const char*>(data);
    while (size > 0) {
        const ssize_t n = ::write(mFd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw OutputError(mFinalPath + ": cannot write: " + errorText(n < 0 ? errno : ENOSPC));
        p += n;
        size -= std::size_t(n);
    }
}

void AtomicFile::writeAt(std::size_t offset, const void* data, std::size_t size) {
    if (mDirect) throw std::logic_error(mFinalPath + ": writeAt on a target written in place");
    mSynced = false;
    const char* p = static_cast<const char*>(data);
    while (size > 0) {
        const ssize_t n = ::pwrite(mFd, p, size, off_t(offset));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw OutputError(mFinalPath + ": cannot write: " + errorText(n < 0 ? errno : ENOSPC));
        p += n, offset += std::size_t(n);
        size -= std::size_t(n);
    }
}

void AtomicFile::startWriteBack(std::size_t offset, std::size_t size) noexcept {
#if defined(__linux__)
    if (!mDirect && size > 0) ::sync_file_range(mFd, off64_t(offset), off64_t(size), SYNC_FILE_RANGE_WRITE);
#else
    (void)offset, (void)size;
#endif
}

void AtomicFile::sync() {
    if (mDirect || mSynced) return;
    if (::fsync(mFd) != 0) throw OutputError(mFinalPath + ": cannot flush to disk: " + errorText(errno));
    mSynced = true;
}

void AtomicFile::commit(FolderSync folderSync) {
    sync();
    const int fd = mFd;
    mFd = -1;
    if (::close(fd) != 0) throw OutputError(mFinalPath + ": cannot write: " + errorText(errno));
    if (mDirect) {
        mCommitted = true;
        return;
    }
    if (std::rename(mTempPath.c_str(), mTargetPath.c_str()) != 0)
        throw OutputError(mFinalPath + ": cannot rename the temporary file into place: " + errorText(errno));
    mCommitted = true;
    // The rename itself on disk (a power cut after commit keeps the new file); a hint only.
    if (folderSync == FolderSync::Now) syncFolder(targetFolder());
}

std::string AtomicFile::targetFolder() const {
    if (mDirect) return {};
    const std::string folder = fs::path(mTargetPath).parent_path().string();
    return folder.empty() ? "." : folder;
}

void syncFolder(const std::string& folder) {
    const int dirFd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dirFd >= 0) {
        ::fsync(dirFd);
        ::close(dirFd);
    }
}

void ensureParentDirectory(const std::string& path) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw OutputError(path + ": cannot create folder " + parent.string() + ": " + ec.message());
}

std::size_t removeStaleTemporaries(const std::string& folder, std::time_t startedBefore) {
    DIR* dir = ::opendir(folder.empty() ? "." : folder.c_str());
    if (!dir) return 0;
    const std::string host = hostField(), ns = pidNamespaceField();
    std::size_t removed = 0;
    while (const dirent* entry = ::readdir(dir)) {
        std::string entryHost, entryNs;
        long pid = 0;
        if (!parseTemporaryName(entry->d_name, entryHost, entryNs, pid)) continue;
        if (entryHost != host || entryNs != ns || pid == long(::getpid())) continue;
        if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
        const std::string path = (fs::path(folder.empty() ? "." : folder) / entry->d_name).string();
        struct stat st;
        if (::lstat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_mtime >= startedBefore) continue;
        if (::unlink(path.c_str()) == 0) ++removed;
    }
    ::closedir(dir);
    return removed;
}

}  // namespace aniso
