// mesh_bench: wall time of every method and stage of the surfacing pipeline on a frame of
// particles, median of several runs, with ratios against the isotropic baseline measured in
// the same invocation. Writes a markdown table to stdout and, with --csv, one row per
// (frame, method, stage).
//
//   mesh_bench [--frame block64k|FILE] [--radius R] [--runs 3] [--threads N] [--csv out.csv]
#include "core/Errors.h"
#include "core/ResourceUsage.h"
#include "formats/ParticleFileReader.h"
#include "support/Lattice.h"
#include "vdb/SurfacePipeline.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace aniso;

namespace {

/// A jittered column of water, `nx * ny * nz` particles of radius `r` (a dam-break block).
ParticleFrame block(int nx, int ny, int nz, double r) {
    ParticleFrame f;
    f.particle_radius = r;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> j(-0.1 * r, 0.1 * r);
    for (int i = 0; i < nx; ++i)
        for (int k = 0; k < ny; ++k)
            for (int l = 0; l < nz; ++l)
                f.position.push_back(2 * r * Vec3d(i, k, l) + Vec3d(j(rng), j(rng), j(rng)));
    return f;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string cpuModel() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown";
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"mesh_bench: time every surfacing method and stage (median of runs)"};
    std::string frameName = "block64k";
    double radius = 0.025;
    int runs = 3, threads = 0;
    std::string csvPath, voxel = "0.5r", neighbour = "8r";
    app.add_option("--frame", frameName,
                   "block64k (generated 40^3 jittered block), block216k (60^3), block:N (about N particles), "
                   "or a particle file")
        ->capture_default_str();
    app.add_option("--radius", radius, "particle radius, world units, for files without one")->capture_default_str();
    app.add_option("--runs", runs, "runs per method; the median is reported")->capture_default_str();
    app.add_option("--threads", threads, "worker threads (0: all cores)")->capture_default_str();
    app.add_option("--voxel-size", voxel, "voxel size (0.5r = half a radius)")->capture_default_str();
    app.add_option("--neighbour-radius", neighbour, "l, neighbourhood radius")->capture_default_str();
    app.add_option("--csv", csvPath, "also write one CSV row per method and stage");
    bool noLevelSet = false;
    app.add_flag("--no-level-set", noLevelSet, "mesh only, as for an .obj-only run (no narrow-band level set)");
    std::string only;
    app.add_option("--method", only, "time only this method (default: all four)");
    bool ablation = false;
    app.add_flag("--ablation", ablation,
                 "instead of the four methods, Wang's parts one by one: yu-turk; wang without the L/N fill "
                 "with G, then with G'; with the fill; with deep-interior tiles; with the settled rows skipped (the default)");
    CLI11_PARSE(app, argc, argv);

    try {
        std::unique_ptr<tbb::global_control> control;
        if (threads > 0)
            control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
        ParticleFrame frame;
        if (frameName == "block64k") frame = block(40, 40, 40, radius);
        else if (frameName == "block216k") frame = block(60, 60, 60, radius);
        else if (frameName.rfind("block:", 0) == 0) {
            const int n = int(std::lround(std::cbrt(std::stod(frameName.substr(6)))));
            frame = block(n, n, n, radius);
        } else {
            frame = readParticleFile(frameName);
            if (!frame.hasRadius()) frame.particle_radius = radius;
        }
        std::printf("# mesh_bench: %s, %zu particles, r = %g, voxel %s, l %s, %d runs, %s threads\n", frameName.c_str(),
                    frame.size(), frame.particle_radius, voxel.c_str(), neighbour.c_str(), runs,
                    threads > 0 ? std::to_string(threads).c_str() : "all");
        std::printf("# machine: %s, %u hardware threads\n\n", cpuModel().c_str(), std::thread::hardware_concurrency());

        struct Row {
            std::string name;
            SurfaceMethod method;
            ResolvedSettings::WangParts parts;
        };
        std::vector<Row> rows;
        if (ablation) {
            rows = {{"yu-turk", SurfaceMethod::YuTurk, {}},
                    {"wang: no fill, G", SurfaceMethod::Wang, {false, false, false, false}},
                    {"wang: no fill, G'", SurfaceMethod::Wang, {true, false, false, false}},
                    {"wang: L/N fill, G'", SurfaceMethod::Wang, {true, true, false, false}},
                    {"wang: fill + tiles", SurfaceMethod::Wang, {true, true, true, false}},
                    {"wang: + settled rows", SurfaceMethod::Wang, {true, true, true, true}}};
        } else {
            for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk,
                                    SurfaceMethod::Wang})
                if (only.empty() || only == methodName(m)) rows.push_back({methodName(m), m, {}});
        }
        const char* stageNames[] = {"neighbours", "statistics", "classification", "kernels", "rasterise", "mesh",
                                    "smooth mesh", "level set"};
        std::FILE* csv = csvPath.empty() ? nullptr : std::fopen(csvPath.c_str(), "w");
        if (csv) std::fprintf(csv, "frame,particles,method,stage,median_seconds\n");

        std::printf(ablation ? "| variant | total s | x yu-turk |" : "| method | total s | x isotropic |");
        std::printf(" near-surface | voxels | triangles |");
        for (const char* s : stageNames) std::printf(" %s |", s);
        std::printf("\n|---|---|---|---|---|---|");
        for (std::size_t i = 0; i < std::size(stageNames); ++i) std::printf("---|");
        std::printf("\n");
        double baseline = 0;
        for (const Row& row : rows) {
            const SurfaceMethod m = row.method;
            SurfaceSettings s;
            s.method = m;
            s.voxelSize = Length::parse(voxel);
            s.neighbourRadius = Length::parse(neighbour);
            ResolvedSettings rs = resolveSettings(s, frame.particle_radius);
            rs.wang = row.parts;
            rs.buildLevelSet = !noLevelSet;
            rs.buildVelocities = !noLevelSet;  // as vdb_aniso_mesh: an .obj run has no use for v
            rs.keepColourField = !noLevelSet;
            std::vector<double> totals;
            std::map<std::string, std::vector<double>> stages;
            SurfaceResult last;
            for (int k = 0; k < runs; ++k) {
                StageTimer t;
                last = reconstructSurface(frame, rs, t);
                totals.push_back(t.total());
                for (const char* sn : stageNames) stages[sn].push_back(t.seconds(sn));
            }
            const double total = median(totals);
            if (baseline == 0) baseline = total;  // the first row: isotropic, or yu-turk for --ablation
            std::printf("| %s | %.3f | %.2f | %zu | %zu | %zu |", row.name.c_str(), total, total / baseline,
                        last.nearSurfaceParticles, last.activeVoxels, last.mesh.triangles.size());
            for (const char* sn : stageNames) std::printf(" %.3f |", median(stages[sn]));
            std::printf("\n");
            if (csv) {
                for (const char* sn : stageNames)
                    std::fprintf(csv, "%s,%zu,%s,%s,%.6f\n", frameName.c_str(), frame.size(), row.name.c_str(), sn,
                                 median(stages[sn]));
                std::fprintf(csv, "%s,%zu,%s,total,%.6f\n", frameName.c_str(), frame.size(), row.name.c_str(), total);
            }
            std::fflush(stdout);
        }
        if (csv) std::fclose(csv);
        std::printf("\npeak memory %.0f MiB\n", peakMemoryMiB());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "mesh_bench: error: %s\n", e.what());
        return kExitFailure;
    }
    return kExitOk;
}
