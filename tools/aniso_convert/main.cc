// aniso_convert: converts one frame of any supported particle file (classic BGEO V5, legacy
// VTK, PySPH HDF5, OpenVDB points, H5Part) to our H5Part cache (one Step#0, written atomically).
// Exit codes (core/Errors.h): 0 ok, 2 usage, 3 input, 4 output or out of memory, 1 internal error.
#include "cache/H5PartCache.h"
#include "cache/ParticleValidation.h"
#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "formats/ParticleFileReader.h"
#include "vdb/VdbPointsReader.h"
#include "../common/ExitCodes.h"
#include "../common/ReadIsolation.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>

using namespace aniso;

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int main(int argc, char** argv) {
    const std::time_t startedAt = std::time(nullptr);
    std::signal(SIGXFSZ, SIG_IGN);  // past RLIMIT_FSIZE a write fails (EFBIG, exit 4) instead of killing us
    std::string input, output, pysphArray, vdbPointsGrid;
    double radius = std::numeric_limits<double>::quiet_NaN();
    double fps = std::numeric_limits<double>::quiet_NaN();
    std::int64_t frameNumber = ParticleFrame::kNoFrame;
    bool quiet = false;

    CLI::App app{
        "Converts one frame of a particle file to an H5Part cache that vdb_aniso_mesh, ParaView and\n"
        "VisIt read. The input format is detected from the file's content, not its extension:\n"
        "classic Houdini BGEO V5 (gzip or plain; partio, SPlisHSPlasH, .bhclassic), legacy VTK\n"
        "(ASCII or binary; POLYDATA / UNSTRUCTURED_GRID), PySPH .hdf5 output, OpenVDB points\n"
        "(.vdb with a PointDataGrid), or H5Part.\n"
        "Example: aniso_convert dam_break_frame_9.bgeo dam_break.0009.h5part --radius 0.025 --frame 9\n",
        "aniso_convert"};
    app.add_option("INPUT", input, "Particle file to read (format detected by content)")->required();
    app.add_option("OUTPUT", output, "H5Part file to write (use the extension .h5part)")->required();
    app.add_option("--radius", radius, "Particle radius R in world units (see below)")
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                char* end = nullptr;
                const double v = std::strtod(text.c_str(), &end);
                return (end != text.c_str() && *end == '\0' && std::isfinite(v) && v > 0)
                           ? std::string()
                           : "must be a positive number in world units, got '" + text + "'";
            },
            "R>0", "positive"));
    app.add_option("--frame", frameNumber, "Frame number N (integer, see below)");
    app.add_option("--fps", fps, "Frames per second F, stored as fps (see below)")->check(CLI::PositiveNumber);
    app.add_option("--pysph-array", pysphArray, "PySPH particle array to read (default: fluid)");
    app.add_option("--vdb-points-grid", vdbPointsGrid,
                   "OpenVDB PointDataGrid to read (default: the first by name)");
    app.add_flag("-q,--quiet", quiet, "Print only errors (default: a summary line on stdout)");
    app.footer(
        "Options in detail:\n"
        "  OUTPUT         One Step#0, written to a temporary name in the same folder and then\n"
        "                 renamed, so a killed run never leaves a partial file. ParaView\n"
        "                 recognises H5Part only by the extension .h5part.\n"
        "  --radius R     Particle radius in world units (the input's length unit; metres in\n"
        "                 our scenes), stored as the cache's particle_radius. Required for BGEO\n"
        "                 and VTK input, which store none (the splashsurf frames in the\n"
        "                 repository's tests/data/external use 0.025). PySPH input gets an\n"
        "                 estimate, r = 0.5 * cbrt(median(m/rho)) (sqrt for 2-D data), else\n"
        "                 median(h)/2; --radius replaces it. For H5Part input it replaces the\n"
        "                 stored radius (with a warning).\n"
        "  --frame N      Picks frame N from a multi-step H5Part input (by its frame attribute,\n"
        "                 else step index N) and stores N as the output's frame number.\n"
        "                 Default: Step#0, and the input's own frame number if it has one.\n"
        "  --fps F        Stored as the cache's fps (replaces the input's). When the input\n"
        "                 stores no time, TimeValue is (N - 1) / F, Houdini's frameToTime\n"
        "                 (frame 1 at t = 0), as aniso_sph and the Houdini export write it.\n"
        "  --pysph-array  PySPH files hold several arrays (fluid, boundary, ...). Default:\n"
        "                 'fluid', else the only array; otherwise the error lists the names.\n"
        "  --vdb-points-grid NAME\n"
        "                 A .vdb may hold several PointDataGrids: default the first by name\n"
        "                 (as vdb_print lists them). Read: P in world space (the grid's\n"
        "                 transform), v, id, radius = median of pscale (else --radius), and\n"
        "                 frame / fps / time metadata.\n"
        "Units in the output: positions in world units, velocity in world units per second,\n"
        "density kg/m^3, mass kg, TimeValue seconds (as the input stores them; no scaling).\n"
        "Exit codes: 0 written; 1 internal error; 2 bad command line, or no radius for an input\n"
        "that stores none; 3 input missing, unreadable or invalid (also non-finite positions);\n"
        "4 output could not be written, or out of memory (an allocation failed).");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        std::cout << app.help();
        return kExitOk;
    } catch (const CLI::ParseError& e) {
        std::cerr << "aniso_convert: " << e.what() << "\nRun 'aniso_convert --help' for the options.\n";
        return kExitUsage;
    }

    registerVdbPointsReader();  // .vdb PointDataGrids (aniso_vdb_points)
    try {
        // Detection first: a missing radius is reported before the data is read.
        const ParticleFormat format = detectParticleFormat(input);
        const bool storesNoRadius = format == ParticleFormat::BgeoV5 || format == ParticleFormat::VtkLegacy;
        if (storesNoRadius && !std::isfinite(radius))
            throw UsageError(input + ": " + formatName(format) +
                             " stores no particle radius: pass --radius R (world units)");

        ReadOptions options;
        options.frame = frameNumber;
        options.pysphArray = pysphArray;
        options.vdbPointsGrid = vdbPointsGrid;
        options.isolateHdf5 = tool::isolatedReadsFromEnvironment();
        ParticleFrame frame = readParticleFile(input, options);  // throws InputError for Unknown
        validateFrame(frame, input, /*dropInvalid=*/false);

        if (std::isfinite(radius)) {
            if (format == ParticleFormat::H5Part && frame.hasRadius() && frame.particle_radius != radius &&
                !quiet)
                std::cerr << "aniso_convert: warning: " << input << " stores particle_radius "
                          << frame.particle_radius << "; writing --radius " << radius << " instead\n";
            frame.particle_radius = radius;
        }
        if (!frame.hasRadius())
            throw UsageError(input + ": no particle radius in the file and none could be estimated: "
                             "pass --radius R (world units)");
        if (frameNumber != ParticleFrame::kNoFrame) frame.frame = frameNumber;
        if (std::isfinite(fps)) frame.fps = fps;  // the writer derives TimeValue when there is none

        if (!quiet && !endsWith(output, ".h5part"))
            std::cerr << "aniso_convert: warning: " << output
                      << " does not end in .h5part; ParaView will not recognise it by name\n";

        ensureParentDirectory(output);
        removeStaleTemporaries(std::filesystem::path(output).parent_path().string(), startedAt);
        writeH5Part(output, frame);
        if (!quiet)
            std::printf("%s (%s): %zu particles, radius %g -> %s\n", input.c_str(), formatName(format),
                        frame.size(), frame.particle_radius, output.c_str());
        return kExitOk;
    } catch (...) {
        const tool::ExitStatus status = tool::currentExitStatus();
        if (status.kind == tool::ExitKind::OutOfMemory)
            std::cerr << "aniso_convert: out of memory (an allocation failed) reading " << input << '\n';
        else if (status.kind == tool::ExitKind::Internal)
            std::cerr << "aniso_convert: internal error: " << status.message << '\n';
        else
            std::cerr << "aniso_convert: " << status.message << '\n';
        return status.code;
    }
}
