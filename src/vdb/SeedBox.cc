// The seeds of a box (vdb/SeedBox.h): Ericson's closest point a voxel at a time, the
// triangle's preparation, and the choice of the version (SeedBoxAvx2.cc where it runs).
#include "vdb/SeedBox.h"

#include "core/CpuFeatures.h"

#include <cmath>

namespace aniso::seeds {

namespace {

double dot(const double u[3], const double v[3]) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
double clamp(double d2) { return d2 > 0 ? d2 : 0.0; }

struct Query {
    double distanceSquared;
    double v, w;
    bool interior;
};

/// The x and y terms of the dot products with ap = p - a, the same for a row of voxels along z
/// (u . ap = (u0 ap0 + u1 ap1) + u2 ap2: the z term added last, as dot() adds it).
struct RowTerms {
    double h, d1, d2, ap2;
    RowTerms(const PreparedTriangle& t, double ap0, double ap1)
        : h(t.normal[0] * ap0 + t.normal[1] * ap1), d1(t.ab[0] * ap0 + t.ab[1] * ap1),
          d2(t.ac[0] * ap0 + t.ac[1] * ap1), ap2(ap0 * ap0 + ap1 * ap1) {}
};

/// The closest point on t to p (ap = p - a: the row's terms and z component apz), unless the
/// plane alone shows it is not nearer than `bound` (squared distance; then distanceSquared =
/// bound). Safe on degenerate triangles.
Query query(const PreparedTriangle& t, const RowTerms& row, double apz, double bound) {
    const double h = row.h + t.normal[2] * apz;  // +-0 where degenerate (the normal is 0)
    if (h * h >= bound) return {bound, 0, 0, false};
    const double d1 = row.d1 + t.ab[2] * apz, d2 = row.d2 + t.ac[2] * apz, ap2 = row.ap2 + apz * apz;
    if (d1 <= 0 && d2 <= 0) return {ap2, 0, 0, false};
    const double d3 = d1 - t.abab, d4 = d2 - t.abac;
    if (d3 >= 0 && d4 <= d3) return {clamp(ap2 - 2 * d1 + t.abab), 1, 0, false};
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double v = t.abab > 0 ? d1 / t.abab : 0.0;
        return {clamp(ap2 - 2 * v * d1 + v * v * t.abab), v, 0, false};
    }
    const double d5 = d1 - t.abac, d6 = d2 - t.acac;
    if (d6 >= 0 && d5 <= d6) return {clamp(ap2 - 2 * d2 + t.acac), 0, 1, false};
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double w = t.acac > 0 ? d2 / t.acac : 0.0;
        return {clamp(ap2 - 2 * w * d2 + w * w * t.acac), 0, w, false};
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {  // edge bc: b + w (c - b)
        const double bc2 = (d4 - d3) + (d5 - d6), w = bc2 > 0 ? (d4 - d3) / bc2 : 0.0;
        const double bp2 = ap2 - 2 * d1 + t.abab;
        return {clamp(bp2 - 2 * w * (d4 - d3) + w * w * bc2), 1 - w, w, false};
    }
    const double sum = va + vb + vc;
    if (!(sum > 0) || !t.hasNormal) return {ap2, 0, 0, false};
    return {h * h, vb / sum, vc / sum, true};
}

}  // namespace

PreparedTriangle prepareTriangle(const double a[3], const double b[3], const double c[3]) {
    PreparedTriangle t;
    for (int i = 0; i < 3; ++i) {
        t.a[i] = a[i];
        t.ab[i] = b[i] - a[i];
        t.ac[i] = c[i] - a[i];
    }
    t.normal[0] = t.ab[1] * t.ac[2] - t.ab[2] * t.ac[1];
    t.normal[1] = t.ab[2] * t.ac[0] - t.ab[0] * t.ac[2];
    t.normal[2] = t.ab[0] * t.ac[1] - t.ab[1] * t.ac[0];
    t.abab = dot(t.ab, t.ab);
    t.abac = dot(t.ab, t.ac);
    t.acac = dot(t.ac, t.ac);
    const double length = std::sqrt(dot(t.normal, t.normal));
    t.hasNormal = length > 0;
    for (double& n : t.normal) n = t.hasNormal ? n / length : 0.0;
    return t;
}

#if defined(ANISO_HAVE_AVX2_SEEDS)
void seedBoxAvx2(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best);
#endif

SeedBoxFunction seedBoxAvx2IfRuns() {
#if defined(ANISO_HAVE_AVX2_SEEDS)
    if (cpuRunsAvx2()) return &seedBoxAvx2;
#endif
    return nullptr;
}

SeedBoxFunction fastestSeedBox() {
    static const SeedBoxFunction avx2 = seedBoxAvx2IfRuns();
    static const SeedBoxFunction fastest = avx2 ? avx2 : &seedBoxScalar;
    return fastest;
}

void seedBox(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best) {
    fastestSeedBox()(t, triangle, box, best);
}

void seedBoxScalar(const PreparedTriangle& t, std::uint32_t triangle, const SeedBox& box, SeedLeafBest& best) {
    for (int x = box.lo[0]; x <= box.hi[0]; ++x)
        for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
            const RowTerms row(t, (box.origin[0] + x) - t.a[0], (box.origin[1] + y) - t.a[1]);
            for (int z = box.lo[2]; z <= box.hi[2]; ++z) {
                const int offset = (x * kLeafDim + y) * kLeafDim + z;
                const double bound = best.distanceSquared[offset];
                const Query q = query(t, row, (box.origin[2] + z) - t.a[2], bound);
                if (q.distanceSquared < bound) {
                    best.distanceSquared[offset] = q.distanceSquared;
                    best.v[offset] = q.v;
                    best.w[offset] = q.w;
                    best.interior[offset] = q.interior;
                    best.triangle[offset] = triangle;
                }
            }
        }
}

}  // namespace aniso::seeds
