// vdb_aniso_mesh: SPH particle caches to smooth surfaces (a .vdb level set, an .obj mesh).
// Run with --help for the usage, the units, the frame patterns and the exit codes.
#include "FrameLoop.h"
#include "Options.h"
#include "ProgressFormat.h"
#include "../common/LoaderPages.h"

#include "../common/ExitCodes.h"
#include "../common/InterruptHandler.h"

#include "core/Errors.h"
#include "core/FreedMemory.h"
#include "vdb/VdbPointsReader.h"

#include <tbb/global_control.h>

#include <iostream>
#include <memory>
#include <string>

namespace {

using aniso::tool::ProgressFormat;

int fail(int code, const char* message, ProgressFormat format) {
    std::cerr << "vdb_aniso_mesh: error: " << message << "\n";
    aniso::tool::reportFailure(format, message);
    return code;
}

/// `options` belongs to main, so that its error lines know options.progressFormat.
int run(int argc, char** argv, aniso::tool::Options& options) {
    using namespace aniso;
    const ProgressFormat& format = options.progressFormat;
    const auto exitNow = tool::parseCommandLine(argc, argv, options);
    if (exitNow) {
        if (*exitNow != kExitOk) tool::reportFailure(format, "bad command line (see the error above)");
        return *exitNow;
    }
    if (options.checkOnly) {
        if (!options.quiet) std::cerr << "vdb_aniso_mesh: the command line is valid\n";
        return kExitOk;
    }
    registerVdbPointsReader();  // .vdb PointDataGrids as input (aniso_vdb_points)
    std::unique_ptr<tbb::global_control> threads;
    if (options.threads > 0)
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                        static_cast<std::size_t>(options.threads));
    const int code = tool::runFrames(options);
    if (code == kExitInterrupted) {
        std::cerr << "vdb_aniso_mesh: interrupted; finished frames are kept\n";
        tool::reportFailure(format, "interrupted by a signal; finished frames are kept");
    } else if (code != kExitOk) {
        tool::reportFailure(format, "some frames failed (see the FAILED lines above)");
    }
    return code;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace aniso;
    tool::releaseLoaderPages();  // ~25 MiB of libopenvdb's symbol tables, read once by the loader
    tool::installInterruptHandlers();
    setReturnFreedMemory(true);  // the heap's free pages back to the system between stages (core/FreedMemory.h)
    tool::Options options;  // options.progressFormat is set once the command line is parsed
    const ProgressFormat& format = options.progressFormat;
    try {
        return run(argc, argv, options);
    } catch (const UsageError& e) {  // settings named by their flags
        return fail(kExitUsage, tool::usageMessage(e).c_str(), format);
    } catch (...) {
        const tool::ExitStatus status = tool::currentExitStatus();
        const std::string message =
            status.kind == tool::ExitKind::OutOfMemory ? "out of memory: " + status.message : status.message;
        return fail(status.code, message.c_str(), format);
    }
}
