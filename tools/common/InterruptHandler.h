// SIGINT / SIGTERM for the programs (vdb_aniso_mesh, aniso_sph): the first one asks the run to
// stop between frames (or stages, or steps), which then exits with kExitInterrupted (5); a second
// one ends the process at once. SIGXFSZ is ignored: past RLIMIT_FSIZE a write fails (EFBIG, exit 4)
// instead of killing the process.
#pragma once

#include <atomic>

namespace aniso::tool {

void installInterruptHandlers();
bool interruptRequested();
/// The signal that asked to stop (SIGINT, SIGTERM), 0 if none.
int interruptSignal();
/// Set by the first signal: for a loop that polls an atomic flag (sph/Simulation.h's RunOptions).
const std::atomic<bool>& interruptFlag();

}  // namespace aniso::tool
