// Post-smoothing of the output mesh: a non-shrinking, feature-preserving low-pass filter of the
// vertex positions, in the signal-processing framework of Taubin (1995, "A signal processing
// approach to fair surface design") with its Chebyshev filter design (Taubin, Zhang & Golub
// 1996, "Optimal surface smoothing as filter design").
//
// K = I - W is the umbrella operator: (W x)_i = sum_j w_ij (x_j - x_i) + x_i over the one-ring,
// sum_j w_ij <= 1, eigenvalues k in [0, 2] (high k: wiggles from edge to edge, k -> 0: the shape). A polynomial
// p(K) filters the positions, p(k) being its gain per frequency:
//   r(k) = T_n((2 + k_c - 2k) / (2 - k_c)) / T_n((2 + k_c) / (2 - k_c)),
// the Chebyshev low-pass of degree n (n umbrella passes): r(0) = 1, |r| <= 1 / T_n(...) on the
// stop band [k_c, 2] (0.023 for n = 14, k_c = 0.05), and
//   p(k) = 1 - (1 - r(k))^2 = 2 r - r^2      (twicing: r applied again to the residual; 2n passes)
// with p'(0) = 0: no first-order shrinking (a noisy sphere of radius 30 edges keeps its mean
// radius within 0.1 %), 0.05 at most on the stop band and |p| <= 1 everywhere. Taubin's
// lambda|mu pairs are the degree-2 case; their stop band starts too high for the error of a
// particle surface, bumps 10 to 30 particle radii wide (the terraces of the particle layers):
// 5 to 80 lambda|mu iterations (k_PB 0.02 to 0.1) left the accuracy benchmark's roughness at
// 0.27 r, where this filter gives 0.23 r with a quarter of the passes of 80 iterations.
//
// Features: w_ij = (f + (1 - f) / (1 + x + x^2/2 + x^3/6)) / valence_i, with
// x = ((1 - n_i . n_j) / (1 - cos theta))^2 (~ a Gaussian in the angle) and the normals n of a
// pre-smoothed copy of the mesh: across an edge where the normals turn by more than ~theta per
// mesh edge the weight drops to f. The weights are not normalised, so a sharp edge of the fluid
// (rounded by the mesher over ~3 voxels) rounds much less, and where every edge of a vertex
// turns (a droplet of one particle, a thread) the vertex moves at the rate f only: small
// droplets keep their volume. The pre-smoothing keeps the weights from reading the float32
// rounding of vertices far from the origin (at 1e5 world units with 0.0125 voxels, 0.6 edges)
// or the particle bumps as features.
//
// The .vdb's level set is built from the smoothed mesh (vdb/MeshLevelSet), so it is smoothed
// with it; the colour field (`density`) is not.
// Linear in vertices and iterations, deterministic and bit-identical for any thread count
// (every pass reads the previous one only), independent of where the mesh lies (displacements
// and differences of positions only). No OpenVDB here.
#pragma once

#include "core/Interruption.h"
#include "core/StageTimer.h"
#include "surface/Mesh.h"

#include <cstdint>
#include <vector>

namespace aniso {

/// In mesh units (edges, eigenvalues of the umbrella operator): resolveSettings
/// (surface/SurfaceSettings.h) scales iterations, passBand and featurePreSmoothing to the voxel
/// size, so that the defaults below are those at the voxel size 0.5 r.
struct MeshSmoothingSettings {
    /// n: degree of the Chebyshev low-pass, applied twice (twicing): 2n umbrella passes.
    /// 0 turns the smoothing off (the mesh, normals included, stays bit for bit as meshed).
    /// Default 14 (tools/bench/accuracy at voxel 0.5 r, wang: roughness 0.274 -> 0.232 r,
    /// normal error 12.3 -> 10.1 deg, bias -0.017 -> -0.025 r, box edge radius 1.07 -> 0.87 r;
    /// 10: 0.242 r, 10.5 deg; 20: 0.222 r, 9.8 deg, -0.032 r); range [0, 1000]. More damps the
    /// stop band harder (about 2 exp(-0.32 n) for k_c 0.05) and lets lower frequencies shrink
    /// a little. Cost: linear, about 0.55 ms per iteration per 100k vertices on 2 threads,
    /// plus a fixed part (adjacency, weights, normals, pre-smoothing) of about 20 iterations.
    int iterations = 14;
    /// k_c: start of the stop band, in eigenvalues of the umbrella operator (dimensionless; a
    /// wave of w mesh edges has about k = 1 - cos(2 pi / w): 0.05 is w = 20 edges, 10 voxels).
    /// Default 0.05; range (0, 1). Lower: damps longer waves, but the pass band, where the shape
    /// is, narrows and starts to shrink; higher: damps short waves only. No effect on cost.
    double passBand = 0.05;
    /// theta: normal angle between neighbouring vertices at which the weight across their edge
    /// has fallen to f + (1 - f) / 2.7, degrees. Default 6 (a 90 degree edge rounded by the
    /// mesher turns by ~25 degrees per mesh edge, the particle bumps by ~2; measured at n = 14,
    /// roughness and box edge radius: 4: 0.248 r, 1.0 r; 6: 0.232 r, 0.87 r; 8: 0.229 r, 1.4 r;
    /// uniform: 0.223 r, 2.2 r, bias -0.046 r); range [0, 180]; 0: no feature weights (uniform
    /// umbrella). No effect on cost.
    double featureAngle = 6.0;
    /// f: the weight across a feature edge, dimensionless. Default 0.02 (a droplet of one
    /// particle keeps 95 % of its meshed volume, a pair 95 %; at 0.1: 70 % and 81 %); range
    /// [0, 1]; 1: uniform. No effect on cost.
    double featureFloor = 0.02;
    /// Degree of the uniform Chebyshev low-pass (once, k_c as above) applied to a copy of the
    /// mesh whose normals give the feature weights. Default 8; range [0, 100]; 0: the normals
    /// of the mesh as it is. Lower lets the float32 rounding of vertices far from the origin
    /// change the weights (at 4: the meshes of a droplet and of the droplet shifted by 1e4 world
    /// units, voxel 0.0125, differ by 4 to 11 float ulps; at 8: by at most 2), higher deforms
    /// small droplets in the copy until they no longer look like features (at 10: a pair keeps
    /// 89 % of its volume). Cost: that many passes, once.
    int featurePreSmoothing = 8;
};

/// The one-ring of every vertex in CSR form: the neighbours of vertex v are
/// neighbours[offsets[v]] .. neighbours[offsets[v + 1] - 1]: for each triangle (v, a, b) around
/// v, in the order of mesh.triangles, its next corner a (on a closed oriented manifold each
/// neighbour exactly once). A vertex is `fixed` unless every edge v-u is used by exactly two
/// triangles, once as v -> u and once as u -> v, and no triangle around v is degenerate: the
/// boundary of an open mesh, non-manifold or inconsistently oriented parts and vertices of no
/// triangle stay where they are.
struct VertexRings {
    std::vector<std::uint32_t> offsets;     ///< vertices + 1 entries
    std::vector<std::uint32_t> neighbours;  ///< one per triangle corner at the vertex
    std::vector<std::uint8_t> fixed;        ///< 1: the vertex does not move
};

/// Builds the rings from the triangles. Deterministic: independent of the thread count.
/// Throws std::out_of_range for a triangle index >= mesh.vertices.size() (and for more than 2^32 - 1
/// vertices or 1431655765 triangles: 32-bit indices and offsets).
VertexRings buildVertexRings(const TriangleMesh& mesh);

/// Area-weighted vertex normals (sum of the face normals (b - a) x (c - a) of the triangles
/// around each vertex, normalised; (0, 0, 1) for a vertex of no or only degenerate triangles):
/// outward for counter-clockwise triangles. Deterministic and thread-count independent.
/// Throws std::out_of_range like buildVertexRings.
void computeVertexNormals(TriangleMesh& mesh);

/// Smooths mesh.vertices in place (fixed vertices stay), then recomputes the normals.
/// Velocities are left as they are. Bit-identical results for any thread count. With
/// settings.iterations == 0 or a mesh without triangles the vertices do not move (normals are
/// computed if the mesh has none: meshIsoSurface leaves them to this stage).
/// Throws std::invalid_argument for settings outside their ranges; Interrupted when `interrupt`
/// (optional, asked between the filter's passes) says stop, the mesh then half smoothed.
void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& settings, const InterruptQuery* interrupt = nullptr);

/// The same, timed as the stage "smooth mesh" in `timer` (also when the smoothing is off).
void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& settings, StageTimer& timer,
                const InterruptQuery* interrupt = nullptr);

}  // namespace aniso
