// Releases the shared libraries' read-only pages that only the dynamic loader needed.
#pragma once

#include <cstddef>

namespace aniso::tool {

/// At start-up the dynamic loader reads the symbol tables of every shared library it resolves
/// relocations in; for libopenvdb (21 MiB of mangled template names in .dynstr) that pages in
/// about 25 MiB, which then count in the process's resident set (and its peak, what `time -v`,
/// SLURM's MaxRSS and --stats report) for the whole run, although nothing reads them again.
/// This drops them from the resident set: madvise(MADV_DONTNEED) on the whole pages of every
/// loaded object's read-only, non-executable segment of minSegmentBytes or more (found with
/// dl_iterate_phdr, from the program headers: no /proc read, which cost ~6 ms of CPU at every
/// start). Such a segment holds clean file pages only, so nothing is lost: a later read faults
/// the page back from the page cache (where it stays, shared with other processes). Writable,
/// executable and relocated (RELRO) segments, and objects with text relocations, are left
/// alone. Returns the MiB advised (the resident part of it is what is released).
/// Call once, early in main, before any thread is started. Smaller segments are left alone: the
/// loader's tables of the large libraries are what matters, and each madvise is a system call.
double releaseLoaderPages(std::size_t minSegmentBytes = std::size_t(1) << 20);

}  // namespace aniso::tool
