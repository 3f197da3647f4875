// --progress-format: the machine-readable progress and failure lines a render farm parses from
// a task's log (Open Job Description, Pixar Tractor), besides the human-readable ones.
#pragma once

#include <string>

namespace aniso::tool {

enum class ProgressFormat {
    Plain,    ///< only the usual "[k/N] frame F: ..." lines
    OpenJd,   ///< also "openjd_progress: P" (P in [0, 100]) and "openjd_fail: REASON"
    Tractor,  ///< also "TR_PROGRESS NN%" (whole percent, 0-100)
};

/// The progress line of `format` for `percent` done (clamped to [0, 100]); empty for Plain.
std::string progressLine(ProgressFormat format, double percent);

/// The failure line of `format` for `reason` (newlines become spaces: one line); empty unless
/// OpenJd (Tractor takes the exit code and the log).
std::string failureLine(ProgressFormat format, const std::string& reason);

/// Writes progressLine / failureLine to stderr (with the other progress lines) when not empty.
void reportProgress(ProgressFormat format, double percent);
void reportFailure(ProgressFormat format, const std::string& reason);

}  // namespace aniso::tool
