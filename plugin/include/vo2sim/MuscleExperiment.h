#pragma once
/** @file
 * A virtual experiment on one isolated musculotendon unit: prescribed excitation and
 * musculotendon length, integrated with SUNDIALS CVODE. */
#include "vo2sim/Excitation.h"
#include "vo2sim/IntegratorSettings.h"
#include "vo2sim/LengthTrajectory.h"
#include "vo2sim/MuscleTrajectory.h"
#include "vo2sim/Tsianos2012Muscle.h"

#include <vector>

namespace vo2sim {

/** Drive a Tsianos2012Muscle with an Excitation and a LengthTrajectory and integrate it with
 * CVODE (BDF, Newton; dense LU for a lumped muscle, SPGMR preconditioned by the motor-unit block
 * structure for a discrete pool: IntegratorSettings::LinearSolver). The integration stops at
 * every break of the excitation or length (pulse edges, ramp corners) and where a sloped
 * excitation crosses a recruitment threshold, and restarts there, so discontinuities are
 * resolved exactly. Energy integrals are integrated as extra states, so they do not depend on
 * the output sampling. Isometric, isovelocity, ramp and work-loop protocols are built from
 * these pieces (see the Python package vo2sim.muscle). */
class MuscleExperiment {
public:
    MuscleExperiment(const Tsianos2012Muscle& muscle, const Excitation& excitation,
                     const LengthTrajectory& length);

    /// Start from this muscle state instead of rest at L_MT(0).
    void setInitialState(const std::vector<double>& y);
    const Tsianos2012Muscle& getMuscle() const { return m_muscle; }

    /// The longest experiment (s): an hour of contraction (the virtual experiments run seconds).
    static constexpr double kMaxDuration_s = 3600.0;
    /// The most samples of a trajectory: every sample holds about 30 series (states, forces,
    /// rates per fibre type), so 1e6 samples are some 240 MB.
    static constexpr double kMaxSamples = 1e6;

    /// Integrate over [0, duration] and sample every outputInterval (the last sample is at
    /// `duration`). Throws InvalidParameter for bad arguments and IntegrationFailure if the
    /// integrator cannot proceed (with the time and state reached).
    MuscleTrajectory simulate(double duration_s, double outputInterval_s,
                              const IntegratorSettings& settings = IntegratorSettings()) const;

private:
    Tsianos2012Muscle m_muscle;
    Excitation m_excitation;
    LengthTrajectory m_length;
    std::vector<double> m_initialState;
};

}  // namespace vo2sim
