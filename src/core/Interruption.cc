#include "core/Interruption.h"

#include "core/Errors.h"

namespace aniso {

void throwIfInterrupted(const InterruptQuery* query, const std::string& stage) {
    if (query && *query && (*query)()) throw Interrupted("interrupted during " + stage);
}

}  // namespace aniso
