#include "energetics/MuscleEnergeticsCoefficients.h"

#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>
#include <initializer_list>

namespace vo2sim {
namespace detail {

namespace {

JsonView openBuiltin(const char* relativePath, const char* model) {
    const JsonView root = parseJson(getEmbeddedDataFile(relativePath), embeddedOrigin(relativePath));
    checkFormat(root, "vo2sim.energetics", 1);
    if (root.get("model").asString() != model)
        root.get("model").fail(std::string("expected \"") + model + "\"");
    return root;
}

template <class T>
struct Field {
    const char* key;
    double T::*member;
};

template <class T>
void readFields(const JsonView& view, T& out, std::initializer_list<Field<T>> fields) {
    for (const Field<T>& f : fields) out.*(f.member) = view.getSourcedNumber(f.key);
}

UmbergerCoefficients readUmberger() {
    using C = UmbergerCoefficients;
    const JsonView root = openBuiltin("energetics/umberger2003.json", "Umberger2003");
    C c;
    readFields<C>(root.get("activation_maintenance"), c,
                  {{"fast_twitch_slope_W_per_kg", &C::amFastTwitchSlope},
                   {"intercept_W_per_kg", &C::amIntercept},
                   {"activation_exponent", &C::amActivationExponent},
                   {"long_fiber_constant_share", &C::amLongFiberConstantShare},
                   {"long_fiber_force_length_share", &C::amLongFiberForceLengthShare}});
    readFields<C>(root.get("shortening_lengthening"), c,
                  {{"slow_twitch_alpha_numerator_W_per_kg", &C::alphaSlowNumerator},
                   {"fast_twitch_alpha_numerator_W_per_kg", &C::alphaFastNumerator},
                   {"fast_to_slow_vmax_ratio", &C::fastToSlowVmaxRatio},
                   {"slow_twitch_shortening_cap_W_per_kg", &C::slowShorteningCap},
                   {"shortening_activation_exponent", &C::shorteningActivationExponent},
                   {"lengthening_activation_exponent", &C::lengtheningActivationExponent},
                   {"lengthening_coefficient_2003", &C::lengtheningCoefficient2003},
                   {"lengthening_coefficient_2010", &C::lengtheningCoefficient2010}});
    readFields<C>(root, c,
                  {{"aerobic_factor_aerobic", &C::aerobicFactor},
                   {"minimum_heat_rate_W_per_kg", &C::minimumHeatRate},
                   {"basal_coefficient_W_per_kg", &C::basalCoefficient},
                   {"basal_exponent", &C::basalExponent},
                   {"specific_tension_Pa", &C::specificTension},
                   {"density_kg_per_m3", &C::density}});
    return c;
}

BhargavaCoefficients readBhargava() {
    using C = BhargavaCoefficients;
    const JsonView root = openBuiltin("energetics/bhargava2004.json", "Bhargava2004");
    C c;
    readFields<C>(root, c,
                  {{"activation_constant_slow_twitch_W_per_kg", &C::activationSlow},
                   {"activation_constant_fast_twitch_W_per_kg", &C::activationFast},
                   {"maintenance_constant_slow_twitch_W_per_kg", &C::maintenanceSlow},
                   {"maintenance_constant_fast_twitch_W_per_kg", &C::maintenanceFast},
                   {"activation_decay_factor", &C::activationDecayFactor},
                   {"shortening_isometric_force_coefficient", &C::shorteningIsometricForce},
                   {"shortening_fiber_force_coefficient", &C::shorteningFiberForce},
                   {"lengthening_fiber_force_coefficient", &C::lengtheningFiberForce},
                   {"force_independent_shortening_coefficient", &C::forceIndependentShortening},
                   {"minimum_heat_rate_W_per_kg", &C::minimumHeatRate},
                   {"basal_coefficient_W_per_kg", &C::basalCoefficient},
                   {"basal_exponent", &C::basalExponent},
                   {"specific_tension_Pa", &C::specificTension},
                   {"density_kg_per_m3", &C::density}});
    const JsonView ld = root.get("maintenance_length_dependence");
    c.maintenanceLengthDependence =
        PiecewiseLinear(ld.getSourcedNumberArray("normalized_fiber_length"),
                        ld.getSourcedNumberArray("factor"), 0.0, ld.getFile() + " " + ld.getPath());
    return c;
}

}  // namespace

const UmbergerCoefficients& getUmbergerCoefficients() {
    static const UmbergerCoefficients c = readUmberger();
    return c;
}

const BhargavaCoefficients& getBhargavaCoefficients() {
    static const BhargavaCoefficients c = readBhargava();
    return c;
}

void checkSharedOptions(const char* where, double effortScaling, double bodyMass,
                        double basalCoefficient, double basalExponent) {
    if (!(std::isfinite(effortScaling) && effortScaling > 0))
        throw InvalidParameter(where, "muscle effort scaling factor", effortScaling, "must be > 0");
    if (!(std::isfinite(bodyMass) && bodyMass >= 0))
        throw InvalidParameter(where, "body mass (kg)", bodyMass, "must be >= 0");
    if (!std::isfinite(basalCoefficient))
        throw InvalidParameter(where, "basal coefficient", basalCoefficient, "must be finite");
    if (!std::isfinite(basalExponent))
        throw InvalidParameter(where, "basal exponent", basalExponent, "must be finite");
}

double calcBasalRate(bool on, double bodyMass, double coefficient, double exponent) {
    return on && bodyMass > 0 ? coefficient * std::pow(bodyMass, exponent) : 0.0;
}

RecruitedShares calcBhargavaRecruitment(double r, double u) {
    const double halfPi = 2.0 * std::atan(1.0);
    return {r * std::sin(halfPi * u), (1.0 - r) * (1.0 - std::cos(halfPi * u))};
}

}  // namespace detail
}  // namespace vo2sim
