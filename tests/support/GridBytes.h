// A grid's tree as OpenVDB writes it into a .vdb, uncompressed: for tests that compare grids
// byte for byte (tiled against untiled, streamed against held, read tile by tile or whole).
#pragma once

#include <openvdb/io/io.h>

#include <sstream>
#include <string>

namespace aniso {

/// The tree's topology and buffers, uncompressed.
template <typename GridT>
std::string treeBytes(const GridT& grid) {
    std::ostringstream os(std::ios_base::binary);
    openvdb::io::setDataCompression(os, openvdb::io::COMPRESS_NONE);
    openvdb::io::setGridClass(os, grid.getGridClass());
    grid.tree().writeTopology(os);
    grid.tree().writeBuffers(os);
    return os.str();
}

/// The same through a grid pointer, "none" for a null one.
template <typename GridPtr>
std::string treeBytesOrNone(const GridPtr& grid) {
    return grid ? treeBytes(*grid) : std::string("none");
}

}  // namespace aniso
