// raster_rows: CPU seconds of the rasterise stage alone for each row code (vdb/RowCode.h), one
// thread (the thread's own CPU clock, so waiting on a loaded machine does not count), the codes
// alternated run by run in one invocation, median and minimum of the runs.
//
//   raster_rows FILE [--radius R] [--runs 7]
#include "CpuSeconds.h"
#include "formats/ParticleFileReader.h"
#include "surface/FieldSplats.h"
#include "vdb/RasteriseField.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <vector>

using namespace aniso;

namespace {
double threadCpuSeconds() { return cpuSeconds(CLOCK_THREAD_CPUTIME_ID); }
const char* nameOf(RowCode c) { return c == RowCode::Avx2 ? "AVX2" : c == RowCode::Sse2 ? "SSE2" : "scalar"; }
}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"raster_rows: the rasterise stage's CPU seconds per row code (one thread, alternated)"};
    std::string file;
    double radius = 0.025;
    int runs = 7;
    app.add_option("file", file, "particle file")->required();
    app.add_option("--radius", radius, "particle radius, world units, for files without one")->capture_default_str();
    app.add_option("--runs", runs, "runs per code")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    openvdb::initialize();
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);  // the work runs on this thread
    ParticleFrame frame = readParticleFile(file);
    if (!frame.hasRadius()) frame.particle_radius = radius;
    const ResolvedSettings settings = resolveSettings(SurfaceSettings{}, frame.particle_radius);
    StageTimer timer;
    const FieldSplats splats = buildFieldSplats(frame, settings, timer);
    RasteriseOptions options = rasteriseOptions(settings);
    std::vector<RowCode> codes = {RowCode::Scalar};
    for (RowCode c : {RowCode::Sse2, RowCode::Avx2})
        if (usableRowCode(c) == c) codes.push_back(c);
    std::vector<std::vector<double>> seconds(codes.size());
    for (int r = 0; r < runs; ++r)
        for (std::size_t k = 0; k < codes.size(); ++k) {
            const std::size_t c = r % 2 ? codes.size() - 1 - k : k;  // alternate the order
            options.simdRows = codes[c];
            const double t0 = threadCpuSeconds();
            const openvdb::FloatGrid::Ptr grid = rasteriseField(splats, options);
            seconds[c].push_back(threadCpuSeconds() - t0);
        }
    std::printf("%s: %zu particles, %d runs\n", file.c_str(), frame.size(), runs);
    for (std::size_t c = 0; c < codes.size(); ++c) {
        std::vector<double>& s = seconds[c];
        std::sort(s.begin(), s.end());
        std::printf("  %-6s median %.3f s CPU, min %.3f s, median / scalar %.2f\n", nameOf(codes[c]), s[s.size() / 2],
                    s[0], s[s.size() / 2] / seconds[0][seconds[0].size() / 2]);
    }
}
