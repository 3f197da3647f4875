// Giving the allocator's free pages back to the system between the stages of a frame.
//
// glibc's malloc keeps the pages of freed blocks: a stage's buffers, freed by one thread's arena
// while the next stage allocates in another's, stay resident and add to the process's peak (on
// the hilbert frame ~40 MiB of the 139 MiB peak were such pages: bench/memory_s8.md). The
// pipeline (vdb/SurfacePipeline) calls returnFreedMemory() after the meshing, once the mesher's
// work trees (and, for a mesh-only run, the colour field) are freed and before the smoothing
// allocates; it does something only after the program asked for it.
#pragma once

namespace aniso {

/// Turns returnFreedMemory() on or off for the whole process. Off by default: a library does not
/// change how its host's allocator behaves unasked; vdb_aniso_mesh turns it on in main().
void setReturnFreedMemory(bool enabled);

/// Whether setReturnFreedMemory(true) is in force.
bool returnsFreedMemory();

/// When turned on and built with glibc: malloc_trim(0), which returns the free pages of every
/// malloc arena (not only the top of the heap) to the system; they fault back in, zeroed, when
/// reused. Returns true if it trimmed. Thread-safe.
bool returnFreedMemory();

}  // namespace aniso
