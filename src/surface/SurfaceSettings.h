// Every parameter of the surfacing method (docs/method.md, parameters), with its default, unit,
// valid range and cost. Lengths are given either in world units or in multiples of the
// particle radius r; resolveSettings() is the one place that converts them.
#pragma once

#include "core/Errors.h"
#include "surface/EdgeSharpening.h"
#include "surface/MeshDecimation.h"
#include "surface/MeshSmoothing.h"

#include <limits>
#include <string>

namespace aniso {

enum class SurfaceMethod {
    Isotropic,   ///< Mueller et al. 2003 colour field, W_iso for every particle
    ZhuBridson,  ///< OpenVDB points::rasterizeSmoothSpheres (Zhu & Bridson 2005), library baseline
    YuTurk,      ///< Yu & Turk 2013: smoothing + anisotropic kernel G for every particle
    Wang,        ///< Wang et al. 2016: classification; G' near the surface, L/N fill inside
};
enum class KernelScale {
    VolumePreserving,  ///< T = diag(t) / (t1 t2 t3)^(1/3): det T = 1, integrates to 1 at any scale
    YuTurkKs,          ///< T = k_s diag(t) (Yu & Turk's constant; only suits their scene units)
};
enum class EigenSolver {
    Iterative,  ///< Eigen SelfAdjointEigenSolver (QL): robust for nearly equal eigenvalues
    Direct,     ///< Eigen computeDirect (closed form): faster, less accurate near coincidence
};

const char* methodName(SurfaceMethod m);
SurfaceMethod parseMethod(const std::string& name);  ///< throws UsageError listing the names

/// A length in world units, or in multiples of the particle radius ("0.5r").
struct Length {
    double value = 0;
    bool inRadii = true;
    double resolve(double particleRadius) const { return inRadii ? value * particleRadius : value; }
    /// "0.5r" or "0.5R" (radii), "0.0125" (world units). Throws UsageError.
    static Length parse(const std::string& text);
    std::string str() const;
};

struct SurfaceSettings {
    SurfaceMethod method = SurfaceMethod::Wang;
    /// Particle radius r, world units; NaN: take `particle_radius` from the cache. > 0.
    double particleRadius = std::numeric_limits<double>::quiet_NaN();
    /// Voxel edge. Default 0.5 r; > 0. Cost and memory grow as 1/voxel^3 (volume) or 1/voxel^2 (surface).
    Length voxelSize{0.5, true};
    /// h: support radius of the isotropic kernel. Default 4 r (two spacings); > 0.
    Length kernelRadius{4.0, true};
    /// l: neighbourhood radius for smoothing and covariance. Default 8 r (= 2h, the paper); > 0.
    /// Neighbour count and cost of stage 1 grow as l^3.
    Length neighbourRadius{8.0, true};
    /// c: iso value of the colour field; (0, 1). NaN (default): per method, 0.5 for isotropic
    /// (a flat face lands on the particles' cell faces) and 0.3 for yu-turk and wang, whose
    /// flattened kernels fall off faster along the normal (README "Choice of defaults").
    /// Lower: fatter surface.
    double isoValue = std::numeric_limits<double>::quiet_NaN();
    /// k_r: largest ratio of kernel axes (clamp); >= 1. Default 4.
    double kr = 4.0;
    /// k_n: isotropic kernel scale for particles with few neighbours; > 0. Default 0.5.
    double kn = 0.5;
    /// N_eps: fewer neighbours within l than this gives an isotropic kernel; >= 0. Default 25.
    int nEps = 25;
    /// lambda: Laplacian smoothing weight of particle centres; [0, 1]. Default 0.3. The paper's
    /// 0.9 pulls a flat face in by 1.1 r with l = 8 r (18 % of a sphere's volume lost, measured).
    double lambda = 0.3;
    /// eta: eigenvalue ratio s1/s3 above which a particle is near-surface; >= 1. Default 1.1.
    double eta = 1.1;
    KernelScale scale = KernelScale::VolumePreserving;
    /// k_s: Yu & Turk's kernel scale, used with KernelScale::YuTurkKs only; > 0. Default 1400.
    double ks = 1400.0;
    EigenSolver eigenSolver = EigenSolver::Iterative;
    /// Mesh adaptivity of volumeToMesh; [0, 1]. 0: uniform triangles; higher: fewer polygons.
    double adaptivity = 0.0;
    /// Half width of the narrow-band level set, in voxels; >= 1. Default 3.
    double halfWidthVoxels = 3.0;
    /// Refuse a frame whose estimated active voxel count exceeds this (memory guard); > 0.
    double maxVoxels = 2.0e9;
    /// Refuse (MemoryLimitError) a frame whose estimated peak memory (surface/SurfaceMemory.h)
    /// exceeds this, GiB (2^30 bytes); > 0; infinite: no limit. The program's default is the
    /// memory the process may use (its cgroup limit or the physical memory, the smaller).
    double memoryLimitGiB = std::numeric_limits<double>::infinity();
    /// Post-smoothing of the mesh (surface/MeshSmoothing.h: a non-shrinking, feature-preserving
    /// Chebyshev low-pass in Taubin's framework), every method. Only the mesh (OBJ, PLY) is
    /// smoothed: the .vdb grids (level set, colour field) are not.
    /// Strength: filter iterations (2 umbrella passes each) at the voxel size 0.5 r; 0: off.
    /// At another voxel size v the filter is scaled to damp the same wavelengths in particle
    /// radii: q = v / 0.5r, iterations and pre-smoothing divided by q (rounded, >= 1), pass band
    /// 0.05 q^2 (<= 0.5). Default 14; [0, 1000]. Cost linear in vertices x iterations (~0.55 ms
    /// per iteration per 100k vertices on 2 threads); more smooths wider bumps, rounds more.
    int meshSmoothingIterations = MeshSmoothingSettings{}.iterations;
    /// theta: normal angle between neighbouring vertices from which their edge counts as a
    /// feature (smoothed less), degrees. Default 6; [0, 180]; 0: no feature weights (uniform).
    double meshSmoothingFeatureAngle = MeshSmoothingSettings{}.featureAngle;
    /// Edge-aware steps after the smoothing (surface/EdgeSharpening.h); 0: off. Default 0; [0, 1000].
    int sharpenEdgesIterations = EdgeSharpeningSettings{}.iterations;
    /// Decimation of the finished mesh (surface/MeshDecimation.h), after the smoothing and the
    /// level set (a .vdb is unchanged): the largest error an edge collapse may add, voxels.
    /// 0: off (default; bench/adaptive_mesh.md, decimation); [0, 100]. Fewer triangles where the
    /// surface is flat; surviving vertices keep their positions, normals and velocities.
    double decimationErrorVoxels = 0.0;
};

/// Settings with every length in world units: what the stages read.
struct ResolvedSettings {
    SurfaceMethod method = SurfaceMethod::Wang;
    double particleRadius = 0;   ///< r, world units
    double particleVolume = 0;   ///< V = (2r)^3 when the cache has no mass/density, world units^3
    double voxelSize = 0;        ///< world units
    double kernelRadius = 0;     ///< h, world units
    double neighbourRadius = 0;  ///< l, world units
    double isoValue = 0.5;
    double kr = 4, kn = 0.5;
    int nEps = 25;
    double lambda = 0.3, eta = 1.1;
    KernelScale scale = KernelScale::VolumePreserving;
    double ks = 1400;
    EigenSolver eigenSolver = EigenSolver::Iterative;
    double adaptivity = 0, halfWidthVoxels = 3, maxVoxels = 2e9;
    double memoryLimitBytes = std::numeric_limits<double>::infinity();  ///< the memory guard's limit
    /// Of the mesh only, not the grids; iterations, pass band and pre-smoothing scaled to the
    /// voxel size (resolveSettings).
    MeshSmoothingSettings meshSmoothing;
    /// The edge-aware step after the smoothing, in mesh edges (voxels).
    EdgeSharpeningSettings edgeSharpening;
    /// The decimation of the finished mesh, its error bound in world units.
    MeshDecimationSettings decimation;

    /// Build the narrow-band level set `surface` (and `v` on its band): only a .vdb needs it, and
    /// it costs as much as the rest of the pipeline. Set by the program from the outputs asked for.
    bool buildLevelSet = true;
    /// Interpolate particle velocities onto the band and the mesh vertices (motion blur): only a
    /// .vdb (`v`) or a .ply (vx vy vz) holds them, OBJ has no place for them. Set by the program.
    bool buildVelocities = true;
    /// Keep the colour field (SurfaceResult::grids->density) after the frame is meshed: the level
    /// set needs it for its far signs, a .vdb's `density` grid is it; a mesh-only run frees it
    /// before the smoothing, the frame's memory peak. Set by the program.
    bool keepColourField = true;

    /// Switches of Wang's method for the ablation benchmark (tools/mesh_bench --ablation); the
    /// defaults are the method. Not user parameters: every combination gives a valid surface.
    struct WangParts {
        bool primeMatrix = true;    ///< G' = (1/h) T^-1 R^T (else Yu & Turk's G = R G')
        bool interiorFill = true;   ///< interior particles add L/N (else a full kernel each)
        bool interiorTiles = true;  ///< deep-interior leaves as tiles (rasteriser)
        bool skipSettled = true;    ///< no kernel rows where the fill alone is above iso (rasteriser)
    } wang;
};

/// Smallest voxel volume OpenVDB's linear transform accepts (3 x its double tolerance 1e-15):
/// below an edge of cbrt(3e-15) = 1.44e-5 world units the pipeline works in units of the
/// particle radius and scales the mesh back; a .vdb (whose transform would hold the voxel)
/// is then refused.
inline constexpr double kMinVoxelVolume = 3e-15;

/// The voxel size, in particle radii, at which SurfaceSettings::meshSmoothingIterations and
/// MeshSmoothingSettings' passBand and featurePreSmoothing hold as given (resolveSettings
/// scales them to other voxel sizes).
inline constexpr double kMeshSmoothingVoxelRadii = 0.5;

/// The iso value used when SurfaceSettings::isoValue is NaN: 0.5 isotropic, 0.3 yu-turk / wang.
double defaultIsoValue(SurfaceMethod method);

/// A setting out of range or missing. what() names it by its SurfaceSettings field
/// ("kr 0.5: must be >= 1", "no particle radius: ...; set particleRadius (world units)"); a
/// program names it its own way with `named` (the CLI: "--kr 0.5: must be >= 1").
struct SettingError : UsageError {
    /// The message is before + setting + after.
    SettingError(std::string setting, std::string before, std::string after)
        : UsageError(before + setting + after), setting(std::move(setting)), before(std::move(before)),
          after(std::move(after)) {}
    /// The message with `name` in place of the field's name.
    std::string named(const std::string& name) const { return before + name + after; }
    std::string setting;  ///< the SurfaceSettings field, e.g. "kr", "voxelSize"
    std::string before, after;
};

/// Checks every range above; throws SettingError naming the field, its value and its range.
void validateSettings(const SurfaceSettings& settings);

/// Converts lengths to world units with r = settings.particleRadius if given, else
/// `cacheRadius`. Throws SettingError (particleRadius) when neither is a positive finite number; the message
/// says whether the cache has no radius or a stored one that is not a radius (NaN included:
/// `cacheRadiusStored`).
ResolvedSettings resolveSettings(const SurfaceSettings& settings, double cacheRadius, bool cacheRadiusStored = false);

}  // namespace aniso
