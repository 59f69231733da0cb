#pragma once
/** @file
 * The energetic muscle: Virtual Muscle 4 force (Cheng, Brown & Loeb 2000; Song et al. 2008) with
 * the recruitment and energetics of Tsianos, Rustin & Loeb (2012), IEEE TNSRE 20(2):117-133. */
#include "vo2sim/FiberTypeDatabase.h"
#include "vo2sim/MuscleParameters.h"
#include "vo2sim/Tsianos2012Energetics.h"
#include "vo2sim/Tsianos2012LumpedRecruitment.h"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace vo2sim {

/** One musculotendon unit of slow and fast fibers that turns excitation and musculotendon length
 * into force and metabolic energy rate.
 *
 * The object holds parameters only and all of its methods are const: the dynamic state lives in
 * a caller-owned array `y` (or, inside Simbody, in the SimTK::State), so one muscle serves any
 * number of threads.
 *
 * ## Force (Virtual Muscle 4; docs/muscle_model.md, "Force")
 * Excitation U (0..1) recruits motor units and sets their firing envelope
 * f_env = fmin + (fmax - fmin)(U - U_th)/(1 - U_th) for U >= U_th (f0.5 units). Two first-order
 * filters give f_int and f_eff (time constant T_f, rise/fall branches); activation
 * Af = 1 - exp(-((Y S f_eff)/(af nf(L)))^nf(L)) includes sag S (fast) and yield Y (slow). The
 * contractile element force is
 *     F_CE = F0 max(0, F_PE1(L, V) + sum_units R_j Af_j (FL(L) FV(V, L) + F_PE2(L))),
 * the series elastic element carries F_SE(L_SE), L_SE = (L_MT - L0 L)/L0T, and a fascicle mass
 * m_eff (half the muscle mass) sits between them: m_eff d^2x/dt^2 = F_SE - F_CE, x = L L0.
 *
 * ## Recruitment
 * - Recruitment::Lumped (default, Tsianos 2012): one lumped unit per fiber type whose recruited
 *   weight R_i = W_i(U_eff) R_i,raw(U_eff) follows an effective excitation state U_eff
 *   (Tsianos2012LumpedRecruitment). 9 states.
 * - Recruitment::NaturalDiscrete (the reference): N equal-PCSA motor units per fiber type,
 *   thresholds U_th,j = max(Ur x cumulative PCSA fraction up to and including unit j, 0.001),
 *   slow units first; each unit has its own f_int, f_eff (and S for fast units). The yield state
 *   depends only on V and is therefore exactly shared by the units of a type.
 *
 * ## Energetics (Tsianos 2012; docs/muscle_model.md, "Energetics"), per fiber type i, in W
 *     E_a,i  = M R_i A_i e_a,tet,i                 activation (A_i = Af at L = 1 by default)
 *     E_xb,i = M R_i Af_i FL_i(L) e_xb,tet,i(v)     cross-bridge cycling (v = V / V_ref)
 *     E_rec,i = r_i (E_a,i + E_xb,i)                ATP/PCr recovery (or first-order lagged)
 * with M the muscle mass and R_i the PCSA-weighted recruited fraction (so M R_i is the active
 * mass). Total metabolic rate E = sum_i (E_a,i + E_xb,i + E_rec,i) (+ basal, optional).
 * Mechanical power P = -F_active v, the power of the active part of the contractile element
 * (positive when shortening; the passive parallel element stores, returns and dissipates energy
 * without metabolism); heat rate Q = E - P is the metabolic heat (viscous heat of the passive
 * element not included). Energy balance over any interval:
 *     integral(E) = integral(Q) + W_ext + delta(tendon, PE1 and kinetic energy) + passive dissipation,
 * with W_ext = -integral(F_SE dL_MT) the work done on the environment (tests/cpp/test_energy_balance).
 *
 * ## State vector (getStateNames() lists it)
 * x (fascicle length, m), v (fascicle velocity, m/s), [U_eff], then per type [Y], per unit
 * f_int, f_eff, [S], then [E_rec per type (W)] when recovery is lagged. */
class Tsianos2012Muscle {
public:
    enum class Recruitment { Lumped, NaturalDiscrete };

    struct Options {
        Recruitment recruitment = Recruitment::Lumped;
        /// Motor units per fiber type in NaturalDiscrete mode.
        int unitsPerFiberType = 100;
        Tsianos2012Energetics::Options energetics;
        /// Valid fascicle lengths (L0 units). The lower bound keeps 1/L terms away from their
        /// pole (below it active force is already cancelled by PE2); the upper bound is
        /// maxLengthFactor x the smallest nf1/(nf1 - nf0), beyond which nf(L) <= 0 and the
        /// activation-frequency relation is undefined (feedbax uses 0.95 as well).
        double minFascicleLength = 0.3;
        double maxLengthFactor = 0.95;
    };

    /// What the environment imposes: excitation (0..1) and musculotendon length (m), and, for
    /// lumped recruitment, optionally the effective excitation U_eff (0..1) instead of its state:
    /// a driver that knows U_eff in closed form (a piecewise-constant excitation,
    /// Tsianos2012LumpedRecruitment::ConstantExcitationResponse) imposes it, and the state's
    /// derivative is then 0. NaN (the default): U_eff is the state's.
    /// `riseFall`, if given, holds each motor unit's branch of the rise/fall time constant
    /// (+1 rising, -1 falling; getNumUnits() values) instead of choosing it from the state
    /// (rising while f_int >= f_eff): the derivative of f_int jumps where the two cross, and a
    /// driver that locates those crossings (root finding) and switches the branch there keeps
    /// the right-hand side smooth between them, as it does at excitation edges.
    /// The lumped recruitment's weights at an effective excitation (calcLumpedWeights): per
    /// fibre type the recruited share of the muscle's PCSA (raw) and the weight R of its lumped
    /// unit (raw times the weighting polynomial).
    struct LumpedWeights {
        double R[2] = {0, 0}, raw[2] = {0, 0};
    };
    /// `lumpedWeights`, with an imposed effectiveExcitation, may hold calcLumpedWeights of it,
    /// for a driver that evaluates many states at one time (a step's Newton iterations, a
    /// Jacobian's columns) to compute once.
    struct Inputs {
        double excitation = 0;
        double musculotendonLength = 0;
        double effectiveExcitation = std::numeric_limits<double>::quiet_NaN();
        const signed char* riseFall = nullptr;
        const LumpedWeights* lumpedWeights = nullptr;
    };

    /// Per-fiber-type results at one instant.
    struct FiberTypeOutputs {
        double recruitedFraction = 0;  ///< recruited share of this type's PCSA, 0..1
        double activation = 0;         ///< sum R_j Af_j / Fpcsa_i: the type's active state, 0..1
        double activationRate = 0;     ///< E_a,i (W)
        double crossBridgeRate = 0;    ///< E_xb,i (W)
        double recoveryRate = 0;       ///< E_rec,i (W)
        double initialRate() const { return activationRate + crossBridgeRate; }
    };

    struct Outputs {
        double fascicleLength = 0;       ///< L (L0 units)
        double fascicleVelocity = 0;     ///< V (L0/s, negative shortening)
        double tendonLength = 0;         ///< L_SE (L0T units)
        double effectiveExcitation = 0;  ///< U_eff (lumped) or U (discrete)
        double tendonForce = 0;          ///< F_SE (N): the force the muscle applies to its path
        double fiberForce = 0;           ///< F_CE (N)
        double activeForce = 0;          ///< force of the active element (N): F0 sum R Af (FL FV + PE2)
        double parallelElasticForce = 0; ///< F_CE - activeForce (N): F0 F_PE1 (viscosity included),
                                         ///< or -activeForce while F_CE is clipped at 0
        std::array<FiberTypeOutputs, 2> fiberTypes;  ///< 0 slow, 1 fast
        double activationRate = 0, crossBridgeRate = 0, recoveryRate = 0, basalRate = 0;  ///< (W)
        double metabolicRate = 0;        ///< total (W)
        double mechanicalPower = 0;      ///< (W), positive when shortening
        double heatRate = 0;             ///< metabolicRate - mechanicalPower (W)
    };

    /// A muscle with the default options and the built-in data sets.
    explicit Tsianos2012Muscle(const MuscleParameters& parameters);
    Tsianos2012Muscle(
        const MuscleParameters& parameters, const Options& options,
        const FiberTypeDatabase& fiberTypes = FiberTypeDatabase::getHumanVM401(),
        const Tsianos2012Energetics& energetics = Tsianos2012Energetics::getDefault(),
        const Tsianos2012LumpedRecruitment& lumped = Tsianos2012LumpedRecruitment::getDefault());

    const MuscleParameters& getParameters() const { return m_params; }
    const Options& getOptions() const { return m_options; }
    const FiberTypeDatabase& getFiberTypes() const { return m_db; }
    const Tsianos2012Energetics& getEnergetics() const { return m_energetics; }
    const Tsianos2012LumpedRecruitment& getLumpedRecruitment() const { return m_lumped; }
    /// Index of U_eff in the state (lumped recruitment), -1 without one.
    int getEffectiveExcitationIndex() const { return m_iUeff; }
    /// The fast fibres' recruitment threshold U2 = Ur x slow fraction.
    double getFastThreshold() const { return m_U2; }
    const std::string& getName() const { return m_params.name; }

    double getMaxIsometricForce() const { return m_F0; }      ///< F0 (N)
    double getOptimalFiberLength() const { return m_L0; }     ///< L0 (m)
    double getTendonLengthAtF0() const { return m_L0T; }      ///< L0T (m)
    double getMass() const { return m_mass; }                 ///< M (kg)
    double getMaxFascicleLength() const { return m_Lmax; }    ///< Lmax (L0 units)
    double getMinValidFascicleLength() const { return m_Lvalid[0]; }
    double getMaxValidFascicleLength() const { return m_Lvalid[1]; }
    /// PCSA fraction of fiber type i (0 slow, 1 fast).
    double getFiberTypeFraction(int i) const { return m_Fpcsa[i]; }
    /// The muscle's active state sum_i Fpcsa_i R_i Af_i (0..1) in these outputs: the share of
    /// the cross-section recruited and activated.
    double calcActiveState(const Outputs& outputs) const;
    /// The PCSA-weighted force-length factor sum_i Fpcsa_i FL_i(L) at fascicle length L (L0).
    double calcForceLengthFactor(double L) const;

    int getNumStates() const { return int(m_stateNames.size()); }
    const std::vector<std::string>& getStateNames() const { return m_stateNames; }
    /// Typical magnitude of each state, for absolute integration tolerances.
    const std::vector<double>& getStateScales() const { return m_stateScales; }
    int getNumUnits() const { return int(m_units.size()); }
    /// The firing envelope f_env (f0.5 units) that excitation U gives motor unit `unit`: 0 below
    /// its threshold, fmin + (fmax - fmin)(U - U_th)/(1 - U_th) from it.
    double calcFiringEnvelope(int unit, double U) const;
    /// The lumped recruitment's weights at effective excitation Ueff (lumped recruitment).
    LumpedWeights calcLumpedWeights(double Ueff) const;
    /// The distinct excitation levels at which a motor unit (or lumped unit) is recruited: the
    /// firing envelope jumps from 0 to fmin there, so an integrator should restart when a
    /// prescribed excitation crosses one (MuscleExperiment does).
    const std::vector<double>& getRecruitmentThresholds() const { return m_thresholds; }

    /// @name Structure of the state vector, for structured (block) Jacobians
    /// Every motor unit's derivatives depend only on its own states (a consecutive block:
    /// f_int, f_eff[, S]) and on the few 'global' states (x, v, U_eff, Y); the global states
    /// depend on the units only through their active forces. Lagged recovery states affect no
    /// derivative. MuscleExperiment uses this to solve the Newton systems of a discrete pool in
    /// O(units) instead of O(units^3).
    /// @{
    std::vector<int> getGlobalStateIndices() const;
    /// (first index, size) of each unit's block.
    std::vector<std::pair<int, int>> getUnitStateBlocks() const;
    /// Which derivatives each state may move: for state k, the states whose derivatives
    /// calcDerivatives computes from it (a superset: where a dependence is exactly zero for some
    /// states, e.g. a branch or a unit at rest, it is still listed). A Jacobian by difference
    /// quotients may perturb states with disjoint lists at once.
    std::vector<std::vector<int>> getStateDependents() const;
    /// Each unit's active force w_j Af_j (FL FV + PE2) (F0 units) into `contributions`
    /// (getNumUnits() values); returns false if F_CE is clipped at 0 (then they do not act).
    bool calcUnitActiveForces(const Inputs& in, const double* y, double* contributions) const;
    /// d(dv/dt)/d(unit active force): -F0/m_eff (1/s^2 per F0 unit, as m/s^2).
    double getActiveForceToAcceleration() const { return -m_F0 / m_massEff; }
    /// @}

    /// Fascicle length L (L0 units) at which the passive fascicle and tendon balance at rest:
    /// F_SE((L_MT - L0 L)/L0T) = F_PE1(L, 0). Throws InvalidParameter naming the musculotendon
    /// length if the balance lies outside the valid fascicle length range.
    double calcPassiveEquilibriumFascicleLength(double musculotendonLength) const;
    /// The resting state at a musculotendon length: passive equilibrium, v = 0, no excitation,
    /// S = aS1, Y = 1.
    void calcRestingState(double musculotendonLength, double* y) const;
    /// The steady state of an isometric contraction at constant excitation U with the fascicle
    /// at length L (L0 units): f_int = f_eff = f_env, U_eff = U, S at its target, Y = 1, v = 0,
    /// lagged recovery at r E_init.
    void calcSteadyIsometricState(double U, double L, double* y) const;
    /// Normalized fiber force F_CE/F0 of that steady state (algebraic, no integration).
    double calcSteadyIsometricForce(double U, double L) const;
    /// The musculotendon length (m) at which a steady isometric contraction at excitation U
    /// holds the fascicle at length L: L L0 + L0T L_SE(F_CE/F0).
    double calcIsometricMusculotendonLength(double U, double L) const;

    /// State derivatives ydot at inputs and state y; if `out` is given it receives the outputs.
    /// Returns 0, or 1 if the state lies outside the model's valid domain (fascicle length out
    /// of range, non-finite values); ydot is then not set. Inputs are not validated here (hot
    /// path): see validateInputs().
    int calcDerivatives(const Inputs& in, const double* y, double* ydot,
                        Outputs* out = nullptr) const;
    /// Outputs at inputs and state y.
    Outputs calcOutputs(const Inputs& in, const double* y) const;
    /// The tendon force F_SE (N) alone at musculotendon length L_MT (m) and state y: what
    /// calcDerivatives reports as Outputs::tendonForce, at a fraction of the cost (it depends
    /// on the fascicle length only).
    double calcTendonForce(double musculotendonLength, const double* y) const {
        return m_F0 * m_db.getTissue().calcTendonForce((musculotendonLength - y[0]) / m_L0T);
    }
    /// Throws InvalidParameter if the excitation is not in [0, 1] or the length is not finite
    /// and positive.
    void validateInputs(const Inputs& in, const std::string& where) const;
    /// Why a state is invalid (empty if valid).
    std::string describeInvalidState(const double* y) const;

private:
    struct Unit {
        int type;         // 0 slow, 1 fast
        double weight;    // PCSA fraction of the whole muscle (discrete); unused (lumped)
        double threshold; // recruitment threshold U_th
        int offset;       // index of f_int; f_eff at offset + 1, S at offset + 2 if sag
    };
    const FiberType& type(int i) const { return i == 0 ? m_db.getSlow() : m_db.getFast(); }
    double calcEnvelope(const FiberType& ft, double U, double threshold) const;

    MuscleParameters m_params;
    Options m_options;
    FiberTypeDatabase m_db;
    Tsianos2012Energetics m_energetics;
    Tsianos2012LumpedRecruitment m_lumped;

    double m_F0 = 0, m_L0 = 0, m_L0T = 0, m_mass = 0, m_massEff = 0, m_Lmax = 0;
    double m_Lvalid[2] = {0, 0};
    double m_Fpcsa[2] = {0, 0};
    double m_Ur = 0, m_U1 = 0, m_U2 = 0;
    double m_velocityRef[2] = {1, 1};  // V_ref of the energetics velocity argument (L0/s)
    double m_eActTet[2] = {0, 0};      // e_a,tet (W/kg)
    Tsianos2012Energetics::CrossBridgeCurve m_crossBridge[2];  // e_xb,tet(v), Options' lengthening model

    std::vector<Unit> m_units;
    std::vector<double> m_thresholds;
    int m_iUeff = -1;
    int m_iY[2] = {-1, -1};
    int m_iErec[2] = {-1, -1};
    std::vector<std::string> m_stateNames;
    std::vector<double> m_stateScales;
};

/// Parse "lumped" / "natural_discrete"; throws InvalidParameter otherwise.
Tsianos2012Muscle::Recruitment parseRecruitment(const std::string& name);
/// The names parseRecruitment accepts, in the enum's order, and the name of a value.
std::vector<std::string> getRecruitmentNames();
std::string getOptionName(Tsianos2012Muscle::Recruitment value);

}  // namespace vo2sim
