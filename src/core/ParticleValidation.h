// Checks of a frame before any stage runs.
#pragma once

#include "core/ParticleFrame.h"

#include <cstddef>
#include <string>

namespace aniso {

/// Checks every per-particle array the stages use: positions, velocity, density and mass
/// must be finite (extra arrays are carried through unchecked). Throws InputError
/// (`<path>: frame <n>: <k> particles with non-finite <arrays>, first at index <i> (<array>; ...)`,
/// where <arrays> names each bad array, e.g. `velocity` or `positions or velocity`, and <array>
/// the first bad particle's) when a value is NaN/Inf and `dropInvalid` is false; otherwise
/// removes those particles (any bad value drops the whole particle) from every per-particle
/// array and returns how many were dropped. Also throws InputError when an optional array's
/// length differs from the particle count.
std::size_t validateFrame(ParticleFrame& frame, const std::string& path, bool dropInvalid);

/// validateFrame's count of the particles with a non-finite value, fed one particle at a time
/// in index order (a frame read in runs, cache/H5PartTileReader.h, gets the same count and text).
class NonFiniteParticles {
public:
    /// Particle `index`: whether its position, velocity, density and mass (true where absent)
    /// are finite. Returns whether all are.
    bool add(std::size_t index, bool position, bool velocity, bool density, bool mass);
    std::size_t count() const { return mBad; }
    /// Throws validateFrame's InputError; `where` is "<path>" or "<path>: frame <n>".
    [[noreturn]] void fail(const std::string& where) const;

private:
    struct Bad {
        const char* name;
        std::size_t count = 0, first = 0;
    };
    Bad mArrays[4] = {{"positions"}, {"velocity"}, {"density"}, {"mass"}};
    std::size_t mBad = 0, mFirst = 0;
};

/// "<path>" or "<path>: frame <n>": how validateFrame names the frame.
std::string frameWhere(const ParticleFrame& frame, const std::string& path);

/// Default limit of checkPositionPrecision: half a particle radius (the surface moves by at
/// most a quarter radius through rounding).
inline constexpr double kMaxFloatUlpInRadii = 0.5;

/// Float32 positions lose resolution far from the origin: float32 values at |x| are |x| 2^-23
/// apart (one ulp, e.g. 0.0078 at 1e5 and 1 at 1e7). Throws InputError (`<path>: frame <n>:
/// float32 positions up to |x| = X are only U apart (float32 resolution), more than F particle
/// radii (limit); write the cache with float64 positions or move the scene nearer the origin`)
/// when the ulp at the largest |coordinate| exceeds `maxUlpInRadii` radii. Float64 positions,
/// empty frames and a non-positive radius pass, unless `float32Output` names an output that
/// stores float32 coordinates near the particles (an OBJ's vertices): then the same limit holds
/// for it whatever the input's precision, and the message names that output. A radius below
/// the float64 spacing at that |x| gets its own message (`particle radius R is smaller than
/// the spacing of float64 values ...: not a radius for these positions`), not float32 advice.
void checkPositionPrecision(const ParticleFrame& frame, double radius, const std::string& path,
                            double maxUlpInRadii = kMaxFloatUlpInRadii, const char* float32Output = nullptr);

}  // namespace aniso
