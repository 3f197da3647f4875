#include "vdb/DensityFog.h"

#include <openvdb/tree/LeafManager.h>
#include <openvdb/tree/NodeManager.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace aniso {

openvdb::FloatGrid::Ptr densityFog(const openvdb::FloatGrid& colourField, double isoValue) {
    if (!(isoValue > 0 && isoValue < 1))
        throw std::invalid_argument("densityFog: iso value " + std::to_string(isoValue) + " is not in (0, 1)");
    openvdb::FloatGrid::Ptr fog = colourField.deepCopy();
    const float scale = float(0.5 / isoValue);
    const auto fogOf = [scale](float phi) { return std::clamp(phi * scale, 0.0f, 1.0f); };
    // Every value, active or not (inactive ones are the background 0 and stay 0), each mapped on
    // its own (the same for any thread count): the leaves' 512 values a leaf at a time, then the
    // tiles of the root and of each internal node, node by node (a tree iterator per voxel was
    // ~85 % of a demo frame's `write vdb`).
    using FloatTree = openvdb::FloatTree;
    openvdb::tree::LeafManager<FloatTree> leaves(fog->tree());
    leaves.foreach([&fogOf](FloatTree::LeafNodeType& leaf, std::size_t) {
        float* values = leaf.buffer().data();
        for (openvdb::Index i = 0; i < FloatTree::LeafNodeType::SIZE; ++i) values[i] = fogOf(values[i]);
    });
    openvdb::tree::NodeManager<FloatTree, FloatTree::RootNodeType::LEVEL - 1> nodes(fog->tree());
    nodes.foreachTopDown([&fogOf](auto& node) {  // the root's tiles (not its background) or a node's
        for (auto tile = node.beginValueAll(); tile; ++tile) tile.setValue(fogOf(*tile));
    });
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->insertMeta("aniso_density_mapping", openvdb::StringMetadata("clamp(phi / (2 * aniso_iso), 0, 1)"));
    return fog;
}

}  // namespace aniso
