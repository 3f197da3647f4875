// The resolved settings the splat tests use: method m, radius r, voxel 0.5 r, h = 4 r, l = 8 r.
#pragma once

#include "surface/SurfaceSettings.h"

namespace aniso::shapes {

inline ResolvedSettings splatSettings(SurfaceMethod m, double r) {
    ResolvedSettings s;
    s.method = m;
    s.particleRadius = r;
    s.particleVolume = 8 * r * r * r;
    s.voxelSize = 0.5 * r;
    s.kernelRadius = 4 * r;
    s.neighbourRadius = 8 * r;
    return s;
}

}  // namespace aniso::shapes
