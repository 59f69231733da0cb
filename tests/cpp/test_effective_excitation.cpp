// The lumped recruitment's effective excitation in closed form (exponential integral and its
// inverse) against published values of E1 and a 1e-12 numerical solution of its own ODE.
#include "numerics/ExponentialIntegral.h"
#include "vo2sim/Tsianos2012LumpedRecruitment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace vo2sim;

TEST(ExponentialIntegral, MatchesTabulatedValues) {
    // E1 to 17 significant digits from mpmath 1.3 (mpmath.e1 at 30 digits); they agree with
    // Abramowitz & Stegun (1964), Table 5.1, to the digits it gives.
    struct { double x, E1; } table[] = {
        {0.01, 4.0379295765381134}, {0.1, 1.8229239584193906}, {0.5, 0.55977359477616081},
        {1.0, 0.21938393439552027}, {2.0, 0.048900510708061120}, {5.0, 1.1482955912753257e-3},
        {10.0, 4.1569689296853243e-6}, {20.0, 9.8355252906498816e-11},
    };
    for (const auto& e : table) EXPECT_NEAR(detail::calcE1(e.x), e.E1, 5e-15 * e.E1) << "x = " << e.x;
}

TEST(ExponentialIntegral, InverseRecoversTheArgument) {
    double worst = 0;
    for (double lg = -21; lg <= std::log10(40.0); lg += 0.0037) {
        const double x = std::pow(10.0, lg);
        const double back = detail::invertE1(detail::calcE1(x));
        worst = std::max(worst, std::fabs(back - x) / x);
    }
    std::printf("largest relative error of invertE1: %.3g\n", worst);
    EXPECT_LT(worst, 1e-13);
}

namespace {
// U_eff by classical Runge-Kutta on its own ODE, dU_eff/dt = (U - U_eff)/T_U, at fixed step h.
double integrate(const Tsianos2012LumpedRecruitment& r, double U, double Ueff, double U2, double t, double h) {
    auto f = [&](double v) { return (U - v) / r.calcExcitationTimeConstant(U, v, U2); };
    const long n = long(std::llround(t / h));
    for (long k = 0; k < n; ++k) {
        const double k1 = f(Ueff), k2 = f(Ueff + 0.5 * h * k1), k3 = f(Ueff + 0.5 * h * k2), k4 = f(Ueff + h * k3);
        Ueff += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return Ueff;
}
}  // namespace

TEST(EffectiveExcitation, ClosedFormEqualsTheOdeSolutionRisingAndFalling) {
    // Over a whole pulse (1 s), for amplitudes across [0, 1], rising from rest or from part
    // way and falling back, at both ends of the fast-threshold range of the published muscles.
    const Tsianos2012LumpedRecruitment& r = Tsianos2012LumpedRecruitment::getDefault();
    struct Case { double U, Ueff0; };
    const Case cases[] = {{0.05, 0.0}, {0.3, 0.0}, {0.6, 0.1}, {0.85, 0.0}, {0.99, 0.0}, {1.0, 0.0},
                          {0.99, 0.98}, {0.0, 0.99}, {0.2, 0.85}, {0.0, 0.05}, {0.5, 0.5}};
    const double times[] = {1e-4, 5e-4, 1e-3, 3e-3, 1e-2, 0.05, 0.2, 1.0};
    double worst = 0;
    for (double U2 : {0.2, 0.6}) {
        for (const Case& c : cases) {
            const auto resp = r.calcConstantExcitationResponse(c.U, c.Ueff0, U2);
            double t0 = 0, ode = c.Ueff0, odeHalf = c.Ueff0;
            for (double t : times) {
                // Steps of 1 and 0.5 us resolve the fastest time constant (1 ms). Fourth order:
                // the finer run's error is about |difference| / 15 (Richardson), required below
                // 1e-13 so that the reference is good to well under the 1e-12 compared.
                ode = integrate(r, c.U, ode, U2, t - t0, 1e-6);
                odeHalf = integrate(r, c.U, odeHalf, U2, t - t0, 0.5e-6);
                t0 = t;
                ASSERT_LT(std::fabs(ode - odeHalf) / 15.0, 1e-13) << "reference not converged";
                const double exact = resp.calcValue(t);
                worst = std::max(worst, std::fabs(exact - odeHalf));
                EXPECT_NEAR(exact, odeHalf, 1e-12)
                    << "U = " << c.U << ", U_eff(0) = " << c.Ueff0 << ", U2 = " << U2 << ", t = " << t;
            }
        }
    }
    std::printf("largest |closed form - ODE|: %.3g\n", worst);
}

TEST(EffectiveExcitation, StaysOnItsSideAndReachesTheExcitation) {
    const Tsianos2012LumpedRecruitment& r = Tsianos2012LumpedRecruitment::getDefault();
    const auto up = r.calcConstantExcitationResponse(0.8, 0.1, 0.4);
    const auto down = r.calcConstantExcitationResponse(0.1, 0.8, 0.4);
    EXPECT_TRUE(up.isRising());
    EXPECT_FALSE(down.isRising());
    double prevUp = 0.1, prevDown = 0.8;
    for (double t = 1e-5; t < 20; t *= 1.5) {
        const double a = up.calcValue(t), b = down.calcValue(t);
        EXPECT_GE(a, prevUp);
        EXPECT_LE(a, 0.8);
        EXPECT_LE(b, prevDown);
        EXPECT_GE(b, 0.1);
        prevUp = a;
        prevDown = b;
    }
    EXPECT_NEAR(up.calcValue(20.0), 0.8, 1e-12);
    EXPECT_DOUBLE_EQ(r.calcConstantExcitationResponse(0.5, 0.5, 0.4).calcValue(0.3), 0.5);
}
