#include "core/StageTimer.h"

#include "core/ResourceUsage.h"

#include <algorithm>
#include <cstdio>

namespace aniso {

StageTimer::Scope::Scope(StageTimer& timer, std::string name)
    : mTimer(timer), mName(std::move(name)), mStart(std::chrono::steady_clock::now()), mPeakBefore(peakMemoryMiB()) {}

StageTimer::Scope::~Scope() {
    const auto end = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(end - mStart).count();
    const double peak = peakMemoryMiB();
    mTimer.add(mName, seconds, peak, peak > mPeakBefore);
    if (mTimer.mListener) mTimer.mListener(mName, seconds);
}

void StageTimer::add(const std::string& name, double seconds, double peakMiB, bool raisedPeak) {
    addStage(name, seconds, peakMiB, false, raisedPeak);
}

void StageTimer::addOverlapped(const std::string& name, double seconds, double peakMiB) {
    addStage(name, seconds, peakMiB, true, true);
}

void StageTimer::addStage(const std::string& name, double seconds, double peakMiB, bool overlapped, bool raisedPeak) {
    for (std::size_t k = 0; k < mStages.size(); ++k) {
        if (mStages[k].first == name) {
            mStages[k].second += seconds;
            if (raisedPeak) mPeakMiB[k] = std::max(mPeakMiB[k], peakMiB);
            return;
        }
    }
    mStages.emplace_back(name, seconds);
    mPeakMiB.push_back(peakMiB);
    mOverlapped.push_back(overlapped);
}

bool StageTimer::overlapped(const std::string& name) const {
    for (std::size_t k = 0; k < mStages.size(); ++k) if (mStages[k].first == name) return mOverlapped[k];
    return false;
}

void StageTimer::merge(const StageTimer& other) {
    for (std::size_t k = 0; k < other.mStages.size(); ++k)
        addStage(other.mStages[k].first, other.mStages[k].second, other.mPeakMiB[k], other.mOverlapped[k], true);
}

double StageTimer::peakMiB(const std::string& name) const {
    for (std::size_t k = 0; k < mStages.size(); ++k) if (mStages[k].first == name) return mPeakMiB[k];
    return 0.0;
}

double StageTimer::seconds(const std::string& name) const {
    for (const auto& s : mStages) if (s.first == name) return s.second;
    return 0.0;
}

double StageTimer::total() const {
    double t = 0;
    for (std::size_t k = 0; k < mStages.size(); ++k) if (!mOverlapped[k]) t += mStages[k].second;
    return t;
}

std::string StageTimer::table() const {
    std::string out;
    char line[160];
    const double sum = total();
    for (std::size_t k = 0; k < mStages.size(); ++k) {
        const auto& s = mStages[k];
        if (mOverlapped[k])
            std::snprintf(line, sizeof line, "  %-24s %9.3f s   beside  %7.0f MiB peak\n", s.first.c_str(), s.second,
                          mPeakMiB[k]);
        else
            std::snprintf(line, sizeof line, "  %-24s %9.3f s  %5.1f %%  %7.0f MiB peak\n", s.first.c_str(), s.second,
                          sum > 0 ? 100.0 * s.second / sum : 0.0, mPeakMiB[k]);
        out += line;
    }
    std::snprintf(line, sizeof line, "  %-24s %9.3f s\n", "total", sum);
    out += line;
    return out;
}

}  // namespace aniso
