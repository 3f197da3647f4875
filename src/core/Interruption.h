// Cancellation: a host's request to stop (Esc in Houdini, Ctrl-C in a program), asked between
// the stages and inside the long loops of a reconstruction. OpenVDB-free; vdb/ReconstructSurface.h
// adapts OpenVDB's util::NullInterrupter to it.
#pragma once

#include <functional>
#include <string>

namespace aniso {

/// True when the host asks to stop. Called from worker threads too (it must be thread-safe)
/// and often (every few milliseconds of work): keep it cheap.
using InterruptQuery = std::function<bool()>;

/// Throws Interrupted ("interrupted during <stage>") when `query` is set and returns true.
void throwIfInterrupted(const InterruptQuery* query, const std::string& stage);

}  // namespace aniso
