// The knee task integrated by Simbody's own integrators (CPodes, Runge-Kutta-Merson), segment by
// segment between the stops: the cross-check of the CVODE driver.
#include "task/KneeTaskSimulator.h"

#include "vo2sim/IntegrationFailure.h"

#include <cmath>
#include <memory>

namespace vo2sim {

using namespace SimTK;

void KneeExtensionTask::Simulator::integrateSimbody(State& s, const std::vector<double>& breaks,
                                                    const std::vector<double>& outputs, const Settings& settings,
                                                    Result& r, std::vector<Snapshot>& snaps) const {
    const System& system = m_system.getSystem();
    const double T = m_system.getModel().getTask().period_s;
    std::unique_ptr<SimTK::Integrator> integ;
    // Simbody's realization count runs on across initialize() (its step count does not): what
    // this integrator has counted so far is subtracted, so each realization counts once.
    long realizationsCounted = 0;
    auto makeIntegrator = [&] {
        realizationsCounted = 0;
        if (settings.integrator == Integrator::CPodes) integ.reset(new CPodesIntegrator(system));
        else integ.reset(new RungeKuttaMersonIntegrator(system));
        integ->setAccuracy(settings.accuracy);
        if (settings.maxStep_s > 0) integ->setMaximumStepSize(settings.maxStep_s);
        integ->setReturnEveryInternalStep(false);
        integ->setInternalStepLimit(int(std::min<long>(settings.maxStepsPerSegment, 1 << 30)));
    };
    makeIntegrator();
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
        // Simbody 3.7's CPodes allocates its vectors anew at every initialize() and frees only
        // the last set when deleted (CPodeInit, found by LeakSanitizer): a fresh integrator per
        // segment frees each set. Either way nothing survives the restart.
        if (seg > 0 && settings.integrator == Integrator::CPodes) makeIntegrator();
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
        r.numRhsEvaluations += integ->getNumRealizations() - realizationsCounted;
        realizationsCounted = integ->getNumRealizations();
        r.numRestarts += 1;
    }
}

}  // namespace vo2sim
