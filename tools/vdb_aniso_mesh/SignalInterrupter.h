// The signals (tools/common/InterruptHandler.h) as an OpenVDB interrupter (vdb/ReconstructSurface.h),
// so that a long stage of a frame stops too, not only the loop between frames.
#pragma once

#include "../common/InterruptHandler.h"

#include <openvdb/util/NullInterrupter.h>

namespace aniso::tool {

struct SignalInterrupter : openvdb::util::NullInterrupter {
    bool wasInterrupted(int /*percent*/ = -1) override { return interruptRequested(); }
};

}  // namespace aniso::tool
