// The reading helpers of cache/H5PartCache.cc shared with the tile-by-tile reader
// (cache/H5PartTileReader.cc): one opening, one error text and one set of layout rules for both.
// Internal to src/cache. Callers hold the HDF5 lock (cache/Hdf5Lock.h) around every call.
#pragma once

#include "core/Errors.h"
#include "core/ParticleFrame.h"

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace aniso::h5part {

/// Owns one HDF5 identifier and closes it with the matching H5xclose.
class Hid {
public:
    Hid() = default;
    Hid(hid_t id, herr_t (*close)(hid_t)) : mId(id), mClose(close) {}
    Hid(Hid&& o) noexcept : mId(std::exchange(o.mId, -1)), mClose(o.mClose) {}
    Hid& operator=(Hid&& o) noexcept {
        reset();
        mId = std::exchange(o.mId, -1);
        mClose = o.mClose;
        return *this;
    }
    ~Hid() { reset(); }
    void reset() {
        if (mId >= 0 && mClose) mClose(mId);
        mId = -1;
    }
    /// Closes now and reports failure (H5Fclose flushes: this is where a full disk shows).
    bool close() {
        const bool ok = mId < 0 || !mClose || mClose(mId) >= 0;
        mId = -1;
        return ok;
    }
    hid_t get() const { return mId; }
    bool valid() const { return mId >= 0; }

private:
    hid_t mId = -1;
    herr_t (*mClose)(hid_t) = nullptr;
};

/// Reader context: the file path and current step, for messages.
struct Reader {
    std::string path;
    int step = -1;
    std::uintmax_t fileSize = 0;  // bytes; bounds the array lengths a corrupt header may claim

    [[noreturn]] void fail(const std::string& problem) const {
        throw InputError(path + (step >= 0 ? ": step " + std::to_string(step) : std::string()) + ": " +
                         problem);
    }
};

/// A 1-D numeric dataset: its length and HDF5 type class.
struct DatasetInfo {
    hsize_t length = 0;
    H5T_class_t cls = H5T_NO_CLASS;
    std::size_t typeSize = 0;
    int rank = 0;
    std::string shape;  // e.g. "10x3", for messages
};

/// Turns off HDF5's printing of error stacks (per thread in thread-safe builds: call every time).
void quietHdf5();

/// The innermost message of HDF5's current error stack (" (HDF5: ...)", "" when empty), then clears it.
std::string hdf5Detail();

/// "Step#<step>".
std::string stepName(int step);

/// Checks the file exists, is a regular non-empty file with the HDF5 signature, and opens it.
Hid openForRead(Reader& r);

/// The number of steps of the open file (indexed once per file).
int stepCount(Reader& r, hid_t file);

/// The step readH5PartFrame reads for `frame` (InputError when none or two).
int stepOfFrame(Reader& r, hid_t file, std::int64_t frame);

bool hasLink(hid_t loc, const char* name);

/// Opens dataset `name` in `group`, requiring 1-D, a numeric class and (if given) a length.
Hid openArray(const Reader& r, hid_t group, const std::string& name, DatasetInfo& info, bool needFloat,
              const hsize_t* expectLength, const std::string& lengthOf = "x");

/// Throws the InputError of a failed read of dataset `name` (an unavailable filter named).
[[noreturn]] void failRead(const Reader& r, hid_t ds, const std::string& name);

/// Root attributes first, then the same names on the step group (which override).
void readFrameAttributes(const Reader& r, hid_t file, hid_t group, ParticleFrame& frame);

/// The datasets of a group, in HDF5's name order.
std::vector<std::string> datasetNames(hid_t group);

/// The x, y, z datasets by vtkH5PartReader's rule (InputError when one is missing).
std::array<std::string, 3> coordinateNames(const Reader& r, const std::vector<std::string>& datasets);

}  // namespace aniso::h5part
