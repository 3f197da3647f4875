// smooth_stage: CPU and wall seconds of the "smooth mesh" stage alone (surface/MeshSmoothing.h)
// on the real index-space mesh of a frame (the default method up to the meshing, as
// vdb/SurfacePipeline.cc builds it), median and minimum of the runs, and a hash of the smoothed
// vertices and normals (FNV-1a over their bytes) so that two builds can be checked for
// identical results. The CPU figure is the process's (every thread), the one to read on a
// shared machine; run two builds' binaries alternately to compare them.
//
//   smooth_stage FILE [--radius R] [--runs 7] [--threads 1]
#include "CpuSeconds.h"
#include "RunFigures.h"
#include "formats/ParticleFileReader.h"
#include "surface/FieldSplats.h"
#include "surface/MeshSmoothing.h"
#include "vdb/MeshField.h"
#include "vdb/RasteriseField.h"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <vector>

using namespace aniso;

namespace {
double processCpuSeconds() { return cpuSeconds(CLOCK_PROCESS_CPUTIME_ID); }
}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"smooth_stage: the smooth mesh stage's seconds on a frame's mesh (median of runs)"};
    std::string file;
    double radius = 0.025;
    int runs = 7, threads = 1;
    app.add_option("file", file, "particle file")->required();
    app.add_option("--radius", radius, "particle radius, world units, for files without one")->capture_default_str();
    app.add_option("--runs", runs, "runs of the smoothing")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--threads", threads, "worker threads")->capture_default_str()->check(CLI::PositiveNumber);
    CLI11_PARSE(app, argc, argv);
    openvdb::initialize();
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    ParticleFrame frame = readParticleFile(file);
    if (!frame.hasRadius()) frame.particle_radius = radius;
    const ResolvedSettings settings = resolveSettings(SurfaceSettings{}, frame.particle_radius);
    StageTimer timer;
    TriangleMesh meshed;
    {
        const FieldSplats splats = buildFieldSplats(frame, settings, timer);
        const openvdb::FloatGrid::Ptr field = rasteriseField(splats, rasteriseOptions(settings));
        meshed = meshIsoSurfaceInIndexSpace(*field, settings.isoValue, settings.adaptivity,
                                            particleMeshOrigin(frame.position, settings.voxelSize));
    }
    std::vector<double> cpu, wall;
    std::uint64_t hash = 0;
    for (int r = 0; r < runs; ++r) {
        TriangleMesh mesh = meshed;
        const double c0 = processCpuSeconds();
        const auto w0 = std::chrono::steady_clock::now();
        smoothMesh(mesh, settings.meshSmoothing);
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
        cpu.push_back(processCpuSeconds() - c0);
        hash = mesh_bench::fnv1a(mesh.normals, mesh_bench::fnv1a(mesh.vertices));
    }
    std::printf("%s: %zu vertices, %zu triangles, %d threads, %d runs: median %.4f s CPU (min %.4f), "
                "%.4f s wall (min %.4f); hash %016llx\n",
                file.c_str(), meshed.vertices.size(), meshed.triangles.size(), threads, runs, mesh_bench::median(cpu),
                *std::min_element(cpu.begin(), cpu.end()), mesh_bench::median(wall), *std::min_element(wall.begin(), wall.end()),
                static_cast<unsigned long long>(hash));
}
