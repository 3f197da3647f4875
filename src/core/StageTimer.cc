#include "core/StageTimer.h"

#include <cstdio>

namespace aniso {

StageTimer::Scope::Scope(StageTimer& timer, std::string name)
    : mTimer(timer), mName(std::move(name)), mStart(std::chrono::steady_clock::now()) {}

StageTimer::Scope::~Scope() {
    const auto end = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(end - mStart).count();
    mTimer.add(mName, seconds);
    if (mTimer.mListener) mTimer.mListener(mName, seconds);
}

void StageTimer::add(const std::string& name, double seconds) {
    for (auto& s : mStages) {
        if (s.first == name) { s.second += seconds; return; }
    }
    mStages.emplace_back(name, seconds);
}

void StageTimer::merge(const StageTimer& other) {
    for (const auto& s : other.mStages) add(s.first, s.second);
}

double StageTimer::seconds(const std::string& name) const {
    for (const auto& s : mStages) if (s.first == name) return s.second;
    return 0.0;
}

double StageTimer::total() const {
    double t = 0;
    for (const auto& s : mStages) t += s.second;
    return t;
}

std::string StageTimer::table() const {
    std::string out;
    char line[160];
    const double sum = total();
    for (const auto& s : mStages) {
        std::snprintf(line, sizeof line, "  %-24s %9.3f s  %5.1f %%\n", s.first.c_str(), s.second,
                      sum > 0 ? 100.0 * s.second / sum : 0.0);
        out += line;
    }
    std::snprintf(line, sizeof line, "  %-24s %9.3f s\n", "total", sum);
    out += line;
    return out;
}

}  // namespace aniso
