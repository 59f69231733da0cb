#include "vo2sim/MuscleParameters.h"

#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace vo2sim {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Defaults {
    double Ur, ratio, massFraction, slowFraction;
};

const Defaults& getDefaults() {
    static const Defaults d = [] {
        const std::string rel = "muscles/vm4_muscle_defaults.json";
        const detail::JsonView root =
            detail::parseJson(detail::getEmbeddedDataFile(rel), detail::embeddedOrigin(rel));
        detail::checkFormat(root, "vo2sim.muscle_defaults", 1);
        return Defaults{root.getSourcedNumber("recruitment_excitation_Ur"),
                        root.getSourcedNumber("tendon_length_at_F0_over_slack"),
                        root.getSourcedNumber("effective_mass_fraction"),
                        root.getSourcedNumber("slow_fraction")};
    }();
    return d;
}

const std::map<std::string, MuscleParameters>& getTable() {
    static const std::map<std::string, MuscleParameters> table = [] {
        const std::string rel = "muscles/tsianos2016_table1.json";
        const detail::JsonView root =
            detail::parseJson(detail::getEmbeddedDataFile(rel), detail::embeddedOrigin(rel));
        detail::checkFormat(root, "vo2sim.muscle_table", 1);
        std::map<std::string, MuscleParameters> out;
        const detail::JsonView muscles = root.get("muscles");
        for (std::size_t i = 0; i < muscles.size(); ++i) {
            const detail::JsonView m = muscles.at(i);
            MuscleParameters p;
            const std::string code = m.get("code").asString();
            p.name = code;
            p.maxIsometricForce = m.getSourcedNumber("F0_N");
            p.optimalFiberLength = m.getSourcedNumber("L0_m");
            p.tendonSlackLength = m.getSourcedNumber("tendon_slack_length_m");
            p.slowFraction = m.getSourcedNumber("slow_fraction");
            if (m.has("path_length_max_m")) p.maxPathLength = m.getSourcedNumber("path_length_max_m");
            out.emplace(code, p);
        }
        return out;
    }();
    return table;
}

}  // namespace

MuscleParameters::MuscleParameters()
    : maxIsometricForce(kNaN), optimalFiberLength(kNaN), tendonSlackLength(kNaN),
      tendonLengthAtF0OverSlack(getDefaults().ratio), tendonLengthAtF0(kNaN),
      slowFraction(getDefaults().slowFraction), fullRecruitmentExcitation(getDefaults().Ur),
      maxFascicleLength(kNaN), maxPathLength(kNaN), mass(kNaN),
      effectiveMassFraction(getDefaults().massFraction) {}

MuscleParameters MuscleParameters::getTsianos2016(const std::string& code) {
    const auto& t = getTable();
    auto it = t.find(code);
    if (it == t.end()) {
        std::string codes;
        for (const auto& kv : t) codes += (codes.empty() ? "" : " ") + kv.first;
        throw InvalidParameter("MuscleParameters::getTsianos2016", "muscle code", code,
                               "unknown (known: " + codes + ")");
    }
    return it->second;
}

std::vector<std::string> MuscleParameters::getTsianos2016Codes() {
    // Table order, not alphabetical: extensors first, as in the study.
    static const char* order[] = {"VL", "VI", "VM", "RF", "SM", "BFlh", "BFsh",
                                  "ST", "GRA", "TFL", "SAR", "LG", "MG"};
    std::vector<std::string> out;
    for (const char* c : order)
        if (getTable().count(c)) out.push_back(c);
    return out;
}

double MuscleParameters::calcTendonLengthAtF0() const {
    return std::isnan(tendonLengthAtF0) ? tendonLengthAtF0OverSlack * tendonSlackLength
                                        : tendonLengthAtF0;
}

double MuscleParameters::calcPhysiologicalCrossSection(const MuscleTissue& tissue) const {
    return maxIsometricForce / tissue.specificTension_Pa;
}

double MuscleParameters::calcMass(const MuscleTissue& tissue) const {
    if (!std::isnan(mass)) return mass;
    return tissue.density_kg_per_m3 * calcPhysiologicalCrossSection(tissue) * optimalFiberLength;
}

double MuscleParameters::calcMaxFascicleLength(const MuscleTissue& tissue) const {
    if (!std::isnan(maxFascicleLength)) return maxFascicleLength;
    // PE1 force at L = Lmax does not depend on Lmax: c1 k1 ln(exp((1 - Lr1)/k1) + 1).
    const double fpe1AtLmax = tissue.calcParallelElasticForceElastic(1.0, 1.0);
    const double lseStar = tissue.calcTendonLength(fpe1AtLmax);
    return (maxPathLength - calcTendonLengthAtF0() * lseStar) / optimalFiberLength;
}

void MuscleParameters::validate(const MuscleTissue& tissue) const {
    const std::string w = "muscle '" + (name.empty() ? std::string("unnamed") : name) + "'";
    auto range = [](double lo, double hi, bool loOpen) {
        std::ostringstream o;
        o << (loOpen ? "(" : "[") << lo << ", " << hi << "]";
        return o.str();
    };
    auto within = [&](const char* n, double v, double lo, double hi, bool loOpen, const char* why) {
        if (!((loOpen ? v > lo : v >= lo) && v <= hi))
            throw InvalidParameter(w, n, v, "must be in " + range(lo, hi, loOpen) + " (" + why + ")");
    };
    within("F0_N", maxIsometricForce, 0, kMaxIsometricForce_N, true, "N; the strongest human muscles reach about 8000");
    within("L0_m", optimalFiberLength, 0, kMaxLength_m, true, "m; the longest human fascicles are about 0.5");
    within("tendon_slack_length_m", tendonSlackLength, 0, kMaxLength_m, true, "m; the longest human tendons are about 0.4");
    if (std::isnan(tendonLengthAtF0)) {
        within("tendon_length_at_F0_over_slack", tendonLengthAtF0OverSlack, 1.0, kMaxTendonStrainRatio, false,
               "a tendon carries F0 only when stretched, and tears at 10-15 % strain");
    } else {
        within("tendon_length_at_F0_m", tendonLengthAtF0, tendonSlackLength, kMaxTendonStrainRatio * tendonSlackLength,
               false, "m; from the slack length to 1.2 times it: tendons tear at 10-15 % strain");
    }
    within("slow_fraction", slowFraction, 0, 1, false, "a fraction of the PCSA");
    within("Ur", fullRecruitmentExcitation, 0, 1, true, "the excitation that recruits every unit");
    if (!std::isnan(mass)) within("mass_kg", mass, 0, kMaxMass_kg, true, "kg; the heaviest human muscle is about 1");
    within("effective_mass_fraction", effectiveMassFraction, 0, 1, true, "a share of the mass");
    // Lmax: at most kMaxMaxFascicleLength, and no more than F0 of passive force at L0.
    auto checkLmax = [&](const char* n, double given, double Lmax) {
        const std::string value = n == std::string("Lmax") ? "" : "gives Lmax = " + std::to_string(Lmax) + ", which ";
        if (!(Lmax > 0 && Lmax <= kMaxMaxFascicleLength))
            throw InvalidParameter(w, n, given, value + "must be in (0, 3] (L0 units: fibres tear long before three "
                                                        "times their optimal length)");
        const double passive = tissue.calcParallelElasticForceElastic(1.0, Lmax);
        if (!(passive <= kMaxPassiveForceAtL0))
            throw InvalidParameter(w, n, given, value + "gives a passive force of " + std::to_string(passive) +
                                                    " F0 at the optimal length; at most 1 F0 (a resting muscle at "
                                                    "L0 is nearly slack: Lmax above about 0.835 with VM4's tissue)");
    };
    if (std::isnan(maxFascicleLength)) {
        if (std::isnan(maxPathLength))
            throw InvalidParameter(w, "Lmax", maxFascicleLength,
                                   "not given: set the maximal fascicle length Lmax (L0 units) or "
                                   "the maximal musculotendon path length");
        within("path_length_max_m", maxPathLength, 0, kMaxPathLength_m, true, "m; a leg's length");
        checkLmax("path_length_max_m", maxPathLength, calcMaxFascicleLength(tissue));
    } else {
        checkLmax("Lmax", maxFascicleLength, maxFascicleLength);
    }
}

}  // namespace vo2sim
