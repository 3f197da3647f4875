// Atomic output: every file a program of the project writes appears whole or not at all.
//
// A regular file is written to a temporary beside its target and renamed over it once its
// bytes are on disk, so a killed task, a full disk or a file-size limit leaves either the old
// file or the complete new one under the final name, never a cut one. Other targets are
// written in place, since renaming a regular file over them would replace the node:
//   - a character or block device, a FIFO (`--obj /dev/null`, a named pipe);
//   - a descriptor of this process (`/dev/stdout`, `/dev/fd/N`, `/proc/self/fd/N`), appended to.
// A symbolic link is followed: its target is replaced (or created) and the link kept.
//
// Temporary names are `.<name>.tmp.<host>.<pid namespace>.<pid>.<16 random hex digits>`,
// created with O_CREAT | O_EXCL: two tasks never share one, even with the same PID (containers,
// two hosts on one NFS scratch). removeStaleTemporaries() removes those of dead tasks.
//
//   AtomicFile out("mesh/fluid.0042.obj");
//   out.write(bytes.data(), bytes.size());    // throws OutputError naming the file: disk full...
//   out.commit();                             // fsync, rename; without it the destructor cleans up
#pragma once

#include <cstddef>
#include <ctime>
#include <string>

namespace aniso {

class AtomicFile {
public:
    /// Opens the place to write `finalPath`: a new temporary beside the (symlink-resolved)
    /// target, or the target itself when it is a device, FIFO or process descriptor. Throws
    /// OutputError (folder missing or not writable, the target a folder, a symlink loop).
    explicit AtomicFile(std::string finalPath);
    /// Closes the file and removes the temporary unless commit() succeeded.
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    /// The path as given.
    const std::string& finalPath() const { return mFinalPath; }
    /// The file being written, for libraries that open files by name (HDF5, std::ofstream):
    /// the temporary, or the target itself when direct(). It exists (empty) from construction.
    const std::string& tempPath() const { return mTempPath; }
    /// True when the target is written in place (device, FIFO, process descriptor): no
    /// temporary, no rename, and nothing to undo if the write fails.
    bool direct() const { return mDirect; }
    /// The open descriptor of tempPath() (write only).
    int fd() const { return mFd; }

    /// Writes all `size` bytes at the current offset, retrying short writes. Throws OutputError
    /// `<final path>: cannot write: <reason>` (no space left on device, file too large (the
    /// RLIMIT_FSIZE of the task, with SIGXFSZ ignored), disk quota exceeded, ...).
    void write(const void* data, std::size_t size);
    /// Writes all `size` bytes at byte `offset` of the file (pwrite: the current offset stays),
    /// for formats that seek back to fill in what they learn later. Not for direct() targets
    /// (std::logic_error). Throws OutputError as write().
    void writeAt(std::size_t offset, const void* data, std::size_t size);
    /// Starts the write-back to disk of bytes [offset, offset + size) already written, without
    /// waiting (Linux sync_file_range), so that the fsync of sync() or commit() finds less left to
    /// do. A hint only: nothing for direct targets or elsewhere than Linux, errors ignored.
    void startWriteBack(std::size_t offset, std::size_t size) noexcept;
    /// Flushes the bytes written so far to disk (fsync) now, so that a later commit() only
    /// closes and renames: several outputs of one frame are flushed while the others are still
    /// being written, then renamed together (job/MeshFrame.cc). Direct targets: nothing to do.
    /// Throws OutputError; the target is untouched.
    void sync();
    /// When commit() flushes the folder that the rename changed: at once, or later by the
    /// caller, who renames several files and then syncs each of their folders once
    /// (syncFolder(targetFolder()): one folder fsync for a frame's .vdb and .obj, not two).
    enum class FolderSync { Now, Later };
    /// Flushes to disk (fsync, unless sync() did since the last write), closes and renames the
    /// temporary over the target, then (FolderSync::Now) syncs the folder; direct targets are
    /// only closed. Throws OutputError; the target is then untouched.
    void commit(FolderSync folderSync = FolderSync::Now);
    /// The folder the target is renamed into ("." for a bare name); empty for direct targets.
    std::string targetFolder() const;

private:
    std::string mFinalPath;
    std::string mTargetPath;  ///< mFinalPath with symbolic links resolved
    std::string mTempPath;
    int mFd = -1;
    bool mDirect = false;
    bool mCommitted = false;
    bool mSynced = false;  ///< no write since the last sync()
};

/// Flushes a folder's entries to disk (fsync of the folder), so that renames into it survive a
/// power cut. A hint: a folder that cannot be opened or synced is ignored.
void syncFolder(const std::string& folder);

/// Whether AtomicFile writes `path` in place (a device, FIFO or descriptor of this process)
/// rather than through a temporary and a rename. Several outputs may share such a path.
bool isWrittenInPlace(const std::string& path);

/// Creates the parent folder of `path` if missing (like mkdir -p). Throws OutputError.
void ensureParentDirectory(const std::string& path);

/// Removes, in `folder`, the temporaries of AtomicFile left by tasks that died: those named for
/// this host and PID namespace whose PID is no longer alive and whose last change is before
/// `startedBefore` (seconds since the epoch; pass the start of the run). Never a live task's,
/// never another host's. Returns how many were removed; a folder that cannot be read removes none.
std::size_t removeStaleTemporaries(const std::string& folder, std::time_t startedBefore);

}  // namespace aniso
