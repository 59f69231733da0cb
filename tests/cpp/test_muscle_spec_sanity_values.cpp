// The numeric sanity checks of the reconstructed muscle model (docs/muscle_model.md, "Numeric
// checks") and the lumped vs discrete table (docs/muscle_model.md, "Recruitment"), reproduced
// from the model.
//
// Each expectation is computed here from the published formula with the published parameter
// values typed into this file (independently of models/ and of the library), and is also
// compared with the value worked out by hand when the model was reconstructed, at that value's
// rounding. The energy checks use the transcribed coefficient set, not the human default.
#include <gtest/gtest.h>

#include <vo2sim/Tsianos2012Muscle.h>

#include <cmath>
#include <vector>

using namespace vo2sim;

namespace {

// Published human VM 4.0.1 values (human_fiber_types.mat, migparra73/bme504Proj @ ed6ff43;
// docs/muscle_model.md, "Parameter values").
struct Published {
    double omega, beta, rho, Vmax, cV0, cV1, aV0, aV1, aV2, bV, af, nf0, nf1;
};
const Published kSlow{1.12435, 2.30, 1.62, -7.88, 5.88, 0.0, -4.70, 8.41, -5.31, 0.34936, 0.56, 2.11, 5.0};
const Published kFast{0.74633, 1.55, 2.12, -9.1516, -5.70, 9.18, -1.53, 0.0, 0.0, 0.68637, 0.56, 2.11, 3.31};

double refFL(const Published& p, double L) {
    return std::exp(-std::pow(std::fabs((std::pow(L, p.beta) - 1) / p.omega), p.rho));
}
double refFV(const Published& p, double V, double L) {
    if (V <= 0) return (p.Vmax - V) / (p.Vmax + (p.cV0 + p.cV1 * L) * V);
    return (p.bV - (p.aV0 + p.aV1 * L + p.aV2 * L * L) * V) / (p.bV + V);
}
double refAf(const Published& p, double f, double L, double YS) {
    const double nf = p.nf0 + p.nf1 * (1 / L - 1);
    return 1 - std::exp(-std::pow(YS * f / (p.af * nf), nf));
}
// Series elastic element cT kT ln(exp((L - LrT)/kT) + 1), cT 27.8, kT 0.0047, LrT 0.964.
double refFSE(double L) { return 27.8 * 0.0047 * std::log(std::exp((L - 0.964) / 0.0047) + 1); }

// Transcribed energetics (HBPNeurorobotics/mouse_locomotion fiber.py @ 1acff0a;
// models/energetics/tsianos2012_transcribed.json).
struct PublishedEnergy { double e1, e2, e3, e4, a, r; };
const PublishedEnergy kSlowE{-76.6, -792, 124, 0.72, 0.33, 1.5};
const PublishedEnergy kFastE{145, -3322, 1530, 1.45, 0.33, 1.0};
double refEinit(const PublishedEnergy& e, double V) {
    return (e.e1 * V * V + e.e2 * V + e.e3) / (e.e4 - V);
}

// Check a value against the published (rounded) number: |x - printed| <= half a unit of the
// last printed digit, plus a small allowance for the hand calculation's intermediate rounding.
void expectPrinted(double x, double printed, double lastDigit, const char* what) {
    EXPECT_NEAR(x, printed, 0.5 * lastDigit + 1e-12) << what;
}

const FiberType& slowType() { return FiberTypeDatabase::getHumanVM401().getSlow(); }
const FiberType& fastType() { return FiberTypeDatabase::getHumanVM401().getFast(); }

MuscleParameters vastusLike() {
    MuscleParameters p = MuscleParameters::getTsianos2016("VL");
    return p;
}

}  // namespace

TEST(MuscleSpecSection9, MassAndForceFromMorphometry) {
    // M = 122.4 g, L0 = 13.8 cm -> PCSA 8.37 cm^2, F0 266 N (VM 4.0.1 manual p.46).
    const double F0 = 31.8 * 122.4 / (1.06 * 13.8);  // N, sigma M / (rho L0)
    expectPrinted(F0, 266, 1, "F0 (N)");
    MuscleParameters p;
    p.maxIsometricForce = F0;
    p.optimalFiberLength = 0.138;
    const MuscleTissue& tissue = FiberTypeDatabase::getHumanVM401().getTissue();
    EXPECT_NEAR(p.calcMass(tissue), 0.1224, 1e-9);
    expectPrinted(p.calcPhysiologicalCrossSection(tissue) * 1e4, 8.37, 0.01, "PCSA (cm^2)");
}

TEST(MuscleSpecSection9, ActivationFrequency) {
    const double f[] = {0.5, 1.0, 1.5, 2.0, 4.0};
    const double printed[] = {0.150, 0.505, 0.809, 0.952, 1.000};
    for (int k = 0; k < 5; ++k) {
        for (const FiberType* ft : {&slowType(), &fastType()}) {
            const double model = ft->calcActivation(f[k], 1.0, 1.0, 1.0);
            EXPECT_NEAR(model, refAf(ft == &slowType() ? kSlow : kFast, f[k], 1.0, 1.0), 1e-12);
            expectPrinted(model, printed[k], 0.001, "Af at L = 1");
        }
    }
    // Strong length dependence of slow activation at f_eff = 1.
    expectPrinted(slowType().calcActivation(1.0, 0.8, 1, 1), 0.113, 0.001, "slow Af(1, 0.8)");
    expectPrinted(slowType().calcActivation(1.0, 1.2, 1, 1), 0.785, 0.001, "slow Af(1, 1.2)");
    EXPECT_NEAR(slowType().calcActivation(1.0, 1.2, 1, 1), refAf(kSlow, 1.0, 1.2, 1.0), 1e-12);
    // Sagged fast fiber at f_eff = 2.
    expectPrinted(fastType().calcActivation(2.0, 1.0, 1.0, 0.96), 0.938, 0.001, "fast Af(2, S 0.96)");
}

TEST(MuscleSpecSection9, ForceLength) {
    const double L[] = {0.6, 0.8, 1.0, 1.2, 1.4};
    const double slow[] = {0.635, 0.828, 1.0, 0.750, 0.345};
    const double fast[] = {0.596, 0.872, 1.0, 0.841, 0.435};
    for (int k = 0; k < 5; ++k) {
        EXPECT_NEAR(slowType().calcForceLength(L[k]), refFL(kSlow, L[k]), 1e-12);
        EXPECT_NEAR(fastType().calcForceLength(L[k]), refFL(kFast, L[k]), 1e-12);
        expectPrinted(slowType().calcForceLength(L[k]), slow[k], 0.001, "slow FL");
        expectPrinted(fastType().calcForceLength(L[k]), fast[k], 0.001, "fast FL");
    }
}

TEST(MuscleSpecSection9, ForceVelocity) {
    const double Vs[] = {-0.5, -1, -3, -7.88, 0.1, 1};
    const double slow[] = {0.682, 0.500, 0.191, 0.0, 1.134, 1.445};
    for (int k = 0; k < 6; ++k) {
        EXPECT_NEAR(slowType().calcForceVelocity(Vs[k], 1.0), refFV(kSlow, Vs[k], 1.0), 1e-12);
        expectPrinted(slowType().calcForceVelocity(Vs[k], 1.0), slow[k], 0.001, "slow FV");
    }
    const double Vf[] = {-1, -1.67, -3, -9.15, 1};
    const double fast[] = {0.645, 0.500, 0.314, 0.0, 1.314};
    for (int k = 0; k < 5; ++k) {
        EXPECT_NEAR(fastType().calcForceVelocity(Vf[k], 1.0), refFV(kFast, Vf[k], 1.0), 1e-12);
        expectPrinted(fastType().calcForceVelocity(Vf[k], 1.0), fast[k], 0.001, "fast FV");
    }
    // V0.5 is where FV = 0.5 (docs/muscle_model.md, "Parameter values"): only cV0 = -5.70 gives
    // the database's -1.67.
    EXPECT_NEAR(fastType().calcForceVelocity(fastType().V05, 1.0), 0.5, 0.002);
}

TEST(MuscleSpecSection9, SeriesElasticElement) {
    const MuscleTissue& t = FiberTypeDatabase::getHumanVM401().getTissue();
    EXPECT_NEAR(t.calcTendonForce(1.0), refFSE(1.0), 1e-12);
    expectPrinted(t.calcTendonForce(1.0), 1.0009, 0.0001, "F_SE(1)");
    expectPrinted(t.calcTendonLength(0.02595), 0.9569, 0.0001, "L_SE at F_PE1(Lmax)");
    EXPECT_NEAR(refFSE(t.calcTendonLength(0.37)), 0.37, 1e-12);  // inverse is exact
    // PE1 at L = Lmax without viscosity: c1 k1 ln(exp((1 - Lr1)/k1) + 1) = 0.02595.
    expectPrinted(t.calcParallelElasticForceElastic(1.2, 1.2), 0.02595, 0.00001, "F_PE1(Lmax)");
    // PE1 at L0 is negligible for Lmax about 1.2.
    EXPECT_LT(t.calcParallelElasticForceElastic(1.0, 1.2), 0.001);
}

TEST(MuscleSpecSection9, TetanicIsometricForceAtL0) {
    // A fully excited VM muscle does not reach F0: discrete ~0.945, lumped 0.96.
    Tsianos2012Muscle::Options discrete;
    discrete.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
    discrete.unitsPerFiberType = 200;
    const double Fd = Tsianos2012Muscle(vastusLike(), discrete).calcSteadyIsometricForce(1.0, 1.0);
    const double Fl = Tsianos2012Muscle(vastusLike()).calcSteadyIsometricForce(1.0, 1.0);
    expectPrinted(Fd, 0.945, 0.001, "discrete tetanic force (F0)");
    expectPrinted(Fl, 0.96, 0.01, "lumped tetanic force (F0)");
    // Independent: every unit fires at fmax = 2; slow Af(2), fast Af(2) with sag 0.96; PE1 and
    // FL = FV = 1 at L0; Lmax of the VL from its path (tiny PE1 added).
    const double Af = 0.5 * refAf(kSlow, 2.0, 1.0, 1.0) + 0.5 * refAf(kFast, 2.0, 1.0, 0.96);
    EXPECT_NEAR(Fd, Af, 0.001);
}

TEST(MuscleSpecSection433, LumpedVsDiscreteTable) {
    // The lumped vs discrete table (docs/muscle_model.md, "Recruitment"): steady isometric L = 1,
    // Ur = 0.8, Fpcsa,S = 0.5, 200 units per type.
    const double U[] = {0.05, 0.2, 0.4, 0.6, 0.8, 1.0};
    const double discrete[] = {0.0104, 0.0635, 0.1965, 0.4109, 0.7194, 0.9451};
    const double lumped[] = {0.0080, 0.0596, 0.1864, 0.4058, 0.7211, 0.9596};
    Tsianos2012Muscle::Options o;
    o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
    o.unitsPerFiberType = 200;
    const Tsianos2012Muscle md(vastusLike(), o), ml(vastusLike());
    for (int k = 0; k < 6; ++k) {
        // The hand calculation is independent of this code; agreement to 1 % (or 2e-4 F0) is
        // required. With 200 units every tabulated U is exactly some unit's threshold (0.05 = Ur x
        // 0.5 x 25/200, ...); the table does not count that unit yet, so the discrete pool is
        // compared just below U.
        EXPECT_NEAR(md.calcSteadyIsometricForce(U[k] - 1e-9, 1.0), discrete[k],
                    std::max(2e-4, 0.01 * discrete[k])) << "discrete at U = " << U[k];
        EXPECT_NEAR(ml.calcSteadyIsometricForce(U[k], 1.0), lumped[k],
                    std::max(2e-4, 0.01 * lumped[k])) << "lumped at U = " << U[k];
    }
}

TEST(MuscleSpecSection433, LumpedWeightingExamples) {
    // U2 = 0.4: A = 0.397, B = 0.626, C = 0.536, tau_f = 0.142, W_S(1) = 1.011, W_F(1) = 1.020.
    const Tsianos2012LumpedRecruitment& r = Tsianos2012LumpedRecruitment::getDefault();
    expectPrinted(r.calcSlowWeight(1.0, 0.4), 1.011, 0.001, "W_S(1)");
    expectPrinted(r.calcFastWeight(1.0, 0.4, 0.8), 1.020, 0.001, "W_F(1)");
    // T_rise and T_fall examples: U2 = 0.40 -> 0.521 s, 0.095 s; U2 = 0.24 -> 0.354 s, 0.088 s.
    expectPrinted(r.calcExcitationTimeConstant(0.5, 0.5, 0.40), 0.521, 0.001, "T_rise(0.40)");
    expectPrinted(r.calcExcitationTimeConstant(0.4, 0.5, 0.40), 0.095, 0.001, "T_fall(0.40)");
    expectPrinted(r.calcExcitationTimeConstant(0.5, 0.5, 0.24), 0.354, 0.001, "T_rise(0.24)");
    expectPrinted(r.calcExcitationTimeConstant(0.4, 0.5, 0.24), 0.088, 0.001, "T_fall(0.24)");
    // Rising constant falls to 1 ms at an error of 1.
    EXPECT_NEAR(r.calcExcitationTimeConstant(1.0, 0.0, 0.40), 1e-3, 1e-12);
}

namespace {
// Rates per kg of one fiber type at L = L0, velocity V (L0/s), from a muscle of only that
// type (one natural-discrete unit holding all of its cross-section, so its weight is exactly 1)
// with the unit firing so fast that Af = 1: the "full activation" of the numeric checks.
struct PerKg { double act, xb, rec, total, power; };
PerKg fullActivationRates(double slowFraction, double V, double firing = 40.0) {
    MuscleParameters p = vastusLike();
    p.slowFraction = slowFraction;
    Tsianos2012Muscle::Options o;
    o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
    o.unitsPerFiberType = 1;
    const Tsianos2012Muscle m(p, o, FiberTypeDatabase::getHumanVM401(), Tsianos2012Energetics::getTranscribed());
    std::vector<double> y(m.getNumStates());
    m.calcSteadyIsometricState(1.0, 1.0, y.data());
    const auto& names = m.getStateNames();
    for (int k = 0; k < m.getNumStates(); ++k)
        if (names[k].rfind("f_int", 0) == 0 || names[k].rfind("f_eff", 0) == 0) y[k] = firing;
    y[1] = V * m.getOptimalFiberLength();
    const auto o2 = m.calcOutputs({1.0, m.getOptimalFiberLength() + m.getTendonLengthAtF0()}, y.data());
    const double M = m.getMass();
    EXPECT_EQ(o2.fiberTypes[slowFraction > 0.5 ? 0 : 1].activation, 1.0);
    return {o2.activationRate / M, o2.crossBridgeRate / M, o2.recoveryRate / M,
            o2.metabolicRate / M, o2.mechanicalPower / M};
}
}  // namespace

TEST(MuscleSpecSection9, EnergySideIsometric) {
    for (int type = 0; type < 2; ++type) {
        const PublishedEnergy& e = type == 0 ? kSlowE : kFastE;
        const double init = refEinit(e, 0), act = e.a * init, xb = init - act;
        const PerKg r = fullActivationRates(type == 0 ? 1.0 : 0.0, 0.0);
        EXPECT_NEAR(r.act + r.xb, init, 1e-6 * init);
        EXPECT_NEAR(r.act, act, 1e-6 * act);
        EXPECT_NEAR(r.xb, xb, 1e-6 * xb);
        EXPECT_NEAR(r.rec, e.r * init, 1e-6 * init);
        expectPrinted(init, type == 0 ? 172 : 1055, 1, "isometric tetanic initial (W/kg)");
        expectPrinted(act, type == 0 ? 57 : 348, 1, "activation part (W/kg)");
        expectPrinted(xb, type == 0 ? 115 : 707, 1, "cross-bridge part (W/kg)");
    }
}

TEST(MuscleSpecSection9, EnergySideShorteningAtOneL0PerSecond) {
    for (int type = 0; type < 2; ++type) {
        const PublishedEnergy& e = type == 0 ? kSlowE : kFastE;
        const PerKg r = fullActivationRates(type == 0 ? 1.0 : 0.0, -1.0);
        EXPECT_NEAR(r.act + r.xb, refEinit(e, -1.0), 1e-6 * refEinit(e, -1.0));
        expectPrinted(r.act + r.xb, type == 0 ? 488 : 2040, type == 0 ? 1 : 10, "initial at V = -1");
        // Mechanical power per kg: sigma/rho x FV(-1) x 1 L0/s = 300 W/kg x FV.
        const double power = 31.8e4 / 1060.0 * refFV(type == 0 ? kSlow : kFast, -1.0, 1.0);
        EXPECT_NEAR(r.power, power, 2e-3 * power);  // PE2 = 0 and no clipping at L0
        expectPrinted(r.power, type == 0 ? 150 : 194, 1, "mechanical power at V = -1");
    }
}

TEST(MuscleSpecSection9, FullExcitationMuscle) {
    // A 50/50 muscle at full isometric excitation: initial ~0.58 kW/kg, total ~1.2 kW/kg;
    // per type initial 164 / 990 W/kg (Af ~0.95 / 0.94), total ~410 / ~1980 W/kg.
    const Tsianos2012Muscle m(vastusLike(), Tsianos2012Muscle::Options(), FiberTypeDatabase::getHumanVM401(),
                              Tsianos2012Energetics::getTranscribed());
    std::vector<double> y(m.getNumStates());
    m.calcSteadyIsometricState(1.0, 1.0, y.data());
    const auto o = m.calcOutputs({1.0, m.calcIsometricMusculotendonLength(1.0, 1.0)}, y.data());
    const double M = m.getMass();
    EXPECT_NEAR((o.activationRate + o.crossBridgeRate) / M, 580, 30);
    EXPECT_NEAR(o.metabolicRate / M, 1200, 60);
    const double half = 0.5 * M;
    EXPECT_NEAR(o.fiberTypes[0].initialRate() / half, 164, 0.05 * 164);
    EXPECT_NEAR(o.fiberTypes[1].initialRate() / half, 990, 0.05 * 990);
    EXPECT_NEAR((o.fiberTypes[0].initialRate() + o.fiberTypes[0].recoveryRate) / half, 410, 0.05 * 410);
    EXPECT_NEAR((o.fiberTypes[1].initialRate() + o.fiberTypes[1].recoveryRate) / half, 1980, 0.05 * 1980);
}

TEST(MuscleSpecSection9, LengtheningCrossBridgeReachesZero) {
    // Linear continuation e_xb(0) + V e'(0), e'(0) = (e2 e4 + e3)/e4^2: zero at +0.134 (slow)
    // and +0.452 L0/s (fast), clamped at 0 beyond; the activation part continues.
    const Tsianos2012Energetics& en = Tsianos2012Energetics::getTranscribed();
    const double zero[] = {0.134, 0.452};
    for (int i = 0; i < 2; ++i) {
        const PublishedEnergy& e = i == 0 ? kSlowE : kFastE;
        const double slope = (e.e2 * e.e4 + e.e3) / (e.e4 * e.e4);
        const double xb0 = (1 - e.a) * e.e3 / e.e4;
        expectPrinted(-xb0 / slope, zero[i], 0.001, "lengthening zero crossing (L0/s)");
        using LM = Tsianos2012Energetics::LengtheningModel;
        EXPECT_NEAR(en.calcTetanicCrossBridgeRate(i, 0.5 * zero[i], LM::LinearClamped),
                    xb0 + 0.5 * zero[i] * slope, 1e-9);
        EXPECT_EQ(en.calcTetanicCrossBridgeRate(i, 2 * zero[i], LM::LinearClamped), 0.0);
        EXPECT_NEAR(en.calcTetanicCrossBridgeRate(i, 2 * zero[i], LM::LinearWithFloor), xb0 / 3, 1e-9);
        const PerKg r = fullActivationRates(i == 0 ? 1.0 : 0.0, 2 * zero[i]);
        EXPECT_EQ(r.xb, 0.0);
        EXPECT_NEAR(r.act, e.a * e.e3 / e.e4, 1e-6);
    }
}
