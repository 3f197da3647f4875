// One process-wide lock around every HDF5 call of the project, and reads isolated in a child
// process: HDF5 1.10's decoders can crash (SIGSEGV in H5HG_read / H5Aexists) on some corrupt
// files in HDF5's oldest file format, which no check before the read can rule out. A frame that
// would crash the library is read first in a forked child; only when the child survives is it
// read again in this process (cost: one fork and a second read, measured in
// tests/hardcases/test_hardcases_stats.cc, IsolatedReadCost).
#pragma once

#include <functional>

namespace aniso {

/// Serialises HDF5 calls (Debian's HDF5 is thread-safe, other builds may not be). Recursive.
/// In a child of runIsolated() it does nothing: the child has one thread, and the parent's lock
/// is owned there by a thread that does not exist.
class Hdf5Lock {
public:
    Hdf5Lock();
    ~Hdf5Lock();
    Hdf5Lock(const Hdf5Lock&) = delete;
    Hdf5Lock& operator=(const Hdf5Lock&) = delete;

private:
    bool mLocked = false;
};

enum class IsolatedOutcome {
    Ok,           ///< fn returned in the child
    Threw,        ///< fn threw in the child (the caller repeats the call to get the exception)
    Crashed,      ///< the child died of a signal or an abnormal exit
    TimedOut,     ///< the child ran longer than the timeout and was killed
    Unavailable,  ///< fork failed (no memory, process limit): nothing was checked
};

struct IsolatedResult {
    IsolatedOutcome outcome = IsolatedOutcome::Unavailable;
    int signal = 0;      ///< the signal that ended the child (Crashed), else 0
    int exitCode = 0;    ///< the child's exit code, when it exited
};

/// Runs `fn` in a forked child process (the HDF5 lock is held across the fork, so no thread of
/// ours is inside HDF5 then) and waits for it at most `timeoutSeconds`. `fn` must not start
/// threads (TBB) in the child. Returns what became of it; never throws for the child's fate.
IsolatedResult runIsolated(const std::function<void()>& fn, double timeoutSeconds);

/// True in a child process of runIsolated().
bool inIsolatedChild();

}  // namespace aniso
