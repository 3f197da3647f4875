// PySPH output files (`<name>_<count>.hdf5`, written by pysph.solver.utils.dump).
// Layout: /particles/<array>/arrays/<prop> (1-D, float64 mostly; attributes name, type,
// stored, stride), /particles/<array>/constants, /solver_data attributes t dt count.
#pragma once

#include "core/ParticleFrame.h"

#include <mutex>
#include <string>
#include <vector>

namespace aniso {

// HDF5 calls of this module (readPySph, pysphArrayNames, format detection) take the one
// process-wide aniso::Hdf5Lock of cache/Hdf5Lock.h, shared with the H5Part reader and writer.

/// Names of the particle arrays under /particles (e.g. "fluid", "boundary"). Throws InputError.
std::vector<std::string> pysphArrayNames(const std::string& path);

/// Reads one particle array: `arrayName`, or when empty "fluid", else the only array (an
/// InputError lists the names otherwise). x y z -> position (float64), u v w -> velocity,
/// rho -> density, m -> mass, gid -> id, other stored 1-component arrays -> extra;
/// /solver_data attribute t -> time (seconds). Properties whose `stored` flag is false are
/// empty placeholders and are ignored.
///
/// PySPH stores no radius; particle_radius follows the rule of pysphRadiusEstimate().
ParticleFrame readPySph(const std::string& path, const std::string& arrayName = {});

/// The radius rule for PySPH data (world units), exposed for tests:
///  1. volume: V = median over particles of m/rho (those with finite m > 0, rho > 0); the rest
///     spacing is d = cbrt(V) (d = sqrt(V) for 2-D data, i.e. all z equal) and r = d / 2;
///  2. else smoothing length: r = median(h) / 2 (h > 0; PySPH sets h = hdx * d with hdx
///     about 1..1.3, so this errs on the large side);
///  3. else NaN (the caller must supply a radius, e.g. aniso_convert --radius).
/// Empty vectors mean "absent".
double pysphRadiusEstimate(const std::vector<double>& m, const std::vector<double>& rho,
                           const std::vector<double>& h, bool twoDimensional);

}  // namespace aniso
