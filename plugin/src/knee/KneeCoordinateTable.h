// Internal: the leg's geometry and dynamics as tabulated functions of the knee angle, for
// right-hand sides that evaluate them thousands of times per simulation.
#pragma once

#include "vo2sim/KneeJointDynamics.h"
#include "vo2sim/LegKinematics.h"

#include <functional>
#include <vector>

namespace vo2sim {
namespace detail {

/** Piecewise-cubic Hermite tables of the 13 path lengths L_j(q) in every geometry region and of
 * the joint's M(q), V(q) and J_e(q), each from its exact value and derivative at the knots
 * (LegKinematics, KneeJointDynamics). The table's derivative is that of its interpolant, so
 * moment arms stay the exact slopes of the tabulated lengths (and gravity the slope of the
 * potential energy): energy bookkeeping holds to round-off.
 *
 * The knots include every knot of the splines the geometry is made of (the knee joint's
 * translations and the moving path points), so each interval lies on one polynomial piece of
 * them, where the interpolation error falls as h^4 (h^3 for derivatives); between those, knots
 * are at most `maxStep_rad` apart, and an interval is bisected until the interpolant matches
 * the exact values and slopes at its quarter points within 1e-11 of each function's scale. Each region's table covers the region's angles within the
 * knee's range and `margin_rad` beyond them (trial states of a step that crosses a switching
 * angle are evaluated in the old region); outside, the exact functions are evaluated.
 * tests/cpp/test_knee_joint_dynamics.cpp checks the tables against the exact functions (and so
 * against Simbody) within 1e-9 relative. Immutable; thread-safe. */
class KneeCoordinateTable {
public:
    KneeCoordinateTable(const LegKinematics& kinematics, const KneeJointDynamics& dynamics,
                        double maxStep_rad = 0.05 * 3.14159265358979323846 / 180.0, double margin_rad = 0.1);

    /// As LegKinematics::calcAllPathLengthsInRegion.
    void calcPathLengths(double q, int region, double* L, double* dLdq) const;
    /// As KneeJointDynamics::calcTerms.
    KneeJointDynamics::Terms calcTerms(double q) const;

private:
    /// Functions f_k(q), k < width, tabulated on knots x_i with values and slopes.
    struct Table {
        std::vector<double> x;      // knots, increasing
        std::vector<double> f, df;  // knot i, function k at [i * width + k]
        int width = 0;
        double lo = 0, hi = 0;      // [x.front(), x.back()]
        double bucketWidth = 1;
        std::vector<int> bucket;    // first interval intersecting each bucket of the range
        bool covers(double q) const { return q >= lo && q <= hi; }
        int locate(double q) const;
        void evaluate(double q, double* value, double* slope) const;
    };
    static std::vector<double> makeKnots(double lo, double hi, const std::vector<double>& breaks, double maxStep);
    static void index(Table& t);
    /// Tabulate `exact` (values and slopes of t.width functions) on [lo, hi].
    static void build(Table& t, double lo, double hi, const std::vector<double>& breaks, double maxStep,
                      const std::function<void(double, double*, double*)>& exact);
    static void hermite(double t, double h, const double* f0, const double* g0, const double* f1, const double* g1,
                        int width, double* value, double* slope);

    const LegKinematics& m_kinematics;
    const KneeJointDynamics& m_dynamics;
    std::vector<Table> m_paths;  // per region
    Table m_joint;               // M, V, J_e
};

}  // namespace detail
}  // namespace vo2sim
