// PySPH HDF5 output reader (layout written by pysph/solver/output.py, HDFOutput._dump):
//   /particles/<array>/arrays/<prop>   1-D dataset (N * stride values), attributes
//                                      name, type, default, stride, stored (numpy bool: enum)
//   /particles/<array>/constants/...   per-array constants (not read)
//   /solver_data                       attributes t (s), dt (s), count (iteration)
// Properties with stored == False are written as empty (0,) placeholders.
#include "formats/ReaderArrays.h"
#include "formats/PySphReader.h"

#include "cache/Hdf5Lock.h"
#include "core/Errors.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <map>
#include <mutex>

namespace aniso {
namespace {

using formats_internal::extraNameAllowed;
using formats_internal::idsFromDoubles;


// HDF5 prints its error stack to stderr by default; we report through exceptions instead.
void silenceHdf5() {
    H5::Exception::dontPrint();
}

bool linkExists(const H5::H5Location& loc, const std::string& name) {
    return H5Lexists(loc.getId(), name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> groupMembers(const H5::Group& group, H5G_obj_t kind) {
    std::vector<std::string> names;
    const hsize_t n = group.getNumObjs();
    for (hsize_t i = 0; i < n; ++i)
        if (group.getObjTypeByIdx(i) == kind) names.push_back(group.getObjnameByIdx(i));
    return names;
}

/// PySPH's `stored` flag: h5py writes numpy bools as an 8-bit enum {FALSE=0, TRUE=1}; accept
/// any integer-like scalar. A missing flag counts as stored.
bool storedFlag(const H5::DataSet& ds) {
    if (!ds.attrExists("stored")) return true;
    const H5::Attribute a = ds.openAttribute("stored");
    const H5::DataType t = a.getDataType();
    const std::size_t size = t.getSize();
    const H5T_class_t cls = t.getClass();
    if ((cls != H5T_ENUM && cls != H5T_INTEGER) || size == 0 || size > 8 ||
        a.getSpace().getSimpleExtentNpoints() != 1)
        return true;
    unsigned char buf[8] = {0};
    a.read(t, buf);  // raw copy in the file's own type; only zero / non-zero matters
    return std::any_of(buf, buf + size, [](unsigned char b) { return b != 0; });
}

std::int64_t strideOf(const H5::DataSet& ds) {
    if (!ds.attrExists("stride")) return 1;
    const H5::Attribute a = ds.openAttribute("stride");
    if (a.getTypeClass() != H5T_INTEGER || a.getSpace().getSimpleExtentNpoints() != 1) return 1;
    std::int64_t s = 1;
    a.read(H5::PredType::NATIVE_INT64, &s);
    return s;
}

/// Reads a 1-D numeric dataset as float64. Returns false (and leaves `out` empty) for
/// anything else. Refuses lengths the file cannot hold (deflate compresses at most ~1032:1).
bool readVector(const H5::DataSet& ds, const std::string& path, const std::string& what,
                std::vector<double>& out) {
    const H5T_class_t cls = ds.getTypeClass();
    if (cls != H5T_FLOAT && cls != H5T_INTEGER) return false;
    const H5::DataSpace space = ds.getSpace();
    if (space.getSimpleExtentNdims() != 1) return false;
    hsize_t n = 0;
    space.getSimpleExtentDims(&n);
    const std::uint64_t logical = std::uint64_t(n) * ds.getDataType().getSize();
    const std::uint64_t stored = ds.getStorageSize();
    if (logical > (1u << 20) && logical / 1100 > stored)
        throw InputError(path + ": " + what + " announces " + std::to_string(n) +
                         " values but the file stores only " + std::to_string(stored) + " bytes for it");
    try {
        out.resize(static_cast<std::size_t>(n));
    } catch (const std::bad_alloc&) {
        throw InputError(path + ": " + what + ": " + std::to_string(n) + " values do not fit in memory");
    }
    if (n > 0) ds.read(out.data(), H5::PredType::NATIVE_DOUBLE);
    return true;
}


double median(std::vector<double> v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

std::string joinNames(const std::vector<std::string>& names) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
    return s.empty() ? "(none)" : s;
}

}  // namespace


double pysphRadiusEstimate(const std::vector<double>& m, const std::vector<double>& rho,
                           const std::vector<double>& h, bool twoDimensional) {
    // Rule 1: rest spacing from the per-particle volume m/rho (area in 2-D), r = spacing / 2.
    if (!m.empty() && m.size() == rho.size()) {
        std::vector<double> vol;
        vol.reserve(m.size());
        for (std::size_t i = 0; i < m.size(); ++i)
            if (std::isfinite(m[i]) && std::isfinite(rho[i]) && m[i] > 0 && rho[i] > 0)
                vol.push_back(m[i] / rho[i]);
        const double v = median(std::move(vol));
        if (std::isfinite(v) && v > 0) return 0.5 * (twoDimensional ? std::sqrt(v) : std::cbrt(v));
    }
    // Rule 2: half the smoothing length.
    std::vector<double> hs;
    for (double x : h)
        if (std::isfinite(x) && x > 0) hs.push_back(x);
    const double hm = median(std::move(hs));
    if (std::isfinite(hm) && hm > 0) return 0.5 * hm;
    return std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::string> pysphArrayNames(const std::string& path) {
    const Hdf5Lock lock;  // serial HDF5
    silenceHdf5();
    try {
        H5::H5File file(path, H5F_ACC_RDONLY);
        if (!linkExists(file, "particles"))
            throw InputError(path + ": no /particles group (not PySPH output)");
        return groupMembers(file.openGroup("particles"), H5G_GROUP);
    } catch (const H5::Exception& e) {
        throw InputError(path + ": cannot read PySPH file: " + e.getDetailMsg());
    }
}

ParticleFrame readPySph(const std::string& path, const std::string& arrayName) {
    const Hdf5Lock lock;  // serial HDF5
    silenceHdf5();
    try {
        H5::H5File file(path, H5F_ACC_RDONLY);
        if (!linkExists(file, "particles"))
            throw InputError(path + ": no /particles group (not PySPH output)");
        const H5::Group particles = file.openGroup("particles");
        const std::vector<std::string> names = groupMembers(particles, H5G_GROUP);

        std::string chosen = arrayName;
        if (chosen.empty()) {
            if (std::find(names.begin(), names.end(), "fluid") != names.end()) chosen = "fluid";
            else if (names.size() == 1) chosen = names[0];
            else
                throw InputError(path + ": several PySPH particle arrays and none is named 'fluid'; "
                                 "choose one of: " + joinNames(names));
        }
        if (std::find(names.begin(), names.end(), chosen) == names.end())
            throw InputError(path + ": no PySPH particle array '" + chosen + "'; the file has: " +
                             joinNames(names));
        if (!linkExists(particles, chosen + "/arrays"))
            throw InputError(path + ": PySPH array '" + chosen + "' has no 'arrays' group");
        const H5::Group arrays = particles.openGroup(chosen + "/arrays");

        // Every stored 1-D property, by name.
        std::map<std::string, std::vector<double>> props;
        for (const std::string& prop : groupMembers(arrays, H5G_DATASET)) {
            const H5::DataSet ds = arrays.openDataSet(prop);
            if (!storedFlag(ds) || strideOf(ds) != 1) continue;  // placeholder / multi-component
            std::vector<double> values;
            if (readVector(ds, path, "PySPH property " + chosen + "/" + prop, values))
                props[prop] = std::move(values);
        }
        const std::string where = path + ": PySPH array '" + chosen + "'";
        for (const char* c : {"x", "y", "z"})
            if (!props.count(c)) throw InputError(where + " has no stored coordinate '" + c + "'");
        const std::size_t n = props["x"].size();
        if (props["y"].size() != n || props["z"].size() != n)
            throw InputError(where + ": x, y, z have different lengths");
        auto take = [&](const char* name) -> std::vector<double> {
            auto it = props.find(name);
            if (it == props.end()) return {};
            if (it->second.size() != n)
                throw InputError(where + ": property '" + name + "' has " +
                                 std::to_string(it->second.size()) +
                                 " values for " + std::to_string(n) + " particles");
            std::vector<double> v = std::move(it->second);
            props.erase(it);
            return v;
        };

        ParticleFrame frame;
        frame.position_is_double = true;
        const std::vector<double> x = take("x"), y = take("y"), z = take("z");
        frame.position.resize(n);
        double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
        for (std::size_t i = 0; i < n; ++i) {
            frame.position[i] = Vec3d(x[i], y[i], z[i]);
            zmin = std::min(zmin, z[i]);
            zmax = std::max(zmax, z[i]);
        }
        const bool twoD = n > 1 && zmin == zmax;

        const std::vector<double> u = take("u"), v = take("v"), w = take("w");
        if (!u.empty() && !v.empty() && !w.empty()) {
            frame.velocity.resize(n);
            for (std::size_t i = 0; i < n; ++i)
                frame.velocity[i] = Vec3f(float(u[i]), float(v[i]), float(w[i]));
        }
        const std::vector<double> rho = take("rho"), m = take("m");
        frame.density.assign(rho.begin(), rho.end());
        frame.mass.assign(m.begin(), m.end());
        std::vector<double> gid = take("gid");
        if (gid.empty()) gid = take("id");  // user-added integer ids, when there is no gid
        if (!gid.empty()) idsFromDoubles(gid, frame.id);
        // h stays in `extra` (kept for round trips) and feeds the radius fallback.
        std::vector<double> h;
        if (props.count("h") && props["h"].size() == n) h = props["h"];
        frame.particle_radius = pysphRadiusEstimate(m, rho, h, twoD);
        for (auto& kv : props)
            if (kv.second.size() == n && extraNameAllowed(kv.first))
                frame.extra[kv.first] = std::move(kv.second);

        if (linkExists(file, "solver_data")) {
            const H5::Group solver = file.openGroup("solver_data");
            if (solver.attrExists("t")) {
                const H5::Attribute t = solver.openAttribute("t");
                const H5T_class_t cls = t.getTypeClass();
                if ((cls == H5T_FLOAT || cls == H5T_INTEGER) && t.getSpace().getSimpleExtentNpoints() == 1)
                    t.read(H5::PredType::NATIVE_DOUBLE, &frame.time);
            }
        }
        return frame;
    } catch (const H5::Exception& e) {
        throw InputError(path + ": cannot read PySPH file: " + e.getDetailMsg());
    }
}

}  // namespace aniso
