#include "TileRun.h"

#include "StatsJson.h"

#include "core/Errors.h"

#include <cstdio>
#include <limits>

namespace aniso::tool {

int parseTileIndex(const std::string& text, const std::array<int, 3>& tiles) {
    const int total = tiles[0] * tiles[1] * tiles[2];
    int i = -1, n = 0;
    char rest = 0;
    if (std::sscanf(text.c_str(), "%d/%d%c", &i, &n, &rest) != 2 || text.find_first_not_of("0123456789/") != std::string::npos)
        throw UsageError("--tile " + text + ": must be I/N (tile I of N, e.g. 3/8)");
    if (total == 1) throw UsageError("--tile " + text + ": needs --tiles NxMxK (the frame's tiles)");
    if (n != total)
        throw UsageError("--tile " + text + ": N must be the number of --tiles, " + std::to_string(total));
    if (i < 0 || i >= n) throw UsageError("--tile " + text + ": I must be in 0.." + std::to_string(n - 1));
    return i;
}

void checkTileRun(const Options& o) {
    const bool tiled = o.tiles != std::array<int, 3>{1, 1, 1};
    if (o.mergeTiles && o.tileIndex >= 0) throw UsageError("--merge and --tile: give one (the merge reads every tile)");
    if (o.mergeTiles && !tiled) throw UsageError("--merge needs --tiles NxMxK (the tiles to merge)");
    if ((o.mergeTiles || o.tileIndex >= 0) && !o.usdPath.empty())
        throw UsageError(std::string(o.mergeTiles ? "--merge" : "--tile") + " with --usd: not supported; write the .vdb/.obj by tiles, then the .usda untiled");
}

std::string partialOutput(const std::string& vdb, const std::string& obj, const std::string& ply) {
    return !vdb.empty() ? vdb : !obj.empty() ? obj : ply;
}

std::vector<TilePartialPaths> tilePartials(const std::string& output, int count) {
    std::vector<TilePartialPaths> out;
    for (int i = 0; i < count; ++i) out.push_back(tilePartialPaths(output, i, count));
    return out;
}

std::uint64_t tileRunHash(const Options& o, const ResolvedSettings& resolved, const std::string& input,
                          std::int64_t frame) {
    SurfaceSettings given = o.settings;
    ResolvedSettings r = resolved;
    given.memoryLimitGiB = r.memoryLimitBytes = std::numeric_limits<double>::infinity();
    std::string text = settingsJson(given, r);
    text += "|tiles " + std::to_string(o.tiles[0]) + "x" + std::to_string(o.tiles[1]) + "x" + std::to_string(o.tiles[2]);
    text += "|level set " + std::to_string(r.buildLevelSet) + " velocities " + std::to_string(r.buildVelocities) +
            " colour field " + std::to_string(r.keepColourField);
    text += "|input " + input + "|frame " + std::to_string(frame);
    return tileSettingsHash(text);
}

}  // namespace aniso::tool
