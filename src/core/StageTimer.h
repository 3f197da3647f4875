// Wall-clock timing of named pipeline stages, printed as a table at the end of a run, with the
// process's peak resident memory (its high-water mark, MiB) at the end of each stage's first run
// and of every later run of it that raised the peak: the stage whose figure first reaches the
// run's peak is the one that set it (a stage run again after the peak, such as the mesher's
// move to world units after the smoothing, does not take the smoothing's figure).
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace aniso {

class StageTimer {
public:
    /// Times one stage while in scope: `{ auto t = timer.scope("neighbours"); ... }`.
    class Scope {
    public:
        Scope(StageTimer& timer, std::string name);
        ~Scope();
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;
    private:
        StageTimer& mTimer;
        std::string mName;
        std::chrono::steady_clock::time_point mStart;
        double mPeakBefore;  ///< the process's peak at the start, MiB
    };

    Scope scope(std::string name) { return Scope(*this, std::move(name)); }
    /// Adds seconds to a stage (stages with the same name add up, in first-seen order) and
    /// records peakMiB (the process's high-water mark at the stage's end) for its first run and
    /// when `raisedPeak` (the high-water mark rose during this run); the largest is kept.
    void add(const std::string& name, double seconds, double peakMiB = 0.0, bool raisedPeak = true);
    /// The same for a stage that ran on another thread beside the others (the .obj written
    /// during the level set): listed (stages(), table(): "beside" for its share), not in total().
    void addOverlapped(const std::string& name, double seconds, double peakMiB = 0.0);
    bool overlapped(const std::string& name) const;
    /// Called as each scope ends, with its stage and seconds (progress and timing callbacks).
    using Listener = std::function<void(const std::string& stage, double seconds)>;
    /// Sets the listener (empty: none); returns the one before.
    Listener setListener(Listener listener) {
        std::swap(listener, mListener);
        return listener;
    }
    /// Adds every stage of another timer.
    void merge(const StageTimer& other);  ///< (overlapped ones stay overlapped)
    double seconds(const std::string& name) const;  ///< 0 for an unknown stage
    /// The process's peak resident memory at the end of the stage's first run or of a later run
    /// that raised it, MiB (0 when unknown).
    double peakMiB(const std::string& name) const;
    double total() const;  ///< of the stages not overlapped: the wall-clock time they took
    const std::vector<std::pair<std::string, double>>& stages() const { return mStages; }
    /// A fixed-width table: stage, seconds, share of the total, peak MiB (peakMiB).
    std::string table() const;

private:
    void addStage(const std::string& name, double seconds, double peakMiB, bool overlapped, bool raisedPeak);

    std::vector<std::pair<std::string, double>> mStages;
    std::vector<double> mPeakMiB;  ///< parallel to mStages
    std::vector<char> mOverlapped;  ///< parallel to mStages: added by addOverlapped
    Listener mListener;
};

}  // namespace aniso
