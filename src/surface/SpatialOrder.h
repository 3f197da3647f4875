// A cache-friendly order of points: along a Morton (Z-order) curve over their bounding box, so
// that points near in space are near in the order (used by surface/MeshSmoothing.cc to number
// the vertices of its passes, whose one-ring reads then hit the cache). No OpenVDB here.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace aniso {

/// The indices 0 .. points.size() - 1 sorted by the Morton code of each point (10 bits per axis
/// over the points' bounding box: 1024 cells an axis, any units), ties (points of one cell) in
/// index order: a permutation, deterministic, independent of the thread count. Non-finite
/// points count as the box's lower corner (code 0). Throws std::out_of_range for more than
/// 2^32 - 1 points.
std::vector<std::uint32_t> mortonOrder(const std::vector<Eigen::Vector3f>& points);

/// The 30-bit Morton code of cell (x, y, z), each in [0, 1024): bit 3i of the code is bit i of
/// x, bit 3i + 1 of y, bit 3i + 2 of z.
std::uint32_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z);

}  // namespace aniso
