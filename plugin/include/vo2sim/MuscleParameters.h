#pragma once
/** @file
 * Morphometry of one musculotendon unit: maximal isometric force, optimal fascicle length,
 * tendon, fiber composition and recruitment, with the Virtual Muscle rules that derive mass,
 * tendon length at F0 and maximal fascicle length from them. */
#include "vo2sim/MuscleTissue.h"

#include <string>
#include <vector>

namespace vo2sim {

/** Parameters of one musculotendon unit, in SI units.
 *
 * Required: F0 (N), L0 (m) and the tendon slack length (m). Everything else has a default read
 * from models/muscles/vm4_muscle_defaults.json. Derived quantities (VM 4.0.1 manual pp.53-55):
 * - tendon length at F0: L0T = tendonLengthAtF0OverSlack x slack, unless L0T is given;
 * - mass: M = rho F0 L0 / sigma (PCSA = F0/sigma, M = rho PCSA L0), unless given;
 * - maximal fascicle length Lmax (in L0), which places the passive parallel element: given
 *   directly, or from the maximal anatomical path length by Virtual Muscle's rule
 *   Lmax = (Lpath,max - L0T L_SE*)/L0, where L_SE* is the tendon length carrying the PE1 force
 *   at L = Lmax (VM 4.0 S-function, mdlInitializeConditions; docs/muscle_model.md, "Force"). */
struct MuscleParameters {
    /// A parameter set with every default filled in and F0, L0, slack unset (NaN).
    MuscleParameters();

    std::string name;                   ///< free text, used in error messages
    double maxIsometricForce = 0;       ///< F0 (N)
    double optimalFiberLength = 0;      ///< L0 (m)
    double tendonSlackLength = 0;       ///< (m)
    double tendonLengthAtF0OverSlack = 0;  ///< L0T / slack (default 1.05)
    double tendonLengthAtF0 = 0;        ///< L0T (m); NaN: derive from slack and the ratio
    double slowFraction = 0;            ///< PCSA fraction of slow fibers, [0, 1]
    double fullRecruitmentExcitation = 0;  ///< Ur, (0, 1]: excitation recruiting every unit
    double maxFascicleLength = 0;       ///< Lmax (L0 units); NaN: derive from maxPathLength
    double maxPathLength = 0;           ///< Lpath,max (m); used when Lmax is NaN
    double mass = 0;                    ///< (kg); NaN: derive from F0, L0 and the tissue
    double effectiveMassFraction = 0;   ///< share of the mass in the fascicle equation of motion

    /// One of the 13 knee muscles of Tsianos & MacFadden 2016 Table 1, by code (VL VI VM RF SM
    /// BFlh BFsh ST GRA TFL SAR LG MG), from models/muscles/tsianos2016_table1.json. Muscles that
    /// cross only the knee come with their maximal path length; the others need Lmax set.
    static MuscleParameters getTsianos2016(const std::string& code);
    static std::vector<std::string> getTsianos2016Codes();

    double calcTendonLengthAtF0() const;
    double calcMass(const MuscleTissue& tissue) const;
    double calcMaxFascicleLength(const MuscleTissue& tissue) const;
    /// PCSA (m^2) = F0 / sigma.
    double calcPhysiologicalCrossSection(const MuscleTissue& tissue) const;

    /// @name Physical ranges (validate() refuses a value outside, naming it and its range)
    /// @{
    /// F0 (N): (0, 20000]. The strongest human muscles (soleus, the vasti) reach about 8000 N.
    static constexpr double kMaxIsometricForce_N = 20000.0;
    /// L0 and the tendon slack length (m): (0, 1]. The longest human fascicles (sartorius) are
    /// about 0.5 m, the longest tendons (the gastrocnemii's) about 0.4 m.
    static constexpr double kMaxLength_m = 1.0;
    /// The maximal musculotendon path length (m): (0, 2], a leg's length.
    static constexpr double kMaxPathLength_m = 2.0;
    /// Tendon length at F0 over slack length: [1, 1.2]. Tendons are stretched 3-5 % at F0
    /// (Virtual Muscle's default 1.05) and tear at 10-15 %.
    static constexpr double kMaxTendonStrainRatio = 1.2;
    /// Lmax (L0 units), which places the passive parallel element, has two bounds:
    /// - the passive force at the optimal length L0 at most F0 (kMaxPassiveForceAtL0): a resting
    ///   muscle at L0 is nearly slack, and with VM4's human tissue this puts Lmax above about
    ///   0.835 (the knee muscles' least is BFsh's 0.843, with 0.94 F0 at L0). Lmax = 0.1 had the
    ///   isometric experiment at L0 report 204 F0;
    /// - at most 3 L0: fibres tear long before three times their optimal length; the largest Lmax
    ///   of the study's sensitivity configurations is 2.17 (RF, longest fascicle, shortest tendon).
    static constexpr double kMaxPassiveForceAtL0 = 1.0;
    static constexpr double kMaxMaxFascicleLength = 3.0;
    /// A given mass (kg): (0, 10]; the heaviest human muscle (gluteus maximus) is about 1 kg.
    static constexpr double kMaxMass_kg = 10.0;
    /// @}

    /// Throws InvalidParameter naming the parameter, its value and its range.
    void validate(const MuscleTissue& tissue) const;
};

}  // namespace vo2sim
