#include "surface/MeshSmoothing.h"

#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace aniso {

namespace {

using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;  // x, y, z, 0: one SIMD register per position
using Field = std::vector<Vec4f>;

constexpr std::size_t kGrain = 2048;  // vertices per task
constexpr double kPi = 3.14159265358979323846;

/// body(i) for i in [0, count), in parallel; every i writes only its own outputs.
template <typename Body>
void forEach(std::size_t count, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
}

/// The fan of every vertex v: for each triangle (v, a, b) around it, in the order of
/// mesh.triangles (a serial counting sort: the same for any thread count), its next corner a
/// and its previous corner b. On a closed oriented manifold the next corners are the one-ring.
struct Fans {
    std::vector<std::uint32_t> offsets;  ///< vertices + 1
    std::vector<std::uint32_t> next, previous;
    std::vector<std::uint8_t> fixed;     ///< see VertexRings
};

Fans buildFans(const TriangleMesh& mesh) {
    const std::size_t nv = mesh.vertices.size();
    if (mesh.triangles.size() > std::size_t(UINT32_MAX / 3))
        throw std::out_of_range("mesh smoothing: more than 1431655765 triangles");
    Fans f;
    f.offsets.assign(nv + 1, 0);
    for (const auto& t : mesh.triangles)
        for (const std::uint32_t v : t) {
            if (v >= nv)
                throw std::out_of_range("mesh smoothing: triangle vertex index " + std::to_string(v) + " >= " +
                                        std::to_string(nv) + " vertices");
            ++f.offsets[v + 1];
        }
    for (std::size_t v = 0; v < nv; ++v) f.offsets[v + 1] += f.offsets[v];
    f.next.resize(f.offsets[nv]);
    f.previous.resize(f.offsets[nv]);
    {
        std::vector<std::uint32_t> fill(f.offsets.begin(), f.offsets.end() - 1);
        for (const auto& t : mesh.triangles) {
            std::uint32_t k = fill[t[0]]++;
            f.next[k] = t[1], f.previous[k] = t[2];
            k = fill[t[1]]++;
            f.next[k] = t[2], f.previous[k] = t[0];
            k = fill[t[2]]++;
            f.next[k] = t[0], f.previous[k] = t[1];
        }
    }
    // Interior vertex of an oriented manifold: every edge v-u in exactly two triangles, once as
    // v -> u (u a next corner) and once as u -> v (u a previous corner), no degenerate triangle.
    f.fixed.assign(nv, 0);
    forEach(nv, [&](std::size_t v) {
        const std::uint32_t begin = f.offsets[v], end = f.offsets[v + 1];
        const std::uint32_t* next = f.next.data();
        const std::uint32_t* previous = f.previous.data();
        bool ok = begin != end;
        for (std::uint32_t k = begin; k < end && ok; ++k) {
            const std::uint32_t a = next[k], b = previous[k];
            int asNext = 0, asPrevious = 0;  // a once among the next corners, once among the previous
            for (std::uint32_t m = begin; m < end; ++m) {
                asNext += next[m] == a;
                asPrevious += previous[m] == a;
            }
            ok = a != v && b != v && a != b && asNext == 1 && asPrevious == 1;
        }
        f.fixed[v] = ok ? 0 : 1;  // (as many next as previous corners: each previous is matched)
    });
    return f;
}

/// Area-weighted unit normals: the sum over the fan of (a - v) x (b - v), twice the area of
/// the triangle (v, a, b) times its normal, normalised; (0, 0, 1) without area. edge(v, u) is
/// the vector from v to u (from differences: exact far from the origin).
template <typename Edge>
void vertexNormals(const Fans& f, const Edge& edge, std::size_t nv, std::vector<Vec3f>& out) {
    out.resize(nv);
    forEach(nv, [&](std::size_t v) {
        Vec3f sum = Vec3f::Zero();
        for (std::uint32_t k = f.offsets[v], end = f.offsets[v + 1]; k < end; ++k)
            sum += edge(v, f.next[k]).cross(edge(v, f.previous[k]));
        const float len = sum.norm();
        out[v] = len > 0 ? Vec3f(sum / len) : Vec3f(0, 0, 1);
    });
}

/// The umbrella operator L = W - I = -K on the one-ring (the next corners of the fans):
/// L(y)_v = sum_j w_vj (y_j - y_v), weights summing to at most 1 per vertex (eigenvalues of K
/// in [0, 2]), all 0 at fixed vertices. Uniform (w_vj = 1 / valence) when `weights` is empty.
struct Umbrella {
    const Fans* fans;
    std::vector<float> weights;  ///< one per fan entry; empty: uniform
    std::vector<float> scale;    ///< per vertex: 1 / valence if uniform, else 1; 0 at fixed vertices
    std::vector<float> total;    ///< per vertex: sum of its weights, <= 1 (0 at fixed vertices)

    float weight(std::uint32_t k, std::size_t v) const { return weights.empty() ? scale[v] : weights[k]; }

    /// In differences y_j - y_v: exact for positions far from the origin.
    Vec4f operator()(const Field& y, std::size_t v) const {
        const Vec4f yv = y[v];
        Vec4f even = Vec4f::Zero(), odd = Vec4f::Zero();  // two sums: half the add latency chain
        std::uint32_t k = fans->offsets[v];
        const std::uint32_t end = fans->offsets[v + 1];
        for (; k + 1 < end; k += 2) {
            even += weight(k, v) * (y[fans->next[k]] - yv);
            odd += weight(k + 1, v) * (y[fans->next[k + 1]] - yv);
        }
        if (k < end) even += weight(k, v) * (y[fans->next[k]] - yv);
        return even + odd;
    }

    /// z_v = a y_v + b (L(y)_v + s_v) - c p_v for v in [begin, end): one pass of the Chebyshev
    /// recurrence. L(y) as sum_j w_vj y_j - total_v y_v, for displacements (small numbers); the
    /// valence 6 of a regular triangulation (nearly every vertex of volumeToMesh's quads) unrolled.
    void step(std::size_t begin, std::size_t end, float a, float b, float c, const Vec4f* y, const Vec4f* s,
              const Vec4f* p, Vec4f* z) const {
        const std::uint32_t* offsets = fans->offsets.data();
        const std::uint32_t* next = fans->next.data();
        const float* w = weights.empty() ? nullptr : weights.data();
        const float* sc = scale.data();
        const float* tot = total.data();
        for (std::size_t v = begin; v < end; ++v) {
            const std::uint32_t k = offsets[v], count = offsets[v + 1] - k;
            const std::uint32_t* n = next + k;
            Vec4f sum;
            if (count == 6 && !w) {
                sum = sc[v] * (((y[n[0]] + y[n[1]]) + (y[n[2]] + y[n[3]])) + (y[n[4]] + y[n[5]]));
            } else if (count == 6) {
                const float* wk = w + k;
                sum = ((wk[0] * y[n[0]] + wk[1] * y[n[1]]) + (wk[2] * y[n[2]] + wk[3] * y[n[3]])) +
                      (wk[4] * y[n[4]] + wk[5] * y[n[5]]);
            } else {
                sum = Vec4f::Zero();
                for (std::uint32_t m = 0; m < count; ++m) sum += (w ? w[k + m] : sc[v]) * y[n[m]];
            }
            z[v] = a * y[v] + b * (sum - tot[v] * y[v] + s[v]) - c * p[v];
        }
    }
};

Umbrella uniformUmbrella(const Fans& f) {
    const std::size_t nv = f.fixed.size();
    Umbrella u{&f, {}, std::vector<float>(nv), std::vector<float>(nv)};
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
    Umbrella u{&f, std::vector<float>(f.next.size()), std::vector<float>(nv, 1.0f), std::vector<float>(nv)};
    const float scale = float(1.0 / (1.0 - std::cos(angleDegrees * kPi / 180.0)));
    const float lo = float(floor), hi = float(1.0 - floor);
    forEach(nv, [&](std::size_t v) {
        const std::uint32_t begin = f.offsets[v], end = f.offsets[v + 1];
        const float norm = f.fixed[v] ? 0.0f : 1.0f / float(end - begin);
        float sum = 0;
        for (std::uint32_t k = begin; k < end; ++k) {
            const float d = (1.0f - normals[v].dot(normals[f.next[k]])) * scale, x = d * d;
            u.weights[k] = norm * (lo + hi / (1.0f + x * (1.0f + x * (0.5f + x * (1.0f / 6.0f)))));
            sum += u.weights[k];
        }
        u.total[v] = sum;
    });
    return u;
}

/// r(K) y - y for the Chebyshev low-pass r of degree n >= 1 with stop band [kc, 2], given
/// source = L(y): the displacement recurrence delta_j = y_j - y (small numbers, independent of
/// where the mesh lies) of T_{j+1} = 2 M T_j - T_{j-1}, M = c0 I + g L, c0 = (2 + kc)/(2 - kc),
/// g = 2/(2 - kc), normalised by T_j(c0) through rho_j = T_{j-1}(c0)/T_j(c0).
/// `work` holds two more fields of the same size (reused between calls).
void chebyshevDisplacement(const Umbrella& L, const Field& source, int n, double kc, Field& out, Field work[2]) {
    const std::size_t nv = source.size();
    const double c0 = (2 + kc) / (2 - kc), g = 2 / (2 - kc);
    Field* prev = &work[0];
    Field* cur = &out;
    Field* next = &work[1];
    for (Field* f : {prev, cur, next}) f->resize(nv);
    const float first = float(g / c0);
    forEach(nv, [&](std::size_t v) {
        (*prev)[v] = Vec4f::Zero();
        (*cur)[v] = first * source[v];  // delta_1 = (g / c0) L y
    });
    double rho = 1 / c0;  // T_0 / T_1
    for (int j = 1; j < n; ++j) {
        const double rhoNext = 1 / (2 * c0 - rho);
        const float a = float(2 * rhoNext * c0), b = float(2 * rhoNext * g), c = float(rho * rhoNext);
        const Field &p = *prev, &y = *cur;
        Field& z = *next;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
            L.step(r.begin(), r.end(), a, b, c, y.data(), source.data(), p.data(), z.data());
        });
        std::swap(prev, cur);
        std::swap(cur, next);
        rho = rhoNext;
    }
    if (cur != &out) std::swap(*cur, out);  // the buffers are interchangeable
}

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
    Fans f = buildFans(mesh);
    return VertexRings{std::move(f.offsets), std::move(f.next), std::move(f.fixed)};
}

void computeVertexNormals(TriangleMesh& mesh) {
    const Fans f = buildFans(mesh);
    const auto& x = mesh.vertices;
    vertexNormals(f, [&](std::size_t v, std::size_t u) { return Vec3f(x[u] - x[v]); }, x.size(), mesh.normals);
}

void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& s) {
    validate(s);
    const std::size_t nv = mesh.vertices.size();
    if (s.iterations == 0 || nv == 0 || mesh.triangles.empty()) {
        if (mesh.normals.size() != nv) computeVertexNormals(mesh);
        return;
    }
    const Fans fans = buildFans(mesh);
    Field x(nv), a, b, work[2];
    forEach(nv, [&](std::size_t v) { x[v] << mesh.vertices[v], 0.0f; });
    // a = L(y), from differences y_j - y_i (exact in float for nearby vertices): translation invariant.
    const auto apply = [&](const Umbrella& L, const Field& y, Field& out, float sign) {
        out.resize(nv);
        forEach(nv, [&](std::size_t v) { out[v] = sign * L(y, v); });
    };

    // 1. Feature weights from the normals of a lightly smoothed copy (x + b).
    Umbrella L = uniformUmbrella(fans);
    if (s.featureAngle > 0 && s.featureFloor < 1) {
        const bool pre = s.featurePreSmoothing > 0;
        if (pre) {
            apply(L, x, a, 1.0f);
            chebyshevDisplacement(L, a, s.featurePreSmoothing, s.passBand, b, work);
        }
        std::vector<Vec3f> normals;
        vertexNormals(fans,
                      [&](std::size_t v, std::size_t u) {
                          const Vec4f e = pre ? Vec4f((x[u] - x[v]) + (b[u] - b[v])) : Vec4f(x[u] - x[v]);
                          return Vec3f(e.head<3>());
                      },
                      nv, normals);
        L = featureUmbrella(fans, normals, s.featureAngle, s.featureFloor);
    }

    // 2. p(K) = 2 r - r^2: b = delta = r(x) - x; the result is x + (r(u) - u) for u = -delta,
    //    whose source is L(u) = -L(delta).
    apply(L, x, a, 1.0f);
    chebyshevDisplacement(L, a, s.iterations, s.passBand, b, work);
    apply(L, b, a, -1.0f);
    chebyshevDisplacement(L, a, s.iterations, s.passBand, b, work);
    forEach(nv, [&](std::size_t v) { mesh.vertices[v] += b[v].head<3>(); });  // 0 at fixed vertices

    const auto& y = mesh.vertices;
    vertexNormals(fans, [&](std::size_t v, std::size_t u) { return Vec3f(y[u] - y[v]); }, nv, mesh.normals);
}

void smoothMesh(TriangleMesh& mesh, const MeshSmoothingSettings& settings, StageTimer& timer) {
    auto t = timer.scope("smooth mesh");
    smoothMesh(mesh, settings);
}

}  // namespace aniso
