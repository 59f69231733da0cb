// Internal: the coefficients of the Umberger (2003/2010) and Bhargava (2004) energetics models,
// read once from the built-in data files models/energetics/umberger2003.json and
// bhargava2004.json, and the recruitment rule both models share.
#pragma once

#include "numerics/PiecewiseLinear.h"

namespace vo2sim {
namespace detail {

struct UmbergerCoefficients {
    double amFastTwitchSlope = 0, amIntercept = 0, amActivationExponent = 0;
    double amLongFiberConstantShare = 0, amLongFiberForceLengthShare = 0;
    double alphaSlowNumerator = 0, alphaFastNumerator = 0, fastToSlowVmaxRatio = 0;
    double slowShorteningCap = 0, shorteningActivationExponent = 0, lengtheningActivationExponent = 0;
    double lengtheningCoefficient2003 = 0, lengtheningCoefficient2010 = 0;
    double aerobicFactor = 0, minimumHeatRate = 0, basalCoefficient = 0, basalExponent = 0;
    double specificTension = 0, density = 0;
};

struct BhargavaCoefficients {
    double activationSlow = 0, activationFast = 0, maintenanceSlow = 0, maintenanceFast = 0;
    double activationDecayFactor = 0;
    PiecewiseLinear maintenanceLengthDependence;
    double shorteningIsometricForce = 0, shorteningFiberForce = 0, lengtheningFiberForce = 0;
    double forceIndependentShortening = 0;
    double minimumHeatRate = 0, basalCoefficient = 0, basalExponent = 0;
    double specificTension = 0, density = 0;
};

const UmbergerCoefficients& getUmbergerCoefficients();
const BhargavaCoefficients& getBhargavaCoefficients();

/// Check the options both models share (effort scaling > 0, body mass >= 0, finite basal
/// coefficient and exponent); throws InvalidParameter naming `where`.
void checkSharedOptions(const char* where, double effortScaling, double bodyMass,
                        double basalCoefficient, double basalExponent);
/// The basal rate coefficient * bodyMass^exponent (W), with a negative option meaning the data
/// file's value; 0 when off or without a body mass.
double calcBasalRate(bool on, double bodyMass, double coefficient, double exponent);

/// Bhargava et al. (2004) recruitment: slow fibres first, u_ST = r sin(pi u/2) and
/// u_FT = (1 - r)(1 - cos(pi u/2)).
struct RecruitedShares {
    double slow = 0, fast = 0;
};
RecruitedShares calcBhargavaRecruitment(double slowTwitchRatio, double excitation);

}  // namespace detail
}  // namespace vo2sim
