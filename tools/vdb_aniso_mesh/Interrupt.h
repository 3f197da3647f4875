// SIGINT / SIGTERM: the first one asks the frame loop to stop between frames (or stages);
// a second one ends the process at once.
#pragma once

namespace aniso::tool {

void installInterruptHandlers();
bool interruptRequested();
/// The signal that asked to stop (SIGINT, SIGTERM), 0 if none.
int interruptSignal();

}  // namespace aniso::tool
