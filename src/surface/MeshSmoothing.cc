#include "surface/MeshSmoothing.h"

#include <Eigen/Geometry>

#if defined(EIGEN_VECTORIZE_SSE)
#include <xmmintrin.h>
#endif
#if defined(EIGEN_VECTORIZE_SSE2)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace aniso {

namespace {

using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;  // x, y, z, 0: one SIMD register per position
using Field = std::vector<Vec4f>;  // (Eigen's default constructor leaves the values uninitialised)

constexpr std::size_t kGrain = 2048;             // vertices per task and per tile (Fans)
constexpr std::size_t kVertexParts = 8;          // the fans' count and fill: up to that many parallel parts
constexpr std::size_t kPartVertices = 1 << 15;   // of at least that many vertices each
constexpr double kPi = 3.14159265358979323846;

/// std::allocator, except that value-initialisation (vector::resize, the size constructor) leaves
/// the elements uninitialised: a buffer whose every element is then written in parallel is not
/// first zeroed, its pages touched, by one thread (about 0.4 ms per MiB).
template <typename T>
struct Uninitialised : std::allocator<T> {
    template <typename U>
    struct rebind {
        using other = Uninitialised<U>;
    };
    Uninitialised() = default;
    template <typename U>
    Uninitialised(const Uninitialised<U>&) noexcept {}
    template <typename U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};
template <typename T>
using Buffer = std::vector<T, Uninitialised<T>>;

/// body(i) for i in [0, count), in parallel; every i writes only its own outputs.
template <typename Body>
void forEach(std::size_t count, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
}

/// f(std::true_type) if flag, else f(std::false_type): a loop compiled for each case.
template <typename F>
void withFlag(bool flag, const F& f) {
    if (flag)
        f(std::true_type{});
    else
        f(std::false_type{});
}

/// Vertices [begin, end) of one valence in the numbering of the fans; valence 0: of any valence
/// (each its own, from the offsets).
struct Run {
    std::uint32_t begin, end, valence;
};

/// f(std::integral_constant<std::uint32_t, N>) with N the valence for the valences whose loops
/// are unrolled (3 to 8: nearly every vertex of volumeToMesh's surfaces), else N = 0.
template <typename F>
void withValence(std::uint32_t valence, const F& f) {
    switch (valence) {
        case 3: return f(std::integral_constant<std::uint32_t, 3>{});
        case 4: return f(std::integral_constant<std::uint32_t, 4>{});
        case 5: return f(std::integral_constant<std::uint32_t, 5>{});
        case 6: return f(std::integral_constant<std::uint32_t, 6>{});
        case 7: return f(std::integral_constant<std::uint32_t, 7>{});
        case 8: return f(std::integral_constant<std::uint32_t, 8>{});
        default: return f(std::integral_constant<std::uint32_t, 0>{});
    }
}

/// The valence class of a run: the valence where unrolled (withValence), else 0.
std::uint32_t runValence(std::uint32_t valence) { return valence >= 3 && valence <= 8 ? valence : 0; }

/// The fan of every vertex v: for each triangle (v, a, b) around it, in the order of
/// mesh.triangles (a counting sort: the same for any thread count), its next corner a and its
/// previous corner b. On a closed oriented manifold the next corners are the one-ring.
/// The vertices are numbered either as in the mesh or, for the smoothing passes, tile by tile
/// (kGrain consecutive mesh vertices) and within a tile grouped by valence (in mesh order within
/// a group), so that a pass runs over runs of one valence with a kernel unrolled for it instead
/// of branching on the valence of every vertex (4 to 8, mixed, on volumeToMesh's surfaces: a
/// branch that mispredicts), the neighbours staying as near in memory as in the mesh. What a
/// vertex computes does not depend on where it is stored: the results are those of mesh order.
struct Fans {
    Buffer<std::uint32_t> toMesh;         ///< index here -> mesh vertex; empty: the mesh's numbering
    Buffer<std::uint32_t> offsets;        ///< vertices + 1
    Buffer<std::uint32_t> next, previous;
    Buffer<std::uint8_t> fixed;           ///< see VertexRings
    std::vector<Run> runs;                ///< tile by tile, every vertex once
    std::vector<std::uint32_t> tileRuns;  ///< tiles + 1: the runs of tile t are tileRuns[t] .. tileRuns[t + 1] - 1
};

/// The vertices (mesh numbering) in parts that count and fill the fans in parallel: part p of
/// `parts` owns the vertices [nv p / parts, nv (p + 1) / parts) and reads every triangle,
/// keeping the corners at its own vertices, so that each fan is in the order of mesh.triangles
/// whatever the number of parts (no per-part counts, no prefix over them). As many parts as
/// worker threads (at most kVertexParts, each of at least kPartVertices vertices).
std::size_t vertexParts(std::size_t nv) {
    const std::size_t threads =
        std::min(std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())),
                 tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    return std::clamp<std::size_t>(std::min(threads, nv / kPartVertices), 1, kVertexParts);
}

/// body(lo, hi) for the parts of the vertices (vertexParts), in parallel.
template <typename Body>
void forVertexParts(std::size_t nv, const Body& body) {
    const std::size_t parts = vertexParts(nv);
    tbb::parallel_for(std::size_t(0), parts, [&](std::size_t part) {
        body(std::uint32_t(nv * part / parts), std::uint32_t(nv * (part + 1) / parts));
    });
}

/// The corners (triangles) at every mesh vertex. Throws std::out_of_range for the first index
/// (in triangle order) >= mesh.vertices.size(), and for more triangles or vertices than 32-bit
/// offsets and indices hold.
Buffer<std::uint32_t> countValences(const TriangleMesh& mesh) {
    const std::size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
    if (nt > std::size_t(UINT32_MAX / 3)) throw std::out_of_range("mesh smoothing: more than 1431655765 triangles");
    if (nv > std::size_t(UINT32_MAX)) throw std::out_of_range("mesh smoothing: more than 4294967295 vertices");
    Buffer<std::uint32_t> valence(nv);
    std::atomic<std::size_t> firstBad{SIZE_MAX};  // 3 triangle + corner: every part stops at the same one
    const std::array<std::uint32_t, 3>* triangles = mesh.triangles.data();
    std::uint32_t* count = valence.data();
    forVertexParts(nv, [&](std::uint32_t lo, std::uint32_t hi) {
        std::fill(count + lo, count + hi, 0u);
        for (std::size_t t = 0; t < nt; ++t)
            for (std::size_t corner = 0; corner < 3; ++corner) {
                const std::uint32_t v = triangles[t][corner];
                if (v - lo < hi - lo) {
                    ++count[v];
                } else if (v >= nv) {
                    firstBad = 3 * t + corner;
                    return;
                }
            }
    });
    const std::size_t bad = firstBad;
    if (bad != SIZE_MAX)
        throw std::out_of_range("mesh smoothing: triangle vertex index " +
                                std::to_string(mesh.triangles[bad / 3][bad % 3]) + " >= " + std::to_string(nv) +
                                " vertices");
    return valence;
}

/// f.toMesh, f.runs and f.tileRuns (see Fans) from the valences of the mesh vertices: grouped
/// by valence within each tile, or in the mesh's numbering (one run of any valence per tile).
void numberVertices(const Buffer<std::uint32_t>& valence, bool byValence, Fans& f) {
    const std::size_t nv = valence.size(), tiles = (nv + kGrain - 1) / kGrain;
    constexpr std::uint32_t kClasses = 9;  // runValence: 0, 3 .. 8
    std::vector<std::array<std::uint32_t, kClasses>> size(tiles);  // vertices per class and tile
    if (byValence) f.toMesh.resize(nv);
    tbb::parallel_for(std::size_t(0), tiles, [&](std::size_t tile) {
        const std::uint32_t begin = std::uint32_t(tile * kGrain);
        const std::uint32_t end = std::uint32_t(std::min(nv, (tile + 1) * kGrain));
        auto& n = size[tile];
        n.fill(0);
        if (!byValence) {
            n[0] = end - begin;
            return;
        }
        for (std::uint32_t v = begin; v < end; ++v) ++n[runValence(valence[v])];
        std::array<std::uint32_t, kClasses> at;  // a counting sort, stable: mesh order per class
        for (std::uint32_t c = 0, sum = begin; c < kClasses; ++c) at[c] = sum, sum += n[c];
        for (std::uint32_t v = begin; v < end; ++v) f.toMesh[at[runValence(valence[v])]++] = v;
    });
    f.tileRuns.assign(1, 0);
    f.runs.clear();
    for (std::size_t tile = 0; tile < tiles; ++tile) {
        std::uint32_t begin = std::uint32_t(tile * kGrain);
        for (std::uint32_t c = 0; c < kClasses; ++c)
            if (size[tile][c]) {
                f.runs.push_back(Run{begin, begin + size[tile][c], c});
                begin += size[tile][c];
            }
        f.tileRuns.push_back(std::uint32_t(f.runs.size()));
    }
}

/// at[v] = f.offsets[index of mesh vertex v in the fans]: where its fan starts (at: resized,
/// any buffer that is no longer needed). fromMesh: mesh vertex -> index in the fans (empty: the same).
void fanStarts(const Fans& f, const Buffer<std::uint32_t>& fromMesh, Buffer<std::uint32_t>& at) {
    const std::size_t nv = f.offsets.size() - 1;
    at.resize(nv);
    forEach(nv, [&](std::size_t v) { at[v] = f.offsets[fromMesh.empty() ? v : fromMesh[v]]; });
}

/// f.next (withNext) and f.previous, each fan in the order of mesh.triangles: every part of the
/// vertices (vertexParts) fills the fans of its own, in parallel. at: fanStarts (consumed).
/// fromMesh: mesh vertex -> index in the fans (empty: the same).
void fillFans(const TriangleMesh& mesh, Buffer<std::uint32_t>& at, const Buffer<std::uint32_t>& fromMesh, Fans& f,
              bool withNext = true) {
    const std::size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
    if (withNext) f.next.resize(f.offsets[nv]);
    f.previous.resize(f.offsets[nv]);
    const std::array<std::uint32_t, 3>* triangles = mesh.triangles.data();
    const std::uint32_t* map = fromMesh.data();
    std::uint32_t* start = at.data();
    std::uint32_t* next = f.next.data();
    std::uint32_t* previous = f.previous.data();
    const auto fill = [&](auto renumbered, auto nextToo, auto whole, std::uint32_t lo, std::uint32_t hi) {
        const auto here = [&](std::uint32_t v) { return renumbered() ? map[v] : v; };
        const auto corner = [&](std::uint32_t v, std::uint32_t a, std::uint32_t b) {
            if (!whole() && v - lo >= hi - lo) return;
            const std::uint32_t k = start[v]++;
            if (nextToo()) next[k] = here(a);
            previous[k] = here(b);
        };
        for (std::size_t t = 0; t < nt; ++t) {
            const std::uint32_t a = triangles[t][0], b = triangles[t][1], c = triangles[t][2];
            corner(a, b, c);
            corner(b, c, a);
            corner(c, a, b);
        }
    };
    forVertexParts(nv, [&](std::uint32_t lo, std::uint32_t hi) {
        withFlag(!fromMesh.empty(), [&](auto renumbered) {
            withFlag(withNext, [&](auto nextToo) {
                // one part: every corner is its own
                withFlag(lo == 0 && hi == nv, [&](auto whole) { fill(renumbered, nextToo, whole, lo, hi); });
            });
        });
    });
}

/// Interior vertex of an oriented manifold: every edge v-u in exactly two triangles, once as
/// v -> u (u a next corner) and once as u -> v (u a previous corner), no degenerate triangle
/// (as many next as previous corners: each previous is matched). n: the valence.
bool interior(std::uint32_t v, const std::uint32_t* next, const std::uint32_t* previous, std::uint32_t n) {
    if (n == 0) return false;
    for (std::uint32_t k = 0; k < n; ++k)
        if (next[k] == v || previous[k] == v || next[k] == previous[k]) return false;
    for (std::uint32_t k = 0; k < n; ++k) {
        const std::uint32_t a = next[k];
        int asNext = 0, asPrevious = 0;  // a once among the next corners, once among the previous
        for (std::uint32_t m = 0; m < n; ++m) {
            asNext += next[m] == a;
            asPrevious += previous[m] == a;
        }
        if (asNext != 1 || asPrevious != 1) return false;
    }
    return true;
}

#if defined(EIGEN_VECTORIZE_SSE2)
/// interior(v, next, previous, n) for 1 <= n <= 8 in the lanes of SSE2 registers: each corner
/// k in lane k of two registers (next[0..7], previous[0..7]; lanes >= n unread), the counts of
/// next[k] among the next and among the previous corners summed lane by lane over the n
/// broadcast corners (no per-corner horizontal step), one mask for the n lanes at the end.
/// N: n if unrolled (else 0). next and previous must be readable for 8 entries.
template <std::uint32_t N>
inline bool interiorLanes(std::uint32_t v, const std::uint32_t* next, const std::uint32_t* previous, std::uint32_t n) {
    const std::uint32_t count = N ? N : n;
    const auto load = [](const std::uint32_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
    const __m128i a0 = load(next), a1 = load(next + 4), b0 = load(previous), b1 = load(previous + 4);
    const __m128i self = _mm_set1_epi32(int(v));
    const __m128i bad0 = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi32(a0, self), _mm_cmpeq_epi32(b0, self)), _mm_cmpeq_epi32(a0, b0));
    const __m128i bad1 = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi32(a1, self), _mm_cmpeq_epi32(b1, self)), _mm_cmpeq_epi32(a1, b1));
    __m128i asNext0 = _mm_setzero_si128(), asNext1 = asNext0, asPrevious0 = asNext0, asPrevious1 = asNext0;  // -count
    for (std::uint32_t m = 0; m < count; ++m) {
        const __m128i x = _mm_set1_epi32(int(next[m])), y = _mm_set1_epi32(int(previous[m]));
        asNext0 = _mm_add_epi32(asNext0, _mm_cmpeq_epi32(a0, x));
        asPrevious0 = _mm_add_epi32(asPrevious0, _mm_cmpeq_epi32(a0, y));
        if (count > 4) {
            asNext1 = _mm_add_epi32(asNext1, _mm_cmpeq_epi32(a1, x));
            asPrevious1 = _mm_add_epi32(asPrevious1, _mm_cmpeq_epi32(a1, y));
        }
    }
    const __m128i once = _mm_set1_epi32(-1);
    const __m128i ok0 = _mm_andnot_si128(bad0, _mm_and_si128(_mm_cmpeq_epi32(asNext0, once), _mm_cmpeq_epi32(asPrevious0, once)));
    const __m128i ok1 = _mm_andnot_si128(bad1, _mm_and_si128(_mm_cmpeq_epi32(asNext1, once), _mm_cmpeq_epi32(asPrevious1, once)));
    const int lanes = _mm_movemask_ps(_mm_castsi128_ps(ok0)) | _mm_movemask_ps(_mm_castsi128_ps(ok1)) << 4;
    const int all = (1 << count) - 1;
    return (lanes & all) == all;
}
#endif

/// f.fixed (see VertexRings), run by run: valences 1 to 8 in SIMD lanes where SSE2 is there
/// (unrolled for the run's valence; not the last fans, with fewer than 8 entries after them),
/// else corner by corner.
void markFixed(Fans& f) {
    const std::size_t nv = f.offsets.size() - 1;
    f.fixed.resize(nv);
    const std::uint32_t entries = f.offsets[nv];
    tbb::parallel_for(std::size_t(0), f.runs.size(), [&](std::size_t r) {
        const Run run = f.runs[r];
        withValence(run.valence, [&](auto valence) {
            for (std::uint32_t v = run.begin; v < run.end; ++v) {
                const std::uint32_t k = f.offsets[v], n = f.offsets[v + 1] - k;
                const std::uint32_t* next = f.next.data() + k;
                const std::uint32_t* previous = f.previous.data() + k;
                bool inside;
#if defined(EIGEN_VECTORIZE_SSE2)
                if (n >= 1 && n <= 8 && k + 8 <= entries)
                    inside = interiorLanes<valence()>(v, next, previous, n);
                else
#endif
                    inside = interior(v, next, previous, n);
                f.fixed[v] = inside ? 0 : 1;
            }
        });
    });
}

/// The fans of the mesh (see Fans), numbered as the mesh or grouped by valence per tile, with
/// `fixed` if withFixed (the normals alone do not need it). Deterministic: independent of the
/// thread count.
Fans buildFans(const TriangleMesh& mesh, bool byValence, bool withFixed) {
    const std::size_t nv = mesh.vertices.size();
    Buffer<std::uint32_t> valence = countValences(mesh);
    Fans f;
    numberVertices(valence, byValence, f);
    Buffer<std::uint32_t> fromMesh;
    if (byValence) {
        fromMesh.resize(nv);
        forEach(nv, [&](std::size_t i) { fromMesh[f.toMesh[i]] = std::uint32_t(i); });
    }
    f.offsets.resize(nv + 1);
    f.offsets[0] = 0;
    for (std::size_t i = 0; i < nv; ++i) f.offsets[i + 1] = f.offsets[i] + valence[byValence ? f.toMesh[i] : i];
    fanStarts(f, fromMesh, valence);  // the valences' buffer: no longer read
    fillFans(mesh, valence, fromMesh, f);
    if (withFixed) markFixed(f);
    return f;
}

/// f.previous again, as buildFans made it: the smoothing's passes read the next corners only, so
/// the previous ones (4 bytes per corner, 24 per vertex) are freed during them and refilled for
/// the normals.
void refillPrevious(const TriangleMesh& mesh, Fans& f) {
    Buffer<std::uint32_t> fromMesh;
    if (!f.toMesh.empty()) {
        fromMesh.resize(f.toMesh.size());
        forEach(f.toMesh.size(), [&](std::size_t i) { fromMesh[f.toMesh[i]] = std::uint32_t(i); });
    }
    Buffer<std::uint32_t> at;
    fanStarts(f, fromMesh, at);
    fillFans(mesh, at, fromMesh, f, /*withNext=*/false);
}

/// body(run) for every run of the fans, tile by tile in parallel.
template <typename Body>
void forEachRun(const Fans& f, const Body& body) {
    tbb::parallel_for(std::size_t(0), f.tileRuns.size() - 1, [&](std::size_t tile) {
        for (std::uint32_t r = f.tileRuns[tile]; r < f.tileRuns[tile + 1]; ++r) body(f.runs[r]);
    });
}

/// a x b in the first three lanes: the same floats as Vec3f::cross (each lane a_i b_j - a_j b_i,
/// both products rounded, then the difference), in SIMD lanes where SSE is there (Eigen 3.4's
/// cross3 falls back to scalars, through memory).
inline Vec4f cross(const Vec4f& a, const Vec4f& b) {
#if defined(EIGEN_VECTORIZE_SSE)
    const __m128 x = _mm_load_ps(a.data()), y = _mm_load_ps(b.data());
    const auto yzx = [](__m128 v) { return _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 0, 2, 1)); };
    Vec4f c;  // (a b.yzx - a.yzx b).yzx: lane i of the difference is a_i b_i+1 - a_i+1 b_i
    _mm_store_ps(c.data(), yzx(_mm_sub_ps(_mm_mul_ps(x, yzx(y)), _mm_mul_ps(yzx(x), y))));
    return c;
#else
    Vec4f c;
    c << a.head<3>().cross(b.head<3>()), 0.0f;
    return c;
#endif
}

/// Area-weighted unit normals: the sum over the fan of (a - v) x (b - v), twice the area of
/// the triangle (v, a, b) times its normal, normalised; (0, 0, 1) without area. edge(v, u) is
/// the vector from v to u as (x, y, z, 0) (from differences: exact far from the origin);
/// store(v, n) takes the normal of v. The cross products and sums in the lanes of a SIMD
/// register: the same float operations as on three scalars, in about a third of the instructions.
template <typename Edge, typename Store>
void vertexNormals(const Fans& f, const Edge& edge, const Store& store) {
    forEach(f.offsets.size() - 1, [&](std::size_t v) {
        Vec4f sum4 = Vec4f::Zero();
        for (std::uint32_t k = f.offsets[v], end = f.offsets[v + 1]; k < end; ++k)
            sum4 += cross(edge(v, f.next[k]), edge(v, f.previous[k]));
        const Vec3f sum = sum4.head<3>();
        const float len = sum.norm();
        store(v, len > 0 ? Vec3f(sum / len) : Vec3f(0, 0, 1));
    });
}

/// The umbrella operator L = W - I = -K on the one-ring (the next corners of the fans):
/// L(y)_v = sum_j w_vj (y_j - y_v), weights summing to at most 1 per vertex (eigenvalues of K
/// in [0, 2]), all 0 at fixed vertices. Uniform (w_vj = 1 / valence) when `weights` is empty.
/// Its kernels run over one run of vertices (Fans), N its valence if unrolled (else 0).
struct Umbrella {
    const Fans* fans;
    Buffer<float> weights;  ///< one per fan entry; empty: uniform
    Buffer<float> scale;    ///< per vertex: 1 / valence, 0 at fixed vertices; uniform only (else empty, unread)
    Buffer<float> total;    ///< per vertex: sum of its weights, <= 1 (0 at fixed vertices)

    /// f(std::integral_constant<std::uint32_t, N>, std::bool_constant<uniform>) for run r.
    template <typename F>
    void dispatch(const Run& r, const F& f) const {
        withValence(r.valence, [&](auto n) {
            if (weights.empty())
                f(n, std::true_type{});
            else
                f(n, std::false_type{});
        });
    }

    /// s_v = sign L(y)_v and d_v = first s_v for the vertices of run r. L(y) in differences
    /// y_j - y_v: exact for positions far from the origin; two sums, half the add latency chain.
    template <std::uint32_t N, bool Uniform>
    void sourceRun(const Run& r, const Vec4f* y, float sign, float first, Vec4f* s, Vec4f* d) const {
        const std::uint32_t* offsets = fans->offsets.data();
        const std::uint32_t* next = fans->next.data();
        const float* w = weights.data();
        const float* sc = scale.data();
        std::uint32_t k = offsets[r.begin];
        for (std::uint32_t v = r.begin; v < r.end; ++v) {
            const std::uint32_t count = N ? N : offsets[v + 1] - k;  // a constant where unrolled
            const std::uint32_t* n = next + k;
            const float* wk = w + k;
            const auto weight = [&](std::uint32_t m) { return Uniform ? sc[v] : wk[m]; };
            const Vec4f yv = y[v];
            Vec4f even = Vec4f::Zero(), odd = Vec4f::Zero();
            std::uint32_t m = 0;
            for (; m + 1 < count; m += 2) {
                even += weight(m) * (y[n[m]] - yv);
                odd += weight(m + 1) * (y[n[m + 1]] - yv);
            }
            if (m < count) even += weight(m) * (y[n[m]] - yv);
            k += count;
            const Vec4f sv = sign * (even + odd);
            s[v] = sv;
            d[v] = first * sv;
        }
    }

    /// z_v = a y_v + b (L(y)_v + s_v) - c p_v for the vertices of run r: one pass of the
    /// Chebyshev recurrence (without p: p = 0, the first pass). L(y) as sum_j w_vj y_j -
    /// total_v y_v, for displacements (small numbers); the sum in a fixed order per valence: a
    /// tree for 6 (a regular triangulation), else fan order.
    template <std::uint32_t N, bool Uniform, bool WithP>
    void stepRun(const Run& r, float a, float b, float c, const Vec4f* y, const Vec4f* s, const Vec4f* p,
                 Vec4f* z) const {
        const std::uint32_t* offsets = fans->offsets.data();
        const std::uint32_t* next = fans->next.data();
        const float* w = weights.data();
        const float* sc = scale.data();
        const float* tot = total.data();
        std::uint32_t k = offsets[r.begin];
        for (std::uint32_t v = r.begin; v < r.end; ++v) {
            const std::uint32_t count = N ? N : offsets[v + 1] - k;
            const std::uint32_t* n = next + k;
            Vec4f sum;
            if (N == 6 && Uniform) {
                sum = sc[v] * (((y[n[0]] + y[n[1]]) + (y[n[2]] + y[n[3]])) + (y[n[4]] + y[n[5]]));
            } else if (N == 6) {
                const float* wk = w + k;
                sum = ((wk[0] * y[n[0]] + wk[1] * y[n[1]]) + (wk[2] * y[n[2]] + wk[3] * y[n[3]])) +
                      (wk[4] * y[n[4]] + wk[5] * y[n[5]]);
            } else {
                sum = Vec4f::Zero();
                for (std::uint32_t m = 0; m < count; ++m) sum += (Uniform ? sc[v] : w[k + m]) * y[n[m]];
            }
            if (WithP)
                z[v] = a * y[v] + b * (sum - tot[v] * y[v] + s[v]) - c * p[v];
            else  // the same bits as with p = 0: x - c 0 = x for every x (c > 0)
                z[v] = a * y[v] + b * (sum - tot[v] * y[v] + s[v]);
            k += count;
        }
    }
};

Umbrella uniformUmbrella(const Fans& f) {
    const std::size_t nv = f.fixed.size();
    Umbrella u{&f, {}, Buffer<float>(nv), Buffer<float>(nv)};
    forEach(nv, [&](std::size_t v) {
        const bool moves = !f.fixed[v];
        u.scale[v] = moves ? 1.0f / float(f.offsets[v + 1] - f.offsets[v]) : 0.0f;
        u.total[v] = moves ? 1.0f : 0.0f;
    });
    return u;
}

/// w_vj = (f + (1 - f) / (1 + x + x^2/2 + x^3/6)) / valence_v, x = ((1 - n_v . n_j) / (1 - cos
/// theta))^2 (the first terms of exp(x): a Gaussian in the angle, without its cost). Not
/// normalised: where every edge of a vertex is a feature (a small droplet, a thin thread) the
/// vertex moves at the rate f only.
Umbrella featureUmbrella(const Fans& f, const std::vector<Vec3f>& normals, double angleDegrees, double floor) {
    const std::size_t nv = f.fixed.size();
    Umbrella u{&f, Buffer<float>(f.next.size()), {}, Buffer<float>(nv)};
    const float scale = float(1.0 / (1.0 - std::cos(angleDegrees * kPi / 180.0)));
    const float lo = float(floor), hi = float(1.0 - floor);
    float* w = u.weights.data();
    forEachRun(f, [&](const Run& r) {  // in three loops, so that the divisions vectorise (4 a time)
        for (std::uint32_t v = r.begin; v < r.end; ++v)  // d = (1 - n_v . n_j) / (1 - cos theta)
            for (std::uint32_t k = f.offsets[v]; k < f.offsets[v + 1]; ++k)
                w[k] = (1.0f - normals[v].dot(normals[f.next[k]])) * scale;
        for (std::uint32_t k = f.offsets[r.begin]; k < f.offsets[r.end]; ++k) {
            const float x = w[k] * w[k];
            w[k] = lo + hi / (1.0f + x * (1.0f + x * (0.5f + x * (1.0f / 6.0f))));
        }
        for (std::uint32_t v = r.begin; v < r.end; ++v) {
            const std::uint32_t begin = f.offsets[v], end = f.offsets[v + 1];
            const float norm = f.fixed[v] ? 0.0f : 1.0f / float(end - begin);
            float sum = 0;
            for (std::uint32_t k = begin; k < end; ++k) {
                w[k] *= norm;
                sum += w[k];
            }
            u.total[v] = sum;
        }
    });
    return u;
}

/// r(K) y - y for the Chebyshev low-pass r of degree n >= 1 with stop band [kc, 2], given
/// y and its source sign L(y): the displacement recurrence delta_j = y_j - y (small numbers,
/// independent of where the mesh lies) of T_{j+1} = 2 M T_j - T_{j-1}, M = c0 I + g L, c0 =
/// (2 + kc)/(2 - kc), g = 2/(2 - kc), normalised by T_j(c0) through rho_j = T_{j-1}(c0)/T_j(c0).
/// Returns the one of the three `work` fields (reused between calls) that holds the result.
/// Three fields: the source, delta_j, and delta_{j-1}, which delta_{j+1} overwrites in place
/// (vertex v reads delta_{j-1} at v only). y may be one of them: only the first pass reads it,
/// and delta_0 = 0 is never read, so its buffer takes delta_2.
Field& chebyshevDisplacement(const Umbrella& L, const Field& y, float sign, int n, double kc, Field (&work)[3]) {
    std::array<Field*, 3> slot;  // source, delta_1, delta_2 (y's buffer if it is in work)
    std::size_t m = 0;
    for (Field& w : work)
        if (&w != &y && m < 2) slot[m++] = &w;
    for (Field& w : work)
        if (&w == &y) slot[m++] = &w;
    for (Field& w : work)
        if (m < 3 && &w != slot[0] && &w != slot[1]) slot[m++] = &w;
    const Fans& f = *L.fans;
    const std::size_t nv = y.size();
    const double c0 = (2 + kc) / (2 - kc), g = 2 / (2 - kc);
    Field& source = *slot[0];
    Field* cur = slot[1];
    Field* prev = slot[2];  // delta_0 = 0 (never read); then delta_{j-1}
    for (Field* field : slot) field->resize(nv);
    const float first = float(g / c0);
    forEachRun(f, [&](const Run& r) {  // delta_1 = (g / c0) L y
        L.dispatch(r, [&](auto valence, auto uniform) {
            L.sourceRun<valence(), uniform()>(r, y.data(), sign, first, source.data(), cur->data());
        });
    });
    double rho = 1 / c0;  // T_0 / T_1
    for (int j = 1; j < n; ++j) {
        const double rhoNext = 1 / (2 * c0 - rho);
        const float a = float(2 * rhoNext * c0), b = float(2 * rhoNext * g), c = float(rho * rhoNext);
        const Vec4f* yj = cur->data();
        Vec4f* p = prev->data();  // read at v, then overwritten at v by delta_{j+1}
        forEachRun(f, [&](const Run& r) {
            L.dispatch(r, [&](auto valence, auto uniform) {
                if (j == 1)  // delta_0 = 0
                    L.stepRun<valence(), uniform(), false>(r, a, b, c, yj, source.data(), p, p);
                else
                    L.stepRun<valence(), uniform(), true>(r, a, b, c, yj, source.data(), p, p);
            });
        });
        std::swap(prev, cur);
        rho = rhoNext;
    }
    return *cur;
}

/// Frees a field's memory (clear keeps it).
void release(Field& field) { Field().swap(field); }

void validate(const MeshSmoothingSettings& s) {
    const auto bad = [](const std::string& what) { return std::invalid_argument("mesh smoothing: " + what); };
    if (s.iterations < 0 || s.iterations > 1000)
        throw bad("iterations " + std::to_string(s.iterations) + " outside [0, 1000]");
    if (!(s.passBand > 0 && s.passBand < 1)) throw bad("pass band " + std::to_string(s.passBand) + " outside (0, 1)");
    if (!(s.featureAngle >= 0 && s.featureAngle <= 180))
        throw bad("feature angle " + std::to_string(s.featureAngle) + " outside [0, 180]");
    if (!(s.featureFloor >= 0 && s.featureFloor <= 1))
        throw bad("feature floor " + std::to_string(s.featureFloor) + " outside [0, 1]");
    if (s.featurePreSmoothing < 0 || s.featurePreSmoothing > 100)
        throw bad("feature pre-smoothing " + std::to_string(s.featurePreSmoothing) + " outside [0, 100]");
}

}  // namespace

VertexRings buildVertexRings(const TriangleMesh& mesh) {
    const Fans f = buildFans(mesh, /*byValence=*/false, /*withFixed=*/true);
    return VertexRings{{f.offsets.begin(), f.offsets.end()},
                       {f.next.begin(), f.next.end()},
                       {f.fixed.begin(), f.fixed.end()}};
}

void computeVertexNormals(TriangleMesh& mesh) {
    const Fans f = buildFans(mesh, /*byValence=*/false, /*withFixed=*/false);
    const std::size_t nv = mesh.vertices.size();
    Field x(nv);
    forEach(nv, [&](std::size_t v) { x[v] << mesh.vertices[v], 0.0f; });
    mesh.normals.resize(nv);
    vertexNormals(f, [&](std::size_t v, std::size_t u) { return Vec4f(x[u] - x[v]); },
                  [&](std::size_t v, const Vec3f& n) { mesh.normals[v] = n; });
}

void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& s, const InterruptQuery* interrupt) {
    validate(s);
    const std::size_t nv = mesh.vertices.size();
    if (s.iterations == 0 || nv == 0 || mesh.triangles.empty()) {
        if (mesh.normals.size() != nv) computeVertexNormals(mesh);
        return;
    }
    // Everything below in the numbering of the fans (grouped by valence per tile): toMesh[v].
    Fans fans = buildFans(mesh, /*byValence=*/true, /*withFixed=*/true);
    Buffer<std::uint32_t>().swap(fans.previous);  // refilled for the normals (refillPrevious)
    const Buffer<std::uint32_t>& toMesh = fans.toMesh;
    Field work[3];  // the positions x in work[0] until the first pass of the low-pass reads them
    Field& x = work[0];
    x.resize(nv);
    forEach(nv, [&](std::size_t v) { x[v] << mesh.vertices[toMesh[v]], 0.0f; });

    // 1. Feature weights from the normals of a lightly smoothed copy (x + delta).
    Umbrella L = uniformUmbrella(fans);
    if (s.featureAngle > 0 && s.featureFloor < 1) {
        const bool pre = s.featurePreSmoothing > 0;
        Field preWork[3];
        const Field& delta = pre ? chebyshevDisplacement(L, x, 1.0f, s.featurePreSmoothing, s.passBand, preWork) : x;
        for (Field& w : preWork)
            if (&w != &delta) release(w);
        refillPrevious(mesh, fans);
        std::vector<Vec3f> normals(nv);
        vertexNormals(
            fans,
            [&](std::size_t v, std::size_t u) {
                return pre ? Vec4f((x[u] - x[v]) + (delta[u] - delta[v])) : Vec4f(x[u] - x[v]);
            },
            [&](std::size_t v, const Vec3f& n) { normals[v] = n; });
        for (Field& w : preWork) release(w);
        Buffer<std::uint32_t>().swap(fans.previous);
        L = featureUmbrella(fans, normals, s.featureAngle, s.featureFloor);
    }
    throwIfInterrupted(interrupt, "smooth mesh");

    // 2. p(K) = 2 r - r^2: delta = r(x) - x; the result is x + (r(u) - u) for u = -delta,
    //    whose source is L(u) = -L(delta). x's buffer is reused after the first pass: the
    //    result is added to the mesh's vertices, the same floats as x.
    const Field& delta = chebyshevDisplacement(L, x, 1.0f, s.iterations, s.passBand, work);
    throwIfInterrupted(interrupt, "smooth mesh");
    Field& y = chebyshevDisplacement(L, delta, -1.0f, s.iterations, s.passBand, work);
    forEach(nv, [&](std::size_t v) {
        Vec4f xv;
        xv << mesh.vertices[toMesh[v]], 0.0f;
        y[v] = xv + y[v];  // the smoothed positions: 0 is added at fixed vertices
        mesh.vertices[toMesh[v]] = y[v].head<3>();
    });
    for (Field& w : work)
        if (&w != &y) release(w);
    L = Umbrella{&fans, {}, {}, {}};
    refillPrevious(mesh, fans);
    mesh.normals.resize(nv);
    vertexNormals(fans, [&](std::size_t v, std::size_t u) { return Vec4f(y[u] - y[v]); },
                  [&](std::size_t v, const Vec3f& n) { mesh.normals[toMesh[v]] = n; });
}

void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& settings, StageTimer& timer,
                const InterruptQuery* interrupt) {
    auto t = timer.scope("smooth mesh");
    smoothMesh(mesh, settings, interrupt);
}

}  // namespace aniso
