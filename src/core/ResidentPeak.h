// The peak resident memory of a stretch of work (one tile of a frame), where the process's own
// peak (getrusage's ru_maxrss) cannot be reset: the resident set polled on a thread of its own,
// and the process's peak when that rose during the stretch (then it is the stretch's, exactly).
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace aniso {

class ResidentPeak {
public:
    /// Starts polling /proc/self/statm every `period` (a spike shorter than that may be missed,
    /// unless it raised the process's peak).
    explicit ResidentPeak(std::chrono::milliseconds period = std::chrono::milliseconds(5));
    ~ResidentPeak();
    ResidentPeak(const ResidentPeak&) = delete;
    ResidentPeak& operator=(const ResidentPeak&) = delete;

    /// Stops polling (once; later calls return the same figure): the largest resident set seen
    /// since the construction, MiB.
    double stopMiB();

private:
    std::chrono::milliseconds mPeriod;
    double mProcessPeakBefore = 0;
    double mMaxMiB = 0;
    bool mStop = false;
    std::mutex mMutex;
    std::condition_variable mWake;
    std::thread mThread;
};

}  // namespace aniso
