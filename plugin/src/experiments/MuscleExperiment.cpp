#include "vo2sim/MuscleExperiment.h"

#include "numerics/BlockArrowheadJacobian.h"
#include "numerics/Breakpoints.h"
#include "numerics/CvodeSolver.h"
#include "vo2sim/IntegrationFailure.h"
#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

namespace {

// Energy integrals appended to the muscle's states.
enum Integral {
    kMetabolic, kActivation, kCrossBridge, kRecovery, kBasal, kInitialSlow, kInitialFast,
    kWork, kPositiveWork, kHeat, kNumIntegrals
};

void setIntegralRates(const Tsianos2012Muscle::Outputs& o, double* d) {
    d[kMetabolic] = o.metabolicRate;
    d[kActivation] = o.activationRate;
    d[kCrossBridge] = o.crossBridgeRate;
    d[kRecovery] = o.recoveryRate;
    d[kBasal] = o.basalRate;
    d[kInitialSlow] = o.fiberTypes[0].initialRate();
    d[kInitialFast] = o.fiberTypes[1].initialRate();
    d[kWork] = o.mechanicalPower;
    d[kPositiveWork] = o.mechanicalPower > 0 ? o.mechanicalPower : 0.0;
    d[kHeat] = o.heatRate;
}

void record(MuscleTrajectory& r, double t, double u, double lmt, double speed,
            const Tsianos2012Muscle::Outputs& o, const double* integrals) {
    r.time.push_back(t);
    r.excitation.push_back(u);
    r.effectiveExcitation.push_back(o.effectiveExcitation);
    r.musculotendonLength.push_back(lmt);
    r.musculotendonSpeed.push_back(speed);
    r.tendonForce.push_back(o.tendonForce);
    r.fiberForce.push_back(o.fiberForce);
    r.activeForce.push_back(o.activeForce);
    r.fascicleLength.push_back(o.fascicleLength);
    r.fascicleVelocity.push_back(o.fascicleVelocity);
    r.tendonLength.push_back(o.tendonLength);
    for (int i = 0; i < 2; ++i) {
        r.activation[i].push_back(o.fiberTypes[i].activation);
        r.recruitedFraction[i].push_back(o.fiberTypes[i].recruitedFraction);
        r.activationRate[i].push_back(o.fiberTypes[i].activationRate);
        r.crossBridgeRate[i].push_back(o.fiberTypes[i].crossBridgeRate);
        r.recoveryRate[i].push_back(o.fiberTypes[i].recoveryRate);
    }
    r.activationRateTotal.push_back(o.activationRate);
    r.crossBridgeRateTotal.push_back(o.crossBridgeRate);
    r.recoveryRateTotal.push_back(o.recoveryRate);
    r.basalRate.push_back(o.basalRate);
    r.metabolicRate.push_back(o.metabolicRate);
    r.mechanicalPower.push_back(o.mechanicalPower);
    r.heatRate.push_back(o.heatRate);
    r.metabolicEnergy.push_back(integrals[kMetabolic]);
    r.activationEnergy.push_back(integrals[kActivation]);
    r.crossBridgeEnergy.push_back(integrals[kCrossBridge]);
    r.recoveryEnergy.push_back(integrals[kRecovery]);
    r.basalEnergy.push_back(integrals[kBasal]);
    r.initialEnergy[0].push_back(integrals[kInitialSlow]);
    r.initialEnergy[1].push_back(integrals[kInitialFast]);
    r.mechanicalWork.push_back(integrals[kWork]);
    r.positiveWork.push_back(integrals[kPositiveWork]);
    r.heat.push_back(integrals[kHeat]);
}

}  // namespace

MuscleExperiment::MuscleExperiment(const Tsianos2012Muscle& muscle, const Excitation& excitation,
                                   const LengthTrajectory& length)
    : m_muscle(muscle), m_excitation(excitation), m_length(length) {}

void MuscleExperiment::setInitialState(const std::vector<double>& y) {
    if (int(y.size()) != m_muscle.getNumStates())
        throw InvalidParameter("MuscleExperiment", "initial state size", double(y.size()),
                               "must equal the muscle's number of states (" +
                                   std::to_string(m_muscle.getNumStates()) + ")");
    const std::string why = m_muscle.describeInvalidState(y.data());
    if (!why.empty()) throw InvalidParameter("MuscleExperiment", "initial state", why, "invalid");
    m_initialState = y;
}

MuscleTrajectory MuscleExperiment::simulate(double duration, double dtOut,
                                            const IntegratorSettings& settings) const {
    const char* w = "muscle experiment";
    if (!(duration > 0 && duration <= kMaxDuration_s))
        throw InvalidParameter(w, "duration_s", duration, "must be in (0, 3600] s (an hour of contraction)");
    if (!(std::isfinite(dtOut) && dtOut > 0 && dtOut <= duration))
        throw InvalidParameter(w, "output_interval_s", dtOut, "must be > 0 and <= the duration");
    if (duration / dtOut > kMaxSamples)
        throw InvalidParameter(w, "output_interval_s", dtOut,
                               "gives " + std::to_string(long(duration / dtOut)) + " samples over " +
                                   std::to_string(duration) + " s, more than 1e6 (about 240 MB)");
    if (!(settings.relativeTolerance > 0 && settings.relativeTolerance < 1))
        throw InvalidParameter(w, "relative_tolerance", settings.relativeTolerance, "must be in (0, 1)");
    if (!(settings.absoluteTolerance > 0))
        throw InvalidParameter(w, "absolute_tolerance", settings.absoluteTolerance, "must be > 0");
    if (!(settings.maxStepSize >= 0))
        throw InvalidParameter(w, "max_step_s", settings.maxStepSize, "must be >= 0");
    if (!(settings.maxStepsPerOutput > 0))
        throw InvalidParameter(w, "max_steps", double(settings.maxStepsPerOutput), "must be > 0");

    const int nm = m_muscle.getNumStates();
    const int n = nm + kNumIntegrals;
    std::vector<double> y(n, 0.0);
    if (m_initialState.empty())
        m_muscle.calcRestingState(m_length.getLength(0.0), y.data());
    else
        std::copy(m_initialState.begin(), m_initialState.end(), y.begin());

    std::vector<double> atol(n);
    const std::vector<double>& scales = m_muscle.getStateScales();
    for (int i = 0; i < nm; ++i) atol[i] = settings.absoluteTolerance * scales[i];
    // Energies: scale by the muscle's order of magnitude (100 W/kg for a second).
    const double energyScale = std::max(1e-3, 100.0 * m_muscle.getMass());
    for (int i = nm; i < n; ++i) atol[i] = settings.absoluteTolerance * energyScale;

    // The interval being integrated: inputs are taken from its own smooth piece.
    double segA = 0, segB = duration;
    auto inputs = [&](double t) {
        return Tsianos2012Muscle::Inputs{m_excitation.getValueOnInterval(t, segA, segB),
                                         m_length.getLengthOnInterval(t, segA, segB)};
    };
    Tsianos2012Muscle::Outputs out;
    std::string lastRejection;  // why the integrator's last trial state was rejected
    long rhsCount = 0;
    auto rhs = [&](double t, const double* yy, double* yd) {
        ++rhsCount;
        if (m_muscle.calcDerivatives(inputs(t), yy, yd, &out) != 0) {
            lastRejection = m_muscle.describeInvalidState(yy);
            return 1;  // recoverable: CVODE retries with a smaller step
        }
        setIntegralRates(out, yd + nm);
        return 0;
    };

    using LS = IntegratorSettings::LinearSolver;
    const bool structured = settings.linearSolver == LS::StructuredKrylov ||
                            (settings.linearSolver == LS::Automatic && n > 40);
    std::vector<double> typical(atol.size());
    for (int i = 0; i < n; ++i) typical[i] = atol[i] / settings.absoluteTolerance;
    // Globals x, v (, U_eff, Y); blocks: the motor units; coupling: each unit's active force,
    // which enters dv/dt with -F0/m_eff. The energy integrals are sinks.
    const std::vector<int> globals = m_muscle.getGlobalStateIndices();
    detail::BlockArrowheadJacobian<3> arrow(n, globals, m_muscle.getUnitStateBlocks(), typical);
    const int nu = m_muscle.getNumUnits();
    detail::CvodeSolver::Preconditioner prec;
    prec.setup = [&](double t, const double* yy, const double* fy, bool jok, bool& jcur, double gamma) {
        return arrow.setup(
            yy, fy, jok, jcur, gamma, [&](const double* yp, double* fp) { return rhs(t, yp, fp); },
            [&](const double* yp, double* c) { return m_muscle.calcUnitActiveForces(inputs(t), yp, c); },
            [&](const double*, double* g) {
                const std::size_t ng = globals.size();
                for (int j = 0; j < nu; ++j)
                    for (std::size_t k = 0; k < ng; ++k)
                        g[j * ng + k] = globals[k] == 1 ? m_muscle.getActiveForceToAcceleration() : 0.0;
            });
    };
    prec.solve = [&](const double* r, double* z, double) { return arrow.solve(r, z); };
    // Jacobian-vector products stay CVODE's difference quotients: the block model omits the
    // energy-integral rows, and using it as J*v measured 409 steps against 277 for the same
    // wall time (scripts/bench_muscle.py, discrete 100 units/type work loop).
    detail::CvodeSolver solver(n, rhs, settings.relativeTolerance, atol, settings.maxStepSize,
                               settings.maxStepsPerOutput, structured ? &prec : nullptr);

    std::vector<double> breaks = m_excitation.getBreakpoints(0, duration);
    for (double b : m_length.getBreakpoints(0, duration)) breaks.push_back(b);
    breaks.push_back(duration);
    detail::mergeBreakpoints(breaks, 0.0);
    // Where a sloped excitation crosses a recruitment threshold, that unit's firing envelope
    // jumps from 0 to fmin: a discontinuity at a known time, so stop and restart there too.
    for (double c : detail::findThresholdCrossings(m_excitation, m_muscle.getRecruitmentThresholds(), breaks, 0.0))
        breaks.push_back(c);
    detail::mergeBreakpoints(breaks, 0.0);

    const long nOut = long(std::floor(duration / dtOut + 1e-9)) + 1;
    std::vector<double> times;
    for (long k = 0; k < nOut; ++k) times.push_back(double(k) * dtOut);
    if (duration - times.back() > 1e-9 * duration) times.push_back(duration);
    else times.back() = duration;

    MuscleTrajectory r;
    std::vector<double> yd(n);
    auto sample = [&](double t) {
        const Tsianos2012Muscle::Inputs in = inputs(t);
        if (m_muscle.calcDerivatives(in, y.data(), yd.data(), &out) != 0)
            throw IntegrationFailure("muscle experiment: " + m_muscle.describeInvalidState(y.data()),
                                     t, std::vector<double>(y.begin(), y.begin() + nm),
                                     m_muscle.getStateNames());
        record(r, t, in.excitation, in.musculotendonLength,
               m_length.getSpeedOnInterval(t, segA, segB), out, y.data() + nm);
    };

    segB = breaks.front();
    {
        const Tsianos2012Muscle::Inputs in0 = inputs(0.0);
        m_muscle.validateInputs(in0, w);
    }
    sample(0.0);
    std::size_t k = 1;
    for (std::size_t s = 0; s < breaks.size(); ++s) {
        segA = s == 0 ? 0.0 : breaks[s - 1];
        segB = breaks[s];
        m_muscle.validateInputs(inputs(segA), w);
        m_muscle.validateInputs(inputs(segB), w);
        solver.restart(segA, y.data());
        double t = segA;
        // Output times this close to a segment boundary are taken at the boundary: CVODE
        // cannot take a step of a few ulps.
        const double eps = 1e-12 * (1.0 + std::fabs(segB));
        while (k < times.size() && times[k] <= segA + eps) {  // at the restart point
            sample(times[k]);
            ++k;
        }
        while (t < segB) {
            const bool output = k < times.size() && times[k] <= segB + eps;
            const double tout = output && times[k] < segB - eps ? times[k] : segB;
            const int flag = solver.advance(tout, segB, y.data(), t);
            solver.rethrowPending();
            if (flag < 0) {
                std::string why = m_muscle.describeInvalidState(y.data());
                if (why.empty() && !lastRejection.empty())
                    why = "the last rejected trial state had " + lastRejection;
                throw IntegrationFailure("muscle experiment: CVODE failed: " +
                                             solver.describeFailure(flag) +
                                             (why.empty() ? "" : "; " + why),
                                         t, std::vector<double>(y.begin(), y.begin() + nm),
                                         m_muscle.getStateNames());
            }
            if (output) {
                sample(times[k]);
                ++k;
            }
        }
    }
    r.numSteps = solver.getNumSteps();
    r.numRhsEvaluations = rhsCount;  // all of them: steps, Jacobians and preconditioner setups
    r.numJacobianEvaluations = solver.getNumJacobianEvaluations();
    r.numRestarts = solver.getNumRestarts();
    r.finalState.assign(y.begin(), y.begin() + nm);
    return r;
}

}  // namespace vo2sim
