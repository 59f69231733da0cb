#include "vo2sim/KneeExtensionTask.h"

#include "numerics/BlockArrowheadJacobian.h"
#include "numerics/Breakpoints.h"
#include "numerics/CvodeSolver.h"
#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "vo2sim/IntegrationFailure.h"
#include "vo2sim/InvalidParameter.h"
#include "vo2sim/InvalidState.h"
#include "vo2sim/KneeExtensionSystem.h"
#include "vo2sim/KneeMusclePath.h"
#include "vo2sim/Tsianos2012MuscleForce.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

namespace vo2sim {

using namespace SimTK;

namespace {

const double kRadToDeg = 180.0 / SimTK::Pi;
constexpr int kMaxMuscleStates = 12;  // lumped muscle: 9 (+2 lagged recovery)

/// The task's own integrals, as z variables integrated with the rest of the state:
/// movement error (deg^2 s) and the energy the ergometer absorbs (J). Applies no force.
class KneeTaskIntegrals : public Force::Custom::Implementation {
public:
    enum { MovementError, ErgometerWork, Num };
    KneeTaskIntegrals(const GeneralForceSubsystem& forces, const KneeExtensionSystem& system,
                      const KneeModel::Task& task)
        : m_forces(forces), m_system(system), m_lo(task.kneeAngleMin_deg), m_hi(task.kneeAngleMax_deg),
          m_period(task.period_s) {}

    /// theta_d(t) (deg): the study's target sinusoid, starting at the flexed end.
    double calcTargetAngle_deg(double t) const {
        return 0.5 * (m_lo + m_hi) - 0.5 * (m_hi - m_lo) * std::cos(2.0 * Pi * t / m_period);
    }
    double get(const State& s, int which) const { return m_forces.getZ(s)[m_z0 + which]; }
    int getFirstSystemZIndex(const State& s) const { return int(m_forces.getZStart(s)) + m_z0; }

    void calcForce(const State&, Vector_<SpatialVec>&, Vector_<Vec3>&, Vector&) const override {}
    Real calcPotentialEnergy(const State&) const override { return 0; }
    void realizeTopology(State& s) const override { m_z0 = int(m_forces.allocateZ(s, Vector(int(Num), 0.0))); }
    void realizeAcceleration(const State& s) const override {
        Vector& zdot = m_forces.updZDot(s);
        const double e = KneeModel::toStudyAngle_deg(m_system.getKneeAngle(s)) - calcTargetAngle_deg(s.getTime());
        zdot[m_z0 + MovementError] = e * e;
        zdot[m_z0 + ErgometerWork] = m_system.getErgometer().calcAbsorbedPower(s);
    }

private:
    const GeneralForceSubsystem& m_forces;
    const KneeExtensionSystem& m_system;
    double m_lo, m_hi, m_period;
    mutable int m_z0 = -1;
};

std::string formatValue(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

// The parameter counts a set may have: 3 per muscle, or 12 with only the quadriceps free. One
// rule for a single set (makeExcitations) and a batch's columns (simulateBatch).
std::string parameterCountRequirement(int numMuscles) {
    return "must be " + std::to_string(3 * numMuscles) +
           " (amplitude, phase_s, duration_s per muscle) or 12 (quadriceps VL VI VM RF only)";
}

}  // namespace

// ------------------------------------------------------------------------------------------
// One System with its muscles: what a thread simulates on.

class KneeExtensionTask::Simulator {
public:
    Simulator(const KneeModel& model, const Tsianos2012Muscle::Options& options, const Tsianos2012Energetics& energetics,
              std::optional<EstablishedMuscleEnergetics::Model> established)
        : m_system(model), m_hasEstablished(established.has_value()) {
        const LegKinematics& kin = m_system.getKinematics();
        const auto& muscles = model.getMuscles();
        auto* geometry = new KneeMuscleGeometry(m_system.getForces(), kin, m_system.getShank());
        Force::Custom(m_system.updForces(), geometry);
        m_geometry = geometry;
        for (std::size_t j = 0; j < muscles.size(); ++j) {
            Tsianos2012Muscle muscle(muscles[j].parameters, options, FiberTypeDatabase::getHumanVM401(), energetics);
            auto path = std::make_shared<KneeMusclePath>(*geometry, int(j));
            std::shared_ptr<const EstablishedMuscleEnergetics> est;
            if (established) est = std::make_shared<const EstablishedMuscleEnergetics>(*established, muscle);
            auto* impl = new Tsianos2012MuscleForce(m_system.getForces(), muscle, path, Excitation::constant(0.0), est);
            Force::Custom(m_system.updForces(), impl);
            m_muscles.push_back(impl);
        }
        auto* integrals = new KneeTaskIntegrals(m_system.getForces(), m_system, model.getTask());
        Force::Custom(m_system.updForces(), integrals);
        m_integrals = integrals;
        m_system.updSystem().realizeTopology();
        State s = m_system.getSystem().getDefaultState();
        m_system.getSystem().realizeModel(s);
        for (const auto* m : m_muscles) m_zFirst.push_back(m->getFirstSystemZIndex(s));
        m_integralsZ = m_integrals->getFirstSystemZIndex(s);
    }

    const KneeExtensionSystem& getSystem() const { return m_system; }
    const std::vector<const Tsianos2012MuscleForce*>& getMuscles() const { return m_muscles; }

    Result run(const std::vector<Excitation>& excitations, const Settings& settings) const;

private:
    struct Snapshot {
        double time, movementError, ergometerWork, mechanicalEnergy;
        std::vector<std::array<double, Tsianos2012MuscleForce::NumIntegrals>> muscles;
    };
    Snapshot takeSnapshot(const State& s) const;
    void sample(const State& s, Result& r) const;
    std::vector<std::string> stateNames(const State& s) const;
    void integrateCvode(State& s, const std::vector<double>& breaks, const std::vector<double>& outputs,
                        const Settings& settings, Result& r, std::vector<Snapshot>& snaps) const;
    void integrateSimbody(State& s, const std::vector<double>& breaks, const std::vector<double>& outputs,
                          const Settings& settings, Result& r, std::vector<Snapshot>& snaps) const;
    void setIntervals(State& s, double a, double b) const {
        for (const auto* m : m_muscles) m->setExcitationInterval(s, a, b);
    }

    KneeExtensionSystem m_system;
    const KneeMuscleGeometry* m_geometry = nullptr;        // owned by its Force::Custom handle
    std::vector<const Tsianos2012MuscleForce*> m_muscles;  // owned by their Force::Custom handles
    const KneeTaskIntegrals* m_integrals = nullptr;
    bool m_hasEstablished = false;
    std::vector<int> m_zFirst;
    int m_integralsZ = -1;
};

KneeExtensionTask::Simulator::Snapshot KneeExtensionTask::Simulator::takeSnapshot(const State& s) const {
    Snapshot snap;
    snap.time = s.getTime();
    snap.movementError = m_integrals->get(s, KneeTaskIntegrals::MovementError);
    snap.ergometerWork = m_integrals->get(s, KneeTaskIntegrals::ErgometerWork);
    snap.mechanicalEnergy = m_system.calcMechanicalEnergy(s);
    for (const auto* m : m_muscles) {
        std::array<double, Tsianos2012MuscleForce::NumIntegrals> e;
        for (int i = 0; i < Tsianos2012MuscleForce::NumIntegrals; ++i)
            e[i] = m->getIntegral(s, Tsianos2012MuscleForce::Integral(i));
        snap.muscles.push_back(e);
    }
    return snap;
}

void KneeExtensionTask::Simulator::sample(const State& s, Result& r) const {
    m_system.getSystem().realize(s, Stage::Velocity);
    r.time_s.push_back(s.getTime());
    r.kneeAngle_deg.push_back(KneeModel::toStudyAngle_deg(m_system.getKneeAngle(s)));
    r.kneeSpeed_deg_s.push_back(m_system.getKneeSpeed(s) * kRadToDeg);
    r.targetAngle_deg.push_back(m_integrals->calcTargetAngle_deg(s.getTime()));
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        const Tsianos2012MuscleForce::Results& mr = m_muscles[j]->getResults(s);
        r.muscles[j].excitation.push_back(mr.excitation);
        r.muscles[j].tendonForce_N.push_back(mr.outputs.tendonForce);
        r.muscles[j].fascicleLength_norm.push_back(mr.outputs.fascicleLength);
        const Tsianos2012Muscle& mu = m_muscles[j]->getMuscle();
        MuscleResult& out = r.muscles[j];
        out.activation.push_back(mu.calcActiveState(mr.outputs));
        out.fascicleVelocity_L0_per_s.push_back(mr.outputs.fascicleVelocity);
        out.fiberForce_N.push_back(mr.outputs.fiberForce);
        out.activeForce_N.push_back(mr.outputs.activeForce);
        out.forceLengthMultiplier.push_back(mu.calcForceLengthFactor(mr.outputs.fascicleLength));
    }
}

std::vector<std::string> KneeExtensionTask::Simulator::stateNames(const State& s) const {
    std::vector<std::string> names(s.getNY());
    for (int i = 0; i < s.getNY(); ++i) names[i] = "y" + std::to_string(i);
    names[0] = "knee_angle_r";
    names[1] = "knee_speed";
    const int z0 = s.getNQ() + s.getNU();
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        const auto& mn = m_muscles[j]->getMuscle().getStateNames();
        for (std::size_t i = 0; i < mn.size(); ++i) names[z0 + m_zFirst[j] + int(i)] = m_muscles[j]->getName() + "." + mn[i];
        for (int i = 0; i < Tsianos2012MuscleForce::NumIntegrals; ++i)
            names[z0 + m_zFirst[j] + int(mn.size()) + i] =
                m_muscles[j]->getName() + "." + Tsianos2012MuscleForce::getIntegralName(Tsianos2012MuscleForce::Integral(i));
    }
    names[z0 + m_integralsZ + KneeTaskIntegrals::MovementError] = "movement_error_deg2s";
    names[z0 + m_integralsZ + KneeTaskIntegrals::ErgometerWork] = "ergometer_work_J";
    return names;
}

KneeExtensionTask::Result KneeExtensionTask::Simulator::run(const std::vector<Excitation>& excitations,
                                                            const Settings& settings) const {
    const KneeModel& model = m_system.getModel();
    const double T = model.getTask().period_s;
    const int nc = settings.numCycles;
    const double tEnd = nc * T;

    State s = m_system.getSystem().getDefaultState();
    m_system.setKneeAngle(s, KneeModel::fromStudyAngle_deg(model.getTask().kneeAngleMin_deg));
    m_system.setKneeSpeed(s, 0.0);
    m_system.getErgometer().setLoad(s, settings.load_W);
    for (std::size_t j = 0; j < m_muscles.size(); ++j) m_muscles[j]->setExcitation(s, excitations[j]);
    m_system.getSystem().realize(s, Stage::Position);
    for (const auto* m : m_muscles) m->setRestingState(s);

    // Stops: cycle boundaries (for the per-cycle integrals), every excitation breakpoint and
    // every recruitment-threshold crossing of a sloped excitation.
    std::vector<double> breaks;
    for (int k = 1; k <= nc; ++k) breaks.push_back(k * T);
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        std::vector<double> own = excitations[j].getBreakpoints(0.0, tEnd);
        own.push_back(tEnd);
        detail::mergeBreakpoints(own, 0.0);
        for (double c : detail::findThresholdCrossings(excitations[j], m_muscles[j]->getMuscle().getRecruitmentThresholds(),
                                                       own, 0.0))
            own.push_back(c);
        breaks.insert(breaks.end(), own.begin(), own.end());
    }
    detail::mergeBreakpoints(breaks, 0.0);
    breaks.back() = tEnd;

    std::vector<double> outputs;
    if (settings.outputInterval_s > 0) {
        const long n = long(std::floor(tEnd / settings.outputInterval_s + 1e-9));
        for (long k = 0; k <= n; ++k) outputs.push_back(double(k) * settings.outputInterval_s);
        if (tEnd - outputs.back() > 1e-9 * tEnd) outputs.push_back(tEnd);
        else outputs.back() = tEnd;
    }

    Result r;
    r.muscles.resize(m_muscles.size());
    for (std::size_t j = 0; j < m_muscles.size(); ++j) r.muscles[j].code = model.getMuscles()[j].code;
    std::vector<Snapshot> snaps;
    setIntervals(s, 0.0, breaks.front());
    snaps.push_back(takeSnapshot(s));

    if (settings.integrator == Integrator::Cvode) integrateCvode(s, breaks, outputs, settings, r, snaps);
    else integrateSimbody(s, breaks, outputs, settings, r, snaps);

    // Per-cycle differences of the integrals (the snapshots sit exactly on cycle boundaries).
    r.averagingCycle = settings.averagingCycle < 0 ? nc - 1 : settings.averagingCycle;
    for (int k = 0; k < nc; ++k) {
        const Snapshot& a = snaps[k];
        const Snapshot& b = snaps[k + 1];
        r.movementError_deg2s.push_back(b.movementError - a.movementError);
        r.cycleErgometerWork_J.push_back(b.ergometerWork - a.ergometerWork);
        r.cycleMechanicalEnergyChange_J.push_back(b.mechanicalEnergy - a.mechanicalEnergy);
        double metabolic = 0, work = 0;
        for (std::size_t j = 0; j < m_muscles.size(); ++j) {
            for (int i = Tsianos2012MuscleForce::ActivationEnergy; i <= Tsianos2012MuscleForce::BasalEnergy; ++i)
                metabolic += b.muscles[j][i] - a.muscles[j][i];
            work += b.muscles[j][Tsianos2012MuscleForce::MusculotendonWork] -
                    a.muscles[j][Tsianos2012MuscleForce::MusculotendonWork];
        }
        r.cycleMetabolicRate_W.push_back(metabolic / T);
        r.cycleMusculotendonWork_J.push_back(work);
    }
    r.totalMovementError_deg2s = snaps.back().movementError;
    const Snapshot& a = snaps[r.averagingCycle];
    const Snapshot& b = snaps[r.averagingCycle + 1];
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        MuscleResult& m = r.muscles[j];
        auto delta = [&](Tsianos2012MuscleForce::Integral i) { return b.muscles[j][i] - a.muscles[j][i]; };
        m.activation_W = delta(Tsianos2012MuscleForce::ActivationEnergy) / T;
        m.crossBridge_W = delta(Tsianos2012MuscleForce::CrossBridgeEnergy) / T;
        m.recovery_W = delta(Tsianos2012MuscleForce::RecoveryEnergy) / T;
        m.basal_W = delta(Tsianos2012MuscleForce::BasalEnergy) / T;
        m.metabolicRate_W = m.activation_W + m.crossBridge_W + m.recovery_W + m.basal_W;
        m.musculotendonWork_J = delta(Tsianos2012MuscleForce::MusculotendonWork);
        m.activeWork_J = delta(Tsianos2012MuscleForce::ActiveWork);
        m.establishedMetabolicRate_W = m_hasEstablished ? delta(Tsianos2012MuscleForce::EstablishedEnergy) / T
                                                        : std::numeric_limits<double>::quiet_NaN();
        r.establishedMetabolicRate_W = j == 0 ? m.establishedMetabolicRate_W
                                              : r.establishedMetabolicRate_W + m.establishedMetabolicRate_W;
        r.activation_W += m.activation_W;
        r.crossBridge_W += m.crossBridge_W;
        r.recovery_W += m.recovery_W;
        r.basal_W += m.basal_W;
        r.metabolicRate_W += m.metabolicRate_W;
        r.musculotendonWork_J += m.musculotendonWork_J;
    }
    r.ergometerLoad_W = settings.load_W;
    r.ergometerMeanPower_W = (b.ergometerWork - a.ergometerWork) / T;
    return r;
}

void KneeExtensionTask::Simulator::integrateCvode(State& s, const std::vector<double>& breaks,
                                                  const std::vector<double>& outputs, const Settings& settings,
                                                  Result& r, std::vector<Snapshot>& snaps) const {
    const System& system = m_system.getSystem();
    const int ny = s.getNY();
    const int nq = s.getNQ(), nu = s.getNU();
    const int z0 = nq + nu;
    const double T = m_system.getModel().getTask().period_s;

    // Absolute tolerances from each variable's typical magnitude.
    std::vector<double> scale(ny, 1.0);
    scale[0] = 1.0;        // knee angle (rad)
    scale[1] = 10.0;       // knee speed (rad/s)
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        const Tsianos2012Muscle& mu = m_muscles[j]->getMuscle();
        const std::vector<double>& sc = mu.getStateScales();
        for (std::size_t i = 0; i < sc.size(); ++i) scale[z0 + m_zFirst[j] + int(i)] = sc[i];
        // Energies: the muscle's order of magnitude, 100 W/kg for a cycle.
        for (int i = 0; i < Tsianos2012MuscleForce::NumIntegrals; ++i)
            scale[z0 + m_zFirst[j] + int(sc.size()) + i] = std::max(1e-3, 100.0 * mu.getMass() * T);
    }
    scale[z0 + m_integralsZ + KneeTaskIntegrals::MovementError] = 100.0;  // deg^2 s
    scale[z0 + m_integralsZ + KneeTaskIntegrals::ErgometerWork] = 10.0;   // J
    std::vector<double> atol(ny);
    for (int i = 0; i < ny; ++i) atol[i] = settings.absoluteTolerance * scale[i];

    State rs = s;  // the right-hand side's scratch state
    std::string lastRejection;
    long rhsCount = 0;
    auto rhs = [&](double t, const double* y, double* yd) {
        ++rhsCount;
        rs.updTime() = t;
        // A State's y and its derivative are contiguous; element access through SimTK's Vector
        // is a call per element (3 % of the run in callgrind), so copy through pointers.
        std::copy(y, y + ny, &rs.updY()[0]);
        try {
            system.realize(rs, Stage::Acceleration);
        } catch (const InvalidState& e) {
            lastRejection = e.what();
            return 1;  // recoverable: CVODE retries with a smaller step
        }
        const double* Yd = &rs.getYDot()[0];
        std::copy(Yd, Yd + ny, yd);
        return 0;
    };

    // Newton systems: globals q, u; one block per muscle (its states depend on their own and on
    // q through L_MT); the globals see muscle j only through its tendon force T_j, with
    // d(du/dt)/dT_j = -dL_j/dq / M(q). Integrals are sinks.
    std::vector<std::pair<int, int>> blocks, sinks;
    for (std::size_t j = 0; j < m_muscles.size(); ++j) {
        const int nm = m_muscles[j]->getNumMuscleStates();
        blocks.emplace_back(z0 + m_zFirst[j], nm);
        sinks.emplace_back(z0 + m_zFirst[j] + nm, int(Tsianos2012MuscleForce::NumIntegrals));
    }
    detail::BlockArrowheadJacobian<kMaxMuscleStates> arrow(ny, {0, 1}, blocks, scale, sinks);
    const LegKinematics& kin = m_system.getKinematics();
    const int nmus = int(m_muscles.size());
    std::vector<double> L(nmus), dLdq(nmus);
    State js = s;  // scratch state for the mass matrix
    double jt = 0;
    detail::CvodeSolver::Preconditioner prec;
    std::vector<double> u(nmus);
    // Block columns: only the muscles' own derivatives, at the right-hand side's time, with the
    // path geometry of the unperturbed knee angle (the blocks do not perturb q).
    // The geometry region is held fixed between stops (see the root functions below).
    int region = kin.findRegion(s.getQ()[0]);
    auto setRegion = [&](State& st) { m_geometry->setRegion(st, region); };
    auto blockRhs = [&](const double* yp, double* fp) {
        kin.calcAllPathLengthsInRegion(yp[0], region, L.data(), dLdq.data());
        for (int j = 0; j < nmus; ++j) {
            const int off = blocks[j].first;
            if (m_muscles[j]->calcZDerivatives(u[j], L[j], dLdq[j] * yp[1], yp + off, fp + off) != 0) {
                lastRejection = m_muscles[j]->getName() + ": " + m_muscles[j]->getMuscle().describeInvalidState(yp + off);
                return 1;
            }
        }
        return 0;
    };
    // After a restart CVODE asks for a fresh Jacobian; the one from just before the stop is a
    // good Newton matrix still (the stop changes inputs, not the structure), so it is reused
    // once, and recomputed as soon as CVODE reports a convergence failure.
    bool haveJacobian = false, reuseAfterRestart = false;
    prec.setup = [&](double t, const double* yy, const double* fy, bool jok, bool& jcur, double gamma) {
        if (!jok && reuseAfterRestart && haveJacobian) jok = true;
        reuseAfterRestart = false;
        haveJacobian = true;
        jt = t;
        js.updTime() = t;
        for (int j = 0; j < nmus; ++j) u[j] = m_muscles[j]->calcExcitation(js);
        return arrow.setup(
            yy, fy, jok, jcur, gamma, [&](const double* yp, double* fp) { return rhs(jt, yp, fp); },
            [&](const double* yp, double* c) {
                kin.calcAllPathLengthsInRegion(yp[0], region, L.data(), dLdq.data());
                for (int j = 0; j < nmus; ++j)
                    c[j] = m_muscles[j]->getMuscle().calcOutputs({0.0, L[j]}, yp + blocks[j].first).tendonForce;
                return true;
            },
            [&](const double* yp, double* g) {
                kin.calcAllPathLengthsInRegion(yp[0], region, L.data(), dLdq.data());
                js.updQ()[0] = yp[0];
                system.realize(js, Stage::Position);
                Matrix M;
                m_system.getMatter().calcM(js, M);
                for (int j = 0; j < nmus; ++j) {
                    g[2 * j] = 0.0;
                    g[2 * j + 1] = -dLdq[j] / M(0, 0);
                }
            },
            blockRhs);
    };
    // The structured J is complete (sinks included), so the block elimination is an exact
    // solve of CVODE's Newton system: refactored (with the saved J) whenever CVODE's gamma has
    // moved since the setup, as a direct solver's matrix would be.
    prec.solve = [&](const double* rr, double* z, double gamma) {
        if (gamma != arrow.getGamma()) arrow.refactor(gamma);
        return arrow.solve(rr, z);
    };
    prec.exact = true;

    std::vector<double> y(ny);
    {
        const Vector& Y = s.getY();
        for (int i = 0; i < ny; ++i) y[i] = Y[i];
    }
    detail::CvodeSolver solver(ny, rhs, settings.relativeTolerance, atol, settings.maxStep_s,
                              settings.maxStepsPerSegment, &prec);
    // Where the knee angle crosses a switching angle of the path geometry, a conditional path
    // point switches and the path lengths jump: stop there (root finding) and continue in the
    // next region, so the jump is integrated exactly.
    {
        std::vector<double> rt(ny, settings.relativeTolerance), at = atol;
        // The fascicle velocities relax to their force balance within milliseconds; their error
        // reaches the force only through the fascicle length, whose tolerance stays.
        for (std::size_t j = 0; j < m_muscles.size(); ++j)
            rt[z0 + m_zFirst[j] + 1] *= settings.fascicleVelocityToleranceFactor;
        // The integrals (energies, work, movement error) are quadratures: nothing depends on
        // them, so, as CVODES treats quadratures by default, they are left out of the error
        // test and integrated on the steps the states need. In the error test they made the
        // step sequence depend on how fast energy accumulates, which scattered the movement
        // error of neighbouring excitation sets 3x more (0.14 against 0.046 deg^2 s of 12.7
        // for 1 ms onset shifts) at the same cost and accuracy. The error norm is the RMS over
        // the states, so that an added integral (an established energetics model) leaves the
        // step sequence unchanged.
        std::vector<bool> excluded(ny, false);
        for (const auto& [first, count] : sinks)  // the muscles' integrals, as the Jacobian knows them
            for (int i = 0; i < count; ++i) excluded[first + i] = true;
        for (int i = 0; i < KneeTaskIntegrals::Num; ++i) excluded[z0 + m_integralsZ + i] = true;
        solver.setTolerances(rt, at, excluded);
    }
    const std::vector<double>& switches = kin.getSwitchingAngles();
    if (!switches.empty())
        solver.setRootFunction(int(switches.size()), [&](double, const double* yy, double* g) {
            for (std::size_t i = 0; i < switches.size(); ++i) g[i] = yy[0] - switches[i];
            return 0;
        });

    State os = s;  // output state
    auto load = [&](State& st, double t, const std::vector<double>& v) {
        st.updTime() = t;
        Vector& Y = st.updY();
        for (int i = 0; i < ny; ++i) Y[i] = v[i];
    };
    auto fail = [&](const std::string& why, double t) {
        throw IntegrationFailure("knee task (cvode): " + why, t, y, stateNames(s));
    };

    std::size_t k = 0;
    // First step of each segment: the last step before the stop. The very first one is fixed,
    // not left to CVODE's estimate, because that estimate depends on the first output time and
    // would make the results depend on the sampling of the time series.
    double h = 1e-4;
    // Every restart (a stop, or a switching angle within a segment ending at b): CVODE starts
    // afresh from y at t0 with the last step, and the preconditioner may keep its saved J.
    auto restartAt = [&](double t0, double b) {
        solver.restart(t0, y.data(), std::min(h, 0.5 * (b - t0)));
        if (settings.recordSteps) r.restartTimes_s.push_back(t0);
        reuseAfterRestart = true;
    };
    for (std::size_t seg = 0; seg < breaks.size(); ++seg) {
        const double a = seg == 0 ? 0.0 : breaks[seg - 1];
        const double b = breaks[seg];
        setIntervals(rs, a, b);
        setIntervals(os, a, b);
        setIntervals(js, a, b);
        for (State* st : {&rs, &os, &js}) setRegion(*st);
        restartAt(a, b);
        const double eps = 1e-12 * (1.0 + std::fabs(b));
        while (k < outputs.size() && outputs[k] <= a + eps) {
            load(os, outputs[k], y);
            sample(os, r);
            ++k;
        }
        // One internal step at a time, sampling the outputs from CVODE's interpolant: the steps
        // (and so the results) do not depend on the output times.
        double t = a;
        std::vector<double> yk(ny);
        for (long steps = 0;; ++steps) {
            const double tPrev = t;
            if (steps >= settings.maxStepsPerSegment)
                fail("more than max_steps_per_segment = " + std::to_string(settings.maxStepsPerSegment) +
                         " steps before the next stop at t = " + formatValue(b) + " s" +
                         (lastRejection.empty() ? "" : "; the last rejected trial state: " + lastRejection) +
                         " [" + solver.describeStatistics() + "]",
                     t);
            const int flag = solver.step(b, y.data(), t);
            solver.rethrowPending();
            if (flag < 0)
                fail("CVODE failed: " + solver.describeFailure(flag) +
                         (lastRejection.empty() ? "" : "; the last rejected trial state: " + lastRejection) +
                         " [" + solver.describeStatistics() + "]",
                     tPrev);
            if (settings.recordSteps) r.stepTimes_s.push_back(t);
            const bool done = flag == 2 || t >= b - eps;
            while (k < outputs.size() && outputs[k] <= t + (done ? eps : 0.0)) {
                if (done && outputs[k] > b - eps) yk = y;
                else solver.interpolate(std::min(outputs[k], t), yk.data());
                load(os, outputs[k], yk);
                sample(os, r);
                ++k;
            }
            if (done) break;
            if (flag == 1) {  // a switching angle: into the region on the far side, and restart
                const std::vector<int> dir = solver.getRootDirections();
                for (std::size_t i = 0; i < dir.size(); ++i)
                    if (dir[i] != 0) region = dir[i] > 0 ? int(i) + 1 : int(i);
                for (State* st : {&rs, &os, &js}) setRegion(*st);
                h = solver.getLastStep();
                restartAt(t, b);
            }
        }
        t = b;
        h = solver.getLastStep();
        // A cycle boundary: bank the integrals.
        const double cycles = b / T;
        if (std::fabs(cycles - std::round(cycles)) < 1e-9 && std::round(cycles) >= 1) {
            load(os, b, y);
            snaps.push_back(takeSnapshot(os));
        }
    }
    load(s, breaks.back(), y);
    r.numSteps = solver.getNumSteps();
    r.numRhsEvaluations = rhsCount;
    r.numJacobianEvaluations = solver.getNumJacobianEvaluations();
    r.numRestarts = solver.getNumRestarts();
}

void KneeExtensionTask::Simulator::integrateSimbody(State& s, const std::vector<double>& breaks,
                                                    const std::vector<double>& outputs, const Settings& settings,
                                                    Result& r, std::vector<Snapshot>& snaps) const {
    const System& system = m_system.getSystem();
    const double T = m_system.getModel().getTask().period_s;
    std::unique_ptr<SimTK::Integrator> integ;
    if (settings.integrator == Integrator::CPodes) integ.reset(new CPodesIntegrator(system));
    else integ.reset(new RungeKuttaMersonIntegrator(system));
    integ->setAccuracy(settings.accuracy);
    if (settings.maxStep_s > 0) integ->setMaximumStepSize(settings.maxStep_s);
    integ->setReturnEveryInternalStep(false);
    integ->setInternalStepLimit(int(std::min<long>(settings.maxStepsPerSegment, 1 << 30)));
    const std::string name = getIntegratorName(settings.integrator);
    auto fail = [&](const std::string& why, const State& st) {
        const Vector& Y = st.getY();
        throw IntegrationFailure("knee task (" + name + "): " + why, st.getTime(),
                                 std::vector<double>(&Y[0], &Y[0] + Y.size()), stateNames(st));
    };
    std::size_t k = 0;
    State os;
    for (std::size_t seg = 0; seg < breaks.size(); ++seg) {
        const double a = seg == 0 ? 0.0 : breaks[seg - 1];
        const double b = breaks[seg];
        setIntervals(s, a, b);
        try {
            integ->initialize(s);  // a restart: no history survives the discontinuity
        } catch (const std::exception& e) {
            fail(e.what(), s);
        }
        const double eps = 1e-12 * (1.0 + std::fabs(b));
        while (k < outputs.size() && outputs[k] <= a + eps) {
            os = integ->getState();
            os.updTime() = outputs[k];
            sample(os, r);
            ++k;
        }
        while (integ->getTime() < b) {
            const bool output = k < outputs.size() && outputs[k] <= b + eps;
            const double tout = output && outputs[k] < b - eps ? outputs[k] : b;
            SimTK::Integrator::SuccessfulStepStatus status;
            try {
                status = integ->stepTo(tout, b);
            } catch (const std::exception& e) {
                fail(e.what(), integ->getState());
            }
            if (status == SimTK::Integrator::ReachedStepLimit)
                fail("more than max_steps_per_segment = " + std::to_string(settings.maxStepsPerSegment) +
                         " internal steps before the next stop",
                     integ->getState());
            if (status == SimTK::Integrator::EndOfSimulation && integ->getTime() < b)
                fail(std::string("stopped: ") + SimTK::Integrator::getTerminationReasonString(integ->getTerminationReason()),
                     integ->getState());
            if (output && integ->getTime() >= tout - eps) {
                sample(integ->getState(), r);
                ++k;
            }
        }
        s = integ->getState();
        const double cycles = b / T;
        if (std::fabs(cycles - std::round(cycles)) < 1e-9 && std::round(cycles) >= 1) snaps.push_back(takeSnapshot(s));
        r.numSteps += integ->getNumStepsTaken();
        r.numRhsEvaluations += integ->getNumRealizations();
        r.numRestarts += 1;
    }
}

// ------------------------------------------------------------------------------------------

struct KneeExtensionTask::Pool {
    KneeModel model;
    Tsianos2012Muscle::Options options;
    Tsianos2012Energetics energetics;
    std::optional<EstablishedMuscleEnergetics::Model> established;
    std::unique_ptr<Simulator> reference;  // read-only queries
    std::mutex mutex;
    std::vector<std::unique_ptr<Simulator>> idle;

    std::unique_ptr<Simulator> acquire() {
        {
            std::lock_guard<std::mutex> lock(mutex);
            if (!idle.empty()) {
                std::unique_ptr<Simulator> s = std::move(idle.back());
                idle.pop_back();
                return s;
            }
        }
        return std::make_unique<Simulator>(model, options, energetics, established);
    }
    void release(std::unique_ptr<Simulator> s) {
        std::lock_guard<std::mutex> lock(mutex);
        idle.push_back(std::move(s));
    }
};

KneeExtensionTask::KneeExtensionTask(const KneeModel& model, const Tsianos2012Muscle::Options& options,
                                     const Tsianos2012Energetics& energetics,
                                     std::optional<EstablishedMuscleEnergetics::Model> established)
    : m_pool(new Pool{model, options, energetics, established, nullptr, {}, {}}) {
    model.validate();
    m_pool->reference = std::make_unique<Simulator>(model, options, energetics, established);
}

std::optional<EstablishedMuscleEnergetics::Model> KneeExtensionTask::getEstablishedEnergetics() const {
    return m_pool->established;
}

KneeExtensionTask::~KneeExtensionTask() = default;

const KneeModel& KneeExtensionTask::getModel() const { return m_pool->model; }
int KneeExtensionTask::getNumMuscles() const { return int(m_pool->model.getMuscles().size()); }
std::vector<std::string> KneeExtensionTask::getMuscleCodes() const {
    std::vector<std::string> c;
    for (const auto& m : m_pool->model.getMuscles()) c.push_back(m.code);
    return c;
}
std::vector<int> KneeExtensionTask::getQuadricepsIndices() const {
    std::vector<int> q;
    for (const char* code : {"VL", "VI", "VM", "RF"}) q.push_back(m_pool->model.getMuscleIndex(code));
    return q;
}
double KneeExtensionTask::getPeriod() const { return m_pool->model.getTask().period_s; }
const Tsianos2012Muscle& KneeExtensionTask::getMuscle(int i) const {
    const auto& m = m_pool->reference->getMuscles();
    if (i < 0 || i >= int(m.size()))
        throw InvalidParameter("knee task", "muscle index", double(i), "must be in [0, " + std::to_string(m.size()) + ")");
    return m[i]->getMuscle();
}

std::vector<Excitation> KneeExtensionTask::makeExcitations(const std::vector<double>& p) const {
    const int nm = getNumMuscles();
    const std::vector<std::string> codes = getMuscleCodes();
    std::vector<int> free;
    if (int(p.size()) == 3 * nm) {
        for (int j = 0; j < nm; ++j) free.push_back(j);
    } else if (p.size() == 12) {
        free = getQuadricepsIndices();
    } else {
        throw InvalidParameter("knee task", "number of excitation parameters", double(p.size()),
                               parameterCountRequirement(nm));
    }
    const double T = getPeriod();
    std::vector<Excitation> e(nm, Excitation::constant(0.0));
    for (std::size_t f = 0; f < free.size(); ++f) {
        const int j = free[f];
        const double A = p[3 * f], phase = p[3 * f + 1], d = p[3 * f + 2];
        auto bad = [&](int i, const char* name, double v, const std::string& req) {
            throw InvalidParameter("knee task", codes[j] + " " + name + " (parameters[" + std::to_string(3 * f + i) + "])",
                                   v, req);
        };
        if (!(A >= 0 && A <= 1)) bad(0, "amplitude", A, "must be in [0, 1]");
        if (!(phase > -0.5 * T && phase <= 0.5 * T))
            bad(1, "phase_s", phase, "must be in (-T/2, T/2] with T = " + formatValue(T) + " s");
        if (!(d >= 0 && d <= T)) bad(2, "duration_s", d, "must be in [0, T] with T = " + formatValue(T) + " s");
        e[j] = Excitation::pulse(A, phase, d, T);
    }
    return e;
}

std::vector<double> KneeExtensionTask::parseParameterSet(const std::string& text, const std::string& origin) const {
    const detail::JsonView root = detail::parseJson(text, origin);
    if (!root.isObject()) root.fail("expected an object with 'parameters' or 'pulses'");
    if (root.has("parameters") == root.has("pulses"))
        root.fail("expected exactly one of the keys 'parameters' and 'pulses'");
    const std::vector<std::string> codes = getMuscleCodes();
    const int nm = getNumMuscles();
    std::vector<double> p;
    if (root.has("parameters")) {
        const detail::JsonView v = root.get("parameters");
        p = v.asNumberArray();
        if (int(p.size()) == 12) {
            std::vector<double> full(3 * nm, 0.0);
            const std::vector<int> quads = getQuadricepsIndices();
            for (int f = 0; f < 4; ++f)
                for (int i = 0; i < 3; ++i) full[3 * quads[f] + i] = p[3 * f + i];
            p.swap(full);
        } else if (int(p.size()) != 3 * nm) {
            v.fail(std::to_string(p.size()) + " values; expected " + std::to_string(3 * nm) +
                   " (amplitude, phase_s, duration_s per muscle) or 12 (quadriceps only)");
        }
    } else {
        const detail::JsonView pulses = root.get("pulses");
        if (!pulses.isObject()) pulses.fail("expected an object {muscle code: pulse}");
        p.assign(3 * nm, 0.0);
        for (const std::string& code : pulses.getKeys()) {
            const detail::JsonView pulse = pulses.get(code);
            const int j = m_pool->model.findMuscle(code);
            if (j < 0) {
                std::string known;
                for (const auto& c : codes) known += " " + c;
                pulse.fail("unknown muscle '" + code + "' (known:" + known + ")");
            }
            if (pulse.isArray()) {
                const std::vector<double> v = pulse.asNumberArray();
                if (v.size() != 3) pulse.fail("expected [amplitude, phase_s, duration_s]");
                for (int i = 0; i < 3; ++i) p[3 * j + i] = v[i];
            } else {
                const char* keys[3] = {"amplitude", "phase_s", "duration_s"};
                for (int i = 0; i < 3; ++i) p[3 * j + i] = pulse.get(keys[i]).asNumber();
            }
        }
    }
    try {
        makeExcitations(p);  // validate now, naming the file
    } catch (const InvalidParameter& e) {
        root.fail(e.what());
    }
    return p;
}

std::vector<double> KneeExtensionTask::loadParameterSet(const std::string& path) const {
    return parseParameterSet(detail::readTextFile(path), path);
}

std::vector<double> KneeExtensionTask::getTypicalParameterSet() const {
    const std::string name = "excitations/typical_knee_extension.json";
    return parseParameterSet(detail::getEmbeddedDataFile(name), detail::embeddedOrigin(name));
}

void KneeExtensionTask::validateSettings(const Settings& s) {
    const char* w = "knee task settings";
    if (!(std::isfinite(s.load_W) && s.load_W >= 0)) throw InvalidParameter(w, "load_W", s.load_W, "must be finite and >= 0");
    if (!(s.numCycles >= 1 && s.numCycles <= 1000))
        throw InvalidParameter(w, "num_cycles", double(s.numCycles), "must be in [1, 1000]");
    if (!(s.averagingCycle >= -1 && s.averagingCycle < s.numCycles))
        throw InvalidParameter(w, "averaging_cycle", double(s.averagingCycle),
                               "must be -1 (the last) or in [0, num_cycles)");
    if (!(s.relativeTolerance > 0 && s.relativeTolerance < 1))
        throw InvalidParameter(w, "relative_tolerance", s.relativeTolerance, "must be in (0, 1)");
    if (!(s.absoluteTolerance > 0 && std::isfinite(s.absoluteTolerance)))
        throw InvalidParameter(w, "absolute_tolerance", s.absoluteTolerance, "must be finite and > 0");
    if (!(s.accuracy > 0 && s.accuracy < 1)) throw InvalidParameter(w, "accuracy", s.accuracy, "must be in (0, 1)");
    if (!(s.maxStep_s >= 0 && std::isfinite(s.maxStep_s)))
        throw InvalidParameter(w, "max_step_s", s.maxStep_s, "must be finite and >= 0");
    if (!(s.outputInterval_s >= 0 && std::isfinite(s.outputInterval_s)))
        throw InvalidParameter(w, "output_interval_s", s.outputInterval_s, "must be finite and >= 0 (0: no time series)");
    if (!(s.fascicleVelocityToleranceFactor >= 1 && std::isfinite(s.fascicleVelocityToleranceFactor)))
        throw InvalidParameter(w, "fascicle_velocity_tolerance_factor", s.fascicleVelocityToleranceFactor,
                               "must be finite and >= 1");
    if (!(s.maxStepsPerSegment > 0))
        throw InvalidParameter(w, "max_steps_per_segment", double(s.maxStepsPerSegment), "must be > 0");
    // Simbody's integrators would have to return after every internal step to record it, and
    // CPodes then takes other steps (1290 against 1329 on the typical set's first cycle).
    if (s.recordSteps && s.integrator != Integrator::Cvode)
        throw InvalidParameter(w, "record_steps", "true",
                               "steps are recorded for the cvode integrator only, not " + getIntegratorName(s.integrator));
    if (s.outputInterval_s > 0 && s.numCycles / s.outputInterval_s > 1e7)
        throw InvalidParameter(w, "output_interval_s", s.outputInterval_s, "gives more than 1e7 samples");
}

KneeExtensionTask::Integrator KneeExtensionTask::parseIntegrator(const std::string& name) {
    if (name == "cvode") return Integrator::Cvode;
    if (name == "cpodes") return Integrator::CPodes;
    if (name == "rkmerson") return Integrator::RungeKuttaMerson;
    throw InvalidParameter("knee task settings", "integrator", name, "must be cvode, cpodes or rkmerson");
}

std::string KneeExtensionTask::getIntegratorName(Integrator i) {
    switch (i) {
    case Integrator::Cvode: return "cvode";
    case Integrator::CPodes: return "cpodes";
    case Integrator::RungeKuttaMerson: return "rkmerson";
    }
    return "?";
}

KneeExtensionTask::Result KneeExtensionTask::simulate(const std::vector<double>& parameters,
                                                      const Settings& settings) const {
    return simulate(makeExcitations(parameters), settings);
}

KneeExtensionTask::Result KneeExtensionTask::simulate(const std::vector<Excitation>& excitations,
                                                      const Settings& settings) const {
    validateSettings(settings);
    if (int(excitations.size()) != getNumMuscles())
        throw InvalidParameter("knee task", "number of excitations", double(excitations.size()),
                               "must be one per muscle (" + std::to_string(getNumMuscles()) + ")");
    std::unique_ptr<Simulator> sim = m_pool->acquire();
    struct Return {
        Pool& pool;
        std::unique_ptr<Simulator>& sim;
        ~Return() { pool.release(std::move(sim)); }
    } giveBack{*m_pool, sim};
    return sim->run(excitations, settings);
}

KneeExtensionTask::BatchResult KneeExtensionTask::simulateBatch(const double* parameters, int numSets, int numColumns,
                                                                const Settings& settings, int numThreads) const {
    validateSettings(settings);
    if (numSets < 0) throw InvalidParameter("knee task batch", "number of parameter sets", double(numSets), "must be >= 0");
    if (numThreads < 0) throw InvalidParameter("knee task batch", "threads", double(numThreads), "must be >= 0 (0: all)");
    const int nm = getNumMuscles();
    // Checked here as well as per row, so that an empty batch of the wrong shape is refused too.
    if (numColumns != 3 * nm && numColumns != 12)
        throw InvalidParameter("knee task batch", "number of columns", double(numColumns),
                               parameterCountRequirement(nm));
    // Validate every row before anything runs: bad input is the caller's error, not a failure.
    std::vector<std::vector<Excitation>> sets;
    sets.reserve(numSets);
    for (int i = 0; i < numSets; ++i) {
        try {
            sets.push_back(makeExcitations(std::vector<double>(parameters + std::size_t(i) * numColumns,
                                                               parameters + std::size_t(i + 1) * numColumns)));
        } catch (const InvalidParameter& e) {
            throw InvalidParameter("knee task batch, parameter set " + std::to_string(i), e.getParameterName(),
                                   e.getValueText(), e.getRequirement());
        }
    }
    Settings quiet = settings;
    quiet.outputInterval_s = 0;  // summaries only

    BatchResult out;
    out.numSets = numSets;
    out.numCycles = settings.numCycles;
    out.numMuscles = nm;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.movementError_deg2s.assign(std::size_t(numSets) * settings.numCycles, nan);
    out.totalMovementError_deg2s.assign(numSets, nan);
    out.metabolicRate_W.assign(numSets, nan);
    out.ergometerMeanPower_W.assign(numSets, nan);
    out.activation_W.assign(numSets, nan);
    out.crossBridge_W.assign(numSets, nan);
    out.recovery_W.assign(numSets, nan);
    out.basal_W.assign(numSets, nan);
    out.musculotendonWork_J.assign(numSets, nan);
    out.muscleMetabolicRate_W.assign(std::size_t(numSets) * nm, nan);
    out.muscleActivation_W.assign(std::size_t(numSets) * nm, nan);
    out.muscleCrossBridge_W.assign(std::size_t(numSets) * nm, nan);
    out.muscleRecovery_W.assign(std::size_t(numSets) * nm, nan);
    out.establishedMetabolicRate_W.assign(numSets, nan);
    out.muscleEstablishedMetabolicRate_W.assign(std::size_t(numSets) * nm, nan);
    out.status.assign(numSets, 0);
    out.errors.assign(numSets, "");

    int threads = numThreads > 0 ? numThreads : int(std::max(1u, std::thread::hardware_concurrency()));
    threads = std::max(1, std::min(threads, numSets));
    std::atomic<int> next{0};
    std::string setupError;
    std::mutex setupMutex;
    auto worker = [&]() {
        std::unique_ptr<Simulator> sim;
        try {
            sim = m_pool->acquire();
        } catch (const std::exception& e) {
            std::lock_guard<std::mutex> lock(setupMutex);
            setupError = e.what();
            return;
        }
        for (int i = next++; i < numSets; i = next++) {
            try {
                const Result r = sim->run(sets[i], quiet);
                for (int k = 0; k < settings.numCycles; ++k)
                    out.movementError_deg2s[std::size_t(i) * settings.numCycles + k] = r.movementError_deg2s[k];
                out.totalMovementError_deg2s[i] = r.totalMovementError_deg2s;
                out.metabolicRate_W[i] = r.metabolicRate_W;
                out.ergometerMeanPower_W[i] = r.ergometerMeanPower_W;
                out.activation_W[i] = r.activation_W;
                out.crossBridge_W[i] = r.crossBridge_W;
                out.recovery_W[i] = r.recovery_W;
                out.basal_W[i] = r.basal_W;
                out.musculotendonWork_J[i] = r.musculotendonWork_J;
                out.establishedMetabolicRate_W[i] = r.establishedMetabolicRate_W;
                for (int j = 0; j < nm; ++j) {
                    const std::size_t ij = std::size_t(i) * nm + j;
                    const MuscleResult& m = r.muscles[j];
                    out.muscleMetabolicRate_W[ij] = m.metabolicRate_W;
                    out.muscleActivation_W[ij] = m.activation_W;
                    out.muscleCrossBridge_W[ij] = m.crossBridge_W;
                    out.muscleRecovery_W[ij] = m.recovery_W;
                    out.muscleEstablishedMetabolicRate_W[ij] = m.establishedMetabolicRate_W;
                }
            } catch (const std::exception& e) {
                out.status[i] = 1;
                out.errors[i] = e.what();
            } catch (...) {
                out.status[i] = 1;
                out.errors[i] = "unknown error";
            }
        }
        m_pool->release(std::move(sim));
    };
    if (threads == 1) {
        worker();
    } else {
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
        for (auto& t : pool) t.join();
    }
    if (!setupError.empty() && next.load() < numSets)
        throw Exception("knee task batch: could not build a simulator: " + setupError);
    return out;
}

}  // namespace vo2sim
