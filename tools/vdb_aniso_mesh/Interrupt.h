// SIGINT / SIGTERM: the first one asks the frame loop to stop between frames (or stages);
// a second one ends the process at once.
#pragma once

#include <openvdb/util/NullInterrupter.h>

namespace aniso::tool {

void installInterruptHandlers();
bool interruptRequested();
/// The signal that asked to stop (SIGINT, SIGTERM), 0 if none.
int interruptSignal();

/// The signals as an OpenVDB interrupter (vdb/ReconstructSurface.h), so that a long stage of a
/// frame stops too, not only the loop between frames.
struct SignalInterrupter : openvdb::util::NullInterrupter {
    bool wasInterrupted(int /*percent*/ = -1) override { return interruptRequested(); }
};

}  // namespace aniso::tool
