// The write obj stage alone: reads an OBJ that writeObj wrote (v, vn, f a//a b//b c//c), then
// writes it again `--runs` times with writeObj and prints the median and minimum of the process
// CPU seconds and of the wall seconds per write. Linked against libaniso_io, so that two
// builds' writers are compared with one binary and LD_LIBRARY_PATH (run them alternately):
//
//   obj_stage mesh.obj [--out /dev/null] [--runs 5] [--threads N]
//
// To /dev/null (a device: no temporary, no fsync) it times the formatting and the writes; to a
// file in a folder it times the whole stage with the fsync and the rename.
#include "ObjReader.h"
#include "RunFigures.h"
#include "io/MeshWriter.h"

#include <tbb/global_control.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

double processCpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: obj_stage mesh.obj [--out PATH] [--runs N] [--threads N]\n");
        return 2;
    }
    std::string out = "/dev/null";
    int runs = 5, threads = 0;
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--out") out = argv[i + 1];
        else if (a == "--runs") runs = std::atoi(argv[i + 1]);
        else if (a == "--threads") threads = std::atoi(argv[i + 1]);
    }
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    const aniso::TriangleMesh mesh = mesh_bench::readObj(argv[1]);
    std::vector<double> cpu, wall;
    for (int r = 0; r < runs; ++r) {
        const double c0 = processCpuSeconds();
        const auto t0 = std::chrono::steady_clock::now();
        aniso::writeObj(mesh, out);
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        cpu.push_back(processCpuSeconds() - c0);
    }
    std::printf("%zu vertices, %zu triangles: cpu median %.4f min %.4f s, wall median %.4f min %.4f s\n",
                mesh.vertices.size(), mesh.triangles.size(), mesh_bench::median(cpu), *std::min_element(cpu.begin(), cpu.end()),
                mesh_bench::median(wall), *std::min_element(wall.begin(), wall.end()));
}
