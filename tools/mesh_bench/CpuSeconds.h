// CPU clocks of the benchmark tools: seconds of a thread's or the process's own CPU time, which
// waiting on a loaded machine does not count.
#pragma once

#include <ctime>

namespace aniso {

/// clock_gettime(clock) in seconds: CLOCK_THREAD_CPUTIME_ID (this thread) or
/// CLOCK_PROCESS_CPUTIME_ID (every thread of the process).
inline double cpuSeconds(clockid_t clock) {
    timespec t;
    clock_gettime(clock, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace aniso
