// The one cubic spline (core/CubicSpline.h) against its analytic properties: W integrates to 1
// over space (Gauss-Legendre on each polynomial piece: exact but for rounding), P's values and
// continuity at the knots, and dP/dq against a central difference of P.
#include "core/CubicSpline.h"

#include <gtest/gtest.h>

using namespace aniso;

namespace {

/// 4 pi int_a^b W(r, h) r^2 dr by 3-point Gauss-Legendre: exact for W r^2 (a quintic on a piece).
double shellIntegral(double a, double b, double h) {
    static const double x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
    static const double w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
        const double r = 0.5 * (a + b) + 0.5 * (b - a) * x[k];
        sum += w[k] * isotropicKernel(r, h) * r * r;
    }
    return 4 * kPi * 0.5 * (b - a) * sum;
}

}  // namespace

TEST(CubicSpline, IntegratesToOne) {
    for (double h : {1e-3, 0.04, 1.0, 250.0}) {
        const double total = shellIntegral(0, 0.5 * h, h) + shellIntegral(0.5 * h, h, h);
        EXPECT_NEAR(total, 1.0, 1e-14) << "h = " << h;
        EXPECT_EQ(isotropicKernel(h, h), 0.0);
        EXPECT_EQ(isotropicKernel(2 * h, h), 0.0);
    }
}

TEST(CubicSpline, ValuesAndKnots) {
    EXPECT_EQ(splineShape(0.0), 1.0);
    EXPECT_EQ(splineShape(0.5), 0.25);           // 1 - 6/4 + 6/8 = 2 (1/2)^3
    EXPECT_DOUBLE_EQ(splineShape(0.25), 1 - 6 * 0.0625 + 6 * 0.015625);
    EXPECT_DOUBLE_EQ(splineShape(0.75), 2 * 0.015625);
    EXPECT_EQ(splineShape(1.0), 0.0);
    EXPECT_DOUBLE_EQ(isotropicKernel(0.0, 2.0), 1.0 / kPi);  // 8 / (pi 2^3)
    EXPECT_NEAR(splineShapeDerivative(0.5 - 1e-15), -1.5, 1e-12);  // continuous at the knot
    EXPECT_DOUBLE_EQ(splineShapeDerivative(0.5), -1.5);
    EXPECT_EQ(splineShapeDerivative(0.0), 0.0);
    EXPECT_EQ(splineShapeDerivative(1.0), 0.0);
}

TEST(CubicSpline, DerivativeMatchesCentralDifference) {
    const double e = 1e-6;
    for (double q = 0.01; q < 1.0; q += 0.0137) {
        if (std::abs(q - 0.5) < 2 * e) continue;
        const double fd = (splineShape(q + e) - splineShape(q - e)) / (2 * e);
        EXPECT_NEAR(splineShapeDerivative(q), fd, 1e-8) << "q = " << q;
    }
}
