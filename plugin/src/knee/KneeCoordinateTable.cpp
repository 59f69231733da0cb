#include "knee/KneeCoordinateTable.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace vo2sim {
namespace detail {

namespace {

// The knots of a coordinate function of the knee coordinate (none for constant and linear ones).
void addKnots(const CoordinateFunction& f, std::vector<double>& out) {
    if (const SimmSpline* s = f.getSpline())
        for (double x : s->getX()) out.push_back(x);
}

}  // namespace

std::vector<double> KneeCoordinateTable::makeKnots(double lo, double hi, const std::vector<double>& breaks,
                                                   double maxStep) {
    std::vector<double> fixed = {lo, hi};
    for (double b : breaks)
        if (b > lo && b < hi) fixed.push_back(b);
    std::sort(fixed.begin(), fixed.end());
    std::vector<double> x;
    for (std::size_t i = 0; i + 1 < fixed.size(); ++i) {
        const double a = fixed[i], b = fixed[i + 1];
        if (b - a < 1e-12) continue;
        const int n = std::max(1, int(std::ceil((b - a) / maxStep)));
        for (int k = 0; k < n; ++k) x.push_back(a + (b - a) * k / n);
    }
    x.push_back(hi);
    return x;
}

void KneeCoordinateTable::index(Table& t) {
    t.lo = t.x.front();
    t.hi = t.x.back();
    // Buckets narrower than the smallest interval would be wasteful; the average one suffices
    // since locate() walks on from the bucket's first interval.
    const int intervals = int(t.x.size()) - 1;
    t.bucketWidth = (t.hi - t.lo) / intervals;
    t.bucket.assign(intervals + 1, 0);
    int i = 0;
    for (int b = 0; b <= intervals; ++b) {
        const double q = t.lo + b * t.bucketWidth;
        while (i + 1 < intervals && t.x[i + 1] <= q) ++i;
        t.bucket[b] = i;
    }
}

int KneeCoordinateTable::Table::locate(double q) const {
    const int intervals = int(x.size()) - 1;
    int b = int((q - lo) / bucketWidth);
    b = std::min(std::max(b, 0), intervals);
    int i = bucket[b];
    while (i + 1 < intervals && x[i + 1] <= q) ++i;
    return i;
}

void KneeCoordinateTable::hermite(double t, double h, const double* f0, const double* g0, const double* f1,
                                  const double* g1, int width, double* value, double* slope) {
    // Cubic Hermite basis on [0, 1] and its derivative (per unit t).
    const double t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    const double d00 = 6 * t2 - 6 * t, d10 = 3 * t2 - 4 * t + 1, d01 = -d00, d11 = 3 * t2 - 2 * t;
    for (int k = 0; k < width; ++k) {
        value[k] = h00 * f0[k] + h * h10 * g0[k] + h01 * f1[k] + h * h11 * g1[k];
        slope[k] = (d00 * f0[k] + d01 * f1[k]) / h + d10 * g0[k] + d11 * g1[k];
    }
}

void KneeCoordinateTable::Table::evaluate(double q, double* value, double* slope) const {
    const int i = locate(q);
    const double h = x[i + 1] - x[i];
    const double* f0 = &f[std::size_t(i) * width];
    const double* g0 = &df[std::size_t(i) * width];
    hermite((q - x[i]) / h, h, f0, g0, f0 + width, g0 + width, width, value, slope);
}

void KneeCoordinateTable::build(Table& t, double lo, double hi, const std::vector<double>& breaks, double maxStep,
                                const std::function<void(double, double*, double*)>& exact) {
    std::vector<double> x = makeKnots(lo, hi, breaks, maxStep);
    const int w = t.width;
    std::vector<double> f(w), df(w);
    auto sample = [&](double q, std::vector<double>& F, std::vector<double>& D) {
        F.resize(w);
        D.resize(w);
        exact(q, F.data(), D.data());
    };
    // Values at the initial knots give each function's scale (its largest value and slope).
    std::vector<std::vector<double>> F(x.size()), D(x.size());
    std::vector<double> scaleF(w, 0.0), scaleD(w, 0.0);
    for (std::size_t i = 0; i < x.size(); ++i) {
        sample(x[i], F[i], D[i]);
        for (int k = 0; k < w; ++k) {
            scaleF[k] = std::max(scaleF[k], std::fabs(F[i][k]));
            scaleD[k] = std::max(scaleD[k], std::fabs(D[i][k]));
        }
    }
    // Bisect every interval whose interpolant misses the function at its quarter points by more
    // than 1e-11 of the scale (where the geometry's higher derivatives are large: the quadriceps'
    // paths near full extension, beyond the task's range).
    t.x.clear();
    t.f.clear();
    t.df.clear();
    std::vector<double> value(w), slope(w), fe, de;
    std::function<void(double, const std::vector<double>&, const std::vector<double>&, double,
                       const std::vector<double>&, const std::vector<double>&, int)>
        refine = [&](double a, const std::vector<double>& Fa, const std::vector<double>& Da, double b,
                     const std::vector<double>& Fb, const std::vector<double>& Db, int depth) {
            bool ok = true;
            const double h = b - a;
            // The interpolant's slope carries the round-off of its values divided by h: a floor
            // below which bisecting makes it worse.
            const double eps = std::numeric_limits<double>::epsilon();
            for (double tq : {0.25, 0.5, 0.75}) {
                if (!ok || h < 1e-7) break;
                hermite(tq, h, Fa.data(), Da.data(), Fb.data(), Db.data(), w, value.data(), slope.data());
                sample(a + tq * h, fe, de);
                for (int k = 0; k < w && ok; ++k)
                    ok = std::fabs(value[k] - fe[k]) <= 1e-11 * scaleF[k] + 8 * eps * std::fabs(fe[k]) &&
                         std::fabs(slope[k] - de[k]) <= 1e-11 * scaleD[k] + 64 * eps * scaleF[k] / h;
            }
            if (ok || h < 1e-7) {
                t.x.push_back(a);
                t.f.insert(t.f.end(), Fa.begin(), Fa.end());
                t.df.insert(t.df.end(), Da.begin(), Da.end());
                return;
            }
            const double m = a + 0.5 * h;
            std::vector<double> Fm, Dm;
            sample(m, Fm, Dm);
            refine(a, Fa, Da, m, Fm, Dm, depth + 1);
            refine(m, Fm, Dm, b, Fb, Db, depth + 1);
        };
    for (std::size_t i = 0; i + 1 < x.size(); ++i) refine(x[i], F[i], D[i], x[i + 1], F[i + 1], D[i + 1], 0);
    t.x.push_back(x.back());
    t.f.insert(t.f.end(), F.back().begin(), F.back().end());
    t.df.insert(t.df.end(), D.back().begin(), D.back().end());
    index(t);
}

KneeCoordinateTable::KneeCoordinateTable(const LegKinematics& kin, const KneeJointDynamics& dyn, double maxStep,
                                         double margin)
    : m_kinematics(kin), m_dynamics(dyn) {
    const KneeModel& model = kin.getModel();
    const int knee = model.getKneeCoordinate();
    const KneeModel::Coordinate& kc = model.getCoordinates()[knee];
    std::vector<double> jointBreaks, pathBreaks;
    for (const KneeModel::TransformAxis& a : kin.getKneeJoint().axes)
        if (a.coordinate == knee) addKnots(a.function, jointBreaks);
    pathBreaks = jointBreaks;
    for (const KneeModel::Muscle& mu : model.getMuscles())
        for (const KneeModel::PathPoint& pp : mu.path)
            if (pp.type == KneeModel::PathPoint::Type::Moving)
                for (int c = 0; c < 3; ++c)
                    if (pp.xyzCoordinate[c] == knee) addKnots(pp.xyz[c], pathBreaks);

    const double lo = kc.rangeMin - margin, hi = kc.rangeMax + margin;
    // The joint: M, V, J_e with slopes dM/dq, -Q_g, dJ_e/dq.
    m_joint.width = 3;
    build(m_joint, lo, hi, jointBreaks, maxStep, [&](double q, double* f, double* df) {
        const KneeJointDynamics::Terms t = dyn.calcTerms(q);
        f[0] = t.mass;
        f[1] = t.potentialEnergy;
        f[2] = t.ergometerArm;
        df[0] = t.massDerivative;
        df[1] = -t.gravityForce;
        df[2] = t.ergometerArmDerivative;
    });

    const std::vector<double>& switches = kin.getSwitchingAngles();
    const int nm = int(model.getMuscles().size());
    for (int r = 0; r <= int(switches.size()); ++r) {
        const double a = r == 0 ? lo : std::max(lo, switches[r - 1] - margin);
        const double b = r == int(switches.size()) ? hi : std::min(hi, switches[r] + margin);
        Table t;
        t.width = nm;
        if (b > a) {
            build(t, a, b, pathBreaks, maxStep,
                  [&](double q, double* L, double* dL) { kin.calcAllPathLengthsInRegion(q, r, L, dL); });
        } else {
            t.lo = std::numeric_limits<double>::infinity();
            t.hi = -t.lo;  // covers nothing: outside the knee's range
        }
        m_paths.push_back(std::move(t));
    }
}

void KneeCoordinateTable::calcPathLengths(double q, int region, double* L, double* dLdq) const {
    const Table& t = m_paths[region];
    if (t.covers(q)) t.evaluate(q, L, dLdq);
    else m_kinematics.calcAllPathLengthsInRegion(q, region, L, dLdq);
}

KneeJointDynamics::Terms KneeCoordinateTable::calcTerms(double q) const {
    if (!m_joint.covers(q)) return m_dynamics.calcTerms(q);
    double f[3], df[3];
    m_joint.evaluate(q, f, df);
    KneeJointDynamics::Terms t;
    t.mass = f[0];
    t.massDerivative = df[0];
    t.potentialEnergy = f[1];
    t.gravityForce = -df[1];
    t.ergometerArm = f[2];
    t.ergometerArmDerivative = df[2];
    return t;
}

}  // namespace detail
}  // namespace vo2sim
