// H5Part reader and writer on the HDF5 C API. Schema: docs/cache_format.md.
//
// Units (as in ParticleFrame): positions in world units (metres in our scenes), velocity in
// world units per second, density and rest_density in kg/m^3, mass in kg, particle_radius in
// world units, TimeValue in seconds, fps in frames per second.
//
// Every HDF5 failure becomes InputError("<path>: step <k>: <problem>") on read and
// OutputError("<path>: <problem>") on write; HDF5's own error printing is switched off.
#include "cache/H5PartCache.h"
#include "cache/H5PartRead.h"

#include "io/AtomicFile.h"
#include "cache/Hdf5FileImage.h"
#include "cache/Hdf5Lock.h"
#include "core/Errors.h"
#include "core/FileProblem.h"
#include "core/FrameTime.h"

#include <hdf5.h>
#include <strings.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <new>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include <sys/stat.h>

namespace aniso {

namespace h5part {

namespace fs = std::filesystem;


// ---- small HDF5 helpers --------------------------------------------------------------------

/// File access without HDF5 file locks: caches live on NFS/Lustre farm storage where locking
/// fails ("unable to lock file"), and our atomic rename already keeps readers off partial files.
/// For writing, the HDF5 1.8 file format: every metadata block carries a checksum, so a corrupt
/// file gives an error instead of feeding garbage to HDF5's decoders; readable by HDF5 >= 1.8
/// (ParaView, VisIt, h5py).
Hid fileAccess(bool forWriting) {
    Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (fapl.valid()) H5Pset_file_locking(fapl.get(), false, true);
    if (fapl.valid() && forWriting) H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
    return fapl;
}

/// Turns off HDF5's printing of error stacks (per thread in thread-safe builds: call every time).
void quietHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

/// The innermost message of HDF5's current error stack ("" when empty), then clears the stack.
std::string hdf5Detail() {
    std::string detail;
    H5Ewalk2(
        H5E_DEFAULT, H5E_WALK_UPWARD,
        [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
            if (n == 0 && e && e->desc) *static_cast<std::string*>(out) = e->desc;
            return 0;
        },
        &detail);
    H5Eclear2(H5E_DEFAULT);
    return detail.empty() ? std::string() : " (HDF5: " + detail + ")";
}

std::string stepName(int step) { return "Step#" + std::to_string(step); }

// Names our writer gives to the fixed arrays; an `extra` array may not take one of them.
const std::set<std::string> kReservedNames = {"x",          "y",          "z",       "id",
                                              "velocity_0", "velocity_1", "velocity_2", "density",
                                              "mass",       "coords_0",   "coords_1", "coords_2"};

// ---- reading -------------------------------------------------------------------------------

/// Checks the file exists, is a regular non-empty file with the HDF5 signature, and opens it.
Hid openForRead(Reader& r) {
    std::error_code ec;
    if (const std::string problem = missingFileProblem(r.path); !problem.empty()) r.fail(problem);
    const fs::file_status st = fs::status(r.path, ec);
    if (fs::is_directory(st)) r.fail("is a directory, not a particle cache file");
    if (!fs::is_regular_file(st)) r.fail("is not a regular file");
    const auto size = fs::file_size(r.path, ec);
    if (ec) r.fail("cannot read file size: " + ec.message());
    if (size == 0) r.fail("empty file (0 bytes)");
    r.fileSize = size;
    if (!std::ifstream(r.path, std::ios::binary)) r.fail("cannot open for reading (permissions?)");
    const htri_t isHdf5 = H5Fis_hdf5(r.path.c_str());
    if (isHdf5 <= 0) r.fail("not an HDF5 file (no HDF5 signature)" + hdf5Detail());
    const Hid fapl = fileAccess(false);
    Hid f(H5Fopen(r.path.c_str(), H5F_ACC_RDONLY, fapl.valid() ? fapl.get() : H5P_DEFAULT), H5Fclose);
    if (!f.valid()) r.fail("cannot open HDF5 file (truncated or corrupt?)" + hdf5Detail());
    return f;
}

std::atomic<std::uint64_t> gIndexVisits{0};  // see h5partIndexVisits()

/// The steps of one file: how many, and (read on first need) each step's `frame` attribute.
struct StepIndex {
    int count = 0;
    bool framesRead = false;
    bool anyFrameAttr = false;
    std::map<std::int64_t, std::vector<int>> stepsOfFrame;  ///< frame attribute -> steps having it
};

/// A file's identity: a file renamed over it or modified in place is another file.
struct FileKey {
    std::string path;
    dev_t dev = 0;
    ino_t ino = 0;
    off_t size = 0;
    long long mtimeNs = 0;
    bool operator==(const FileKey& o) const {
        return path == o.path && dev == o.dev && ino == o.ino && size == o.size && mtimeNs == o.mtimeNs;
    }
};

/// The opened file's identity (fstat of HDF5's own descriptor: no race with a rename).
std::optional<FileKey> keyOf(const Reader& r, hid_t file) {
    void* handle = nullptr;
    struct stat st;
    if (H5Fget_vfd_handle(file, H5P_DEFAULT, &handle) < 0 || !handle || ::fstat(*static_cast<int*>(handle), &st) != 0) {
        H5Eclear2(H5E_DEFAULT);
        return std::nullopt;
    }
    return FileKey{r.path, st.st_dev, st.st_ino, st.st_size, st.st_mtim.tv_sec * 1000000000LL + st.st_mtim.tv_nsec};
}

/// Names of the root links that look like steps ("Step#..."), checked against the layout
/// rules: one pass over the root group (H5Literate; H5Lget_name_by_idx costs O(links) a call).
int countSteps(const Reader& r, hid_t file) {
    std::vector<std::string> names;
    hsize_t at = 0;
    const herr_t listed = H5Literate(
        file, H5_INDEX_NAME, H5_ITER_NATIVE, &at,
        [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
            ++gIndexVisits;
            if (std::strncmp(name, "Step#", 5) == 0) static_cast<std::vector<std::string>*>(out)->push_back(name);
            return 0;
        },
        &names);
    if (listed < 0) r.fail("cannot list the root group (corrupt file?)" + hdf5Detail());
    std::set<long long> indices;
    for (const std::string& name : names) {
        const std::string digits = name.substr(5);
        const bool numeric = !digits.empty() && digits.size() <= 9 &&
                             digits.find_first_not_of("0123456789") == std::string::npos;
        if (!numeric) r.fail("bad step name '" + name + "' (expected Step#<n>)");
        if (digits.size() > 1 && digits[0] == '0')
            r.fail("zero-padded step name '" + name + "' (ParaView and VisIt need Step#0, Step#1, ...)");
        indices.insert(std::stoll(digits));
    }
    if (indices.empty()) r.fail("no Step#0 group: not an H5Part particle cache");
    const long long count = static_cast<long long>(indices.size());
    if (*indices.begin() != 0 || *indices.rbegin() != count - 1)
        r.fail("steps are not contiguous from Step#0 (found " + std::to_string(count) + " steps, Step#" +
               std::to_string(*indices.begin()) + " .. Step#" + std::to_string(*indices.rbegin()) + ")");
    return static_cast<int>(count);
}

std::int64_t readFrameAttr(const Reader& r, hid_t group);

/// The step index of an open file, built once per file and kept for its next reads (the last
/// few files; callers hold the HDF5 lock). `withFrames` also reads every step's frame
/// attribute (one group open per step). Linear in steps.
StepIndex& stepIndex(Reader& r, hid_t file, bool withFrames) {
    static std::deque<std::pair<FileKey, StepIndex>> cache;  // most recent first
    static StepIndex uncached;
    const std::optional<FileKey> key = keyOf(r, file);
    auto found = std::find_if(cache.begin(), cache.end(), [&](const auto& e) { return key && e.first == *key; });
    StepIndex* index = &uncached;
    if (found != cache.end()) {
        index = &found->second;
    } else {
        StepIndex fresh;
        fresh.count = countSteps(r, file);
        if (key) {
            if (cache.size() >= 8) cache.pop_back();
            cache.emplace_front(*key, std::move(fresh));
            index = &cache.front().second;
        } else {
            uncached = std::move(fresh);
        }
    }
    if (withFrames && !index->framesRead) {
        std::map<std::int64_t, std::vector<int>> stepsOfFrame;
        bool any = false;
        for (int step = 0; step < index->count; ++step) {
            ++gIndexVisits;
            r.step = step;
            Hid g(H5Gopen2(file, stepName(step).c_str(), H5P_DEFAULT), H5Gclose);
            if (!g.valid()) r.fail(stepName(step) + " is not a group" + hdf5Detail());
            const std::int64_t f = readFrameAttr(r, g.get());
            if (f == ParticleFrame::kNoFrame) continue;
            any = true;
            stepsOfFrame[f].push_back(step);
        }
        r.step = -1;
        index->stepsOfFrame = std::move(stepsOfFrame);
        index->anyFrameAttr = any;
        index->framesRead = true;
    }
    return *index;
}

int stepCount(Reader& r, hid_t file) { return stepIndex(r, file, false).count; }

bool hasLink(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

DatasetInfo inspect(const Reader& r, hid_t ds, const std::string& name) {
    DatasetInfo info;
    Hid type(H5Dget_type(ds), H5Tclose);
    Hid space(H5Dget_space(ds), H5Sclose);
    if (!type.valid() || !space.valid()) r.fail("cannot read the type of dataset " + name + hdf5Detail());
    info.cls = H5Tget_class(type.get());
    info.typeSize = H5Tget_size(type.get());
    info.rank = H5Sget_simple_extent_ndims(space.get());
    if (info.rank < 0) r.fail("cannot read the shape of dataset " + name + hdf5Detail());
    hsize_t dims[H5S_MAX_RANK] = {};
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    for (int i = 0; i < info.rank; ++i) info.shape += (i ? "x" : "") + std::to_string(dims[i]);
    info.length = info.rank == 1 ? dims[0] : 0;
    // A corrupt header can claim any length: refuse more values than the file could hold even
    // compressed (deflate compresses at most ~1030:1), instead of allocating petabytes.
    const double maxValues = (static_cast<double>(r.fileSize) + 4096.0) * 1100.0 / std::max<std::size_t>(info.typeSize, 1);
    for (int i = 0; i < info.rank; ++i)
        if (static_cast<double>(dims[i]) > maxValues)
            r.fail("dataset " + name + " claims " + std::to_string(dims[i]) + " values, more than a " +
                   std::to_string(r.fileSize) + "-byte file can hold (corrupt file?)");
    return info;
}

/// The first filter of dataset `ds` that this HDF5 library cannot apply (e.g. LZF, Blosc:
/// plugins h5py or PyTables bring), as "<name> (filter id <n>)"; "" when all are available.
std::string unavailableFilter(hid_t ds) {
    Hid plist(H5Dget_create_plist(ds), H5Pclose);
    if (!plist.valid()) return {};
    const int count = H5Pget_nfilters(plist.get());
    for (int i = 0; i < count; ++i) {
        unsigned flags = 0, config = 0;
        std::size_t nValues = 0;
        char name[128] = {0};
        const H5Z_filter_t id = H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &nValues, nullptr,
                                               sizeof name, name, &config);
        if (id >= 0 && H5Zfilter_avail(id) <= 0)
            return std::string(*name ? name : "unnamed") + " (filter id " + std::to_string(id) + ")";
    }
    H5Eclear2(H5E_DEFAULT);
    return {};
}

void failRead(const Reader& r, hid_t ds, const std::string& name) {
    const std::string detail = hdf5Detail();
    if (const std::string filter = unavailableFilter(ds); !filter.empty())
        r.fail("cannot read dataset " + name + ": unsupported HDF5 filter " + filter +
               ", not in this HDF5 library (rewrite the cache without it where the filter is available; h5py has LZF)");
    r.fail("cannot read dataset " + name + " (truncated or corrupt?)" + detail);
}

/// Reads a whole 1-D dataset converted to `memType` (HDF5 converts int/float widths).
template <typename T>
std::vector<T> readArray(const Reader& r, hid_t ds, const std::string& name, hsize_t n, hid_t memType) {
    std::vector<T> values(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(ds, memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) failRead(r, ds, name);
    return values;
}

/// Opens dataset `name` in `group`, requiring 1-D, a numeric class and (if given) a length.
Hid openArray(const Reader& r, hid_t group, const std::string& name, DatasetInfo& info, bool needFloat,
              const hsize_t* expectLength, const std::string& lengthOf) {
    H5O_info_t oinfo;
    if (H5Oget_info_by_name(group, name.c_str(), &oinfo, H5P_DEFAULT) < 0 || oinfo.type != H5O_TYPE_DATASET)
        r.fail(name + " is not a dataset");
    Hid ds(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.valid()) r.fail("cannot open dataset " + name + hdf5Detail());
    info = inspect(r, ds.get(), name);
    if (info.rank != 1)
        r.fail("dataset " + name + " is " + (info.rank == 0 ? std::string("a scalar") : info.shape + " (" +
               std::to_string(info.rank) + "-D)") + "; expected a 1-D array of one value per particle");
    if (info.cls != H5T_FLOAT && info.cls != H5T_INTEGER)
        r.fail("dataset " + name + " is not numeric");
    if (needFloat && (info.cls != H5T_FLOAT || (info.typeSize != 4 && info.typeSize != 8)))
        r.fail("dataset " + name + " has type " + (info.cls == H5T_INTEGER ? "int" : "float") +
               std::to_string(info.typeSize * 8) + "; coordinates must be float32 or float64");
    if (expectLength && info.length != *expectLength)
        r.fail("dataset " + name + " has " + std::to_string(info.length) + " values but " + lengthOf + " has " +
               std::to_string(*expectLength));
    return ds;
}

/// Reads a numeric scalar attribute (or one-element array) as double; false when absent.
bool readNumberAttr(const Reader& r, hid_t obj, const char* name, double& out) {
    if (H5Aexists(obj, name) <= 0) return false;
    Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
    Hid type(a.valid() ? H5Aget_type(a.get()) : -1, H5Tclose);
    Hid space(a.valid() ? H5Aget_space(a.get()) : -1, H5Sclose);
    if (!type.valid() || !space.valid()) r.fail(std::string("cannot read attribute ") + name + hdf5Detail());
    const H5T_class_t cls = H5Tget_class(type.get());
    if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1)
        r.fail(std::string("attribute ") + name + " must be a single number");
    if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &out) < 0)
        r.fail(std::string("cannot read attribute ") + name + hdf5Detail());
    return true;
}

/// Reads a string attribute (fixed or variable length); false when absent.
bool readStringAttr(const Reader& r, hid_t obj, const char* name, std::string& out) {
    if (H5Aexists(obj, name) <= 0) return false;
    Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
    Hid type(a.valid() ? H5Aget_type(a.get()) : -1, H5Tclose);
    Hid space(a.valid() ? H5Aget_space(a.get()) : -1, H5Sclose);
    if (!type.valid() || !space.valid()) r.fail(std::string("cannot read attribute ") + name + hdf5Detail());
    if (H5Tget_class(type.get()) != H5T_STRING || H5Sget_simple_extent_npoints(space.get()) != 1)
        r.fail(std::string("attribute ") + name + " must be a single string");
    if (H5Tis_variable_str(type.get()) > 0) {
        Hid mem(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(mem.get(), H5T_VARIABLE);
        H5Tset_cset(mem.get(), H5Tget_cset(type.get()));  // no ASCII <-> UTF-8 conversion in HDF5
        char* s = nullptr;
        if (H5Aread(a.get(), mem.get(), &s) < 0) r.fail(std::string("cannot read attribute ") + name + hdf5Detail());
        out = s ? s : "";
        H5free_memory(s);
    } else {
        const std::size_t size = H5Tget_size(type.get());
        if (size == 0 || size > (1u << 20)) r.fail(std::string("attribute ") + name + " has a bad string size");
        Hid mem(H5Tcopy(type.get()), H5Tclose);  // same size, padding and character set
        std::string buf(size, '\0');
        if (H5Aread(a.get(), mem.get(), buf.data()) < 0)
            r.fail(std::string("cannot read attribute ") + name + hdf5Detail());
        out = buf.substr(0, buf.find('\0'));
    }
    return true;
}

/// The `frame` attribute of a step, or kNoFrame. Accepts integers and integral floats.
std::int64_t readFrameAttr(const Reader& r, hid_t group) {
    double v = 0;
    if (!readNumberAttr(r, group, "frame", v)) return ParticleFrame::kNoFrame;
    if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 9.0e15)
        r.fail("attribute frame is not an integer");
    // Re-read integers exactly (a double loses int64 precision above 2^53).
    Hid a(H5Aopen(group, "frame", H5P_DEFAULT), H5Aclose);
    std::int64_t f = static_cast<std::int64_t>(v);
    if (a.valid()) H5Aread(a.get(), H5T_NATIVE_INT64, &f);
    return f;
}

/// Root attributes first, then the same names on the step group (which override).
void readFrameAttributes(const Reader& r, hid_t file, hid_t group, ParticleFrame& frame) {
    for (hid_t obj : {file, group}) {
        frame.particle_radius_stored |= readNumberAttr(r, obj, "particle_radius", frame.particle_radius);
        readNumberAttr(r, obj, "rest_density", frame.rest_density);
        readNumberAttr(r, obj, "fps", frame.fps);
        readStringAttr(r, obj, "scene", frame.scene);
    }
    readNumberAttr(r, group, "TimeValue", frame.time);
    frame.frame = readFrameAttr(r, group);
}

/// The datasets of a group, in HDF5's name order (byte order: the order H5Part and VTK list them).
std::vector<std::string> datasetNames(hid_t g) {
    std::vector<std::string> out;
    H5G_info_t ginfo;
    if (H5Gget_info(g, &ginfo) < 0) return out;
    for (hsize_t i = 0; i < ginfo.nlinks; ++i) {
        const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
        if (len < 0) continue;
        std::string name(static_cast<std::size_t>(len) + 1, '\0');
        H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
        name.resize(static_cast<std::size_t>(len));
        H5O_info_t oinfo;
        if (H5Oget_info_by_name(g, name.c_str(), &oinfo, H5P_DEFAULT) < 0 || oinfo.type != H5O_TYPE_DATASET) {
            H5Eclear2(H5E_DEFAULT);
            continue;
        }
        out.push_back(std::move(name));
    }
    return out;
}

/// Names a coordinate dataset may have, per axis (vtkH5PartReader's list), compared ignoring case.
const char* const kCoordinateNames[3][3] = {
    {"x", "coords_0", "coords0"}, {"y", "coords_1", "coords1"}, {"z", "coords_2", "coords2"}};

bool isCoordinateNameOf(int axis, const std::string& name) {
    for (const char* candidate : kCoordinateNames[axis])
        if (strcasecmp(name.c_str(), candidate) == 0) return true;
    return false;
}

bool isCoordinateName(const std::string& name) {
    return isCoordinateNameOf(0, name) || isCoordinateNameOf(1, name) || isCoordinateNameOf(2, name);
}

/// vtkH5PartReader's rule (VTK IO/H5part, RequestInformation + vtkPickArray): for each axis the
/// first dataset in name order whose name equals x, coords_0 or coords0 (y: ..._1 / ...1, z:
/// ..._2 / ...2) ignoring case. So `x`, `X`, `coords_0`, `Coords_0`, `COORDS0` all are x; when
/// a step has several (say `X` and `x`), the first in byte order wins (`X`), as in ParaView.
std::array<std::string, 3> coordinateNames(const Reader& r, const std::vector<std::string>& datasets) {
    std::array<std::string, 3> names;
    for (int axis = 0; axis < 3; ++axis) {
        for (const std::string& name : datasets)
            if (isCoordinateNameOf(axis, name)) {
                names[axis] = name;
                break;
            }
        if (names[axis].empty())
            r.fail(std::string("missing dataset ") + kCoordinateNames[axis][0] + " (coordinates are x, y, z or " +
                   "coords_0..2 or coords0..2, in any case)");
    }
    return names;
}

ParticleFrame readStep(Reader& r, hid_t file, int step) {
    const int count = stepIndex(r, file, false).count;
    r.step = step;
    if (step < 0 || step >= count)
        r.fail("no such step (the file has " + std::to_string(count) + " steps, Step#0 .. Step#" +
               std::to_string(count - 1) + ")");
    Hid group(H5Gopen2(file, stepName(step).c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.valid()) r.fail(stepName(step) + " is not a group" + hdf5Detail());
    const hid_t g = group.get();

    ParticleFrame frame;
    readFrameAttributes(r, file, g, frame);

    // Coordinates by vtkH5PartReader's rule (coordinateNames).
    const std::vector<std::string> links = datasetNames(g);
    const std::array<std::string, 3> coordNames = coordinateNames(r, links);
    const char* names[3] = {coordNames[0].c_str(), coordNames[1].c_str(), coordNames[2].c_str()};
    DatasetInfo info;
    std::vector<double> xyz[3];
    hsize_t n = 0;
    for (int axis = 0; axis < 3; ++axis) {
        Hid ds = openArray(r, g, names[axis], info, true, axis ? &n : nullptr, names[0]);
        if (axis == 0) n = info.length;
        if (info.typeSize == 8) frame.position_is_double = true;
        xyz[axis] = readArray<double>(r, ds.get(), names[axis], n, H5T_NATIVE_DOUBLE);
    }
    frame.position.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < frame.position.size(); ++i) frame.position[i] = Vec3d(xyz[0][i], xyz[1][i], xyz[2][i]);

    // Known optional arrays: must have one value per particle.
    if (hasLink(g, "id")) {
        Hid ds = openArray(r, g, "id", info, false, &n, names[0]);
        if (info.cls != H5T_INTEGER) r.fail("dataset id must be integer (int64)");
        frame.id = readArray<std::int64_t>(r, ds.get(), "id", n, H5T_NATIVE_INT64);
    }
    const bool hasVelocity = hasLink(g, "velocity_0") && hasLink(g, "velocity_1") && hasLink(g, "velocity_2");
    if (hasVelocity) {
        frame.velocity.resize(static_cast<std::size_t>(n));
        for (int axis = 0; axis < 3; ++axis) {
            const std::string name = "velocity_" + std::to_string(axis);
            Hid ds = openArray(r, g, name, info, false, &n, names[0]);
            const auto v = readArray<float>(r, ds.get(), name, n, H5T_NATIVE_FLOAT);
            for (std::size_t i = 0; i < v.size(); ++i) frame.velocity[i][axis] = v[i];
        }
    }
    for (auto [name, dst] : {std::pair<const char*, std::vector<float>*>{"density", &frame.density},
                             {"mass", &frame.mass}}) {
        if (!hasLink(g, name)) continue;
        Hid ds = openArray(r, g, name, info, false, &n, names[0]);
        *dst = readArray<float>(r, ds.get(), name, n, H5T_NATIVE_FLOAT);
    }

    // Any other 1-D numeric dataset of one value per particle goes to `extra`; other objects
    // (groups, strings, 2-D arrays, per-step scalars) are not per-particle arrays: skipped.
    for (const std::string& name : links) {
        if (isCoordinateName(name) || name == "id" || name == "density" ||
            name == "mass" || (hasVelocity && name.rfind("velocity_", 0) == 0 && name.size() == 10 &&
                               name[9] >= '0' && name[9] <= '2'))
            continue;
        Hid ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
        if (!ds.valid()) r.fail("cannot open dataset " + name + hdf5Detail());
        info = inspect(r, ds.get(), name);
        if (info.rank != 1 || info.length != n || (info.cls != H5T_FLOAT && info.cls != H5T_INTEGER)) continue;
        frame.extra[name] = readArray<double>(r, ds.get(), name, n, H5T_NATIVE_DOUBLE);
    }
    return frame;
}

int stepOfFrame(Reader& r, hid_t file, std::int64_t frame) {
    const StepIndex& index = stepIndex(r, file, true);
    const int count = index.count;
    const auto found = index.stepsOfFrame.find(frame);
    if (found != index.stepsOfFrame.end()) {
        const std::vector<int>& steps = found->second;
        if (steps.size() > 1)
            r.fail("frame " + std::to_string(frame) + ": steps " + stepName(steps[0]) + " and " +
                   stepName(steps[1]) + (steps.size() > 2 ? " (and " + std::to_string(steps.size() - 2) + " more)" : "") +
                   " both have frame attribute " + std::to_string(frame) + ": which one is meant is unknown");
        return steps.front();
    }
    if (!index.anyFrameAttr && frame >= 0 && frame < count) return static_cast<int>(frame);
    r.fail("frame " + std::to_string(frame) + ": not in this file (" + std::to_string(count) + " steps, " +
           (index.anyFrameAttr ? "none with frame attribute " + std::to_string(frame)
                               : "no frame attributes and no step index " + std::to_string(frame)) + ")");
}

/// Runs `body(reader, file)` under the HDF5 lock, turning allocation failures into InputError.
template <typename F>
auto withFile(const std::string& path, F&& body) {
    Hdf5Lock lock;  // serial HDF5 (cache/Hdf5Lock.h)
    quietHdf5();
    Reader r{path};
    try {
        Hid file = openForRead(r);
        return body(r, file.get());
    } catch (const std::bad_alloc&) {
        r.fail("an array is too large to read (corrupt file?)");
    } catch (const std::length_error&) {
        r.fail("an array is too large to read (corrupt file?)");
    }
}

}  // namespace h5part

namespace {

using namespace h5part;
namespace fs = std::filesystem;

// ---- writing -------------------------------------------------------------------------------

struct Writer {
    std::string path;
    [[noreturn]] void fail(const std::string& problem) const {
        throw OutputError(path + ": " + problem + hdf5Detail());
    }
};

/// A creation property list (H5P_FILE_CREATE, H5P_GROUP_CREATE, H5P_DATASET_CREATE) that records
/// no object times: HDF5 otherwise stamps each object header with the second it was written, so
/// the same frame written twice (aniso_sph --resume, a farm re-run) gave different bytes.
Hid untimed(hid_t cls) {
    Hid p(H5Pcreate(cls), H5Pclose);
    if (p.valid()) H5Pset_obj_track_times(p.get(), false);
    return p;
}

template <typename T>
void writeArray(const Writer& w, hid_t group, const std::string& name, const std::vector<T>& values,
                hid_t fileType, hid_t memType) {
    const hsize_t n = values.size();
    Hid space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    const Hid dcpl = untimed(H5P_DATASET_CREATE);
    Hid ds(H5Dcreate2(group, name.c_str(), fileType, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
           H5Dclose);
    if (!ds.valid()) w.fail("cannot create dataset " + name);
    if (n > 0 && H5Dwrite(ds.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
        w.fail("cannot write dataset " + name + " (disk full?)");
}

void writeNumberAttr(const Writer& w, hid_t obj, const char* name, hid_t fileType, hid_t memType,
                     const void* value) {
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a(H5Acreate2(obj, name, fileType, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a.valid() || H5Awrite(a.get(), memType, value) < 0) w.fail(std::string("cannot write attribute ") + name);
}

void writeDoubleAttr(const Writer& w, hid_t obj, const char* name, double v) {
    writeNumberAttr(w, obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}

/// Fixed-length UTF-8 string (read by h5py, ParaView and VisIt alike); "" is one NUL byte.
void writeStringAttr(const Writer& w, hid_t obj, const char* name, const std::string& s) {
    const std::string stored = s.empty() ? std::string(1, '\0') : s;
    Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), stored.size());
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a.valid() || H5Awrite(a.get(), type.get(), stored.data()) < 0) w.fail(std::string("cannot write attribute ") + name);
}

bool sameValue(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

/// Refuses frames the reader could not read back the same (before any file is created).
void checkWritable(const Writer& w, const ParticleFrame& f, std::size_t index) {
    const std::size_t n = f.size();
    const std::string where = "frame " + (f.frame == ParticleFrame::kNoFrame ? "#" + std::to_string(index)
                                                                             : std::to_string(f.frame));
    auto check = [&](const char* name, std::size_t size, bool optional) {
        if (size != n && !(optional && size == 0))
            throw OutputError(w.path + ": " + where + ": " + name + " has " + std::to_string(size) +
                              " values for " + std::to_string(n) + " particles");
    };
    check("id", f.id.size(), true);
    check("velocity", f.velocity.size(), true);
    check("density", f.density.size(), true);
    check("mass", f.mass.size(), true);
    for (const auto& [name, values] : f.extra) {
        if (name.empty() || name.find('/') != std::string::npos || name == "." || kReservedNames.count(name))
            throw OutputError(w.path + ": " + where + ": extra array name '" + name + "' is not allowed");
        check(("extra array " + name).c_str(), values.size(), false);
    }
}

/// Writes one frame as group Step#<step>; per-file attributes that differ from the root's are
/// repeated on the step group.
void writeStep(const Writer& w, hid_t file, int step, const ParticleFrame& f, const ParticleFrame& root) {
    const Hid gcpl = untimed(H5P_GROUP_CREATE);
    Hid g(H5Gcreate2(file, stepName(step).c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) w.fail("cannot create group " + stepName(step));

    // TimeValue (seconds, float64) is always written: ParaView and VisIt animate by it. Unknown
    // time falls back to frameToTime(frame, fps) = (frame - 1) / fps, else to the step index.
    double time = f.time;
    if (!std::isfinite(time))
        time = (f.frame != ParticleFrame::kNoFrame && std::isfinite(f.fps) && f.fps > 0)
                   ? frameToTime(f.frame, f.fps)
                   : static_cast<double>(step);
    writeDoubleAttr(w, g.get(), "TimeValue", time);
    if (f.frame != ParticleFrame::kNoFrame)
        writeNumberAttr(w, g.get(), "frame", H5T_STD_I64LE, H5T_NATIVE_INT64, &f.frame);
    if (!sameValue(f.particle_radius, root.particle_radius)) writeDoubleAttr(w, g.get(), "particle_radius", f.particle_radius);
    if (!sameValue(f.rest_density, root.rest_density)) writeDoubleAttr(w, g.get(), "rest_density", f.rest_density);
    if (!sameValue(f.fps, root.fps)) writeDoubleAttr(w, g.get(), "fps", f.fps);
    if (f.scene != root.scene) writeStringAttr(w, g.get(), "scene", f.scene);

    const std::size_t n = f.size();
    const hid_t posType = f.position_is_double ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;
    std::vector<double> column(n);
    for (int axis = 0; axis < 3; ++axis) {
        for (std::size_t i = 0; i < n; ++i) column[i] = f.position[i][axis];
        writeArray(w, g.get(), std::string(1, "xyz"[axis]), column, posType, H5T_NATIVE_DOUBLE);
    }
    if (!f.id.empty()) writeArray(w, g.get(), "id", f.id, H5T_STD_I64LE, H5T_NATIVE_INT64);
    if (!f.velocity.empty()) {
        std::vector<float> v(n);
        for (int axis = 0; axis < 3; ++axis) {
            for (std::size_t i = 0; i < n; ++i) v[i] = f.velocity[i][axis];
            writeArray(w, g.get(), "velocity_" + std::to_string(axis), v, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT);
        }
    }
    if (!f.density.empty()) writeArray(w, g.get(), "density", f.density, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT);
    if (!f.mass.empty()) writeArray(w, g.get(), "mass", f.mass, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT);
    for (const auto& [name, values] : f.extra) writeArray(w, g.get(), name, values, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
}

void writeFile(const std::string& path, const ParticleFrame* frames, std::size_t count) {
    Hdf5Lock lock;  // serial HDF5 (cache/Hdf5Lock.h)
    quietHdf5();
    const Writer w{path};
    if (count == 0) throw OutputError(path + ": no frames to write");
    for (std::size_t i = 0; i < count; ++i) checkWritable(w, frames[i], i);

    const fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw OutputError(path + ": cannot write: " + parent.string() + " is not an existing folder");
    if (fs::is_directory(path, ec)) throw OutputError(path + ": cannot write: is a directory");

    // The file is built in memory (HDF5's core driver, no backing store) and its image written
    // through AtomicFile: HDF5 never writes to disk, so a full disk or a file-size limit is one
    // checked write (HDF5 1.10 crashes at exit after a failed close on disk), and devices and
    // FIFOs take caches like any other output.
    AtomicFile out(path);
    const Hid fapl = fileAccess(true);
    if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 4 << 20, /*backing_store=*/0) < 0)
        w.fail("cannot set up HDF5's in-memory file" + hdf5Detail());
    const Hid fcpl = untimed(H5P_FILE_CREATE);  // the root group's times
    Hid file(H5Fcreate(out.tempPath().c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose);
    if (!file.valid()) w.fail("cannot create the HDF5 file in memory" + hdf5Detail());
    // Per-file attributes (from the first frame) on the root group.
    const ParticleFrame& root = frames[0];
    if (std::isfinite(root.particle_radius)) writeDoubleAttr(w, file.get(), "particle_radius", root.particle_radius);
    if (std::isfinite(root.rest_density)) writeDoubleAttr(w, file.get(), "rest_density", root.rest_density);
    if (std::isfinite(root.fps)) writeDoubleAttr(w, file.get(), "fps", root.fps);
    if (!root.scene.empty()) writeStringAttr(w, file.get(), "scene", root.scene);
    // Root values that are NaN are simply absent; compare steps against what the reader will see.
    ParticleFrame rootSeen;
    rootSeen.particle_radius = std::isfinite(root.particle_radius) ? root.particle_radius : rootSeen.particle_radius;
    rootSeen.rest_density = std::isfinite(root.rest_density) ? root.rest_density : rootSeen.rest_density;
    rootSeen.fps = std::isfinite(root.fps) ? root.fps : rootSeen.fps;
    rootSeen.scene = root.scene;
    for (std::size_t i = 0; i < count; ++i) writeStep(w, file.get(), static_cast<int>(i), frames[i], rootSeen);
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) w.fail("cannot finish the HDF5 file" + hdf5Detail());
    const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
    std::vector<char> image(size > 0 ? std::size_t(size) : 0);
    if (size <= 0 || H5Fget_file_image(file.get(), image.data(), image.size()) != size)
        w.fail("cannot take the HDF5 file's image" + hdf5Detail());
    if (!file.close()) w.fail("cannot close the HDF5 file in memory" + hdf5Detail());
    repairSuperblockChecksum(image);
    out.write(image.data(), image.size());  // all of it, or OutputError (disk full, file size limit)
    out.commit();
}

}  // namespace

int h5partStepCount(const std::string& path) {
    return withFile(path, [](Reader& r, hid_t file) { return stepIndex(r, file, false).count; });
}

ParticleFrame readH5PartStep(const std::string& path, int step) {
    return withFile(path, [step](Reader& r, hid_t file) { return readStep(r, file, step); });
}

ParticleFrame readH5PartFrame(const std::string& path, std::int64_t frame) {
    return withFile(path, [frame](Reader& r, hid_t file) { return readStep(r, file, stepOfFrame(r, file, frame)); });
}

std::uint64_t h5partIndexVisits() { return gIndexVisits.load(); }

void writeH5Part(const std::string& path, const ParticleFrame& frame) { writeFile(path, &frame, 1); }

void writeH5PartSteps(const std::string& path, const std::vector<ParticleFrame>& frames) {
    writeFile(path, frames.data(), frames.size());
}

}  // namespace aniso
