// Writes sample cache files for tools/h5part_check.py: good ones with our writer, bad ones
// (each breaking one ParaView/VisIt layout rule) with the raw HDF5 API.
// Usage: h5part_write_sample <folder>
//        h5part_write_sample --read FILE...   (prints each step, or the InputError; exit 3 on error)
#include "RawH5.h"
#include "cache/H5PartCache.h"
#include "core/Errors.h"

#include <cstdio>
#include <exception>
#include <filesystem>

using namespace aniso;

namespace {
int readFiles(int argc, char** argv) {
    int status = 0;
    for (int i = 2; i < argc; ++i) {
        try {
            const int steps = h5partStepCount(argv[i]);
            for (int k = 0; k < steps; ++k) {
                const ParticleFrame f = readH5PartStep(argv[i], k);
                std::printf("%s: step %d: %zu particles, float%d, time %g, frame %lld, radius %g, scene '%s', "
                            "%zu extra arrays\n",
                            argv[i], k, f.size(), f.position_is_double ? 64 : 32, f.time,
                            static_cast<long long>(f.frame), f.particle_radius, f.scene.c_str(), f.extra.size());
            }
        } catch (const InputError& e) {
            std::printf("%s\n", e.what());
            status = 3;
        }
    }
    return status;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc >= 2 && std::string(argv[1]) == "--read") return readFiles(argc, argv);
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <folder>\n", argv[0]);
        return 2;
    }
    const std::string dir = argv[1];
    try {
        std::filesystem::create_directories(dir);
        std::vector<ParticleFrame> frames(3);
        for (int k = 0; k < 3; ++k) {
            ParticleFrame& f = frames[k];
            for (int i = 0; i < 4 + 3 * k; ++i) {
                f.position.emplace_back(0.1 * i, 0.2 * k, 0.3);
                f.id.push_back(i);
                f.velocity.emplace_back(1.0f, 0.0f, -1.0f);
                f.density.push_back(1000.0f);
            }
            f.frame = 10 + k;
            f.fps = 24;
            f.time = (f.frame - 1) / 24.0;  // (frame - 1) / fps, as every writer here
            f.particle_radius = 0.01;
            f.scene = "sample";
            f.position_is_double = k == 1;  // all steps need not share the type; each step's x y z do
        }
        writeH5PartSteps(dir + "/good_multi.h5part", frames);
        writeH5Part(dir + "/good_single.h5part", frames[0]);

        {  // Step#0000: ParaView reads 0 points
            rawh5::File f(dir + "/bad_padded.h5part");
            rawh5::step(f.id, "Step#0000", 3);
        }
        {  // starts at Step#1
            rawh5::File f(dir + "/bad_start1.h5part");
            rawh5::step(f.id, "Step#1", 3);
            rawh5::step(f.id, "Step#2", 3);
        }
        {  // TimeValue float32
            rawh5::File f(dir + "/bad_time32.h5part");
            rawh5::Group g(f.id, "Step#0");
            rawh5::attribute(g.id, "TimeValue", H5T_IEEE_F32LE, 0.5);
            for (const char* a : {"x", "y", "z"}) rawh5::dataset(g.id, a, H5T_IEEE_F32LE, {1, 2});
        }
        {  // a second step attribute starting with "time" (VisIt takes it as a time)
            rawh5::File f(dir + "/bad_timeattr.h5part");
            rawh5::step(f.id, "Step#0", 3);
            const hid_t g = H5Gopen2(f.id, "Step#0", H5P_DEFAULT);
            rawh5::attribute(g, "time", H5T_IEEE_F64LE, 0.5);
            H5Gclose(g);
        }
        {  // x float32, y float64
            rawh5::File f(dir + "/bad_mixed.h5part");
            rawh5::Group g(f.id, "Step#0");
            rawh5::attribute(g.id, "TimeValue", H5T_IEEE_F64LE, 0.0);
            rawh5::dataset(g.id, "x", H5T_IEEE_F32LE, {1, 2});
            rawh5::dataset(g.id, "y", H5T_IEEE_F64LE, {1, 2});
            rawh5::dataset(g.id, "z", H5T_IEEE_F32LE, {1, 2});
        }
        {  // lengths differ
            rawh5::File f(dir + "/bad_lengths.h5part");
            rawh5::Group g(f.id, "Step#0");
            rawh5::attribute(g.id, "TimeValue", H5T_IEEE_F64LE, 0.0);
            rawh5::dataset(g.id, "x", H5T_IEEE_F32LE, {1, 2, 3});
            rawh5::dataset(g.id, "y", H5T_IEEE_F32LE, {1, 2});
            rawh5::dataset(g.id, "z", H5T_IEEE_F32LE, {1, 2, 3});
        }
        {  // no TimeValue
            rawh5::File f(dir + "/bad_notime.h5part");
            rawh5::Group g(f.id, "Step#0");
            for (const char* a : {"x", "y", "z"}) rawh5::dataset(g.id, a, H5T_IEEE_F32LE, {1, 2});
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "h5part_write_sample: %s\n", e.what());
        return 1;
    }
    return 0;
}
