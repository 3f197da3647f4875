// Verlet neighbour lists of the simulator (sph/WcsphSolver.h, step 2), in compact CSR form:
// for every fluid particle its fluid neighbours and its boundary neighbours (static, then rigid),
// and for every rigid boundary particle its fluid neighbours. Every list is in a fixed order (the
// grids' cell order, fluid order for the transposed lists): the sums over them do not depend on
// the thread count.
#pragma once

#include "core/NeighbourGrid.h"
#include "sph/SceneConfig.h"

#include <cstdint>
#include <vector>

namespace aniso::sph {

struct NeighbourLists {
    /// Fluid i -> fluid neighbours j != i within the reach: fluid[fluidOffset[i] .. fluidOffset[i + 1]).
    std::vector<std::uint32_t> fluidOffset, fluid;
    /// Fluid i -> boundary neighbours: b < staticCount is static particle b, b >= staticCount is
    /// rigid particle b - staticCount (static ones first).
    std::vector<std::uint32_t> boundaryOffset, boundary;
    /// Rigid particle k -> fluid particles having it as a boundary neighbour, ascending (empty without rigid particles).
    std::vector<std::uint32_t> rigidOffset, rigidFluid;
    /// Per-chunk buffers, kept between builds (no reallocation at every rebuild).
    std::vector<std::vector<std::uint32_t>> chunkFluid, chunkBoundary;
};

/// Where fluid particles look for static boundary particles: within `reach` (world units) of the
/// container's walls (from inside) or of an obstacle. Elsewhere none is within reach.
struct StaticBoundaryRegion {
    Box container;
    std::vector<Box> obstacles;
    double reach = 0;
    bool contains(const Vec3d& x) const;
};

/// Rebuilds `lists` for the fluid positions `x` (fluidGrid: over x), the static boundary particles
/// of staticGrid (`staticCount` of them, queried where `region` says) and the rigid particles of
/// rigidGrid (`rigidCount`; nullptr or 0: none), all within `reach` (world units, at most the
/// grids' cell size).
void buildNeighbourLists(const std::vector<Vec3d>& x, const NeighbourGrid& fluidGrid,
                         const NeighbourGrid& staticGrid, std::uint32_t staticCount,
                         const StaticBoundaryRegion& region, const NeighbourGrid* rigidGrid,
                         std::size_t rigidCount, double reach, NeighbourLists& lists);

}  // namespace aniso::sph
