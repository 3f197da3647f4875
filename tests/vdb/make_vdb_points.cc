// Writes a .vdb with an OpenVDB PointDataGrid for the command-line tests (VdbPointsSample),
// and optionally the same particles as an H5Part reference:
//   make_vdb_points OUT.vdb [--n 8] [--spacing 0.05] [--offset X] [--frame N] [--fps F]
//                   [--double] [--no-pscale] [--reference REF.h5part]
// Particles: latticeSample(n, spacing, (X, X, X), seed 1); pscale = spacing / 2 (the radius).
#include "VdbPointsSample.h"

#include "cache/H5PartCache.h"

#include <iostream>
#include <stdexcept>
#include <string>

int main(int argc, char** argv) {
    using namespace aniso;
    try {
        std::string out, reference;
        int n = 8;
        double spacing = 0.05, offset = 0;
        bool noPscale = false, doubles = false;
        std::int64_t frame = ParticleFrame::kNoFrame;
        double fps = 0;
        for (int i = 1; i < argc; ++i) {
            const std::string arg = argv[i];
            const auto next = [&]() -> std::string {
                if (i + 1 >= argc) throw std::runtime_error(arg + " needs a value");
                return argv[++i];
            };
            if (arg == "--n") n = std::stoi(next());
            else if (arg == "--spacing") spacing = std::stod(next());
            else if (arg == "--offset") offset = std::stod(next());
            else if (arg == "--frame") frame = std::stoll(next());
            else if (arg == "--fps") fps = std::stod(next());
            else if (arg == "--double") doubles = true;
            else if (arg == "--no-pscale") noPscale = true;
            else if (arg == "--reference") reference = next();
            else if (out.empty()) out = arg;
            else throw std::runtime_error("unexpected argument " + arg);
        }
        if (out.empty()) throw std::runtime_error("usage: make_vdb_points OUT.vdb [options]");
        test::VdbPointsSample s = test::latticeSample(n, spacing, Vec3d(offset, offset, offset), 1);
        s.voxelSize = spacing;
        s.doubleAttributes = doubles;
        if (noPscale) s.pscale.clear();
        if (frame != ParticleFrame::kNoFrame) s.frameMetadata = frame;
        if (fps > 0) s.fpsMetadata = fps;
        test::writeVdbPointsSample(out, s);
        if (!reference.empty()) {
            ParticleFrame f;
            f.position = s.position;
            f.position_is_double = true;
            f.velocity = s.velocity;
            f.id = s.id;
            if (!noPscale) f.particle_radius = doubles ? 0.5 * spacing : double(float(0.5 * spacing));
            f.frame = frame;
            if (fps > 0) f.fps = fps;
            writeH5Part(reference, f);
        }
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "make_vdb_points: " << e.what() << "\n";
        return 1;
    }
}
