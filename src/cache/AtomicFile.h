// Atomic replacement of an output file: write to a temporary name in the target's folder,
// then rename over the target. A process killed at any moment leaves either the old file or
// the complete new one, never a truncated file under the final name.
#pragma once

#include <string>

namespace aniso {

class AtomicFile {
public:
    /// Picks a temporary path beside `finalPath` (same folder, so rename is atomic). Creates no file.
    explicit AtomicFile(std::string finalPath);
    /// Removes the temporary file unless commit() succeeded.
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    /// Where to write: `<dir>/.<name>.tmp.<pid>.<n>`.
    const std::string& tempPath() const { return mTempPath; }
    const std::string& finalPath() const { return mFinalPath; }
    /// fsyncs the temporary file and renames it to the final path. Throws OutputError on failure.
    void commit();

private:
    std::string mFinalPath;
    std::string mTempPath;
    bool mCommitted = false;
};

/// Creates the parent folder of `path` if missing (like mkdir -p). Throws OutputError.
void ensureParentDirectory(const std::string& path);

}  // namespace aniso
