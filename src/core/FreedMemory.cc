#include "core/FreedMemory.h"

#include <atomic>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace aniso {

namespace {
std::atomic<bool> gEnabled{false};
}

void setReturnFreedMemory(bool enabled) { gEnabled.store(enabled, std::memory_order_relaxed); }

bool returnsFreedMemory() { return gEnabled.load(std::memory_order_relaxed); }

bool returnFreedMemory() {
#if defined(__GLIBC__)
    if (!returnsFreedMemory()) return false;
    malloc_trim(0);
    return true;
#else
    return false;
#endif
}

}  // namespace aniso
