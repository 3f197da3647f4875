// Half-edge collapses of a closed, oriented, manifold triangle mesh under a quadric error bound
// (Garland & Heckbert): each collapse moves a vertex u onto a neighbour v (v keeps its position),
// so the survivors are a subset of the input's vertices, untouched. Every collapse is checked
// locally before it is done (link condition, valences, normal turn, triangle shape), so the
// result stays a closed, oriented 2-manifold and no closed component gets fewer than 4 vertices.
// Parallel over spatial cells, the same result for any thread count. No OpenVDB here.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace aniso {

struct EdgeCollapseSettings {
    /// Largest error of a collapse, world units (> 0, else nothing collapses). The error of
    /// vertex v after it absorbed the vertices S (v among them) is
    ///   sqrt( sum_{s in S} sum_{t around s, as meshed} area_t * dist(p_v, plane_t)^2
    ///         / sum_{s in S} sum_{t around s, as meshed} area_t ),
    /// the area-weighted root mean squared distance of v's position to the planes of the input
    /// triangles around the input vertices it stands for (a triangle counted once per vertex
    /// of it in S). A collapse u -> v is done only when v's error after it is within the bound.
    double maxError = 0;
    /// Largest turn of a triangle's normal in one collapse, degrees.
    double maxNormalTurnDegrees = 30;
    /// A collapse may not make a triangle thinner than this shape quality (4 sqrt(3) area /
    /// sum of squared edge lengths: 1 equilateral, 0 flat) unless it was thinner already.
    double minTriangleQuality = 0.1;
    /// Edge length of the spatial cells decimated in parallel, world units; 0: 32 x the mean
    /// edge length of the input.
    double cellSize = 0;
};

struct EdgeCollapseReport {
    std::size_t collapses = 0;
    std::size_t lockedVertices = 0;  ///< never free in any pass (near cell faces each time, or not manifold)
};

using Triangle = std::array<std::uint32_t, 3>;

/// The triangles left after the collapses, in their input order, on the input's vertex indices
/// (the removed vertices appear in none). `normals` (outward, one per vertex, or empty): a
/// collapse may not make a triangle face against the sum of its vertices' normals. Meant for a
/// closed oriented manifold: a vertex whose triangles do not form one fan (every edge once in
/// each direction around it), or that has more than 64 or fewer than 3, never moves, is never
/// collapsed onto, and its neighbours never move. A mesh of 2^30 triangles or more is returned
/// as it is.
std::vector<Triangle> collapseEdges(const std::vector<Eigen::Vector3f>& vertices,
                                    const std::vector<Eigen::Vector3f>& normals,
                                    const std::vector<Triangle>& triangles, const EdgeCollapseSettings& settings,
                                    EdgeCollapseReport* report = nullptr);

}  // namespace aniso
