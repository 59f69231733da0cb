// The documented energetics choices (docs/muscle_model.md, "Documented choices"), each checked
// where it differs from the default, against values computed here from the published formulas
// and the transcribed coefficients (docs/muscle_model.md, "Energetics").
#include <gtest/gtest.h>

#include <vo2sim/MuscleExperiment.h>

#include <cmath>
#include <vector>

using namespace vo2sim;
using E = Tsianos2012Energetics;

namespace {
// Transcribed coefficients (HBPNeurorobotics/mouse_locomotion fiber.py @ 1acff0a) and human
// VM 4.0.1 activation constants.
const double e1[2] = {-76.6, 145}, e2[2] = {-792, -3322}, e3[2] = {124, 1530}, e4[2] = {0.72, 1.45};
const double a = 0.33, r[2] = {1.5, 1.0}, nf0 = 2.11, nf1[2] = {5.0, 3.31}, af = 0.56;
double einit(int i, double v) { return (e1[i] * v * v + e2[i] * v + e3[i]) / (e4[i] - v); }
double refAf(int i, double f, double L, double YS = 1) {
    const double nf = nf0 + nf1[i] * (1 / L - 1);
    return 1 - std::exp(-std::pow(YS * f / (af * nf), nf));
}

// A single-type muscle of one natural-discrete unit (weight exactly 1).
Tsianos2012Muscle pureMuscle(int type, E::Options eo) {
    MuscleParameters p = MuscleParameters::getTsianos2016("VL");
    p.slowFraction = type == 0 ? 1.0 : 0.0;
    Tsianos2012Muscle::Options o;
    o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
    o.unitsPerFiberType = 1;
    o.energetics = eo;
    return Tsianos2012Muscle(p, o, FiberTypeDatabase::getHumanVM401(), Tsianos2012Energetics::getTranscribed());
}

// Outputs in the steady isometric state at U = 1 and fascicle length L, velocity V.
Tsianos2012Muscle::Outputs steady(const Tsianos2012Muscle& m, double L, double V = 0) {
    std::vector<double> y(m.getNumStates());
    m.calcSteadyIsometricState(1.0, L, y.data());
    y[1] = V * m.getOptimalFiberLength();
    return m.calcOutputs({1.0, L * m.getOptimalFiberLength() + m.getTendonLengthAtF0()}, y.data());
}
}  // namespace

TEST(EnergeticsOptions, ActivationScalingAtShortLength) {
    // At L = 0.8 activation depends strongly on length (Af(1, 0.8) = 0.113 vs 0.505 at L = 1;
    // docs/muscle_model.md, "Numeric checks"),
    // so the three scalings differ. Steady state at U = 1: f_eff = fmax = 2, Y = 1, S = 1 (slow).
    const double L = 0.8;
    for (auto [scaling, expectedAf] : {std::pair<E::ActivationScaling, double>{E::ActivationScaling::AfAtOptimalLength, refAf(0, 2.0, 1.0)},
                                       {E::ActivationScaling::AfAtCurrentLength, refAf(0, 2.0, L)},
                                       {E::ActivationScaling::FiringRate, 2.0 / 2.0}}) {
        E::Options eo;
        eo.activationScaling = scaling;
        const Tsianos2012Muscle m = pureMuscle(0, eo);
        const auto o = steady(m, L);
        EXPECT_NEAR(o.activationRate, m.getMass() * expectedAf * a * einit(0, 0), 1e-9 * o.activationRate);
        // The cross-bridge term always uses Af and FL at the actual length.
        const double FL = std::exp(-std::pow(std::fabs((std::pow(L, 2.30) - 1) / 1.12435), 1.62));
        EXPECT_NEAR(o.crossBridgeRate, m.getMass() * refAf(0, 2.0, L) * FL * (1 - a) * einit(0, 0),
                    1e-9 * o.crossBridgeRate);
    }
}

TEST(EnergeticsOptions, VelocityNormalization) {
    // Fast fibers shortening at 1 L0/s: v = -1 (L0/s), -1/|V0.5| = -1/1.67 or -1/|Vmax|.
    for (auto [vn, vref] : {std::pair<E::VelocityNormalization, double>{E::VelocityNormalization::L0PerSecond, 1.0},
                            {E::VelocityNormalization::V05, 1.67}, {E::VelocityNormalization::Vmax, 9.1516}}) {
        E::Options eo;
        eo.velocityNormalization = vn;
        const Tsianos2012Muscle m = pureMuscle(1, eo);
        const auto o = steady(m, 1.0, -1.0);
        const double Af = refAf(1, 2.0, 1.0, 0.96);  // sag settled at aS2
        EXPECT_NEAR(o.crossBridgeRate, m.getMass() * Af * (einit(1, -1.0 / vref) - a * einit(1, 0)),
                    1e-9 * o.crossBridgeRate) << "V_ref " << vref;
    }
}

TEST(EnergeticsOptions, LengtheningFloor) {
    // Lengthening at 1 L0/s is past the zero crossing of both types (0.134 and 0.452 L0/s).
    for (int i = 0; i < 2; ++i) {
        E::Options clamp, floor;
        clamp.lengthening = E::LengtheningModel::LinearClamped;
        floor.lengthening = E::LengtheningModel::LinearWithFloor;
        const Tsianos2012Muscle mc = pureMuscle(i, clamp), mf = pureMuscle(i, floor);
        EXPECT_EQ(steady(mc, 1.0, 1.0).crossBridgeRate, 0.0);
        const double Af = refAf(i, 2.0, 1.0, i == 1 ? 0.96 : 1.0);  // yield stays 1 in the state
        EXPECT_NEAR(steady(mf, 1.0, 1.0).crossBridgeRate, mf.getMass() * Af * (1 - a) * einit(i, 0) / 3.0, 1e-9);
    }
}

TEST(EnergeticsOptions, BasalRate) {
    E::Options eo;
    eo.includeBasal = true;
    const Tsianos2012Muscle m = pureMuscle(0, eo);
    const auto o = steady(m, 1.0);
    EXPECT_NEAR(o.basalRate, 0.63 * m.getMass(), 1e-12);  // 13 kcal/kg/day
    EXPECT_NEAR(o.metabolicRate, o.activationRate + o.crossBridgeRate + o.recoveryRate + 0.63 * m.getMass(), 1e-9);
    // And at rest the muscle still costs its basal rate.
    std::vector<double> y(m.getNumStates());
    m.calcRestingState(0.25, y.data());
    EXPECT_NEAR(m.calcOutputs({0.0, 0.25}, y.data()).metabolicRate, 0.63 * m.getMass(), 1e-12);
}

TEST(EnergeticsOptions, RecoveryLagStepResponse) {
    // Hold a steady maximal contraction whose lagged recovery starts at zero: E_rec follows
    // r E_init (1 - exp(-t / tau)), tau = 30 s.
    E::Options eo;
    eo.recovery = E::Recovery::FirstOrderLag;
    const Tsianos2012Muscle m(MuscleParameters::getTsianos2016("VL"), [&] {
        Tsianos2012Muscle::Options o;
        o.energetics = eo;
        return o;
    }(), FiberTypeDatabase::getHumanVM401(), Tsianos2012Energetics::getTranscribed());
    std::vector<double> y(m.getNumStates());
    m.calcSteadyIsometricState(1.0, 1.0, y.data());
    const double lmt = m.calcIsometricMusculotendonLength(1.0, 1.0);
    const auto o0 = m.calcOutputs({1.0, lmt}, y.data());
    std::vector<double> y0 = y;
    const auto& names = m.getStateNames();
    for (int k = 0; k < m.getNumStates(); ++k)
        if (names[k].rfind("recovery_rate", 0) == 0) y0[k] = 0;
    MuscleExperiment e(m, Excitation::constant(1.0), LengthTrajectory::constant(lmt));
    e.setInitialState(y0);
    const MuscleTrajectory t = e.simulate(30.0, 1.0);
    for (int i = 0; i < 2; ++i) {
        const double target = r[i] * o0.fiberTypes[i].initialRate();
        EXPECT_NEAR(t.recoveryRate[i][0], 0.0, 1e-12);
        EXPECT_NEAR(t.recoveryRate[i][10], target * (1 - std::exp(-10.0 / 30.0)), 2e-4 * target);
        EXPECT_NEAR(t.recoveryRate[i].back(), target * (1 - std::exp(-1.0)), 2e-4 * target);
    }
    // Energy is conserved in the long run: the lag only delays recovery.
    EXPECT_LT(t.recoveryEnergy.back(), 30.0 * (r[0] * o0.fiberTypes[0].initialRate() + r[1] * o0.fiberTypes[1].initialRate()));
}
