// The study's pulse parameters (PulseParameterLayout) on the knee task: where each value lives in
// the full and quadriceps-only vectors, the ranges, the optimizers' closed box, and that a
// 12-value set drives exactly the quadriceps.
#include "vo2sim/InvalidParameter.h"
#include "vo2sim/KneeExtensionTask.h"
#include "vo2sim/PulseParameterLayout.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

using namespace vo2sim;

namespace {

const KneeExtensionTask& task() {
    static const KneeExtensionTask t;
    return t;
}

}  // namespace

TEST(PulseParameterLayout, TheFullLayoutIsThreeValuesPerModelMuscleInModelOrder) {
    const PulseParameterLayout full = task().getPulseLayout();
    ASSERT_EQ(full.getNumParameters(), 39);
    EXPECT_EQ(full.getMuscleCodes(), task().getMuscleCodes());
    EXPECT_EQ(full.getParameterNames()[3 * 12 + 1], task().getMuscleCodes()[12] + " phase_s");
    // T = 1 s in the study: amplitude [0, 1], phase (-0.5, 0.5], duration [0, 1].
    ASSERT_DOUBLE_EQ(task().getPeriod(), 1.0);
    for (int j = 0; j < 13; ++j) {
        EXPECT_EQ(full.getLowerBounds()[3 * j], 0.0);
        EXPECT_EQ(full.getLowerBounds()[3 * j + 1], -0.5);
        EXPECT_EQ(full.getLowerBounds()[3 * j + 2], 0.0);
        EXPECT_EQ(full.getUpperBounds()[3 * j], 1.0);
        EXPECT_EQ(full.getUpperBounds()[3 * j + 1], 0.5);
        EXPECT_EQ(full.getUpperBounds()[3 * j + 2], 1.0);
        EXPECT_GT(full.getSearchLowerBounds()[3 * j + 1], -0.5);
        EXPECT_LT(full.getSearchLowerBounds()[3 * j + 1], -0.5 + 1e-8);
    }
}

TEST(PulseParameterLayout, EveryCornerOfTheSearchBoxIsAValidSetAndTheExcludedPhaseIsNot) {
    const PulseParameterLayout full = task().getPulseLayout();
    EXPECT_NO_THROW(task().makeExcitations(full.getSearchLowerBounds()));
    EXPECT_NO_THROW(task().makeExcitations(full.getUpperBounds()));
    try {
        task().makeExcitations(full.getLowerBounds());
        ADD_FAILURE() << "a phase of -T/2 was accepted";
    } catch (const InvalidParameter& e) {
        EXPECT_EQ(e.getParameterName(), task().getMuscleCodes()[0] + " phase_s (parameters[1])");
    }
}

TEST(PulseParameterLayout, TheQuadricepsLayoutPlacesItsValuesAtTheirMuscles) {
    const PulseParameterLayout quad = task().getPulseLayout(true);
    ASSERT_EQ(quad.getNumParameters(), 12);
    ASSERT_EQ(quad.getMuscleCodes(), (std::vector<std::string>{"VL", "VI", "VM", "RF"}));
    std::vector<double> p(12);
    for (int i = 0; i < 12; ++i) p[i] = 0.01 * (i + 1);
    const std::vector<double> full = quad.expand(p);
    ASSERT_EQ(full.size(), 39u);
    const std::vector<std::string> codes = task().getMuscleCodes();
    for (int j = 0; j < 13; ++j) {
        const auto f = std::find(quad.getMuscleCodes().begin(), quad.getMuscleCodes().end(), codes[j]);
        for (int i = 0; i < 3; ++i) {
            const double expected = f == quad.getMuscleCodes().end()
                                        ? 0.0
                                        : p[3 * (f - quad.getMuscleCodes().begin()) + i];
            EXPECT_EQ(full[3 * j + i], expected) << codes[j] << " " << i;
        }
    }
    EXPECT_EQ(quad.select(full), p);
    // A 12-value set drives the quadriceps with their pulses and nothing else.
    const std::vector<Excitation> e = task().makeExcitations(p);
    const std::vector<Excitation> eFull = task().makeExcitations(full);
    for (int j = 0; j < 13; ++j)
        for (double t : {0.0, 0.013, 0.05, 0.3, 0.77})
            EXPECT_EQ(e[j].getValue(t), eFull[j].getValue(t)) << codes[j] << " at " << t;
    EXPECT_EQ(e[task().getModel().getMuscleIndex("VL")].getValue(0.03), 0.01);  // VL: 0.01 from 0.02 to 0.05 s
}

TEST(PulseParameterLayout, BadValuesAndCountsAreNamed) {
    const PulseParameterLayout quad = task().getPulseLayout(true);
    std::vector<double> p(12, 0.1);
    p[3 * 2 + 2] = 1.5;  // VM duration beyond T
    try {
        quad.checkParameters(p, "my optimizer");
        ADD_FAILURE() << "a duration of 1.5 T was accepted";
    } catch (const InvalidParameter& e) {
        EXPECT_EQ(e.getParameterName(), "VM duration_s (parameters[8])");
        EXPECT_NE(std::string(e.what()).find("my optimizer"), std::string::npos) << e.what();
    }
    EXPECT_THROW(quad.checkParameters(std::vector<double>(11, 0.1), "x"), InvalidParameter);
    EXPECT_THROW(quad.expand(std::vector<double>(39, 0.1)), InvalidParameter);
    EXPECT_THROW(quad.select(std::vector<double>(12, 0.1)), InvalidParameter);
    EXPECT_THROW(PulseParameterLayout({"A"}, {3}, 2, 1.0), InvalidParameter);
    EXPECT_THROW(PulseParameterLayout({"A"}, {0}, 2, 0.0), InvalidParameter);
}

TEST(PulseParameterLayout, ASetsSizeChoosesItsLayoutAndAnyOtherSizeNamesBoth) {
    // The study's two layouts: 3 values for each of the model's 13 muscles, or for the four
    // quadriceps alone (Tsianos & MacFadden 2016, Methods).
    const int all = 3 * task().getNumMuscles(), quadriceps = 3 * int(KneeExtensionTask::getQuadricepsCodes().size());
    ASSERT_EQ(all, 39);
    ASSERT_EQ(quadriceps, 12);
    EXPECT_EQ(task().getPulseLayoutOfSize(all).getMuscleCodes(), task().getMuscleCodes());
    EXPECT_EQ(task().getPulseLayoutOfSize(quadriceps).getMuscleCodes(), KneeExtensionTask::getQuadricepsCodes());
    try {
        task().getPulseLayoutOfSize(38, "my caller", "number of values");
        ADD_FAILURE() << "38 values were accepted";
    } catch (const InvalidParameter& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("my caller"), std::string::npos) << what;
        EXPECT_NE(what.find("number of values"), std::string::npos) << what;
        EXPECT_NE(what.find("39"), std::string::npos) << what;
        EXPECT_NE(what.find("12 (quadriceps VL VI VM RF only)"), std::string::npos) << what;
    }
}
