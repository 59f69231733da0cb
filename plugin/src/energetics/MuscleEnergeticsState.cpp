#include "vo2sim/MuscleEnergeticsProperties.h"
#include "vo2sim/MuscleEnergeticsState.h"

#include "vo2sim/InvalidParameter.h"

#include <cmath>

namespace vo2sim {

namespace {
void requireFinite(const std::string& where, const char* name, double v) {
    if (!std::isfinite(v)) throw InvalidParameter(where, name, v, "must be finite");
}
void requireInUnitInterval(const std::string& where, const char* name, double v) {
    requireFinite(where, name, v);
    if (v < 0 || v > 1) throw InvalidParameter(where, name, v, "must be in [0, 1]");
}
void requirePositive(const std::string& where, const char* name, double v) {
    requireFinite(where, name, v);
    if (v <= 0) throw InvalidParameter(where, name, v, "must be > 0");
}
}  // namespace

void MuscleEnergeticsState::validate(const std::string& where) const {
    requireInUnitInterval(where, "excitation", excitation);
    requireInUnitInterval(where, "activation", activation);
    requirePositive(where, "normalized fiber length", normalizedFiberLength);
    requireFinite(where, "fiber velocity (m/s)", fiberVelocity);
    requireFinite(where, "active fiber force (N)", activeFiberForce);
    requireFinite(where, "fiber force (N)", fiberForce);
    requireInUnitInterval(where, "active force-length multiplier", activeForceLengthMultiplier);
}

void MuscleEnergeticsProperties::validate(const std::string& where) const {
    requirePositive(where, "max isometric force (N)", maxIsometricForce);
    requirePositive(where, "optimal fiber length (m)", optimalFiberLength);
    requirePositive(where, "max contraction velocity (L0/s)", maxContractionVelocity_L0_per_s);
    requireInUnitInterval(where, "slow-twitch ratio", slowTwitchRatio);
    if (mass) requirePositive(where, "muscle mass (kg)", *mass);
    if (specificTension) requirePositive(where, "specific tension (Pa)", *specificTension);
    if (density) requirePositive(where, "density (kg/m^3)", *density);
}

double MuscleEnergeticsProperties::calcMass(double defaultSpecificTension, double defaultDensity,
                                            const std::string& where) const {
    validate(where);
    if (mass) return *mass;
    // A cylinder of the physiological cross-section F0/sigma and the fibre length L0, as
    // OpenSim's metabolics probes compute it, so that our watts are comparable with theirs.
    return maxIsometricForce / specificTension.value_or(defaultSpecificTension) *
           density.value_or(defaultDensity) * optimalFiberLength;
}

}  // namespace vo2sim
