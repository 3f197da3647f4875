// The decimate stage alone (surface/MeshDecimation.h) on a mesh read from an OBJ that writeObj
// wrote: the process CPU seconds and the wall seconds of `--runs` decimations of fresh copies,
// median and minimum, the triangles left and a hash of the result (FNV-1a over the triangles
// and vertices) so that builds and thread counts can be checked for identical results. Linked
// against libaniso_surface, so two builds are compared with one binary and LD_LIBRARY_PATH
// (run them alternately). --out writes the last result as an OBJ.
//
//   decimate_stage mesh.obj --error WORLD_UNITS [--runs 5] [--threads N] [--out o.obj]
#include "CpuSeconds.h"
#include "ObjReader.h"
#include "RunFigures.h"
#include "io/MeshWriter.h"
#include "surface/MeshDecimation.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: decimate_stage mesh.obj --error WORLD [--runs N] [--threads N] [--out o.obj]\n");
        return 2;
    }
    std::string out;
    int runs = 5, threads = 0;
    double error = 0;
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--out") out = argv[i + 1];
        else if (a == "--runs") runs = std::atoi(argv[i + 1]);
        else if (a == "--threads") threads = std::atoi(argv[i + 1]);
        else if (a == "--error") error = std::atof(argv[i + 1]);
    }
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    const aniso::TriangleMesh input = mesh_bench::readObj(argv[1]);
    aniso::MeshDecimationSettings settings;
    settings.maxError = error;
    std::vector<double> cpu, wall;
    aniso::TriangleMesh mesh;
    for (int r = 0; r < runs; ++r) {
        mesh = input;
        const double c0 = aniso::cpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
        const auto t0 = std::chrono::steady_clock::now();
        aniso::decimateMesh(mesh, settings);
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        cpu.push_back(aniso::cpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - c0);
    }
    const std::uint64_t hash = mesh_bench::fnv1a(mesh.vertices, mesh_bench::fnv1a(mesh.triangles));
    std::printf("%zu -> %zu triangles, hash %016llx: cpu median %.4f min %.4f s, wall median %.4f min %.4f s\n",
                input.triangles.size(), mesh.triangles.size(), static_cast<unsigned long long>(hash), mesh_bench::median(cpu),
                *std::min_element(cpu.begin(), cpu.end()), mesh_bench::median(wall), *std::min_element(wall.begin(), wall.end()));
    if (!out.empty()) aniso::writeObj(mesh, out);
}
