#include "core/ResidentPeak.h"

#include "core/ResourceUsage.h"

#include <algorithm>

namespace aniso {

ResidentPeak::ResidentPeak(std::chrono::milliseconds period)
    : mPeriod(period), mProcessPeakBefore(peakMemoryMiB()), mMaxMiB(currentMemoryMiB()) {
    mThread = std::thread([this] {
        std::unique_lock<std::mutex> lock(mMutex);
        while (!mStop) {
            mMaxMiB = std::max(mMaxMiB, currentMemoryMiB());
            mWake.wait_for(lock, mPeriod, [this] { return mStop; });
        }
    });
}

ResidentPeak::~ResidentPeak() { stopMiB(); }

double ResidentPeak::stopMiB() {
    if (mThread.joinable()) {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            mStop = true;
        }
        mWake.notify_all();
        mThread.join();
        mMaxMiB = std::max(mMaxMiB, currentMemoryMiB());
        const double processPeak = peakMemoryMiB();
        if (processPeak > mProcessPeakBefore) mMaxMiB = std::max(mMaxMiB, processPeak);
    }
    return mMaxMiB;
}

}  // namespace aniso
