// The frame checks live in core since the library split (issue 15): core/ParticleValidation.h.
// This header keeps the old include path working.
#pragma once

#include "core/ParticleValidation.h"
