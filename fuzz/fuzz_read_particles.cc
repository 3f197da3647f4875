// libFuzzer target: any bytes, written to a file, read by readParticleFile (every format, detected
// by content) and validated. The only acceptable failure is aniso::InputError; a crash, a
// sanitizer report, a hang or any other exception is a bug. Built and run by tools/fuzz/run_fuzz.sh.
// HDF5 inputs go through the production path: read first in a forked child (cache/Hdf5Lock.h),
// so a crash inside the HDF5 library is an InputError; ANISO_READ_ISOLATION=0 fuzzes in-process
// (finds the HDF5 library's own crashes: keep those as tests/hardcases/regressions/hdf5lib-*).
#include "cache/ParticleValidation.h"
#include "core/Errors.h"
#include "formats/ParticleFileReader.h"
#include "../tools/common/ReadIsolation.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const std::string path = "/tmp/aniso_fuzz_input." + std::to_string(::getpid());
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return 0;
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
    try {
        aniso::ReadOptions options;
        options.isolationTimeout = 20;
        options.isolateHdf5 = aniso::tool::isolatedReadsFromEnvironment();
        aniso::ParticleFrame frame = aniso::readParticleFile(path, options);
        aniso::validateFrame(frame, path, true);
    } catch (const aniso::InputError&) {
        // expected for malformed input
    }
    return 0;
}
