#pragma once
/** @file
 * The time series a virtual muscle experiment produces, in SI units unless the name says so. */
#include <array>
#include <vector>

namespace vo2sim {

/** Sampled results of a MuscleExperiment. All vectors have one entry per output time.
 * Rates are in W, forces in N, energies in J; index 0 of per-type arrays is slow, 1 fast. */
struct MuscleTrajectory {
    std::vector<double> time;                    ///< (s)
    std::vector<double> excitation;              ///< u (0..1) driving the interval ending here
    std::vector<double> effectiveExcitation;     ///< U_eff (lumped) or u (discrete)
    std::vector<double> musculotendonLength;     ///< L_MT (m)
    std::vector<double> musculotendonSpeed;      ///< dL_MT/dt (m/s)
    std::vector<double> tendonForce;             ///< F_SE (N): the muscle's force on its path
    std::vector<double> fiberForce;              ///< F_CE (N)
    std::vector<double> activeForce;             ///< active part of F_CE (N)
    std::vector<double> fascicleLength;          ///< L (L0 units)
    std::vector<double> fascicleVelocity;        ///< V (L0/s, negative shortening)
    std::vector<double> tendonLength;            ///< L_SE (L0T units)
    std::array<std::vector<double>, 2> activation;        ///< per-type active state (0..1)
    std::array<std::vector<double>, 2> recruitedFraction; ///< per-type recruited PCSA share
    std::array<std::vector<double>, 2> activationRate;    ///< per-type activation heat rate E_a (W)
    std::array<std::vector<double>, 2> crossBridgeRate;   ///< per-type cross-bridge rate E_xb (W)
    std::array<std::vector<double>, 2> recoveryRate;      ///< per-type recovery rate E_rec (W)
    std::vector<double> activationRateTotal, crossBridgeRateTotal, recoveryRateTotal;  ///< (W)
    std::vector<double> basalRate;               ///< (W), 0 unless enabled
    std::vector<double> metabolicRate;           ///< total E (W)
    std::vector<double> mechanicalPower;         ///< P (W), positive when shortening
    std::vector<double> heatRate;                ///< E - P (W)
    // Time integrals from t = 0, integrated with the state (not from the samples).
    std::vector<double> metabolicEnergy;         ///< (J)
    std::vector<double> activationEnergy, crossBridgeEnergy, recoveryEnergy, basalEnergy;  ///< (J)
    std::array<std::vector<double>, 2> initialEnergy;  ///< per-type activation + cross-bridge energy (J)
    std::vector<double> mechanicalWork;          ///< net work of the contractile element (J)
    std::vector<double> positiveWork;            ///< integral of max(P, 0) (J)
    std::vector<double> heat;                    ///< (J)
    /// Integrator statistics.
    long numSteps = 0, numRhsEvaluations = 0, numJacobianEvaluations = 0, numRestarts = 0;
    /// State at the final time (the muscle's state vector), to continue a simulation.
    std::vector<double> finalState;
};

}  // namespace vo2sim
