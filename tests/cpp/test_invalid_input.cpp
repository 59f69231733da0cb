// Invalid parameters and inputs raise InvalidParameter naming the parameter and its value.
#include <gtest/gtest.h>

#include <vo2sim/IntegrationFailure.h>
#include <vo2sim/InvalidParameter.h>
#include <vo2sim/MuscleExperiment.h>

#include <cmath>
#include <functional>
#include <limits>

using namespace vo2sim;

namespace {
void expectInvalid(const std::function<void()>& f, const std::string& name, const std::string& value) {
    try {
        f();
        ADD_FAILURE() << "no exception for " << name;
    } catch (const InvalidParameter& e) {
        EXPECT_EQ(e.getParameterName(), name) << e.what();
        EXPECT_NE(std::string(e.what()).find(value), std::string::npos) << e.what();
    }
}
MuscleParameters vl() { return MuscleParameters::getTsianos2016("VL"); }
const double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST(InvalidInput, MuscleParameters) {
    expectInvalid([] { auto p = vl(); p.maxIsometricForce = -5; Tsianos2012Muscle m(p); }, "F0_N", "-5");
    expectInvalid([] { auto p = vl(); p.optimalFiberLength = 0; Tsianos2012Muscle m(p); }, "L0_m", "= 0");
    expectInvalid([] { auto p = vl(); p.slowFraction = 1.2; Tsianos2012Muscle m(p); }, "slow_fraction", "1.2");
    expectInvalid([] { auto p = vl(); p.slowFraction = -0.1; Tsianos2012Muscle m(p); }, "slow_fraction", "-0.1");
    expectInvalid([] { auto p = vl(); p.tendonSlackLength = kNaN; Tsianos2012Muscle m(p); }, "tendon_slack_length_m", "nan");
    expectInvalid([] { auto p = vl(); p.fullRecruitmentExcitation = 0; Tsianos2012Muscle m(p); }, "Ur", "= 0");
    expectInvalid([] { auto p = vl(); p.tendonLengthAtF0OverSlack = 0.9; Tsianos2012Muscle m(p); },
                  "tendon_length_at_F0_over_slack", "0.9");
    expectInvalid([] { auto p = vl(); p.maxPathLength = kNaN; Tsianos2012Muscle m(p); }, "Lmax", "not given");
    expectInvalid([] { auto p = vl(); p.maxFascicleLength = -1; Tsianos2012Muscle m(p); }, "Lmax", "-1");
    expectInvalid([] { MuscleParameters::getTsianos2016("XX"); }, "muscle code", "XX");
    expectInvalid([] {
        Tsianos2012Muscle::Options o;
        o.recruitment = Tsianos2012Muscle::Recruitment::NaturalDiscrete;
        o.unitsPerFiberType = 0;
        Tsianos2012Muscle m(vl(), o);
    }, "units_per_fiber_type", "0");
    expectInvalid([] { parseRecruitment("continuous"); }, "recruitment", "continuous");
}

// Physically impossible values are refused with their range: Lmax = 0.1 had the isometric
// experiment at L0 report 204 F0; the knee model's own muscles (Lmax 0.84 to 1.88) stay valid.
TEST(InvalidInput, MuscleParametersOutsideTheirPhysicalRange) {
    expectInvalid([] { auto p = vl(); p.maxFascicleLength = 0.1; Tsianos2012Muscle m(p); }, "Lmax",
                  "gives a passive force of 203.09");
    expectInvalid([] { auto p = vl(); p.maxFascicleLength = 0.8; Tsianos2012Muscle m(p); }, "Lmax", "at most 1 F0");
    expectInvalid([] { auto p = vl(); p.maxFascicleLength = 3.5; Tsianos2012Muscle m(p); }, "Lmax", "(0, 3]");
    expectInvalid([] { auto p = vl(); p.maxIsometricForce = 1e300; Tsianos2012Muscle m(p); }, "F0_N", "(0, 20000]");
    expectInvalid([] { auto p = vl(); p.optimalFiberLength = 3; Tsianos2012Muscle m(p); }, "L0_m", "(0, 1]");
    expectInvalid([] { auto p = vl(); p.tendonLengthAtF0OverSlack = 2; Tsianos2012Muscle m(p); },
                  "tendon_length_at_F0_over_slack", "[1, 1.2]");
    expectInvalid([] { auto p = vl(); p.mass = 1e300; Tsianos2012Muscle m(p); }, "mass_kg", "(0, 10]");
    expectInvalid([] { auto p = vl(); p.maxPathLength = 0.18; Tsianos2012Muscle m(p); }, "path_length_max_m",
                  "gives Lmax = 0.26");
    for (const std::string& code : MuscleParameters::getTsianos2016Codes()) {
        auto p = MuscleParameters::getTsianos2016(code);
        if (std::isnan(p.maxPathLength)) p.maxFascicleLength = 1.3;
        EXPECT_NO_THROW(Tsianos2012Muscle m(p)) << code;
    }
}

TEST(InvalidInput, ExcitationAndLength) {
    expectInvalid([] { Excitation::constant(kNaN); }, "excitation", "nan");
    expectInvalid([] { Excitation::constant(1.5); }, "excitation", "1.5");
    expectInvalid([] { Excitation::pulse(0.5, 0.6, 0.2, 1.0); }, "phase_s", "0.6");
    expectInvalid([] { Excitation::pulse(0.5, 0.0, 1.2, 1.0); }, "duration_s", "1.2");
    expectInvalid([] { Excitation::pulse(0.5, 0.0, 0.2, 0.0); }, "period_s", "0");
    expectInvalid([] { Excitation::sampled({0, 1, 1}, {0, 0.5, 0.6}); }, "time_s[2]", "1");
    expectInvalid([] { Excitation::sampled({0, 1}, {0, kNaN}); }, "excitation[1]", "nan");
    expectInvalid([] { LengthTrajectory::constant(-0.1); }, "length_m", "-0.1");
    expectInvalid([] { LengthTrajectory::sinusoid(0.2, 0.3, 1.0); }, "amplitude_m", "0.3");
    const Tsianos2012Muscle m(vl());
    std::vector<double> y(m.getNumStates());
    m.calcRestingState(0.25, y.data());
    expectInvalid([&] { m.validateInputs({kNaN, 0.25}, "test"); }, "excitation", "nan");
    expectInvalid([&] { m.validateInputs({0.5, -1}, "test"); }, "musculotendon_length_m", "-1");
}

TEST(InvalidInput, LengthOutsideValidRange) {
    const Tsianos2012Muscle m(vl());
    // Far too short: even a slack tendon leaves the fascicle below 0.3 L0.
    expectInvalid([&] { m.calcPassiveEquilibriumFascicleLength(0.10); }, "musculotendon_length_m", "too short");
    expectInvalid([&] { m.calcPassiveEquilibriumFascicleLength(0.40); }, "musculotendon_length_m", "too long");
    expectInvalid([&] { std::vector<double> y(m.getNumStates()); m.calcSteadyIsometricState(1.0, 1.8, y.data()); },
                  "fascicle_length_norm", "1.8");
    // Starting inside the range, a length ramp that drags the fascicle beyond Lvalid fails
    // with the time and the reason.
    const MuscleExperiment e(m, Excitation::constant(0.0), LengthTrajectory::ramp(0.25, 0.0, 0.40, 0.5));
    try {
        e.simulate(0.6, 0.01);
        ADD_FAILURE() << "no exception";
    } catch (const IntegrationFailure& f) {
        EXPECT_NE(std::string(f.what()).find("outside the model's valid range"), std::string::npos) << f.what();
        EXPECT_GT(f.getTime(), 0.0);
        EXPECT_EQ(int(f.getState().size()), m.getNumStates());
    }
}

TEST(InvalidInput, ExperimentSettings) {
    const Tsianos2012Muscle m(vl());
    const MuscleExperiment e(m, Excitation::constant(0.5), LengthTrajectory::constant(0.25));
    expectInvalid([&] { e.simulate(-1, 0.01); }, "duration_s", "-1");
    expectInvalid([&] { e.simulate(1, 0); }, "output_interval_s", "0");
    expectInvalid([&] { e.simulate(1e6, 1); }, "duration_s", "(0, 3600] s");
    expectInvalid([&] { e.simulate(10, 1e-6); }, "output_interval_s", "more than 1e6");
    IntegratorSettings s;
    s.relativeTolerance = kNaN;
    expectInvalid([&] { e.simulate(1, 0.01, s); }, "relative_tolerance", "nan");
    MuscleExperiment e2 = e;
    expectInvalid([&] { e2.setInitialState({1, 2}); }, "initial state size", "2");
}
