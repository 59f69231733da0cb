#include "vo2sim/EstablishedMuscleEnergetics.h"

#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

namespace {
MuscleEnergeticsProperties propertiesOf(const Tsianos2012Muscle& m) {
    MuscleEnergeticsProperties p;
    p.maxIsometricForce = m.getMaxIsometricForce();
    p.optimalFiberLength = m.getOptimalFiberLength();
    p.maxContractionVelocity_L0_per_s = std::fabs(m.getFiberTypes().getFast().Vmax);
    p.slowTwitchRatio = m.getParameters().slowFraction;
    p.mass = m.getMass();
    return p;
}
}  // namespace

const char* EstablishedMuscleEnergetics::getModelName(Model model) {
    switch (model) {
    case Model::Umberger2010: return "umberger2010";
    case Model::Bhargava2004: return "bhargava2004";
    case Model::Uchida2016: return "uchida2016";
    }
    return "?";
}

namespace {
constexpr EstablishedMuscleEnergetics::Model kModels[] = {EstablishedMuscleEnergetics::Model::Umberger2010,
                                                          EstablishedMuscleEnergetics::Model::Bhargava2004,
                                                          EstablishedMuscleEnergetics::Model::Uchida2016};
}  // namespace

std::vector<std::string> EstablishedMuscleEnergetics::getModelNames() {
    std::vector<std::string> names;
    for (Model m : kModels) names.push_back(getModelName(m));
    return names;
}

EstablishedMuscleEnergetics::Model EstablishedMuscleEnergetics::parseModel(const std::string& name,
                                                                           const std::string& parameter) {
    for (Model m : kModels)
        if (name == getModelName(m)) return m;
    std::string known;
    for (const std::string& n : getModelNames()) known += (known.empty() ? "" : ", ") + n;
    throw InvalidParameter("energetics", parameter, name, "expected one of " + known);
}

EstablishedMuscleEnergetics::EstablishedMuscleEnergetics(Model model, const Tsianos2012Muscle& muscle,
                                                         ExcitationInput excitation)
    : m_model(model), m_excitationInput(excitation), m_muscle(muscle) {
    const MuscleEnergeticsProperties p = propertiesOf(muscle);
    switch (model) {
    case Model::Umberger2010: m_umberger.emplace(p); break;
    case Model::Bhargava2004: m_bhargava.emplace(p); break;
    case Model::Uchida2016: m_uchida.emplace(p); break;
    }
}

MuscleEnergeticsState EstablishedMuscleEnergetics::calcState(double u, const Tsianos2012Muscle::Outputs& o) const {
    MuscleEnergeticsState s;
    s.excitation = u;
    // Rounding in the lumped weights can leave the active state a hair above 1.
    s.activation = std::min(1.0, std::max(0.0, m_muscle.calcActiveState(o)));
    if (m_excitationInput == ExcitationInput::ActiveState) s.excitation = s.activation;
    s.normalizedFiberLength = o.fascicleLength;
    s.fiberVelocity = o.fascicleVelocity * m_muscle.getOptimalFiberLength();
    s.activeFiberForce = std::max(0.0, o.activeForce);
    s.fiberForce = o.fiberForce;
    s.activeForceLengthMultiplier = std::min(1.0, std::max(0.0, m_muscle.calcForceLengthFactor(o.fascicleLength)));
    return s;
}

double EstablishedMuscleEnergetics::calcRate(double u, const Tsianos2012Muscle::Outputs& o) const {
    const MuscleEnergeticsState s = calcState(u, o);
    if (m_umberger) return m_umberger->calcRates(s).total;
    if (m_bhargava) return m_bhargava->calcRates(s).total;
    return m_uchida->calcRates(s).total;
}

}  // namespace vo2sim
