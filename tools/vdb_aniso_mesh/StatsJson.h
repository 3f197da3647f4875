// The --stats file: one JSON document with the resolved settings and one record per frame.
#pragma once

#include "FrameLoop.h"

#include <string>

namespace aniso::tool {

/// The document as text (deterministic key order; NaN and Inf become null).
std::string statsJson(const RunReport& report);

/// Writes statsJson(report) atomically. Throws OutputError.
void writeStatsJson(const std::string& path, const RunReport& report);

}  // namespace aniso::tool
