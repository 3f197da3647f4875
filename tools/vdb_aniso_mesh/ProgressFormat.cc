#include "ProgressFormat.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

namespace aniso::tool {

std::string progressLine(ProgressFormat format, double percent) {
    percent = std::isnan(percent) ? 0.0 : std::clamp(percent, 0.0, 100.0);
    char text[64];
    switch (format) {
        case ProgressFormat::Plain: return {};
        case ProgressFormat::OpenJd: std::snprintf(text, sizeof text, "openjd_progress: %.1f", percent); return text;
        case ProgressFormat::Tractor:  // whole percent, never 100 before the end
            std::snprintf(text, sizeof text, "TR_PROGRESS %d%%", static_cast<int>(std::floor(percent)));
            return text;
    }
    return {};
}

std::string failureLine(ProgressFormat format, const std::string& reason) {
    if (format != ProgressFormat::OpenJd) return {};
    std::string line = "openjd_fail: " + reason;
    std::replace(line.begin(), line.end(), '\n', ' ');
    std::replace(line.begin(), line.end(), '\r', ' ');
    return line;
}

void reportProgress(ProgressFormat format, double percent) {
    if (const std::string line = progressLine(format, percent); !line.empty()) std::cerr << line << std::endl;
}

void reportFailure(ProgressFormat format, const std::string& reason) {
    if (const std::string line = failureLine(format, reason); !line.empty()) std::cerr << line << std::endl;
}

}  // namespace aniso::tool
