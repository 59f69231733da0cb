#include "vo2sim/Bhargava2004MuscleEnergetics.h"

#include "energetics/MuscleEnergeticsCoefficients.h"
#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

namespace {
const char* kWhere = "Bhargava2004MuscleEnergetics";

void checkOptions(const Bhargava2004MuscleEnergetics::Options& o) {
    detail::checkSharedOptions(kWhere, o.muscleEffortScalingFactor, o.bodyMass, o.basalCoefficient,
                               o.basalExponent);
}
}  // namespace

Bhargava2004MuscleEnergetics::Bhargava2004MuscleEnergetics(const MuscleEnergeticsProperties& muscle)
    : Bhargava2004MuscleEnergetics(muscle, Options()) {}

Bhargava2004MuscleEnergetics::Bhargava2004MuscleEnergetics(const MuscleEnergeticsProperties& muscle,
                                                           const Options& options)
    : m_muscle(muscle), m_options(options) {
    checkOptions(options);
    const detail::BhargavaCoefficients& c = detail::getBhargavaCoefficients();
    m_mass = muscle.calcMass(c.specificTension, c.density, kWhere);
    m_basalCoefficient = options.basalCoefficient >= 0 ? options.basalCoefficient : c.basalCoefficient;
    m_basalExponent = options.basalExponent >= 0 ? options.basalExponent : c.basalExponent;
}

double Bhargava2004MuscleEnergetics::calcMaintenanceLengthFactor(double normalizedFiberLength) const {
    if (!(std::isfinite(normalizedFiberLength) && normalizedFiberLength > 0))
        throw InvalidParameter(kWhere, "normalized fiber length", normalizedFiberLength, "must be > 0");
    return detail::getBhargavaCoefficients().maintenanceLengthDependence.getValue(normalizedFiberLength);
}

Bhargava2004MuscleEnergetics::Rates
Bhargava2004MuscleEnergetics::calcRates(const MuscleEnergeticsState& state) const {
    state.validate(kWhere);
    const detail::BhargavaCoefficients& c = detail::getBhargavaCoefficients();
    const Options& o = m_options;
    const double F0 = m_muscle.maxIsometricForce;
    if (state.activeFiberForce < -1e-6 * F0)
        throw InvalidParameter(kWhere, "active fiber force (N)", state.activeFiberForce,
                               "must be >= 0 (a fibre cannot push)");

    const double k = o.muscleEffortScalingFactor;
    const double u = k * state.excitation;
    const double a = k * state.activation;
    // As OpenSim: effort scaling acts on the active force; the passive force is unchanged.
    const double activeForce = k * state.activeFiberForce;
    const double passiveForce = state.fiberForce - state.activeFiberForce;
    const double fiberForce = activeForce + passiveForce;
    const double v = state.fiberVelocity;
    const double fIso = a * state.activeForceLengthMultiplier * F0;
    const detail::RecruitedShares rec = detail::calcBhargavaRecruitment(m_muscle.slowTwitchRatio, u);

    const bool needAll = o.forbidNegativeTotalPower;  // as OpenSim: see Umberger2010MuscleEnergetics
    double act = 0, maint = 0, sh = 0, w = 0;  // W
    if (needAll || o.activationRateOn)
        act = m_mass * c.activationDecayFactor * (c.activationSlow * rec.slow + c.activationFast * rec.fast);
    if (needAll || o.maintenanceRateOn)
        maint = m_mass * c.maintenanceLengthDependence.getValue(state.normalizedFiberLength) *
                (c.maintenanceSlow * rec.slow + c.maintenanceFast * rec.fast);
    if (needAll || o.shorteningRateOn) {
        double alpha;
        if (o.useForceDependentShorteningConstant)
            alpha = v <= 0 ? c.shorteningIsometricForce * fIso + c.shorteningFiberForce * fiberForce
                           : c.lengtheningFiberForce * fiberForce;
        else
            alpha = v <= 0 ? c.forceIndependentShortening * fiberForce : 0.0;
        sh = -alpha * v;
    }
    if (needAll || o.mechanicalWorkRateOn) {
        if (o.includeNegativeMechanicalWork || v <= 0) w = -activeForce * v;
    }
    if (o.forbidNegativeTotalPower) {
        const double sum = act + maint + sh + w;
        if (sum < 0) sh -= sum;
    }

    Rates out;
    out.activation = o.activationRateOn ? act : 0.0;
    out.maintenance = o.maintenanceRateOn ? maint : 0.0;
    out.shortening = o.shorteningRateOn ? sh : 0.0;
    out.mechanicalWork = o.mechanicalWorkRateOn ? w : 0.0;
    const double minimumHeat = c.minimumHeatRate * m_mass;
    if (o.enforceMinimumHeatRate && o.activationRateOn && o.maintenanceRateOn && o.shorteningRateOn &&
        act + maint + sh < minimumHeat)
        out.minimumHeatRateTopUp = minimumHeat - (act + maint + sh);
    out.basal = detail::calcBasalRate(o.basalRateOn, o.bodyMass, m_basalCoefficient, m_basalExponent);
    out.total = out.activation + out.maintenance + out.shortening + out.mechanicalWork + out.basal +
                out.minimumHeatRateTopUp;
    return out;
}

}  // namespace vo2sim
