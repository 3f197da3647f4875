// H5Part read tile by tile: hyperslab reads of runs of particles (see the header).
#include "cache/H5PartTileReader.h"

#include "cache/H5PartRead.h"
#include "cache/Hdf5Lock.h"
#include "core/ParticleValidation.h"

#include <algorithm>
#include <cmath>
#include <new>

namespace aniso {

using namespace h5part;

struct H5PartTileReader::Open {
    Reader r;
    Hid file, group;
    std::string names[3];
    Hid xyz[3], velocity[3], density, mass;
    bool hasVelocity = false, hasDensity = false, hasMass = false;
    bool ieeeFloatPositions = true;  ///< x, y, z all IEEE float32 (read as float, widened exactly)
    hsize_t stored = 0;
    ParticleFrame attributes;
    std::vector<std::size_t> invalid;  ///< dropped particles, ascending
    Vec3d lowest = Vec3d::Zero(), highest = Vec3d::Zero();
    hsize_t run = kH5PartRunParticles;  ///< particles a run

    /// Values [first, first + count) of `ds` converted to `memType` into `out`.
    void readRange(const Hid& ds, const std::string& name, hid_t memType, hsize_t first, hsize_t count, void* out) const {
        if (count == 0) return;
        Hid fileSpace(H5Dget_space(ds.get()), H5Sclose);
        Hid memSpace(H5Screate_simple(1, &count, nullptr), H5Sclose);
        if (!fileSpace.valid() || !memSpace.valid() ||
            H5Sselect_hyperslab(fileSpace.get(), H5S_SELECT_SET, &first, nullptr, &count, nullptr) < 0 ||
            H5Dread(ds.get(), memType, memSpace.get(), fileSpace.get(), H5P_DEFAULT, out) < 0)
            failRead(r, ds.get(), name);
    }
};

namespace {

/// The buffers of one run of particles.
struct Run {
    std::vector<double> axis[3];
    std::vector<float> stored[3];  ///< IEEE float32 positions as stored
    std::vector<Vec3d> position;
    std::vector<float> velocity[3], density, mass;

    void readPositions(const H5PartTileReader::Open& o, hsize_t first, hsize_t count) {
        position.resize(count);
        if (o.ieeeFloatPositions) {  // read as stored, widened here: the values HDF5's conversion gives, 30 % less CPU
            for (int a = 0; a < 3; ++a) {
                stored[a].resize(count);
                o.readRange(o.xyz[a], o.names[a], H5T_NATIVE_FLOAT, first, count, stored[a].data());
            }
            for (std::size_t i = 0; i < count; ++i) position[i] = Vec3d(stored[0][i], stored[1][i], stored[2][i]);
            return;
        }
        for (int a = 0; a < 3; ++a) {
            axis[a].resize(count);
            o.readRange(o.xyz[a], o.names[a], H5T_NATIVE_DOUBLE, first, count, axis[a].data());
        }
        for (std::size_t i = 0; i < count; ++i) position[i] = Vec3d(axis[0][i], axis[1][i], axis[2][i]);
    }
    /// velocity, density and mass of [first, first + count), those the frame has.
    void readOthers(const H5PartTileReader::Open& o, hsize_t first, hsize_t count) {
        if (o.hasVelocity)
            for (int a = 0; a < 3; ++a) {
                velocity[a].resize(count);
                o.readRange(o.velocity[a], "velocity_" + std::to_string(a), H5T_NATIVE_FLOAT, first, count, velocity[a].data());
            }
        if (o.hasDensity) density.resize(count), o.readRange(o.density, "density", H5T_NATIVE_FLOAT, first, count, density.data());
        if (o.hasMass) mass.resize(count), o.readRange(o.mass, "mass", H5T_NATIVE_FLOAT, first, count, mass.data());
    }
};

/// Runs `body` under the HDF5 lock with HDF5's printing off, allocation failures as InputError.
template <typename F>
auto locked(const Reader& r, F&& body) {
    Hdf5Lock lock;
    quietHdf5();
    try {
        return body();
    } catch (const std::bad_alloc&) {
        r.fail("an array is too large to read (corrupt file?)");
    }
}

}  // namespace

H5PartTileReader::H5PartTileReader(const std::string& path, std::optional<std::int64_t> frame, std::size_t runParticles)
    : mOpen(new Open) {
    Open& o = *mOpen;
    o.run = std::max<hsize_t>(runParticles, 1);
    o.r.path = path;
    locked(o.r, [&] {
        o.file = openForRead(o.r);
        const int count = stepCount(o.r, o.file.get());
        const int step = frame ? stepOfFrame(o.r, o.file.get(), *frame) : 0;
        o.r.step = step;
        if (step < 0 || step >= count)
            o.r.fail("no such step (the file has " + std::to_string(count) + " steps, Step#0 .. Step#" +
                     std::to_string(count - 1) + ")");
        o.group = Hid(H5Gopen2(o.file.get(), stepName(step).c_str(), H5P_DEFAULT), H5Gclose);
        if (!o.group.valid()) o.r.fail(stepName(step) + " is not a group" + hdf5Detail());
        const hid_t g = o.group.get();
        readFrameAttributes(o.r, o.file.get(), g, o.attributes);
        const std::array<std::string, 3> coords = coordinateNames(o.r, datasetNames(g));
        DatasetInfo info;
        for (int a = 0; a < 3; ++a) {
            o.names[a] = coords[a];
            o.xyz[a] = openArray(o.r, g, coords[a], info, true, a ? &o.stored : nullptr, coords[0]);
            if (a == 0) o.stored = info.length;
            if (info.typeSize == 8) o.attributes.position_is_double = true;
            const Hid type(H5Dget_type(o.xyz[a].get()), H5Tclose);
            o.ieeeFloatPositions &= type.valid() && (H5Tequal(type.get(), H5T_IEEE_F32LE) > 0 || H5Tequal(type.get(), H5T_IEEE_F32BE) > 0);
        }
        if (hasLink(g, "id")) {
            const Hid id = openArray(o.r, g, "id", info, false, &o.stored, coords[0]);
            if (info.cls != H5T_INTEGER) o.r.fail("dataset id must be integer (int64)");
        }
        o.hasVelocity = hasLink(g, "velocity_0") && hasLink(g, "velocity_1") && hasLink(g, "velocity_2");
        if (o.hasVelocity)
            for (int a = 0; a < 3; ++a)
                o.velocity[a] = openArray(o.r, g, "velocity_" + std::to_string(a), info, false, &o.stored, coords[0]);
        if ((o.hasDensity = hasLink(g, "density"))) o.density = openArray(o.r, g, "density", info, false, &o.stored, coords[0]);
        if ((o.hasMass = hasLink(g, "mass"))) o.mass = openArray(o.r, g, "mass", info, false, &o.stored, coords[0]);
        return 0;
    });
}

H5PartTileReader::~H5PartTileReader() {
    Hdf5Lock lock;  // the identifiers close under the lock
    mOpen.reset();
}

std::size_t H5PartTileReader::storedParticles() const { return std::size_t(mOpen->stored); }

std::size_t H5PartTileReader::validate(const std::string& source, bool dropInvalid) {
    Open& o = *mOpen;
    NonFiniteParticles bad;
    Vec3d lo = Vec3d::Constant(INFINITY), hi = -lo;
    std::vector<std::size_t> invalid;
    locked(o.r, [&] {
        Run run;
        for (hsize_t first = 0; first < o.stored; first += o.run) {
            const hsize_t count = std::min<hsize_t>(o.run, o.stored - first);
            run.readPositions(o, first, count);
            run.readOthers(o, first, count);
            for (std::size_t i = 0; i < count; ++i) {
                const Vec3d& p = run.position[i];
                const bool ok = bad.add(std::size_t(first) + i, p.allFinite(),
                                        !o.hasVelocity || (std::isfinite(run.velocity[0][i]) && std::isfinite(run.velocity[1][i]) &&
                                                           std::isfinite(run.velocity[2][i])),
                                        !o.hasDensity || std::isfinite(run.density[i]), !o.hasMass || std::isfinite(run.mass[i]));
                if (!ok) {
                    if (dropInvalid) invalid.push_back(std::size_t(first) + i);
                    continue;
                }
                lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
            }
        }
        return 0;
    });
    if (bad.count() > 0 && !dropInvalid) bad.fail(frameWhere(o.attributes, source));
    o.invalid = std::move(invalid);
    if (o.stored > o.invalid.size()) o.lowest = lo, o.highest = hi;
    return o.invalid.size();
}

const ParticleFrame& H5PartTileReader::attributes() const { return mOpen->attributes; }

std::size_t H5PartTileReader::size() const { return std::size_t(mOpen->stored) - mOpen->invalid.size(); }

bool H5PartTileReader::hasVelocity() const { return mOpen->hasVelocity; }

const Vec3d& H5PartTileReader::lowest() const { return mOpen->lowest; }

const Vec3d& H5PartTileReader::highest() const { return mOpen->highest; }

void H5PartTileReader::forEachPositionRun(const std::function<void(const Vec3d*, std::size_t)>& visit) const {
    const Open& o = *mOpen;
    Run run;
    auto skip = o.invalid.begin();
    for (hsize_t first = 0; first < o.stored; first += o.run) {
        const hsize_t count = std::min<hsize_t>(o.run, o.stored - first);
        locked(o.r, [&] {
            run.readPositions(o, first, count);
            return 0;
        });
        std::size_t kept = 0;  // the dropped particles out
        for (std::size_t i = 0; i < count; ++i) {
            if (skip != o.invalid.end() && *skip == first + i) {
                ++skip;
                continue;
            }
            run.position[kept++] = run.position[i];
        }
        if (kept) visit(run.position.data(), kept);  // outside the lock: the visitor may run threads
    }
}

ParticleFrame H5PartTileReader::particlesNear(const std::function<bool(const Vec3d&)>& near) const {
    const Open& o = *mOpen;
    ParticleFrame sub = frameAttributes(o.attributes);
    sub.scene.clear();
    Run run;
    std::vector<std::size_t> picked;  // indices within the run
    auto skip = o.invalid.begin();
    locked(o.r, [&] {
        for (hsize_t first = 0; first < o.stored; first += o.run) {
            const hsize_t count = std::min<hsize_t>(o.run, o.stored - first);
            run.readPositions(o, first, count);
            picked.clear();
            for (std::size_t i = 0; i < count; ++i) {
                if (skip != o.invalid.end() && *skip == first + i) {
                    ++skip;
                    continue;
                }
                if (near(run.position[i])) picked.push_back(i);
            }
            if (picked.empty()) continue;
            // The other arrays over the picked particles' index range of the run.
            const std::size_t lo = picked.front(), span = picked.back() - lo + 1;
            run.readOthers(o, first + lo, span);
            for (const std::size_t i : picked) {
                sub.position.push_back(run.position[i]);
                const std::size_t j = i - lo;
                if (o.hasVelocity) sub.velocity.emplace_back(run.velocity[0][j], run.velocity[1][j], run.velocity[2][j]);
                if (o.hasMass) sub.mass.push_back(run.mass[j]);
                if (o.hasDensity) sub.density.push_back(run.density[j]);
            }
        }
        return 0;
    });
    return sub;
}

double H5PartTileReader::residentBytes() const { return double(mOpen->invalid.size()) * sizeof(std::size_t); }

double H5PartTileReader::readBufferBytes() const {
    // Run: 3 doubles (or floats) and a Vec3d of positions, 5 floats of the others, an index: <= 68 B a particle.
    return double(mOpen->run) * (3 * sizeof(double) + sizeof(Vec3d) + 5 * sizeof(float) + sizeof(std::size_t));
}

}  // namespace aniso
