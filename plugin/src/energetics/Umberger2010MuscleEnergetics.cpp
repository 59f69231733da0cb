#include "vo2sim/Umberger2010MuscleEnergetics.h"

#include "energetics/MuscleEnergeticsCoefficients.h"
#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

namespace {
const char* kWhere = "Umberger2010MuscleEnergetics";

void checkOptions(const Umberger2010MuscleEnergetics::Options& o) {
    // < 0 means "the data file's value"; 0 would silently switch the heat terms off.
    if (!std::isfinite(o.aerobicFactor) || o.aerobicFactor == 0)
        throw InvalidParameter(kWhere, "aerobic factor", o.aerobicFactor, "must be > 0 (or < 0 for the default)");
    detail::checkSharedOptions(kWhere, o.muscleEffortScalingFactor, o.bodyMass, o.basalCoefficient,
                               o.basalExponent);
}
}  // namespace

Umberger2010MuscleEnergetics::Umberger2010MuscleEnergetics(const MuscleEnergeticsProperties& muscle)
    : Umberger2010MuscleEnergetics(muscle, Options()) {}

Umberger2010MuscleEnergetics::Umberger2010MuscleEnergetics(const MuscleEnergeticsProperties& muscle,
                                                           const Options& options)
    : m_muscle(muscle), m_options(options) {
    checkOptions(options);
    const detail::UmbergerCoefficients& c = detail::getUmbergerCoefficients();
    m_mass = muscle.calcMass(c.specificTension, c.density, kWhere);
    m_aerobicFactor = options.aerobicFactor > 0 ? options.aerobicFactor : c.aerobicFactor;
    m_basalCoefficient = options.basalCoefficient >= 0 ? options.basalCoefficient : c.basalCoefficient;
    m_basalExponent = options.basalExponent >= 0 ? options.basalExponent : c.basalExponent;
}

Umberger2010MuscleEnergetics::Rates
Umberger2010MuscleEnergetics::calcRates(const MuscleEnergeticsState& state) const {
    state.validate(kWhere);
    const detail::UmbergerCoefficients& c = detail::getUmbergerCoefficients();
    const Options& o = m_options;
    const double F0 = m_muscle.maxIsometricForce;
    if (state.activeFiberForce < -1e-6 * F0)
        throw InvalidParameter(kWhere, "active fiber force (N)", state.activeFiberForce,
                               "must be >= 0 (a fibre cannot push)");

    const double u = o.muscleEffortScalingFactor * state.excitation;
    const double a = o.muscleEffortScalingFactor * state.activation;
    // Roundoff of an equilibrium solver can leave a tiny negative active force.
    const double activeForce = std::max(0.0, o.muscleEffortScalingFactor * state.activeFiberForce);
    const double lNorm = state.normalizedFiberLength;
    const double vNorm = state.fiberVelocity / m_muscle.optimalFiberLength;  // L0/s, as in [U03]
    const double fIso = state.activeForceLengthMultiplier;
    const double S = m_aerobicFactor;

    double A = 0;
    switch (o.activationTerm) {
    case ActivationTerm::ExcitationOrMean: A = u > a ? u : 0.5 * (u + a); break;
    case ActivationTerm::Excitation: A = u; break;
    case ActivationTerm::Activation: A = a; break;
    }

    double r = m_muscle.slowTwitchRatio;
    if (o.useBhargavaRecruitment) {
        const detail::RecruitedShares s = detail::calcBhargavaRecruitment(r, u);
        // At u = 0 nothing is recruited; the limit of the share as u -> 0 is 1 (slow first).
        r = u == 0 ? 1.0 : s.slow / (s.slow + s.fast);
    }

    // OpenSim evaluates every term when the non-negative-total rule needs them, whether or not
    // the term is reported; we do the same so that the reported terms agree with its probes.
    const bool needAll = o.forbidNegativeTotalPower;
    double am = 0, sl = 0, w = 0;  // W/kg
    if (needAll || o.activationMaintenanceRateOn) {
        const double h = c.amFastTwitchSlope * (1.0 - r) + c.amIntercept;
        const double lengthShare = lNorm <= 1.0 ? 1.0
            : c.amLongFiberConstantShare + c.amLongFiberForceLengthShare * fIso;
        am = S * std::pow(A, c.amActivationExponent) * h * lengthShare;
    }
    if (needAll || o.shorteningRateOn) {
        const double vmaxFast = m_muscle.maxContractionVelocity_L0_per_s;
        const double vmaxSlow = vmaxFast / c.fastToSlowVmaxRatio;
        const double alphaSlow = c.alphaSlowNumerator / vmaxSlow;
        const double alphaFast = c.alphaFastNumerator / vmaxFast;
        if (vNorm <= 0) {
            const double slow = std::min(-alphaSlow * vNorm, c.slowShorteningCap);
            const double fast = -alphaFast * vNorm;
            sl = S * std::pow(A, c.shorteningActivationExponent) * (r * slow + (1.0 - r) * fast);
        } else {
            const double k = o.includeNegativeMechanicalWork ? c.lengtheningCoefficient2003
                                                             : c.lengtheningCoefficient2010;
            sl = S * std::pow(A, c.lengtheningActivationExponent) * k * alphaSlow * vNorm;
        }
        if (lNorm > 1.0) sl *= fIso;
    }
    if (needAll || o.mechanicalWorkRateOn) {
        if (o.includeNegativeMechanicalWork || state.fiberVelocity <= 0)
            w = -activeForce * state.fiberVelocity / m_mass;
    }
    if (o.forbidNegativeTotalPower) {
        const double sum = am + sl + w;
        if (sum < 0) sl -= sum;  // the absorbed energy leaves as heat, not as chemical energy
    }

    Rates out;
    out.activationMaintenance = o.activationMaintenanceRateOn ? am * m_mass : 0.0;
    out.shortening = o.shorteningRateOn ? sl * m_mass : 0.0;
    out.mechanicalWork = o.mechanicalWorkRateOn ? w * m_mass : 0.0;
    if (o.enforceMinimumHeatRate && o.activationMaintenanceRateOn && o.shorteningRateOn &&
        am + sl < c.minimumHeatRate)
        out.minimumHeatRateTopUp = (c.minimumHeatRate - (am + sl)) * m_mass;
    out.basal = detail::calcBasalRate(o.basalRateOn, o.bodyMass, m_basalCoefficient, m_basalExponent);
    out.total = out.activationMaintenance + out.shortening + out.mechanicalWork + out.basal +
                out.minimumHeatRateTopUp;
    return out;
}

}  // namespace vo2sim
