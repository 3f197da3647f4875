// Writes a tiny H5Part cache for the command-line tests: an n x n x n lattice block.
//   make_test_cache OUT.h5part [--n 10] [--radius 0.025] [--spacing 0.05] [--frame N]
//                   [--empty] [--nan K] [--no-radius] [--steps K]
// --nan K makes the first K positions NaN; --steps K writes K steps (frames 1..K) in one file.
#include "cache/H5PartCache.h"

#include <cstdlib>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

namespace {

struct Args {
    std::string out;
    int n = 10, nan = 0, steps = 0;
    double radius = 0.025, spacing = 0.05;
    long frame = 1;
    bool empty = false, noRadius = false;
};

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(arg + " needs a value");
            return argv[++i];
        };
        if (arg == "--n") a.n = std::stoi(next());
        else if (arg == "--radius") a.radius = std::stod(next());
        else if (arg == "--spacing") a.spacing = std::stod(next());
        else if (arg == "--frame") a.frame = std::stol(next());
        else if (arg == "--nan") a.nan = std::stoi(next());
        else if (arg == "--steps") a.steps = std::stoi(next());
        else if (arg == "--empty") a.empty = true;
        else if (arg == "--no-radius") a.noRadius = true;
        else if (a.out.empty()) a.out = arg;
        else throw std::runtime_error("unexpected argument " + arg);
    }
    if (a.out.empty()) throw std::runtime_error("usage: make_test_cache OUT.h5part [options]");
    return a;
}

aniso::ParticleFrame lattice(const Args& a, long frame) {
    aniso::ParticleFrame f;
    if (!a.empty)
        for (int k = 0; k < a.n; ++k)
            for (int j = 0; j < a.n; ++j)
                for (int i = 0; i < a.n; ++i)
                    f.position.emplace_back(i * a.spacing, j * a.spacing, k * a.spacing);
    for (int i = 0; i < a.nan && i < static_cast<int>(f.position.size()); ++i)
        f.position[i].x() = std::numeric_limits<double>::quiet_NaN();
    if (!a.noRadius) f.particle_radius = a.radius;
    f.rest_density = 1000;
    f.fps = 24;
    f.frame = frame;
    f.time = frame / 24.0;
    f.scene = "lattice";
    return f;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        const Args a = parse(argc, argv);
        if (a.steps > 0) {
            std::vector<aniso::ParticleFrame> frames;
            for (long f = 1; f <= a.steps; ++f) frames.push_back(lattice(a, f));
            aniso::writeH5PartSteps(a.out, frames);
        } else {
            aniso::writeH5Part(a.out, lattice(a, a.frame));
        }
    } catch (const std::exception& e) {
        std::cerr << "make_test_cache: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
