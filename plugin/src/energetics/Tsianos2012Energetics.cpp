#include "vo2sim/Tsianos2012Energetics.h"

#include "core/OptionNames.h"
#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "vo2sim/DataFileError.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>

namespace vo2sim {

namespace {
const char* kTypeNames[2] = {"slow", "fast"};
}

namespace {
using VN = Tsianos2012Energetics::VelocityNormalization;
using AS = Tsianos2012Energetics::ActivationScaling;
using LM = Tsianos2012Energetics::LengtheningModel;
using RC = Tsianos2012Energetics::Recovery;
const detail::OptionName<VN> kVelocityNormalizations[] = {
    {VN::FromCoefficientSet, "from_coefficients"}, {VN::L0PerSecond, "L0_per_s"}, {VN::V05, "V05"}, {VN::Vmax, "Vmax"}};
const detail::OptionName<AS> kActivationScalings[] = {{AS::AfAtOptimalLength, "af_at_optimal_length"},
                                                      {AS::AfAtCurrentLength, "af_at_current_length"},
                                                      {AS::FiringRate, "firing_rate"}};
const detail::OptionName<LM> kLengtheningModels[] = {{LM::FromCoefficientSet, "from_coefficients"},
                                                     {LM::LinearClamped, "linear_clamped"},
                                                     {LM::LinearWithFloor, "linear_with_floor"}};
const detail::OptionName<RC> kRecoveries[] = {{RC::Instantaneous, "instantaneous"}, {RC::FirstOrderLag, "first_order_lag"}};
}  // namespace

Tsianos2012Energetics::VelocityNormalization
parseVelocityNormalization(const std::string& name, const std::string& parameter) {
    return detail::parseOptionName(kVelocityNormalizations, name, "energetics", parameter);
}
Tsianos2012Energetics::ActivationScaling parseActivationScaling(const std::string& name) {
    return detail::parseOptionName(kActivationScalings, name, "energetics", "activation_scaling");
}
Tsianos2012Energetics::LengtheningModel parseLengtheningModel(const std::string& name) {
    return detail::parseOptionName(kLengtheningModels, name, "energetics", "lengthening");
}
Tsianos2012Energetics::Recovery parseRecovery(const std::string& name) {
    return detail::parseOptionName(kRecoveries, name, "energetics", "recovery");
}
std::vector<std::string> getVelocityNormalizationNames() { return detail::listOptionNames(kVelocityNormalizations); }
std::vector<std::string> getActivationScalingNames() { return detail::listOptionNames(kActivationScalings); }
std::vector<std::string> getLengtheningModelNames() { return detail::listOptionNames(kLengtheningModels); }
std::vector<std::string> getRecoveryNames() { return detail::listOptionNames(kRecoveries); }
std::string getOptionName(Tsianos2012Energetics::VelocityNormalization v) {
    return detail::getOptionName(kVelocityNormalizations, v);
}
std::string getOptionName(Tsianos2012Energetics::ActivationScaling v) { return detail::getOptionName(kActivationScalings, v); }
std::string getOptionName(Tsianos2012Energetics::LengtheningModel v) { return detail::getOptionName(kLengtheningModels, v); }
std::string getOptionName(Tsianos2012Energetics::Recovery v) { return detail::getOptionName(kRecoveries, v); }

Tsianos2012Energetics Tsianos2012Energetics::parse(const std::string& jsonText,
                                                   const std::string& origin) {
    const detail::JsonView root = detail::parseJson(jsonText, origin);
    detail::checkFormat(root, "vo2sim.energetics", 1);
    Tsianos2012Energetics e;
    e.m_name = root.get("name").asString();
    const std::string model = root.get("model").asString();
    if (model != "Tsianos2012")
        root.get("model").fail("expected \"Tsianos2012\", found \"" + model + "\"");
    const std::string vn = root.getSourcedString("velocity_normalization");
    if (vn == "from_coefficients")
        root.get("velocity_normalization").fail("a coefficient set must name a velocity unit");
    try {
        e.m_velocityUnit = parseVelocityNormalization(vn, "velocity_normalization");
    } catch (const InvalidParameter& ex) {
        root.get("velocity_normalization").fail(ex.what());
    }
    if (root.get("velocity_normalization").has("fixed"))
        e.m_velocityUnitFixed = root.get("velocity_normalization").get("fixed").asBool();
    const detail::JsonView types = root.get("fiber_types");
    for (int i = 0; i < 2; ++i) {
        const detail::JsonView t = types.get(kTypeNames[i]);
        Coefficients& c = e.m_coef[i];
        c.e1 = t.getSourcedNumber("e1");
        c.e2 = t.getSourcedNumber("e2");
        c.e3 = t.getSourcedNumber("e3");
        c.e4 = t.getSourcedNumber("e4");
        c.activationFraction = t.getSourcedNumber("activation_fraction_a");
        c.recoveryRatio = t.getSourcedNumber("recovery_ratio_r");
        c.recoveryTimeConstant_s = t.getSourcedNumber("recovery_time_constant_s");
    }
    e.m_lengtheningFloor = root.getSourcedNumber("lengthening_floor_fraction");
    {
        const std::string lm = root.getSourcedString("lengthening_model");
        if (lm == "from_coefficients") root.get("lengthening_model").fail("a coefficient set must name its lengthening model");
        try {
            e.m_lengthening = parseLengtheningModel(lm);
        } catch (const InvalidParameter& ex) {
            root.get("lengthening_model").fail(ex.what());
        }
    }
    e.m_basal = root.getSourcedNumber("basal_rate_W_per_kg");
    try {
        e.validate();
    } catch (const InvalidParameter& ex) {
        throw DataFileError(origin, "", 0, ex.what());
    }
    return e;
}

Tsianos2012Energetics Tsianos2012Energetics::load(const std::string& path) {
    return parse(detail::readTextFile(path), path);
}

const Tsianos2012Energetics& Tsianos2012Energetics::getTranscribed() {
    return getBuiltin("tsianos2012_transcribed");
}

const Tsianos2012Energetics& Tsianos2012Energetics::getHuman() { return getBuiltin("tsianos2012_human"); }

const Tsianos2012Energetics& Tsianos2012Energetics::getDefault() { return getHuman(); }

namespace {
// The built-in sets, the default first, parsed once from the compiled-in files.
const std::vector<Tsianos2012Energetics>& builtinSets() {
    static const std::vector<Tsianos2012Energetics> sets = [] {
        std::vector<Tsianos2012Energetics> v;
        for (const char* rel : {"energetics/tsianos2012_human.json", "energetics/tsianos2012_human_barclay96.json",
                                "energetics/tsianos2012_transcribed.json"})
            v.push_back(Tsianos2012Energetics::parse(detail::getEmbeddedDataFile(rel), detail::embeddedOrigin(rel)));
        return v;
    }();
    return sets;
}
}  // namespace

const Tsianos2012Energetics& Tsianos2012Energetics::getBuiltin(const std::string& name) {
    for (const Tsianos2012Energetics& e : builtinSets())
        if (name == e.getName()) return e;
    std::string names;
    for (const std::string& n : getBuiltinNames()) names += (names.empty() ? "" : ", ") + n;
    throw InvalidParameter("Tsianos2012Energetics", "energetics set", name,
                           "unknown built-in set (available: " + names + ")");
}

std::vector<std::string> Tsianos2012Energetics::getBuiltinNames() {
    std::vector<std::string> names;
    for (const Tsianos2012Energetics& e : builtinSets()) names.push_back(e.getName());
    return names;
}

double Tsianos2012Energetics::calcTetanicInitialRate(int i, double v) const {
    const Coefficients& c = m_coef[i];
    return (c.e1 * v * v + c.e2 * v + c.e3) / (c.e4 - v);
}

double Tsianos2012Energetics::calcTetanicInitialRateSlopeAtZero(int i) const {
    const Coefficients& c = m_coef[i];
    return (c.e2 * c.e4 + c.e3) / (c.e4 * c.e4);
}

double Tsianos2012Energetics::calcTetanicActivationRate(int i) const {
    return m_coef[i].activationFraction * calcTetanicInitialRate(i, 0.0);
}

double Tsianos2012Energetics::calcTetanicCrossBridgeRate(int i, double v, LengtheningModel model) const {
    return getCrossBridgeCurve(i, model).calcRate(v);
}

Tsianos2012Energetics::CrossBridgeCurve Tsianos2012Energetics::getCrossBridgeCurve(int i, LengtheningModel model) const {
    const Coefficients& c = m_coef.at(i);
    CrossBridgeCurve k;
    k.m_e1 = c.e1;
    k.m_e2 = c.e2;
    k.m_e3 = c.e3;
    k.m_e4 = c.e4;
    k.m_activation = calcTetanicActivationRate(i);
    k.m_isometric = calcTetanicInitialRate(i, 0.0) - k.m_activation;
    k.m_slope = calcTetanicInitialRateSlopeAtZero(i);
    if (model == LengtheningModel::FromCoefficientSet) model = m_lengthening;
    k.m_floored = model == LengtheningModel::LinearWithFloor;
    k.m_floor = m_lengtheningFloor * k.m_isometric;
    return k;
}

void Tsianos2012Energetics::validate() const {
    const std::string where = "energetics set '" + m_name + "'";
    for (int i = 0; i < 2; ++i) {
        const Coefficients& c = m_coef[i];
        const std::string w = where + " fiber type '" + kTypeNames[i] + "'";
        for (auto [n, v] : {std::pair<const char*, double>{"e1", c.e1}, {"e2", c.e2},
                            {"e3", c.e3}})
            if (!std::isfinite(v)) throw InvalidParameter(w, n, v, "must be finite");
        if (!(c.e4 > 0 && std::isfinite(c.e4)))
            throw InvalidParameter(w, "e4", c.e4, "must be > 0 (pole of e_init,tet beyond lengthening)");
        if (!(c.e3 > 0)) throw InvalidParameter(w, "e3", c.e3, "isometric rate e3/e4 must be > 0");
        if (!(c.activationFraction >= 0 && c.activationFraction <= 1))
            throw InvalidParameter(w, "activation_fraction_a", c.activationFraction, "must be in [0, 1]");
        if (!(c.recoveryRatio >= 0 && std::isfinite(c.recoveryRatio)))
            throw InvalidParameter(w, "recovery_ratio_r", c.recoveryRatio, "must be >= 0");
        if (!(c.recoveryTimeConstant_s > 0 && std::isfinite(c.recoveryTimeConstant_s)))
            throw InvalidParameter(w, "recovery_time_constant_s", c.recoveryTimeConstant_s, "must be > 0");
    }
    if (!(m_lengtheningFloor >= 0 && m_lengtheningFloor <= 1))
        throw InvalidParameter(where, "lengthening_floor_fraction", m_lengtheningFloor, "must be in [0, 1]");
    if (!(m_basal >= 0 && std::isfinite(m_basal)))
        throw InvalidParameter(where, "basal_rate_W_per_kg", m_basal, "must be >= 0");
}

}  // namespace vo2sim
