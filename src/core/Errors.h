// Error types of the library and the exit codes that main() maps them to.
// Library code throws; it never calls exit(). Only a program's main() turns
// an exception into an exit code (see README "Exit codes").
#pragma once

#include <stdexcept>
#include <string>

namespace aniso {

/// Exit codes shared by every program of the project (documented in --help and README).
enum ExitCode : int {
    kExitOk = 0,           ///< every requested frame was written
    kExitFailure = 1,      ///< an internal error (a bug): report it
    kExitUsage = 2,        ///< bad command line or settings; nothing was read
    kExitInput = 3,        ///< an input file is missing, unreadable or invalid
    kExitOutput = 4,       ///< an output could not be made: not writable (disk full, permissions) or not
                           ///< enough memory (the frame's estimated need is above the limit, or an
                           ///< allocation failed)
    kExitInterrupted = 5,  ///< stopped by a signal or an interrupter; finished frames are kept
};

/// Bad parameters or command line (maps to kExitUsage).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// A missing, unreadable or invalid input (maps to kExitInput).
/// The message names the file, the frame (where known) and the problem.
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// An output that could not be written (maps to kExitOutput).
struct OutputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// A frame or a scene that needs more memory than the process may use (maps to kExitOutput, like
/// a full disk: the input is fine, the machine too small): its estimated need is above the memory
/// limit or a size cap, refused before the big allocations. The message names the estimated
/// need and the limit. (A failed allocation, std::bad_alloc, maps to kExitOutput too.)
struct MemoryLimitError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// A run stopped on request (maps to kExitInterrupted): a signal, or a host's interrupter
/// (core/Interruption.h) between stages or inside a long loop; nothing of the frame is written.
struct Interrupted : std::runtime_error {
    using std::runtime_error::runtime_error;
};

}  // namespace aniso
