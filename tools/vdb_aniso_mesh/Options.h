// Command line of vdb_aniso_mesh: what to read, what to write, and the surfacing settings.
#pragma once

#include "ProgressFormat.h"

#include "core/Errors.h"
#include "surface/SurfaceSettings.h"
#include "vdb/VdbWriter.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace aniso::tool {

struct Options {
    std::string input;    ///< a cache file or a frame pattern
    std::string vdbPath;  ///< empty: no .vdb output
    std::string objPath;  ///< empty: no .obj output
    std::string plyPath;  ///< empty: no .ply output (binary, with per-vertex velocity)
    std::string usdPath;  ///< empty: no .usda output (UsdGeomMesh, and UsdVolVolume with --vdb)
    double usdMetersPerUnit = 1;  ///< --usd-meters-per-unit: the stage's metersPerUnit
    char usdUpAxis = 'Y';         ///< --usd-up-axis: Y or Z
    std::string statsPath;
    bool density = false;
    bool vdbHalf = false;                                   ///< --half: 16-bit floats in the .vdb
    VdbCompression vdbCompression = VdbCompression::Blosc;  ///< --vdb-compression
    bool verbose = false;
    bool quiet = false;
    ProgressFormat progressFormat = ProgressFormat::Plain;  ///< --progress-format
    bool skipExisting = false;
    bool checkOnly = false;  ///< --check: check the command line, read and write nothing
    bool continueOnError = false;
    bool dropInvalid = false;
    int threads = 0;  ///< 0: every core
    /// --tiles NxMxK: the frame tile by tile (vdb/TiledSurface.h); {1, 1, 1}: whole, or tiled
    /// only when the memory guard refuses it whole (--memory-limit).
    std::array<int, 3> tiles{1, 1, 1};
    int tileIndex = -1;       ///< --tile I/N: only tile I, written as a partial (TileRun.h); -1: every tile
    bool mergeTiles = false;  ///< --merge: the frame from its tiles' partials (TileRun.h)
    SurfaceSettings settings;
    /// Frames to do, in order. Empty: one frame without a number (Step#0 of INPUT).
    std::vector<std::int64_t> frames;
};

/// Parses and checks the command line (settings ranges, frame patterns, outputs distinct
/// from inputs). Returns an exit code when the program should stop at once (--help,
/// --version: 0; a CLI11 parse error: kExitUsage, message printed), nullopt to go on.
/// Throws UsageError for every other mistake.
std::optional<int> parseCommandLine(int argc, const char* const* argv, Options& options);

const char* kernelScaleName(KernelScale scale);  ///< "volume", "ks"
const char* eigenSolverName(EigenSolver solver);  ///< "iterative", "direct"
/// The message of `e`, a SettingError's with the option's flag in place of the settings field
/// ("kr 0.5: must be >= 1" -> "--kr 0.5: must be >= 1").
std::string usageMessage(const UsageError& e);
/// The flag of a SurfaceSettings field ("kr" -> "--kr"); the field's name when it has none.
std::string optionOfSetting(const std::string& setting);
/// Shortest text that reads back as the same double.
std::string formatNumber(double value);

}  // namespace aniso::tool
