// Energy balance of the musculotendon unit over a work loop.
//
// First law for the muscle: the metabolic energy E splits into metabolic heat Q and the work of
// the active contractile element, and that work goes to the environment (W_ext, measured at the
// tendon as an experimenter would: -integral F_SE dL_MT), to stored energy (tendon strain,
// parallel-element strain, fascicle kinetic energy) and to viscous dissipation in the passive
// element:
//     integral E dt = integral Q dt + W_ext + delta E_tendon + delta E_PE1 + delta E_kin + D_visc
// E and Q are integrated by CVODE with the state; every other term is computed here from the
// sampled tendon force, the imposed length and the published element formulas.
#include <gtest/gtest.h>

#include <vo2sim/MuscleExperiment.h>

#include <cmath>
#include <cstdio>

using namespace vo2sim;

namespace {
// Published VM 4.0.1 human tissue constants (human_fiber_types.mat; VM 4.0.1 manual p.48).
const double c1 = 23, k1 = 0.046, Lr1 = 1.17, eta = 0.01, cT = 27.8, kT = 0.0047, LrT = 0.964;

double softplusIntegral(double a, double b, double k, double shift) {
    // integral of k ln(1 + exp((x - shift)/k)) dx over [a, b] by composite Simpson.
    const int n = 4000;
    const double h = (b - a) / n;
    auto f = [&](double x) {
        const double z = (x - shift) / k;
        return k * (z > 30 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z)));
    };
    double s = f(a) + f(b);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * f(a + i * h);
    return s * h / 3;
}

double trapezoid(const std::vector<double>& t, const std::vector<double>& y) {
    double s = 0;
    for (std::size_t k = 1; k < t.size(); ++k) s += 0.5 * (y[k] + y[k - 1]) * (t[k] - t[k - 1]);
    return s;
}
}  // namespace

TEST(EnergyBalance, WorkLoopFirstLaw) {
    const MuscleParameters p = MuscleParameters::getTsianos2016("VL");
    const Tsianos2012Muscle m(p);
    const double F0 = m.getMaxIsometricForce(), L0 = m.getOptimalFiberLength();
    const double L0T = m.getTendonLengthAtF0(), Lmax = m.getMaxFascicleLength();
    const double meff = p.effectiveMassFraction * m.getMass();
    const double mean = m.calcIsometricMusculotendonLength(0.0, 1.05);
    // 1 Hz, +-0.2 L0, pulses of 0.6 excitation from 0.1 s before the length maximum (the force
    // lags the excitation by tens of ms) for 0.35 s: net positive work.
    const double f = 1.0, T = 1.0 / f, A = 0.2 * L0;
    const MuscleExperiment e(m, Excitation::pulse(0.6, -0.1, 0.35, T),
                             LengthTrajectory::sinusoid(mean, A, f));
    const MuscleTrajectory r = e.simulate(3 * T, 2e-5);
    const std::size_t n = r.time.size();

    // External work done by the muscle on the environment: -integral F_SE dL_MT/dt.
    std::vector<double> pext(n), pvisc(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double speed = -A * 2 * M_PI * f * std::sin(2 * M_PI * f * r.time[k]);
        EXPECT_NEAR(r.musculotendonSpeed[k], speed, 1e-9);
        pext[k] = -r.tendonForce[k] * speed;
        // Passive parallel force (elastic + viscous) while F_CE > 0; while F_CE is clipped at 0
        // the passive side takes up exactly the active force.
        const double L = r.fascicleLength[k], V = r.fascicleVelocity[k];
        const double pe1 = c1 * k1 * std::log1p(std::exp((L / Lmax - Lr1) / k1)) + eta * V;
        const double passive = r.fiberForce[k] > 0 ? pe1 : -r.activeForce[k] / F0;
        // Power into the passive element beyond its elastic storage = viscous dissipation
        // (+ the elastic power it does not transmit while the fibre force is clipped).
        const double elastic = c1 * k1 * std::log1p(std::exp((L / Lmax - Lr1) / k1));
        pvisc[k] = (passive - elastic) * F0 * V * L0;
    }
    const double Wext = trapezoid(r.time, pext);
    const double Dvisc = trapezoid(r.time, pvisc);
    const double dTendon = F0 * L0T * softplusIntegral(r.tendonLength.front(), r.tendonLength.back(), kT, LrT) * cT;
    const double dPE1 = F0 * L0 * Lmax * c1 *
                        softplusIntegral(r.fascicleLength.front() / Lmax, r.fascicleLength.back() / Lmax, k1, Lr1);
    const double v0 = r.fascicleVelocity.front() * L0, v1 = r.fascicleVelocity.back() * L0;
    const double dKin = 0.5 * meff * (v1 * v1 - v0 * v0);

    const double E = r.metabolicEnergy.back(), Q = r.heat.back();
    const double rhs = Q + Wext + dTendon + dPE1 + dKin + Dvisc;
    std::printf("E %.4f J = Q %.4f + Wext %.4f + dTendon %.5f + dPE1 %.5f + dKin %.2e + Dvisc %.4f "
                "(sum %.4f, relative difference %.2e)\n",
                E, Q, Wext, dTendon, dPE1, dKin, Dvisc, rhs, (rhs - E) / E);
    EXPECT_GT(E, 10.0);
    EXPECT_GT(Wext, 1.0) << "the loop should do net positive work";
    EXPECT_GT(Dvisc, 0.0) << "viscosity dissipates";
    EXPECT_NEAR(rhs, E, 1e-3 * E) << "E " << E << " Q " << Q << " Wext " << Wext << " dT " << dTendon
                                  << " dPE1 " << dPE1 << " dKin " << dKin << " Dvisc " << Dvisc;
    // Since Q = E - W_active, the balance is a mechanics check: the active element's work
    // (integrated with the state) equals what the test accounts for at the tendon, in stored
    // energy and in viscous heat. Hold it to 1e-5 of that work.
    const double Wact = r.mechanicalWork.back();
    EXPECT_NEAR(Wact, Wext + dTendon + dPE1 + dKin + Dvisc, 1e-5 * Wact);
    // And the sampled heat rate integrates to the integrated heat.
    EXPECT_NEAR(trapezoid(r.time, r.heatRate), Q, 1e-3 * E);
}
