// The Python module `vdb_aniso_mesh`: numpy arrays in, the surface out (vdb/ReconstructSurface.h).
//
//   import vdb_aniso_mesh as vam
//   mesh = vam.reconstruct(points, radius=0.025, method="wang", velocities=v)
//   mesh.vertices (n, 3) float32, mesh.triangles (m, 3) uint32, mesh.normals, mesh.velocities
//
// The work runs on a worker thread with the GIL released; the calling thread waits, and every
// 20 ms takes the GIL to check for signals (Ctrl-C: KeyboardInterrupt) and to ask the caller's
// `interrupter`; either stops the work through an OpenVDB interrupter the stages ask.
#include "PythonSettings.h"

#include "core/Errors.h"
#include "vdb/ReconstructSurface.h"
#include "vdb/VdbWriter.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <tbb/global_control.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

namespace py = pybind11;
using namespace aniso;

namespace {

PyObject* gInterrupted = nullptr;  ///< vdb_aniso_mesh.Interrupted (a KeyboardInterrupt)

/// An array argument kept alive for the call, with its view.
struct Vec3Input {
    py::array array;
    Vec3ArrayView view;
};
struct ScalarInput {
    py::array array;
    ScalarArrayView view;
};

std::string shapeText(const py::array& a) {
    std::string text = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) text += (i ? ", " : "") + std::to_string(a.shape(i));
    return text + (a.ndim() == 1 ? ",)" : ")");
}

/// float32 kept as it is (the precision checks see it), anything else as float64, C order.
template <typename View>
std::pair<py::array, View> floatArray(const py::handle& object, const char* name) {
    py::array any = py::array::ensure(object);
    if (!any) throw py::value_error(std::string(name) + ": expected an array of numbers");
    if (any.dtype().kind() != 'f' && any.dtype().kind() != 'i' && any.dtype().kind() != 'u')
        throw py::value_error(std::string(name) + ": expected numbers, got dtype " +
                              py::str(any.dtype()).cast<std::string>());
    if (any.dtype().is(py::dtype::of<float>())) {
        auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
        return {a, View(a.data(), std::size_t(a.size()))};
    }
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(any);
    return {a, View(a.data(), std::size_t(a.size()))};
}

Vec3Input vec3Array(const py::handle& object, const char* name, std::optional<std::size_t> count) {
    auto [array, flat] = floatArray<ScalarArrayView>(object, name);
    if (array.ndim() != 2 || array.shape(1) != 3)
        throw py::value_error(std::string(name) + ": expected shape (n, 3), got " + shapeText(array));
    const std::size_t n = std::size_t(array.shape(0));
    if (count && n != *count)
        throw py::value_error(std::string(name) + ": " + std::to_string(n) + " rows for " + std::to_string(*count) +
                              " points");
    Vec3Input in{array, {}};
    if (array.dtype().is(py::dtype::of<float>())) in.view = Vec3ArrayView(static_cast<const float*>(array.data()), n);
    else in.view = Vec3ArrayView(static_cast<const double*>(array.data()), n);
    return in;
}

ScalarInput scalarArray(const py::handle& object, const char* name, std::size_t count) {
    auto [array, view] = floatArray<ScalarArrayView>(object, name);
    if (array.ndim() != 1 || std::size_t(array.shape(0)) != count)
        throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(count) + ",), got " +
                              shapeText(array));
    return {array, view};
}

/// Raised as Python's KeyboardInterrupt subclass vam.Interrupted when the caller's interrupter
/// said stop.
class FlagInterrupter : public openvdb::util::NullInterrupter {
public:
    bool wasInterrupted(int = -1) override { return stop.load(std::memory_order_relaxed); }
    std::atomic<bool> stop{false};
};

/// n rows of 3 values of type T copied from contiguous 3-vectors.
template <typename T, typename Row>
py::array_t<T> rows3(const std::vector<Row>& values) {
    static_assert(sizeof(Row) == 3 * sizeof(T), "rows of 3 packed values");
    py::array_t<T> out({py::ssize_t(values.size()), py::ssize_t(3)});
    if (!values.empty()) std::memcpy(out.mutable_data(), values.data(), values.size() * sizeof(Row));
    return out;
}

[[noreturn]] void raise(PyObject* type, const std::string& message) {
    PyErr_SetString(type, message.c_str());
    throw py::error_already_set();
}

/// Rethrows the work's exception as the Python exception it means (GIL held).
[[noreturn]] void rethrowAsPython(std::exception_ptr error) {
    try {
        std::rethrow_exception(error);
    } catch (const SettingError& e) {
        throw py::value_error(python::keywordMessage(e));
    } catch (const UsageError& e) {
        throw py::value_error(e.what());
    } catch (const InputError& e) {
        throw py::value_error(e.what());
    } catch (const MemoryLimitError& e) {
        raise(PyExc_MemoryError, e.what());
    } catch (const OutputError& e) {
        raise(PyExc_OSError, e.what());
    } catch (const Interrupted& e) {
        raise(gInterrupted, e.what());
    }
}

/// Runs `work` on a worker thread with the GIL released; polls signals and `interrupter` from
/// this thread every 20 ms and sets `flag` when either says stop. Rethrows (GIL held) the
/// signal's or the interrupter's Python exception, else the callbacks', else the work's.
void runInterruptibly(const std::function<void()>& work, FlagInterrupter& flag, const py::object& interrupter,
                      std::exception_ptr& callbackError) {
    std::exception_ptr workError, hostError;
    std::mutex mutex;
    std::condition_variable doneSignal;
    bool done = false;
    {
        py::gil_scoped_release release;
        std::thread worker([&] {
            try {
                work();
            } catch (...) {
                workError = std::current_exception();
            }
            std::lock_guard<std::mutex> lock(mutex);
            done = true;
            doneSignal.notify_all();
        });
        for (;;) {
            {
                std::unique_lock<std::mutex> lock(mutex);
                if (doneSignal.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) break;
            }
            if (flag.stop) continue;
            py::gil_scoped_acquire acquire;
            try {
                if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C: KeyboardInterrupt
                if (!interrupter.is_none() && py::bool_(interrupter())) flag.stop = true;
            } catch (...) {
                hostError = std::current_exception();
                flag.stop = true;
            }
        }
        worker.join();
    }
    if (hostError) std::rethrow_exception(hostError);
    if (callbackError) std::rethrow_exception(callbackError);
    if (workError) rethrowAsPython(workError);
}

py::object reconstruct(const py::object& points, const py::object& velocities, const py::object& radii,
                       const py::object& masses, const py::object& densities, const py::object& vdbPath,
                       bool vdbDensity, bool grids, const py::object& progress, const py::object& interrupter,
                       int threads, bool dropInvalid, const py::kwargs& kwargs) {
    const SurfaceSettings settings = python::settingsFromKeywords(kwargs);
    if (threads < 0) throw py::value_error("threads " + std::to_string(threads) + ": must be >= 0 (0: every core)");

    const Vec3Input positions = vec3Array(points, "points", std::nullopt);
    const std::size_t n = positions.view.size();
    ParticleArrays particles;
    particles.positions = positions.view;
    std::optional<Vec3Input> v;
    std::optional<ScalarInput> r, m, rho;
    if (!velocities.is_none()) particles.velocities = (v = vec3Array(velocities, "velocities", n))->view;
    if (!radii.is_none()) particles.radii = (r = scalarArray(radii, "radii", n))->view;
    if (!masses.is_none()) particles.masses = (m = scalarArray(masses, "masses", n))->view;
    if (!densities.is_none()) particles.densities = (rho = scalarArray(densities, "densities", n))->view;

    const std::string vdb = vdbPath.is_none() ? "" : py::str(vdbPath).cast<std::string>();
    py::object pyopenvdb = py::none();
    if (grids) {
        try {
            pyopenvdb = py::module_::import("pyopenvdb");
        } catch (const py::error_already_set&) {
            throw py::value_error("grids=True needs pyopenvdb (Debian's python3-openvdb); give vdb_path to write "
                                  "the grids to a .vdb instead");
        }
    }

    FlagInterrupter flag;
    std::exception_ptr callbackError;
    ReconstructOptions options;
    options.interrupter = &flag;
    options.buildLevelSet = !vdb.empty() || grids;
    options.buildVelocities = true;
    options.dropInvalid = dropInvalid;
    if (!progress.is_none())
        options.progress = [&progress, &flag, &callbackError](const std::string& stage, double fraction) {
            py::gil_scoped_acquire acquire;
            if (callbackError) return;
            try {
                progress(stage, fraction);
            } catch (...) {  // the caller's exception stops the work and is raised
                callbackError = std::current_exception();
                flag.stop = true;
            }
        };
    StageTimer timer;
    options.timer = &timer;

    SurfaceResult result;
    std::size_t dropped = 0;
    std::optional<tbb::global_control> threadLimit;
    if (threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    const std::string gridsPath = vdb;
    runInterruptibly(
        [&] {
            result = reconstructSurface(particles, settings, options, &dropped);
            if (!gridsPath.empty()) {
                VdbWriteOptions write;
                write.withDensity = vdbDensity;
                write.metadata = {{"creator", std::string("vdb_aniso_mesh ") + ANISO_VERSION + " (python)"},
                                  {"aniso_method", std::string(methodName(settings.method))}};
                writeVdb(result, gridsPath, write);
            }
        },
        flag, interrupter, callbackError);

    py::dict out;
    const TriangleMesh& mesh = result.mesh;
    out["vertices"] = rows3<float>(mesh.vertices);
    out["normals"] = rows3<float>(mesh.normals);
    out["triangles"] = rows3<std::uint32_t>(mesh.triangles);
    out["velocities"] = mesh.velocities.empty() ? py::object(py::none()) : py::object(rows3<float>(mesh.velocities));
    out["origin"] = py::make_tuple(mesh.origin.x(), mesh.origin.y(), mesh.origin.z());
    out["particles"] = result.particles;
    out["dropped"] = dropped;
    out["near_surface_particles"] = result.nearSurfaceParticles;
    out["active_voxels"] = result.activeVoxels;
    out["stage_seconds"] = timer.stages();
    out["vdb_path"] = vdb.empty() ? py::object(py::none()) : py::object(py::str(vdb));
    out["grids"] = py::none();
    if (grids) {
        // Handed over through a .vdb: pyopenvdb's grids are Boost.Python objects of its own build.
        std::string path = vdb;
        py::object tempfile = py::module_::import("tempfile"), os = py::module_::import("os");
        if (path.empty()) {
            py::tuple handle = tempfile.attr("mkstemp")(py::arg("suffix") = ".vdb");
            os.attr("close")(handle[0]);
            path = handle[1].cast<std::string>();
            VdbWriteOptions write;
            write.withDensity = vdbDensity;
            writeVdb(result, path, write);
        }
        out["grids"] = pyopenvdb.attr("readAll")(path)[py::int_(0)];
        if (vdb.empty()) os.attr("remove")(path);
    }
    return py::module_::import("types").attr("SimpleNamespace")(**out);
}

}  // namespace

PYBIND11_MODULE(vdb_aniso_mesh, m) {
    m.doc() = "Surfaces from particles with anisotropic kernels (Yu & Turk 2013, Wang et al. 2016): numpy "
              "arrays in, a triangle mesh (and OpenVDB grids) out.";
    m.attr("__version__") = ANISO_VERSION;
    gInterrupted = py::exception<Interrupted>(m, "Interrupted", PyExc_KeyboardInterrupt).release().ptr();
    m.def("settings_table", &python::settingsTableAsList,
          "The parameters, one dict each (keyword, name, symbol, type, unit, range, low, high, default, choices, "
          "description, cost, help): the keyword arguments of reconstruct().");
    m.def("reconstruct", &reconstruct, py::arg("points"), py::kw_only(), py::arg("velocities") = py::none(),
          py::arg("radii") = py::none(), py::arg("masses") = py::none(), py::arg("densities") = py::none(),
          py::arg("vdb_path") = py::none(), py::arg("vdb_density") = false, py::arg("grids") = false,
          py::arg("progress") = py::none(), py::arg("interrupter") = py::none(), py::arg("threads") = 0,
          py::arg("drop_invalid") = false,
          R"(Reconstructs the surface of particles.

points: (n, 3) positions, world units (float32 kept, other numbers as float64).
velocities: (n, 3) world units per second, optional: the mesh's velocities (motion blur).
radii: (n,) per-particle radii (Houdini's pscale), optional; all equal (the method has one radius r),
    used when radius is not given. masses, densities: (n,), optional (particle volumes m / rho).
vdb_path: write the grids (level set 'surface', 'v'; with vdb_density the colour field 'density').
grids: hand the grids to pyopenvdb (needs pyopenvdb). progress(stage, fraction): called after each
stage; an exception it raises stops the work and is raised. interrupter(): polled every 20 ms;
True stops the work (vdb_aniso_mesh.Interrupted, a KeyboardInterrupt). Ctrl-C stops it too.
threads: worker threads, 0: every core. drop_invalid: drop particles with NaN / Inf values.
Settings: every row of settings_table() as a keyword (radius, method, voxel_size, ...), with the
same defaults and ranges as the command line; out of range or malformed: ValueError naming it.

Returns a namespace: vertices (m, 3) float32 relative to origin (zero unless the fluid is far from
the world origin), normals (m, 3) float32, triangles (k, 3) uint32 (counter-clockwise seen from
outside), velocities (m, 3) float32 or None, origin, particles, dropped, near_surface_particles,
active_voxels, stage_seconds, vdb_path, grids (pyopenvdb grids or None).)");
}
