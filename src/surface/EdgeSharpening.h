// An edge-aware step after the mesh smoothing: each vertex moves to the point that best fits the
// planes of its triangles (a quadric error function, as dual contouring places its vertices),
// solved only along the directions in which those planes' normals disagree enough. Where the
// normals of a one-ring spread (a fluid edge rounded by the mesher and the smoothing over ~3
// voxels) the vertex moves out towards the planes' intersection: the edge sharpens; where they
// agree (a face, the particle bumps) only the normal direction is solved and the step is a small
// normal-direction average. It exists for the .vdb: meshing a distance field rounds a convex edge
// by itself (linear interpolation of a convex distance along the cell edges, one vertex at the
// average of a cell's crossings), so the level set's zero must start sharper than the mesh
// should end.
// Deterministic and bit-identical for any thread count (Jacobi steps, each vertex reading the
// previous positions only, sums in the triangles' order). No OpenVDB here.
#pragma once

#include "core/StageTimer.h"
#include "surface/Mesh.h"

namespace aniso {

/// In mesh units: the pipeline sharpens the mesh in the grid's index space (voxels).
struct EdgeSharpeningSettings {
    /// Jacobi steps; 0: off (the mesh stays bit for bit). Default 0: off. On the accuracy
    /// benchmark (5 shapes x 3 seeds, bench/edge_sharpening.md) 2 steps sharpen the box edges of
    /// the .vdb's surface meshed again from 0.97 r to 0.77 r radius at today's .obj roughness
    /// and normal error (0.232 r, 10.08 deg), the .obj's from 0.76 r to 0.52 r (1.5 % rougher);
    /// 4 steps: 0.55 r, 0.237 r. Range [0, 1000]. Cost: ~0.3 s a step on 380k triangles (loaded).
    /// Connected parts of < 2000 vertices (small droplets) never move.
    int iterations = 0;
    /// The step moves the vertices within this many rings of a feature vertex (one whose ring's
    /// normals disagree across two directions), so that the whole rounded band of an edge
    /// moves, not only its crest (which the .vdb's voxels cannot hold). Range [0, 100].
    int featureRings = 4;
    /// A direction of the one-ring's plane-normal tensor (sum of n n^T) is solved when its
    /// eigenvalue is at least this fraction of the largest (dimensionless, (0, 1]): the normals
    /// spread by more than about asin(sqrt(t)) degrees across it. Lower: sharpens gentler
    /// curvature too (and the particle bumps); higher: only the sharpest edges.
    double rankThreshold = 0.1;
    /// Largest move of a vertex per step, in mesh units (voxels), so that no step folds a
    /// triangle. Range (0, 1].
    double maxStep = 0.25;
};

/// Moves mesh.vertices (those of the feature zone the smoothing may move: buildVertexRings'
/// non-fixed ones) `settings.iterations` times as above, then recomputes the normals (mesh.normals
/// are read as they are, computed when missing). Velocities are left
/// alone. Throws std::invalid_argument for settings outside their ranges.
void sharpenEdges(TriangleMesh& mesh, const EdgeSharpeningSettings& settings);

/// The same, timed as the stage "sharpen edges" in `timer` (nothing recorded when off).
void sharpenEdges(TriangleMesh& mesh, const EdgeSharpeningSettings& settings, StageTimer& timer);

}  // namespace aniso
