// AtomicFile lives in the io layer (no HDF5) since the library split (issue 15): io/AtomicFile.h.
// This header keeps the old include path working.
#pragma once

#include "io/AtomicFile.h"
