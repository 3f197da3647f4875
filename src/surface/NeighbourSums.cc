#include "surface/NeighbourSums.h"

#include "core/CpuFeatures.h"

#include "surface/SumsKernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aniso {

#if defined(ANISO_HAVE_AVX2_SUMS)
namespace sums {
Output sumAvx2(const Input& in);  // NeighbourSumsAvx2.cc
}
#endif

namespace {

constexpr float kFar = 1e18f;  // u of the padding: never passes the prefilter

sums::Output sse2Sums(const sums::Input& in) {
#if defined(__SSE2__)
    return sums::sumKernel<sums::PackSse2>(in);
#else
    return sums::sumKernel<sums::PackScalar>(in);
#endif
}

sums::Output avx2Sums(const sums::Input& in) {
#if defined(ANISO_HAVE_AVX2_SUMS)
    return sums::sumAvx2(in);
#else
    return sse2Sums(in);
#endif
}

}  // namespace

SumsCode fastestSumsCode() {
#if defined(ANISO_HAVE_AVX2_SUMS)
    if (cpuRunsAvx2()) return SumsCode::Avx2;
#endif
#if defined(__SSE2__)
    return SumsCode::Sse2;
#else
    return SumsCode::Scalar;
#endif
}

SumsCode usableSumsCode(SumsCode requested) {
    const SumsCode fastest = fastestSumsCode();
    return requested == SumsCode::Fastest || (requested == SumsCode::Avx2 && fastest != SumsCode::Avx2) ? fastest
                                                                                                      : requested;
}

double sqrtLimit(double r) {
    double t = r * r;
    while (t > 0 && std::sqrt(t) >= r) t = std::nextafter(t, 0.0);
    while (std::sqrt(t) < r) t = std::nextafter(t, std::numeric_limits<double>::infinity());
    return t;
}

SumRadii::SumRadii(double l_, double h_)
    : l(l_), h(h_), R(std::max(l_, h_)), invL(1.0 / l_), invH(1.0 / h_), invR(1.0 / R) {
    limitL = std::min(R * R, sqrtLimit(l));
    limitH = std::min(R * R, sqrtLimit(h));
}

void CellCandidates::gather(const NeighbourGrid& grid, const CellStencil& stencil, std::size_t c,
                            const std::vector<double>& sortedVolumes, const SumRadii& radii) {
    const auto& pos = grid.sortedPositions();
    const NeighbourGrid::Cell cell = grid.cell(c);
    mRef = pos[cell.begin];
    mRuns.clear();
    std::size_t m = 0;
    stencil.forEachRun(grid, c, mCursor, [&](std::uint32_t a, std::uint32_t b) {
        mRuns.push_back({a, b});
        m += b - a;
    });
    // The candidates, then padding to a multiple of 8 (prefilter) and the sentinel that pads the
    // hit lists to a multiple of 4 (sums): farther than R from every particle of the cell, which
    // lie within sqrt(3) cellSize of mRef.
    mCount = m;
    const std::size_t padded = (m + 7) / 8 * 8;
    mPoint.resize(4 * (m + 1));
    for (auto& u : mU) u.assign(padded, kFar);
    float *u0 = mU[0].data(), *u1 = mU[1].data(), *u2 = mU[2].data();
    std::size_t k = 0;
    for (const auto& [a, b] : mRuns) {
        for (std::uint32_t q = a; q < b; ++q, ++k) {
            const Vec3d& x = pos[q];
            double* point = &mPoint[4 * k];
            point[0] = x.x();
            point[1] = x.y();
            point[2] = x.z();
            point[3] = sortedVolumes[q];
            const Vec3d u = (x - mRef) * radii.invR;
            u0[k] = float(u.x());
            u1[k] = float(u.y());
            u2[k] = float(u.z());
        }
    }
    const double far = 4 * (radii.R + grid.cellSize());
    double* sentinel = &mPoint[4 * m];
    sentinel[0] = mRef.x() + far;
    sentinel[1] = mRef.y();
    sentinel[2] = mRef.z();
    sentinel[3] = 0.0;
    mHit.resize(mU[0].size() + 8);
    mHitH.resize(mU[0].size() + 8);
}

NeighbourSums CellCandidates::sum(const Vec3d& xi, const SumRadii& r, SumsCode code) {
    sums::Input in;
    for (int k = 0; k < 3; ++k) in.u[k] = mU[k].data();
    in.padded = mU[0].size();
    in.point = mPoint.data();
    in.sentinel = std::uint32_t(mCount);
    in.hit = mHit.data();
    in.hitH = mHitH.data();
    const Vec3d ui = (xi - mRef) * r.invR;  // as the candidates' u: i is one of them
    for (int k = 0; k < 3; ++k) {
        in.xi[k] = xi[k];
        in.ui[k] = float(ui[k]);
    }
    in.limitL = r.limitL;
    in.limitH = r.limitH;
    in.invL = r.invL;
    in.invH = r.invH;
    code = usableSumsCode(code);
    const sums::Output o = code == SumsCode::Avx2   ? avx2Sums(in)
                           : code == SumsCode::Sse2 ? sse2Sums(in)
                                                    : sums::sumKernel<sums::PackScalar>(in);
    NeighbourSums s;
    s.w = o.w;
    s.wy = Vec3d(o.wy[0], o.wy[1], o.wy[2]);
    s.wyy << o.wyy[0], o.wyy[1], o.wyy[2], o.wyy[1], o.wyy[3], o.wyy[4], o.wyy[2], o.wyy[4], o.wyy[5];
    s.colour = o.colour;
    s.inL = std::int32_t(o.inL);
    s.inH = std::int32_t(o.inH);
    return s;
}

}  // namespace aniso
