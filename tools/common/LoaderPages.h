// Releases the shared libraries' read-only pages that only the dynamic loader needed.
#pragma once

namespace aniso::tool {

/// At start-up the dynamic loader reads the symbol tables of every shared library it resolves
/// relocations in; for libopenvdb (21 MiB of mangled template names in .dynstr) that pages in
/// about 25 MiB, which then count in the process's resident set (and its peak, what `time -v`,
/// SLURM's MaxRSS and --stats report) for the whole run, although nothing reads them again.
/// This drops them from the resident set: madvise(MADV_DONTNEED) on every read-only private
/// file mapping that holds no private (written) page, read from /proc/self/smaps. Such a mapping
/// holds clean file pages only, so nothing is lost: a later read faults the page back from the
/// page cache (where it stays, shared with other processes). Writable, executable and relocated
/// (RELRO) mappings are left alone. Returns the MiB released (0 where /proc is unavailable).
/// Call once, early in main, before any thread is started.
double releaseLoaderPages();

}  // namespace aniso::tool
