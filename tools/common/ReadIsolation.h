// The programs' switch of the readers' HDF5 isolation (ReadOptions::isolateHdf5): on unless the
// environment variable ANISO_READ_ISOLATION is "0" (debugging, fuzzing the readers in-process).
// The library reads no environment: the programs set the option from it.
#pragma once

#include <cstdlib>
#include <cstring>

namespace aniso::tool {

inline bool isolatedReadsFromEnvironment() {
    const char* v = std::getenv("ANISO_READ_ISOLATION");
    return !(v && std::strcmp(v, "0") == 0);
}

}  // namespace aniso::tool
