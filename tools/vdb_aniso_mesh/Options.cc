#include "Options.h"

#include "TileRun.h"

#include "cache/AtomicFile.h"
#include "cache/FramePattern.h"
#include "core/Errors.h"
#include "core/MemoryBudget.h"
#include "surface/SettingsTable.h"
#include "surface/SurfaceMemory.h"
#include "../common/MemoryLimit.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <stdexcept>

namespace aniso::tool {

namespace {

namespace fs = std::filesystem;

const char* const kDescription =
    "vdb_aniso_mesh " ANISO_VERSION
    ": turns SPH particle caches into smooth surfaces (an OpenVDB level set and/or an OBJ mesh)\n"
    "with anisotropic kernels (Yu & Turk 2013; Wang et al. 2016 by default).";

const char* const kFooter = R"(Inputs: H5Part caches (our format), PySPH HDF5 output, Houdini BGEO V5, legacy VTK
point files and OpenVDB points (.vdb: its PointDataGrid, the first by name), detected by content.

Lengths (--radius, --voxel-size, --kernel-radius, --neighbour-radius) are in world units
(the cache's units, metres in our scenes), or in multiples of the particle radius r when
written with a trailing 'r' ("0.5r"). r is --radius if given, else the cache's
particle_radius attribute; without either, the run stops with exit code 2.

Frame patterns (in INPUT, --vdb, --obj, --ply, --usd, --stats): $F (not padded), $F4 (zero-padded to
4 digits, $F2..$F9), #### (one digit per '#'), %04d or %d. Quote them in the shell.
Frames: --frames 1-240, 1-240x2 (every 2nd), 1-10,20,30-40; --frame N for one frame (one
farm task). INPUT without a pattern and --frame N: frame N of a multi-step file (by its
frame attribute, else step index); without --frame: its first step.

Outputs are written atomically (a temporary file, then a rename): a full disk, a quota or a
kill leaves complete files or none (exit 4 names the file). Devices, FIFOs and /dev/stdout
are written in place; symbolic links are followed. Missing folders are created. An empty
frame (no particles) writes an empty OBJ and a VDB with an empty surface grid; it is not an
error.

Exit codes:
  0  every requested frame was written (or skipped by --skip-existing)
  1  internal error (a bug: please report it with the command line)
  2  bad command line or settings; nothing was read
  3  an input file is missing, unreadable or invalid (with --continue-on-error:
     reported at the end, after the other frames were done)
  4  an output could not be made: a file could not be written (permissions, disk
     full), or the frame needs more memory than the process may use (refused before
     the big allocations, the estimate and the limit named: see --memory-limit), or
     an allocation failed
  5  interrupted by SIGINT/SIGTERM; frames finished before are kept

Examples:
  vdb_aniso_mesh 'cache/fluid.$F4.h5part' --frames 1-240 --vdb 'mesh/fluid.$F4.vdb' \
      --obj 'mesh/fluid.$F4.obj' --stats mesh/stats.json --skip-existing
  vdb_aniso_mesh fluid.h5part --frame 12 --method yu-turk --voxel-size 0.0125 \
      --kernel-radius 4r --obj fluid.0012.obj --threads 8 -v)";

/// Option values CLI11 stores as text; converted and checked after parsing.
struct RawOptions {
    std::map<std::string, std::string> settingTexts;  ///< lengths and names, by SurfaceSettings field
    std::string frames, vdbCompression, usdUpAxis, tiles, tile;
    std::int64_t frame = 0;
};

std::string defaultText(const std::string& text) { return " Default: " + text + "."; }

/// "NxMxK", each 1..64.
std::array<int, 3> parseTiles(const std::string& text) {
    std::array<int, 3> n{};
    char rest = 0;
    if (std::sscanf(text.c_str(), "%dx%dx%d%c", &n[0], &n[1], &n[2], &rest) != 3 ||
        text.find_first_not_of("0123456789x") != std::string::npos)
        throw UsageError("--tiles " + text + ": must be NxMxK (three whole numbers, e.g. 2x2x2)");
    for (const int k : n)
        if (k < 1 || k > 64) throw UsageError("--tiles " + text + ": each count must be in 1..64");
    return n;
}

/// CLI11's layout with only the value name after an option (no "Excludes:", "Needs:" noise:
/// the descriptions say it).
class HelpFormatter : public CLI::Formatter {
public:
    std::string make_option_opts(const CLI::Option* opt) const override {
        if (opt->get_type_size() == 0 || opt->get_type_name().empty()) return "";
        return " " + opt->get_type_name();
    }
};

void addInputOutputOptions(CLI::App& app, Options& o, RawOptions& raw) {
    app.add_option("INPUT", o.input, "Particle cache file or frame pattern (see below).")->type_name("PATH");
    auto* frames = app.add_option("--frames", raw.frames,
                                  "Frames to do: 1-240, 1-240x2, 1-10,20. Needs a frame pattern in the outputs.")
                       ->type_name("LIST");
    app.add_option("--frame", raw.frame, "One frame (a farm task); also picks the frame of a multi-step file (excludes --frames).")
        ->type_name("N")
        ->excludes(frames);
    auto* vdb = app.add_option("--vdb", o.vdbPath, "Write the level set grid 'surface' to this .vdb file.")
                    ->type_name("PATH");
    app.add_option("--obj", o.objPath, "Write the triangle mesh to this .obj file (world units).")->type_name("PATH");
    app.add_option("--ply", o.plyPath,
                   "Write the mesh as binary PLY (x y z, nx ny nz, and vx vy vz in world units per second\n"
                   "when the cache has velocities: per-vertex motion blur).")
        ->type_name("PATH");
    auto* usd = app.add_option("--usd", o.usdPath,
                               "Write the frame as a USD stage (.usda text): a UsdGeomMesh (points, normals, and\n"
                               "velocities in world units per second when the cache has velocities) and, with --vdb,\n"
                               "a UsdVolVolume whose OpenVDBAsset fields reference the .vdb's grids. Numbered frames\n"
                               "are time samples at the frame number: tools/usd/usd_sequence.py makes one stage of them.")
                    ->type_name("PATH");
    app.add_option("--usd-meters-per-unit", o.usdMetersPerUnit,
                   "The USD stage's metersPerUnit: metres per world unit, > 0." + defaultText("1 (metres, as in our scenes)"))
        ->type_name("M")
        ->needs(usd);
    app.add_option("--usd-up-axis", raw.usdUpAxis, "The USD stage's upAxis." + defaultText("Y (our scenes' gravity is -y)"))
        ->type_name("Y|Z")
        ->needs(usd);
    app.add_flag("--density", o.density,
                 "Also write the colour field phi as the fog grid 'density' in [0, 1]:\n"
                 "clamp(phi / (2 iso), 0, 1), 0.5 on the surface (needs --vdb).")
        ->needs(vdb);
    app.add_flag("--half", o.vdbHalf,
                 "Store the .vdb's float values as 16-bit halves (Houdini's \"Save to 16-bit\"): relative error\n"
                 "<= 2^-11, i.e. the level set's zero moves by at most 0.0015 voxel; smaller files.")
        ->needs(vdb);
    app.add_option("--vdb-compression", raw.vdbCompression,
                   "How the .vdb's voxels are compressed: blosc (fast, OpenVDB >= 3, Houdini >= 15), zip\n"
                   "(smaller, slower, every reader) or none." + defaultText("blosc"))
        ->type_name("blosc|zip|none")
        ->needs(vdb);
    app.add_option("--stats", o.statsPath,
                   "Write per-frame statistics and the resolved settings (world units) to this JSON file.")
        ->type_name("FILE.json");
}

/// The command line's name of each setting of the table (surface/SettingsTable.h), in its
/// order, with what only the program says: its exit codes, its memory model, its default limit.
struct SettingFlag {
    const char* field;
    const char* flag;
    const char* valueName;
    const char* note = "";         ///< appended to the table's help
    const char* defaultText = "";  ///< the program's default where it differs from SurfaceSettings{}
};
const SettingFlag kSettingFlags[] = {
    {"method", "--method", "NAME"},
    {"particleRadius", "--radius", "LENGTH"},
    {"voxelSize", "--voxel-size", "LENGTH"},
    {"kernelRadius", "--kernel-radius", "LENGTH"},
    {"neighbourRadius", "--neighbour-radius", "LENGTH"},
    {"isoValue", "--iso", "VALUE"},
    {"kr", "--kr", "RATIO"},
    {"kn", "--kn", "SCALE"},
    {"nEps", "--neps", "COUNT"},
    {"lambda", "--lambda", "WEIGHT"},
    {"eta", "--eta", "RATIO"},
    {"scale", "--kernel-scale", "volume|ks"},
    {"ks", "--ks", "SCALE"},
    {"eigenSolver", "--eigen", "iterative|direct"},
    {"adaptivity", "--adaptivity", "VALUE"},
    {"halfWidthVoxels", "--half-width", "VOXELS"},
    {"maxVoxels", "--max-voxels", "COUNT", "Exit 4 when refused; see --memory-limit."},
    {"memoryLimitGiB", "--memory-limit", "GiB", "Exit 4 when refused.",
     "the memory the process may use, the smaller of its cgroup limit (memory.max, v2; memory.limit_in_bytes, "
     "v1) and the physical memory"},
    {"meshSmoothingIterations", "--mesh-smoothing-iters", "N"},
    {"meshSmoothingFeatureAngle", "--mesh-smoothing-feature-angle", "DEGREES"},
    {"sharpenEdgesIterations", "--sharpen-edges", "N"},
    {"decimationErrorVoxels", "--decimate-error", "VOXELS"},
};

const SettingFlag* flagOfSetting(const std::string& field) {
    for (const SettingFlag& f : kSettingFlags)
        if (field == f.field) return &f;
    return nullptr;
}

/// The memory model's figures (bench/memory_model.md), for --memory-limit's help.
std::string memoryModelText() {
    return "The estimate, measured (bench/memory_model.md): " + formatNumber(kBaseBytes / 1e6) + " MB + " +
           formatNumber(kBytesPerParticle) + " bytes a particle + " + formatNumber(kBytesPerKernelVoxel) +
           " bytes a voxel of the leaves (8^3 voxels) some kernel touches (with a .vdb: " +
           formatNumber(kBytesPerParticle + kBytesPerParticleLevelSet) + " and " +
           formatNumber(kBytesPerKernelVoxel + kBytesPerKernelVoxelLevelSet) +
           "; leaves inside the fluid, tiles, cost nothing), or " + formatNumber(kBytesPerLeafVisit) +
           " bytes a (leaf, particle) pair of the rasteriser where that is more.";
}

/// `text` broken at spaces into lines of at most `width` characters when it is longer than
/// `longest` (CLI11 does not wrap).
std::string wrapped(const std::string& text, std::size_t width = 100, std::size_t longest = 140) {
    if (text.size() <= longest) return text;
    std::string out, line;
    std::size_t start = 0;
    while (start < text.size()) {
        std::size_t end = text.find(' ', start);
        if (end == std::string::npos) end = text.size();
        const std::string word = text.substr(start, end - start);
        if (!line.empty() && line.size() + 1 + word.size() > width) {
            out += line + "\n";
            line.clear();
        }
        line += (line.empty() ? "" : " ") + word;
        start = end + 1;
    }
    return out + line;
}

/// One option a row of the settings table (surface/SettingsTable.h): numbers parsed by CLI11
/// into the settings, lengths and names kept as text for applyRawOptions.
void addSurfaceOptions(CLI::App& app, Options& o, RawOptions& raw) {
    for (const SettingDescriptor& d : settingsTable()) {
        const SettingFlag* f = flagOfSetting(d.field);
        if (!f) throw std::logic_error(std::string("setting ") + d.field + " has no command-line flag");
        std::string help = settingHelp(d);
        if (*f->defaultText) help = help.substr(0, help.rfind(" Default: ")) + " Default: " + f->defaultText + ".";
        if (d.real == &SurfaceSettings::memoryLimitGiB)
            help.insert(help.rfind(" Default: "), " " + memoryModelText());
        if (*f->note) help.insert(help.rfind(" Default: "), std::string(" ") + f->note);
        help = wrapped(help);
        CLI::Option* option = nullptr;
        switch (d.type) {
            case SettingType::Real: option = app.add_option(f->flag, o.settings.*d.real, help); break;
            case SettingType::Integer: option = app.add_option(f->flag, o.settings.*d.integer, help); break;
            case SettingType::Length:
            case SettingType::Choice: option = app.add_option(f->flag, raw.settingTexts[d.field], help); break;
        }
        option->type_name(f->valueName);
    }
}

void addRunOptions(CLI::App& app, Options& o, RawOptions& raw) {
    app.add_option("--threads", o.threads, "Worker threads, >= 0; 0: every core. Default: 0.")->type_name("N");
    app.add_option("--tiles", raw.tiles,
                   "Surface each frame as N x M x K tiles of whole leaves, one after the other (each\n"
                   "from its particles plus a halo): the same outputs with less memory. Default: 1x1x1,\n"
                   "and k x k x k (k = 2..8) when --memory-limit refuses a frame whole.")
        ->type_name("NxMxK");
    app.add_option("--tile", raw.tile,
                   "With --tiles: compute only tile I (0..N-1, N tiles) of each frame and write it as a\n"
                   "partial beside the first of --vdb/--obj/--ply (OUT.tileIofN.vdb and .mesh): one farm task a tile.")
        ->type_name("I/N");
    app.add_flag("--merge", o.mergeTiles,
                 "With --tiles: write each frame's outputs from its tiles' partials (every --tile I/N task\n"
                 "done, same command line); exit 3 naming the tile when one is missing or of other settings.");
    auto* verbose = app.add_flag("-v,--verbose", o.verbose, "Print a table of seconds per stage for every frame.");
    app.add_flag("-q,--quiet", o.quiet, "Print errors only: no progress line, no summary (excludes -v).")
        ->excludes(verbose);
    app.add_option_function<std::string>(
           "--progress-format",
           [&o](const std::string& name) {
               if (name == "plain") o.progressFormat = ProgressFormat::Plain;
               else if (name == "openjd") o.progressFormat = ProgressFormat::OpenJd;
               else if (name == "tractor") o.progressFormat = ProgressFormat::Tractor;
               else throw CLI::ValidationError("--progress-format " + name, "must be openjd, tractor or plain");
           },
           "Also print farm progress lines on stderr, even with -q: openjd (openjd_progress: P, and "
           "openjd_fail: REASON on failure), tractor (TR_PROGRESS NN%) or plain (none). Default: plain.")
        ->type_name("FORMAT");
    app.add_flag("--check", o.checkOnly,
                 "Check the command line (settings, frames, output paths) and exit: 0, or 2 for a usage error. "
                 "Reads and writes nothing (a farm job's first task).");
    app.add_flag("--skip-existing,--no-clobber", o.skipExisting,
                 "Skip a frame whose every requested output exists and is complete (a truncated or unreadable file is redone).");
    app.add_flag("--continue-on-error", o.continueOnError,
                 "On a missing or invalid input frame, report it and go on; exit code 3 at the end.");
    app.add_flag("--drop-invalid", o.dropInvalid,
                 "Drop particles with a NaN/Inf position, velocity, density or mass (counted in the stats). Default: such a frame is an error.");
    app.set_version_flag("--version", std::string("vdb_aniso_mesh ") + ANISO_VERSION, "Print the version and exit.");
}

void applyRawOptions(const CLI::App& app, const RawOptions& raw, Options& o) {
    SurfaceSettings& s = o.settings;
    if (raw.vdbCompression == "blosc") o.vdbCompression = VdbCompression::Blosc;
    else if (raw.vdbCompression == "zip") o.vdbCompression = VdbCompression::Zip;
    else if (raw.vdbCompression == "none") o.vdbCompression = VdbCompression::None;
    else if (!raw.vdbCompression.empty())
        throw UsageError("--vdb-compression " + raw.vdbCompression + ": must be blosc, zip or none");
    if (raw.usdUpAxis == "Y" || raw.usdUpAxis == "y") o.usdUpAxis = 'Y';
    else if (raw.usdUpAxis == "Z" || raw.usdUpAxis == "z") o.usdUpAxis = 'Z';
    else if (!raw.usdUpAxis.empty()) throw UsageError("--usd-up-axis " + raw.usdUpAxis + ": must be Y or Z");
    if (!(o.usdMetersPerUnit > 0) || !std::isfinite(o.usdMetersPerUnit))
        throw UsageError("--usd-meters-per-unit " + formatNumber(o.usdMetersPerUnit) + ": must be > 0");
    for (const SettingDescriptor& d : settingsTable()) {
        const auto text = raw.settingTexts.find(d.field);
        if (text != raw.settingTexts.end() && app.count(flagOfSetting(d.field)->flag))
            setSettingFromText(d, s, text->second);
        // NaN means "not given" in SurfaceSettings: refuse it as an explicit value.
        if (d.type == SettingType::Real && app.count(flagOfSetting(d.field)->flag) && std::isnan(s.*d.real))
            throw SettingError(d.field, "", " nan: must be " + d.range.text());
    }
    validateSettings(s);
    if (o.threads < 0) throw UsageError("--threads " + std::to_string(o.threads) + ": must be >= 0");

    if (!app.count("--memory-limit")) s.memoryLimitGiB = processMemoryLimitBytes() / kBytesPerGiB;
    if (app.count("--frames")) o.frames = parseFrameRange(raw.frames);
    if (app.count("--frame")) o.frames = {raw.frame};
    if (app.count("--tiles")) o.tiles = parseTiles(raw.tiles);
    if (app.count("--tile")) o.tileIndex = parseTileIndex(raw.tile, o.tiles);
    checkTileRun(o);
}

/// `path` made absolute, with symbolic links resolved as far as the path exists.
fs::path normalised(const std::string& path) {
    std::error_code ec;
    const fs::path absolute = fs::absolute(path, ec).lexically_normal();
    const fs::path canonical = fs::weakly_canonical(absolute, ec);
    return ec ? absolute : canonical.lexically_normal();
}

/// Same file: the same inode where both exist, else the same normalised path. Devices and
/// FIFOs (/dev/null) may take several outputs.
bool samePath(const std::string& a, const std::string& b) {
    if (isWrittenInPlace(b)) return false;
    std::error_code ec;
    if (fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec)) return true;
    return normalised(a) == normalised(b);
}

void checkPattern(const char* what, const std::string& path, const Options& o) {
    if (path.empty()) return;
    if (hasFramePattern(path) && o.frames.empty())
        throw UsageError(std::string(what) + " " + path + ": has a frame pattern; give --frame N or --frames LIST");
    if (!hasFramePattern(path) && o.frames.size() > 1 && std::string(what) != "INPUT" &&
        std::string(what) != "--stats" && !isWrittenInPlace(path))
        throw UsageError(std::string(what) + " " + path + ": has no frame pattern, but " +
                         std::to_string(o.frames.size()) + " frames are requested (every frame would overwrite it)");
}

void checkPaths(const Options& o) {
    if (o.input.empty()) throw UsageError("no INPUT given (run with --help for the usage)");
    if (o.vdbPath.empty() && o.objPath.empty() && o.plyPath.empty() && o.usdPath.empty())
        throw UsageError("no output given: use --vdb PATH, --obj PATH, --ply PATH and/or --usd PATH");
    checkPattern("INPUT", o.input, o);
    checkPattern("--vdb", o.vdbPath, o);
    checkPattern("--obj", o.objPath, o);
    checkPattern("--ply", o.plyPath, o);
    checkPattern("--usd", o.usdPath, o);
    checkPattern("--stats", o.statsPath, o);
    if (hasFramePattern(o.statsPath) && o.frames.size() > 1)
        throw UsageError("--stats " + o.statsPath + ": a frame pattern here needs a single --frame");

    const std::vector<std::int64_t> frames = o.frames.empty() ? std::vector<std::int64_t>{0} : o.frames;
    for (std::int64_t f : frames) {
        const std::string in = expandFramePattern(o.input, f);
        const std::string vdb = expandFramePattern(o.vdbPath, f);
        const std::string obj = expandFramePattern(o.objPath, f);
        const std::string ply = expandFramePattern(o.plyPath, f);
        const std::string usd = expandFramePattern(o.usdPath, f);
        const std::string stats = expandFramePattern(o.statsPath, f);
        for (const auto& [option, out] :
             {std::pair{"--vdb", vdb}, {"--obj", obj}, {"--ply", ply}, {"--usd", usd}, {"--stats", stats}})
            if (!out.empty() && samePath(in, out))
                throw UsageError(std::string(option) + " " + out + ": is the input file; refusing to overwrite it");
        if (!vdb.empty() && !obj.empty() && samePath(vdb, obj))
            throw UsageError("--vdb and --obj are the same file: " + vdb);
        if (!ply.empty() && ((!vdb.empty() && samePath(ply, vdb)) || (!obj.empty() && samePath(ply, obj))))
            throw UsageError("--ply " + ply + ": is also another output");
        if (!usd.empty() && ((!vdb.empty() && samePath(usd, vdb)) || (!obj.empty() && samePath(usd, obj)) ||
                             (!ply.empty() && samePath(usd, ply))))
            throw UsageError("--usd " + usd + ": is also another output");
    }
}

}  // namespace

std::string optionOfSetting(const std::string& setting) {
    const SettingFlag* flag = flagOfSetting(setting);
    return flag ? flag->flag : setting;
}

std::string usageMessage(const UsageError& e) {
    if (const auto* setting = dynamic_cast<const SettingError*>(&e)) return setting->named(optionOfSetting(setting->setting));
    return e.what();
}

std::string formatNumber(double value) { return aniso::formatNumber(value); }

const char* kernelScaleName(KernelScale scale) {
    return findSetting("scale")->choices.names.at(static_cast<std::size_t>(scale));
}

const char* eigenSolverName(EigenSolver solver) {
    return findSetting("eigenSolver")->choices.names.at(static_cast<std::size_t>(solver));
}

std::optional<int> parseCommandLine(int argc, const char* const* argv, Options& options) {
    CLI::App app(kDescription, "vdb_aniso_mesh");
    app.footer(kFooter);
    auto formatter = std::make_shared<HelpFormatter>();
    formatter->column_width(30);
    app.formatter(formatter);
    RawOptions raw;
    addInputOutputOptions(app, options, raw);
    addSurfaceOptions(app, options, raw);
    addRunOptions(app, options, raw);
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "vdb_aniso_mesh: error: " << e.what() << " (run with --help for the usage)\n";
        return kExitUsage;
    }
    applyRawOptions(app, raw, options);
    checkPaths(options);
    return std::nullopt;
}

}  // namespace aniso::tool
