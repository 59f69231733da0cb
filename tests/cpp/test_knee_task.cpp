// The muscle-driven knee task (KneeExtensionTask): energy bookkeeping, start-up transient,
// accuracy of the default tolerances, agreement of the three integrators, batch = serial bit for
// bit, smooth dependence on pulse edges, the errors of bad input and failed integrations, and
// natural-discrete recruitment in the compiled path.
#include "vo2sim/IntegrationFailure.h"
#include "vo2sim/InvalidParameter.h"
#include "vo2sim/KneeExtensionTask.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

using namespace vo2sim;

namespace {

const KneeExtensionTask& task() {
    static const KneeExtensionTask t;
    return t;
}

KneeExtensionTask::Settings at23W() {
    KneeExtensionTask::Settings s;
    s.load_W = 23.5;
    return s;
}

// Full excitation of the four quadriceps all cycle long: it hyperextends the knee until the
// integration fails (the failure tests).
std::vector<double> fullQuadricepsDrive() {
    std::vector<double> full(39, 0.0);
    for (int q : task().getQuadricepsIndices()) {
        full[3 * q] = 1.0;
        full[3 * q + 2] = 1.0;
    }
    return full;
}

double rms(const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(s / a.size());
}

}  // namespace

// Per cycle: work of the 13 musculotendon units on the leg = change of the leg's kinetic +
// gravitational potential energy + work absorbed by the ergometer. The model has no other
// non-conservative element at the skeleton (no joint damping or limit forces), so the passive
// dissipation term is zero; the muscles' own passive dissipation is inside their work.
TEST(KneeExtensionTask, EnergyBookkeepingOverEachCycle) {
    const KneeExtensionTask::Result r = task().simulate(task().getTypicalParameterSet(), at23W());
    for (std::size_t k = 0; k < r.cycleMusculotendonWork_J.size(); ++k) {
        const double W = r.cycleMusculotendonWork_J[k];
        const double rhs = r.cycleMechanicalEnergyChange_J[k] + r.cycleErgometerWork_J[k];
        std::printf("cycle %zu: muscle work %.5f J, delta E %.5f J + ergometer %.5f J (relative difference %.1e)\n",
                    k, W, r.cycleMechanicalEnergyChange_J[k], r.cycleErgometerWork_J[k], rhs / W - 1);
        EXPECT_GT(W, 1.0);
        EXPECT_NEAR(rhs, W, 0.01 * W) << "cycle " << k;
    }
    // The ergometer does absorb energy, close to the law's load on this near-target motion.
    EXPECT_GT(r.ergometerMeanPower_W, 10.0);
}

// The default number of cycles puts the averaging cycle past the start-up transient.
TEST(KneeExtensionTask, LastCyclesAgreeAtTheDefaultCycleCount) {
    const KneeExtensionTask::Result r = task().simulate(task().getTypicalParameterSet(), at23W());
    const std::size_t n = r.cycleMetabolicRate_W.size();
    ASSERT_EQ(n, std::size_t(KneeExtensionTask::Settings().numCycles));
    ASSERT_GE(n, 2u);
    for (double e : r.cycleMetabolicRate_W) std::printf("cycle metabolic rate %.3f W\n", e);
    EXPECT_NEAR(r.cycleMetabolicRate_W[n - 1], r.cycleMetabolicRate_W[n - 2], 0.01 * r.cycleMetabolicRate_W[n - 1]);
    EXPECT_DOUBLE_EQ(r.metabolicRate_W, r.activation_W + r.crossBridge_W + r.recovery_W + r.basal_W);
}

// The default tolerances meet the engine's accuracy bar against a tight-tolerance reference.
namespace {
// The reference of the engine's accuracy bar (vo2sim.benchmarks.accuracy): 1e-9 on every state,
// U_eff integrated, the compiled right-hand side with every switch located.
KneeExtensionTask::Settings reference(KneeExtensionTask::Settings s) {
    s.relativeTolerance = s.absoluteTolerance = 1e-9;
    s.fascicleVelocityToleranceFactor = 1;
    s.effectiveExcitation = KneeExtensionTask::EffectiveExcitation::Integrated;
    s.maxStepsPerSegment = 1000000;
    return s;
}
// The bar on one simulation: every cycle's movement error within 1 % or 0.02 deg^2 s, metabolic
// rate within 0.5 %, RMS knee angle within 0.1 deg.
void expectWithinTheBar(const KneeExtensionTask::Result& run, const KneeExtensionTask::Result& ref, const char* what) {
    ASSERT_EQ(run.time_s.size(), ref.time_s.size()) << what;
    const double angle = rms(run.kneeAngle_deg, ref.kneeAngle_deg);
    const double energy = run.metabolicRate_W / ref.metabolicRate_W - 1;
    double worst = 0;
    for (std::size_t k = 0; k < ref.movementError_deg2s.size(); ++k) {
        const double d = std::fabs(run.movementError_deg2s[k] - ref.movementError_deg2s[k]);
        worst = std::max(worst, d / ref.movementError_deg2s[k]);
        EXPECT_TRUE(d <= 0.01 * ref.movementError_deg2s[k] || d <= 0.02) << what << ": cycle " << k;
    }
    std::printf("%s: RMS knee angle %.4f deg, metabolic rate %+.3f %%, movement error %.3f %% at worst\n", what, angle,
                100 * energy, 100 * worst);
    EXPECT_LE(angle, 0.1) << what;
    EXPECT_LE(std::fabs(energy), 0.005) << what;
}
}  // namespace

// The defaults on the typical set, against the accuracy bar's reference (the bar's other sets
// and the population ranking: tests/python/test_engine_accuracy.py, docs/benchmarks.md).
TEST(KneeExtensionTask, DefaultTolerancesMeetTheAccuracyBar) {
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 1e-3;
    const std::vector<double> p = task().getTypicalParameterSet();
    expectWithinTheBar(task().simulate(p, s), task().simulate(p, reference(s)), "default settings");
}

// The pure Simbody path (every right-hand side realizing the System, U_eff integrated, the
// rise/fall switches left to the error control) and the compiled one give the same results
// within the accuracy bar; so does each of the compiled path's parts switched off alone.
TEST(KneeExtensionTask, TheSimbodyPathAndTheCompiledPathAgree) {
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 1e-3;
    const std::vector<double> p = task().getTypicalParameterSet();
    const KneeExtensionTask::Result ref = task().simulate(p, reference(s));
    KneeExtensionTask::Settings simbody = s;
    simbody.rightHandSide = KneeExtensionTask::RightHandSide::Simbody;
    simbody.effectiveExcitation = KneeExtensionTask::EffectiveExcitation::Integrated;
    const KneeExtensionTask::Result a = task().simulate(p, simbody);
    EXPECT_EQ(a.numImposedEffectiveExcitations, 0);
    expectWithinTheBar(a, ref, "Simbody right-hand side");
    KneeExtensionTask::Settings integrated = s;
    integrated.effectiveExcitation = KneeExtensionTask::EffectiveExcitation::Integrated;
    expectWithinTheBar(task().simulate(p, integrated), ref, "compiled, U_eff integrated");
    KneeExtensionTask::Settings unlocated = s;
    unlocated.locateRiseFallSwitches = false;
    expectWithinTheBar(task().simulate(p, unlocated), ref, "compiled, rise/fall switches not located");
}

// Located rise/fall switches make tight runs agree whatever the path: with VL's onset 3 ms early
// (a falling VM edge then meets f_int = f_eff), the compiled path with U_eff exact and a 10 us
// first step once crept through thousands of failed steps at 1e-7 and ended on a wrong motion
// (a last-cycle movement error of 353 against 13.4 deg^2 s).
TEST(KneeExtensionTask, TightRunsAgreeWhateverTheEffectiveExcitationAndFirstStep) {
    std::vector<double> p = task().getTypicalParameterSet();
    p[3 * task().getModel().getMuscleIndex("VL") + 1] -= 3e-3;
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 0;
    s.relativeTolerance = s.absoluteTolerance = 1e-7;
    s.fascicleVelocityToleranceFactor = 1;
    std::vector<double> last;
    for (auto e : {KneeExtensionTask::EffectiveExcitation::Exact, KneeExtensionTask::EffectiveExcitation::Integrated})
        for (double h0 : {1e-5, 1.0}) {
            s.effectiveExcitation = e;
            s.restartStep_s = h0;
            last.push_back(task().simulate(p, s).movementError_deg2s.back());
        }
    for (double v : last) EXPECT_NEAR(v, last[0], 1e-3 * last[0]);
}

// CVODE, Simbody's CPodes and Runge-Kutta-Merson integrate the same model to the same result.
TEST(KneeExtensionTask, TheThreeIntegratorsAgree) {
    KneeExtensionTask::Settings s = at23W();
    s.numCycles = 1;
    s.outputInterval_s = 1e-3;
    s.relativeTolerance = s.absoluteTolerance = 1e-6;
    const std::vector<double> p = task().getTypicalParameterSet();
    const KneeExtensionTask::Result cvode = task().simulate(p, s);
    for (auto integ : {KneeExtensionTask::Integrator::CPodes, KneeExtensionTask::Integrator::RungeKuttaMerson}) {
        s.integrator = integ;
        s.accuracy = 1e-5;
        const KneeExtensionTask::Result r = task().simulate(p, s);
        ASSERT_EQ(r.time_s.size(), cvode.time_s.size());
        const double angle = rms(r.kneeAngle_deg, cvode.kneeAngle_deg);
        std::printf("%s vs cvode: RMS knee angle %.4f deg, metabolic rate %.2e, ergometer %.2e\n",
                    KneeExtensionTask::getIntegratorName(integ).c_str(), angle,
                    r.metabolicRate_W / cvode.metabolicRate_W - 1, r.ergometerMeanPower_W / cvode.ergometerMeanPower_W - 1);
        EXPECT_LE(angle, 0.02);
        EXPECT_NEAR(r.metabolicRate_W, cvode.metabolicRate_W, 1e-3 * cvode.metabolicRate_W);
        EXPECT_NEAR(r.movementError_deg2s[0], cvode.movementError_deg2s[0], 1e-3 * cvode.movementError_deg2s[0]);
        // Each realization counted once: Runge-Kutta-Merson evaluates 5 stages per step attempt
        // and CPodes at most a few per step (its Newton iterations), so the count lies within
        // a small multiple of the steps. (Simbody's own count runs on across the restarts at
        // the stops; summed per segment it once reached more than 200 per step.)
        EXPECT_GE(r.numRhsEvaluations, integ == KneeExtensionTask::Integrator::RungeKuttaMerson ? 5 * r.numSteps
                                                                                                : r.numSteps);
        EXPECT_LE(r.numRhsEvaluations, 20 * r.numSteps);
    }
}

// Recording the steps (Settings::recordSteps) leaves every result as it is, bit for bit, and
// records one increasing time per internal step and the restarts at every stop. Simbody's
// integrators refuse it.
TEST(KneeExtensionTask, RecordingTheStepsChangesNothing) {
    const std::vector<double> p = task().getTypicalParameterSet();
    KneeExtensionTask::Settings s = at23W();
    s.numCycles = 1;
    const KneeExtensionTask::Result plain = task().simulate(p, s);
    s.recordSteps = true;
    const KneeExtensionTask::Result rec = task().simulate(p, s);
    EXPECT_TRUE(plain.stepTimes_s.empty() && plain.restartTimes_s.empty());
    EXPECT_EQ(rec.numSteps, plain.numSteps);
    EXPECT_EQ(rec.metabolicRate_W, plain.metabolicRate_W);
    EXPECT_EQ(rec.movementError_deg2s, plain.movementError_deg2s);
    EXPECT_EQ(rec.kneeAngle_deg, plain.kneeAngle_deg);
    EXPECT_EQ(long(rec.stepTimes_s.size()), rec.numSteps);
    EXPECT_EQ(long(rec.restartTimes_s.size()), rec.numRestarts);
    EXPECT_TRUE(std::is_sorted(rec.stepTimes_s.begin(), rec.stepTimes_s.end()));
    EXPECT_TRUE(std::is_sorted(rec.restartTimes_s.begin(), rec.restartTimes_s.end()));
    ASSERT_FALSE(rec.stepTimes_s.empty());
    EXPECT_GT(rec.stepTimes_s.front(), 0.0);
    EXPECT_NEAR(rec.stepTimes_s.back(), 1.0, 1e-9);  // one cycle of 1 s
    EXPECT_EQ(rec.restartTimes_s.front(), 0.0);
    for (auto integ : {KneeExtensionTask::Integrator::CPodes, KneeExtensionTask::Integrator::RungeKuttaMerson}) {
        s.integrator = integ;
        try {
            task().simulate(p, s);
            ADD_FAILURE() << "record_steps accepted for " << KneeExtensionTask::getIntegratorName(integ);
        } catch (const InvalidParameter& e) {
            EXPECT_NE(std::string(e.what()).find("record_steps"), std::string::npos) << e.what();
        }
    }
}

// Batches give the same numbers, bit for bit, as one-at-a-time simulations, for any thread count.
TEST(KneeExtensionTask, BatchEqualsSerialBitForBit) {
    const std::vector<double> base = task().getTypicalParameterSet();
    const int n = 5, cols = int(base.size());
    std::vector<double> P;
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < cols; ++c) P.push_back(c % 3 == 0 ? std::min(1.0, base[c] * (0.8 + 0.1 * i)) : base[c]);
    KneeExtensionTask::Settings s = at23W();
    const KneeExtensionTask::BatchResult one = task().simulateBatch(P.data(), n, cols, s, 1);
    const KneeExtensionTask::BatchResult two = task().simulateBatch(P.data(), n, cols, s, 2);
    const KneeExtensionTask::BatchResult many = task().simulateBatch(P.data(), n, cols, s, 4);
    s.outputInterval_s = 0;
    for (int i = 0; i < n; ++i) {
        const KneeExtensionTask::Result r =
            task().simulate(std::vector<double>(P.begin() + i * cols, P.begin() + (i + 1) * cols), s);
        ASSERT_EQ(one.status[i], 0) << one.errors[i];
        EXPECT_EQ(one.metabolicRate_W[i], r.metabolicRate_W);
        EXPECT_EQ(one.totalMovementError_deg2s[i], r.totalMovementError_deg2s);
        for (auto* b : {&two, &many}) {
            EXPECT_EQ(b->metabolicRate_W[i], one.metabolicRate_W[i]);
            EXPECT_EQ(b->ergometerMeanPower_W[i], one.ergometerMeanPower_W[i]);
            for (int k = 0; k < one.numCycles; ++k)
                EXPECT_EQ(b->movementError_deg2s[i * one.numCycles + k], one.movementError_deg2s[i * one.numCycles + k]);
            for (int j = 0; j < one.numMuscles; ++j)
                EXPECT_EQ(b->muscleMetabolicRate_W[i * one.numMuscles + j], one.muscleMetabolicRate_W[i * one.numMuscles + j]);
        }
    }
    // The time series do not change the summaries either.
    s.outputInterval_s = 0.01;
    const KneeExtensionTask::Result sampled =
        task().simulate(std::vector<double>(P.begin(), P.begin() + cols), s);
    EXPECT_EQ(sampled.metabolicRate_W, one.metabolicRate_W[0]);
}

// Moving a pulse edge by 1 ms changes the results smoothly: edges (and the path geometry's
// switching angles) are integrated exactly, so the default-tolerance results follow the
// tight-tolerance ones with a near-constant offset and no step-size jumps between neighbours.
// VL's pulse in the typical set wraps across the period's end (onset 0.785 s, end 0.483 s of
// the next period), so both its rising edge (onset) and its falling edge (duration) are moved.
namespace {
void expectSmoothUnderEdgeShift(int column, const char* what, double minStep_W) {
    const std::vector<double> base = task().getTypicalParameterSet();
    const int vl = task().getModel().getMuscleIndex("VL");
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 0;
    KneeExtensionTask::Settings tight = s;
    tight.relativeTolerance = tight.absoluteTolerance = 1e-7;
    tight.fascicleVelocityToleranceFactor = 1;
    const int K = 7;
    std::vector<double> E, Eref, err, errRef;
    for (int k = 0; k < K; ++k) {
        std::vector<double> p = base;
        p[3 * vl + column] += 1e-3 * (k - K / 2);
        const KneeExtensionTask::Result r = task().simulate(p, s), ref = task().simulate(p, tight);
        E.push_back(r.metabolicRate_W);
        Eref.push_back(ref.metabolicRate_W);
        err.push_back(r.movementError_deg2s.back());
        errRef.push_back(ref.movementError_deg2s.back());
    }
    auto scatter = [&](const std::vector<double>& f, const std::vector<double>& g) {
        double mean = 0, worst = 0;
        for (int k = 0; k < K; ++k) mean += (f[k] - g[k]) / K;
        for (int k = 0; k < K; ++k) worst = std::max(worst, std::fabs(f[k] - g[k] - mean));
        return worst;
    };
    double step = 0;  // the mean change of the metabolic rate per 1 ms of the edge
    for (int k = 0; k + 1 < K; ++k) step += std::fabs(Eref[k + 1] - Eref[k]) / (K - 1);
    const double noiseE = scatter(E, Eref), noiseErr = scatter(err, errRef);
    std::printf("VL %s -3..+3 ms: metabolic rate changes %.3f W per ms; step-size scatter %.3f W; "
                "movement error scatter %.4f deg^2 s of %.2f\n", what, step, noiseE, noiseErr, errRef[K / 2]);
    EXPECT_GT(step, minStep_W) << what;        // the edge matters ...
    // ... and numerical scatter stays well below its effect, or (for an edge that matters little,
    // as the end of VL's pulse: the muscle is relaxing) below a tenth of the 0.5 % accuracy bar.
    EXPECT_LE(noiseE, std::max(0.25 * step, 5e-4 * Eref[K / 2])) << what;
    // Without the geometry regions the path-length jumps gave 2.3 % at a 1e-8 tolerance.
    EXPECT_LE(noiseErr, 0.01 * errRef[K / 2]) << what;
}
}  // namespace

TEST(KneeExtensionTask, MovingAPulseEdgeByOneMillisecondChangesResultsSmoothly) {
    expectSmoothUnderEdgeShift(1, "onset (rising edge)", 0.1);
}

TEST(KneeExtensionTask, MovingAFallingPulseEdgeByOneMillisecondChangesResultsSmoothly) {
    expectSmoothUnderEdgeShift(2, "duration (falling edge)", 0.01);
}

// A sampled time series runs through the same exact-edge machinery as the pulse. (1) A series
// through the knots of a ramp is the ramp: the same breakpoints and values, so the same steps
// and numbers bit for bit. (2) The typical set's pulses, resampled as trapezoids with 0.1 ms
// ramps centred on each edge (the same area), must give nearly the pulses' answer, and the
// driver must stop at every knot.
TEST(KneeExtensionTask, ASampledExcitationIsIntegratedLikeTheEquivalentPulse) {
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 0;
    s.recordSteps = true;
    const double tEnd = s.numCycles * task().getPeriod();
    std::vector<Excitation> ramps(task().getNumMuscles(), Excitation::ramp(0.3, 0.05, 1.7, 0.25));
    std::vector<Excitation> sampledRamps(task().getNumMuscles(), Excitation::sampled({0.3, 1.7}, {0.05, 0.25}));
    const KneeExtensionTask::Result a = task().simulate(ramps, s), b = task().simulate(sampledRamps, s);
    EXPECT_EQ(a.numSteps, b.numSteps);
    EXPECT_EQ(a.metabolicRate_W, b.metabolicRate_W);
    EXPECT_EQ(a.movementError_deg2s, b.movementError_deg2s);

    const std::vector<Excitation> pulses = task().makeExcitations(task().getTypicalParameterSet());
    const double h = 5e-5;
    std::vector<Excitation> trapezoids;
    std::vector<double> knots;
    std::size_t edges = 0;
    for (const Excitation& e : pulses) {
        std::vector<double> t{0.0}, u{e.getValue(0.0)};
        for (double edge : e.getBreakpoints(0.0, tEnd)) {
            for (double tk : {edge - h, edge + h}) {
                t.push_back(tk);
                u.push_back(e.getValue(tk));
                knots.push_back(tk);
            }
            ++edges;
        }
        t.push_back(tEnd);
        u.push_back(e.getValue(tEnd));
        trapezoids.push_back(Excitation::sampled(t, u));
    }
    const KneeExtensionTask::Result pr = task().simulate(pulses, s), tr = task().simulate(trapezoids, s);
    std::printf("pulses: %.4f W, %.4f deg^2 s, %ld steps, %ld restarts; 0.1 ms trapezoids: %.4f W, %.4f deg^2 s, "
                "%ld steps, %ld restarts (%zu edges)\n",
                pr.metabolicRate_W, pr.movementError_deg2s.back(), pr.numSteps, pr.numRestarts, tr.metabolicRate_W,
                tr.movementError_deg2s.back(), tr.numSteps, tr.numRestarts, edges);
    EXPECT_GT(edges, 50u);
    for (double tk : knots) {
        const bool stopped = std::any_of(tr.restartTimes_s.begin(), tr.restartTimes_s.end(),
                                         [&](double r) { return std::fabs(r - tk) < 1e-12; });
        EXPECT_TRUE(stopped) << "no restart at the knot t = " << tk;
    }
    EXPECT_NEAR(tr.metabolicRate_W, pr.metabolicRate_W, 2e-3 * pr.metabolicRate_W);
    EXPECT_NEAR(tr.movementError_deg2s.back(), pr.movementError_deg2s.back(), 0.01 * pr.movementError_deg2s.back());
}

// The Newton systems are solved exactly at every tolerance. With SPGMR (10 Krylov vectors) as
// the linear solver, the 1e-7 run of this input (VL onset 5 ms later than the typical set's)
// ended at a movement error of 26.9 deg^2 s against 13.3 at the default tolerance and 13.3 for
// its neighbours: a tight reference must not be the less reliable run.
TEST(KneeExtensionTask, TightToleranceAgreesWithDefaultAtLateVastusLateralisOnset) {
    std::vector<double> p = task().getTypicalParameterSet();
    p[3 * task().getModel().getMuscleIndex("VL") + 1] += 5e-3;
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 0;
    KneeExtensionTask::Settings tight = s;
    tight.relativeTolerance = tight.absoluteTolerance = 1e-7;
    tight.fascicleVelocityToleranceFactor = 1;
    const KneeExtensionTask::Result r = task().simulate(p, s), ref = task().simulate(p, tight);
    std::printf("VL onset +5 ms: movement error %.4f (default) vs %.4f (1e-7) deg^2 s, metabolic rate %.3f vs %.3f W\n",
                r.movementError_deg2s.back(), ref.movementError_deg2s.back(), r.metabolicRate_W, ref.metabolicRate_W);
    EXPECT_NEAR(r.movementError_deg2s.back(), ref.movementError_deg2s.back(), 0.01 * ref.movementError_deg2s.back());
    EXPECT_NEAR(r.metabolicRate_W, ref.metabolicRate_W, 0.005 * ref.metabolicRate_W);
}

TEST(KneeExtensionTask, BadParametersAreNamed) {
    std::vector<double> p = task().getTypicalParameterSet();
    auto expectBad = [&](std::vector<double> q, const std::string& name) {
        try {
            task().makeExcitations(q);
            FAIL() << "no exception for " << name;
        } catch (const InvalidParameter& e) {
            EXPECT_NE(e.getParameterName().find(name), std::string::npos) << e.what();
        }
    };
    std::vector<double> q = p;
    q[0] = 1.2;
    expectBad(q, "VL amplitude");
    q = p;
    q[4] = -0.5;  // VI phase at -T/2 is excluded
    expectBad(q, "VI phase_s");
    q = p;
    q[8] = 1.01;
    expectBad(q, "VM duration_s");
    q = p;
    q[1] = std::numeric_limits<double>::quiet_NaN();
    expectBad(q, "VL phase_s");
    expectBad(std::vector<double>(38, 0.0), "number of excitation parameters");
    EXPECT_EQ(task().makeExcitations(std::vector<double>(12, 0.0)).size(), 13u);

    // A batch checks every row before it runs any, and names the row.
    std::vector<double> P(2 * 39, 0.0);
    P[39 + 2] = std::numeric_limits<double>::quiet_NaN();
    try {
        task().simulateBatch(P.data(), 2, 39, at23W(), 1);
        FAIL() << "no exception";
    } catch (const InvalidParameter& e) {
        EXPECT_NE(std::string(e.what()).find("parameter set 1"), std::string::npos) << e.what();
    }
    EXPECT_THROW(task().simulateBatch(P.data(), 2, 7, at23W(), 1), InvalidParameter);
    KneeExtensionTask::Settings s = at23W();
    s.numCycles = 0;
    EXPECT_THROW(task().simulate(p, s), InvalidParameter);
    EXPECT_THROW(KneeExtensionTask::parseIntegrator("euler"), InvalidParameter);
}

// Full quadriceps drive hyperextends the knee until the vasti leave their valid fascicle-length
// range: a clear IntegrationFailure with the time and state; in a batch, only that row fails.
TEST(KneeExtensionTask, AFailedIntegrationIsReportedWithTimeAndState) {
    // Full quadriceps drive on the unloaded ergometer hyperextends the knee until a vastus's
    // fascicle leaves the model's valid range (0.3 L0, near 0.46 s). (Against the 23.5 W load the
    // leg stops at 177 deg and the run completes, now that the rise/fall switches are located:
    // before, CVODE crept to a stall there too.)
    const std::vector<double> full = fullQuadricepsDrive();
    KneeExtensionTask::Settings s = at23W();
    s.load_W = 0;
    s.outputInterval_s = 0;
    try {
        task().simulate(full, s);
        FAIL() << "no exception";
    } catch (const IntegrationFailure& e) {
        EXPECT_GT(e.getTime(), 0.0);
        EXPECT_LT(e.getTime(), 3.0);
        EXPECT_EQ(e.getState().size(), e.getStateNames().size());
        EXPECT_EQ(e.getStateNames()[0], "knee_angle_r");
        EXPECT_NE(std::string(e.what()).find("valid"), std::string::npos) << e.what();
    }
    std::vector<double> P = task().getTypicalParameterSet();
    P.insert(P.end(), full.begin(), full.end());
    const KneeExtensionTask::BatchResult b = task().simulateBatch(P.data(), 2, 39, s, 2);
    EXPECT_EQ(b.status[0], 0);
    EXPECT_EQ(b.status[1], 1);
    EXPECT_TRUE(std::isnan(b.metabolicRate_W[1]));
    EXPECT_FALSE(b.errors[1].empty());
    EXPECT_TRUE(std::isfinite(b.metabolicRate_W[0]));
}

// The same input through Simbody's integrators: they stall near 2.66 s (CPodes' step shrinks
// below t's resolution, Runge-Kutta-Merson cannot advance), and either way the error is an
// IntegrationFailure named for the integrator, with the time and the state.
TEST(KneeExtensionTask, AFailedIntegrationIsReportedByEveryIntegrator) {
    const std::vector<double> full = fullQuadricepsDrive();
    for (auto integrator : {KneeExtensionTask::Integrator::CPodes, KneeExtensionTask::Integrator::RungeKuttaMerson}) {
        KneeExtensionTask::Settings s = at23W();
        s.outputInterval_s = 0;
        s.integrator = integrator;
        s.maxStepsPerSegment = 3000;  // both stall near 2.66 s; fail there quickly
        const std::string name = KneeExtensionTask::getIntegratorName(integrator);
        try {
            task().simulate(full, s);
            FAIL() << "no exception with " << name;
        } catch (const IntegrationFailure& e) {
            std::printf("%s: %s (t = %.4f s)\n", name.c_str(), e.what(), e.getTime());
            EXPECT_NE(std::string(e.what()).find("knee task (" + name + ")"), std::string::npos) << e.what();
            EXPECT_GT(e.getTime(), 0.0);
            EXPECT_LT(e.getTime(), 3.0);
            EXPECT_EQ(e.getState().size(), e.getStateNames().size());
            EXPECT_EQ(e.getStateNames()[0], "knee_angle_r");
        }
    }
}

// Without excitation no motor unit is recruited: no metabolic energy at all, and the leg hangs
// near 90 deg, moved only by the passive muscles and gravity.
TEST(KneeExtensionTask, ThePassiveLegUsesNoEnergy) {
    KneeExtensionTask::Settings s;
    s.numCycles = 1;
    const KneeExtensionTask::Result r = task().simulate(std::vector<double>(39, 0.0), s);
    EXPECT_EQ(r.metabolicRate_W, 0.0);
    double lo = 1e9, hi = -1e9;
    for (double a : r.kneeAngle_deg) {
        lo = std::min(lo, a);
        hi = std::max(hi, a);
    }
    std::printf("passive leg: knee between %.2f and %.2f deg\n", lo, hi);
    EXPECT_GT(lo, 80.0);
    EXPECT_LT(hi, 100.0);
}

// Natural-discrete recruitment in the compiled CVODE path (NestedArrowheadJacobian: each muscle's
// motor units eliminated onto its x, v, Y, each muscle onto the knee's q, u).
namespace {
const KneeExtensionTask& discreteTask(int unitsPerFiberType) {
    auto make = [](int units) {
        Tsianos2012Muscle::Options o;
        o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
        o.unitsPerFiberType = units;
        return std::make_unique<KneeExtensionTask>(KneeModel::getDefault(), o);
    };
    static const std::unique_ptr<KneeExtensionTask> two = make(2), ten = make(10);
    return unitsPerFiberType == 2 ? *two : *ten;
}
}  // namespace

// With 10 motor units per fibre type, the default settings meet the engine's accuracy bar on the
// typical set against a 1e-9 reference of the same discrete model (measured: RMS knee angle 0.015
// deg, metabolic rate -0.044 %, movement error 0.19 % at worst; docs/benchmarks.md has the bar's
// other sets and its population).
TEST(KneeExtensionTask, DiscreteRecruitmentMeetsTheAccuracyBarOfItsOwnReference) {
    const KneeExtensionTask& t = discreteTask(10);
    EXPECT_EQ(t.getMuscle(0).getNumStates(), 53);  // x, v, Y, 10 slow units x 2, 10 fast x 3
    KneeExtensionTask::Settings s = at23W();
    s.outputInterval_s = 1e-3;
    const std::vector<double> p = t.getTypicalParameterSet();
    const KneeExtensionTask::Result run = t.simulate(p, s);
    std::printf("10 units per type: %ld steps, %ld right-hand sides, %ld Jacobians, %ld restarts\n", run.numSteps,
                run.numRhsEvaluations, run.numJacobianEvaluations, run.numRestarts);
    EXPECT_GT(run.numJacobianEvaluations, 0);  // CVODE's Newton systems, by the structured solve
    expectWithinTheBar(run, t.simulate(p, reference(s)), "natural discrete, 10 units per type");
}

// The compiled path (closed-form dynamics, nested block solve, rise/fall switches located) and
// the Simbody path integrated by Simbody's CPodes (dense Newton matrices, every right-hand side
// a realization of the System, the switches left to its error control) agree at tight
// tolerances: one cycle, 2 units per fibre type (CPodes' dense Jacobians of the 264 states take
// seconds), both at 1e-8. Measured: movement error 6.2e-5, metabolic rate 1.3e-6 and the knee
// angle 5.3e-4 deg (RMS) apart.
TEST(KneeExtensionTask, DiscreteRecruitmentAgreesWithTheSimbodyPathAndCPodes) {
    const KneeExtensionTask& t = discreteTask(2);
    KneeExtensionTask::Settings s = at23W();
    s.numCycles = 1;
    s.outputInterval_s = 1e-3;
    s.relativeTolerance = s.absoluteTolerance = 1e-8;
    s.fascicleVelocityToleranceFactor = 1;
    const std::vector<double> p = t.getTypicalParameterSet();
    const KneeExtensionTask::Result compiled = t.simulate(p, s);
    s.integrator = KneeExtensionTask::Integrator::CPodes;
    s.accuracy = 1e-8;
    const KneeExtensionTask::Result cpodes = t.simulate(p, s);
    ASSERT_EQ(cpodes.time_s.size(), compiled.time_s.size());
    const double angle = rms(cpodes.kneeAngle_deg, compiled.kneeAngle_deg);
    const double error = cpodes.movementError_deg2s[0] / compiled.movementError_deg2s[0] - 1;
    const double energy = cpodes.metabolicRate_W / compiled.metabolicRate_W - 1;
    std::printf("2 units per type, CPodes vs compiled at 1e-8: RMS knee angle %.2e deg, movement error %.2e, "
                "metabolic rate %.2e\n", angle, error, energy);
    EXPECT_LE(angle, 1e-3);
    EXPECT_LE(std::fabs(error), 2e-4);
    EXPECT_LE(std::fabs(energy), 2e-5);
}

// A batch of discrete-recruitment sets equals its serial runs bit for bit, and an out-of-range
// pool size is refused naming the parameter and its value.
TEST(KneeExtensionTask, DiscreteRecruitmentBatchesAndBadPoolSizes) {
    const KneeExtensionTask& t = discreteTask(2);
    std::vector<double> P = t.getTypicalParameterSet();
    const int cols = int(P.size());
    for (int c = 0; c < cols; ++c) P.push_back(c % 3 == 0 ? 0.9 * P[c] : P[c]);
    KneeExtensionTask::Settings s = at23W();
    s.numCycles = 2;
    s.outputInterval_s = 0;
    const KneeExtensionTask::BatchResult b = t.simulateBatch(P.data(), 2, cols, s, 2);
    for (int i = 0; i < 2; ++i) {
        ASSERT_EQ(b.status[i], 0) << b.errors[i];
        const KneeExtensionTask::Result r = t.simulate(std::vector<double>(P.begin() + i * cols, P.begin() + (i + 1) * cols), s);
        EXPECT_EQ(b.metabolicRate_W[i], r.metabolicRate_W);
        EXPECT_EQ(b.totalMovementError_deg2s[i], r.totalMovementError_deg2s);
    }
    for (int units : {0, -3, 100001}) {
        Tsianos2012Muscle::Options o;
        o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
        o.unitsPerFiberType = units;
        try {
            KneeExtensionTask bad(KneeModel::getDefault(), o);
            ADD_FAILURE() << "units_per_fiber_type " << units << " accepted";
        } catch (const InvalidParameter& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("units_per_fiber_type"), std::string::npos) << what;
            EXPECT_NE(what.find(std::to_string(units)), std::string::npos) << what;
        }
    }
}
