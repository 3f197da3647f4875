// vdb_aniso_mesh: SPH particle caches to smooth surfaces (a .vdb level set, an .obj mesh).
// Run with --help for the usage, the units, the frame patterns and the exit codes.
#include "FrameLoop.h"
#include "Options.h"

#include "../common/ExitCodes.h"
#include "../common/InterruptHandler.h"

#include "core/Errors.h"

#include <tbb/global_control.h>

#include <iostream>
#include <memory>
#include <string>

namespace {

int fail(int code, const char* message) {
    std::cerr << "vdb_aniso_mesh: error: " << message << "\n";
    return code;
}

int run(int argc, char** argv) {
    using namespace aniso;
    tool::Options options;
    if (const auto exitNow = tool::parseCommandLine(argc, argv, options)) return *exitNow;
    std::unique_ptr<tbb::global_control> threads;
    if (options.threads > 0)
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                        static_cast<std::size_t>(options.threads));
    const int code = tool::runFrames(options);
    if (code == kExitInterrupted) std::cerr << "vdb_aniso_mesh: interrupted; finished frames are kept\n";
    return code;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace aniso;
    tool::installInterruptHandlers();
    try {
        return run(argc, argv);
    } catch (const UsageError& e) {  // settings named by their flags
        return fail(kExitUsage, tool::usageMessage(e).c_str());
    } catch (...) {
        const tool::ExitStatus status = tool::currentExitStatus();
        const std::string message =
            status.kind == tool::ExitKind::OutOfMemory ? "out of memory: " + status.message : status.message;
        return fail(status.code, message.c_str());
    }
}
