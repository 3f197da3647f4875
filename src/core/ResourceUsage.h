// Process resource figures for run statistics.
#pragma once

namespace aniso {

/// Peak resident set size of this process so far, in MiB (getrusage ru_maxrss).
double peakMemoryMiB();
/// Current resident set size of this process, in MiB (/proc/self/statm); 0 if unknown.
double currentMemoryMiB();

}  // namespace aniso
