#include "vdb/DensityFog.h"

#include <openvdb/tools/ValueTransformer.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace aniso {

openvdb::FloatGrid::Ptr densityFog(const openvdb::FloatGrid& colourField, double isoValue) {
    if (!(isoValue > 0 && isoValue < 1))
        throw std::invalid_argument("densityFog: iso value " + std::to_string(isoValue) + " is not in (0, 1)");
    openvdb::FloatGrid::Ptr fog = colourField.deepCopy();
    const float scale = float(0.5 / isoValue);
    // Every value, active or not (inactive ones are the background 0 and stay 0); per value, so
    // the result is the same for any thread count.
    openvdb::tools::foreach(fog->beginValueAll(), [scale](const openvdb::FloatGrid::ValueAllIter& it) {
        it.setValue(std::clamp(*it * scale, 0.0f, 1.0f));
    });
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->insertMeta("aniso_density_mapping", openvdb::StringMetadata("clamp(phi / (2 * aniso_iso), 0, 1)"));
    return fog;
}

}  // namespace aniso
