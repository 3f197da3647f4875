// Tiny HDF5 C-API helpers for tests: build files our writer never writes (bad layouts).
#pragma once

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace rawh5 {

/// Creates (truncates) `path`; closes on destruction.
struct File {
    hid_t id;
    explicit File(const std::string& path) : id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
        if (id < 0) throw std::runtime_error("rawh5: cannot create " + path);
    }
    ~File() { H5Fclose(id); }
};

/// Creates group `name` in `loc`; closes on destruction.
struct Group {
    hid_t id;
    Group(hid_t loc, const std::string& name) : id(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) {
        if (id < 0) throw std::runtime_error("rawh5: cannot create group " + name);
    }
    ~Group() { H5Gclose(id); }
};

/// Dataset `name` of file type `type` and shape `dims`, values converted from double.
inline void dataset(hid_t loc, const std::string& name, hid_t type, const std::vector<double>& values,
                    std::vector<hsize_t> dims = {}) {
    if (dims.empty()) dims = {values.size()};
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t ds = H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (ds < 0) throw std::runtime_error("rawh5: cannot create dataset " + name);
    if (!values.empty()) H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(ds);
    H5Sclose(space);
}

/// Scalar numeric attribute of file type `type`.
inline void attribute(hid_t loc, const std::string& name, hid_t type, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
    H5Aclose(a);
    H5Sclose(space);
}

/// A valid-looking step: x y z of `type` with `n` points, TimeValue float64.
inline void step(hid_t file, const std::string& name, std::size_t n, hid_t type = H5T_IEEE_F32LE) {
    Group g(file, name);
    attribute(g.id, "TimeValue", H5T_IEEE_F64LE, 0.0);
    std::vector<double> v(n, 1.0);
    for (const char* axis : {"x", "y", "z"}) dataset(g.id, axis, type, v);
}

}  // namespace rawh5
