#include "vo2sim/Tsianos2012LumpedRecruitment.h"

#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "numerics/ExponentialIntegral.h"
#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

namespace {
double horner(const std::vector<double>& c, double x) {
    double y = 0;
    for (double ci : c) y = y * x + ci;
    return y;
}
std::vector<double> readPoly(const detail::JsonView& v, const std::string& key, std::size_t minTerms) {
    std::vector<double> c = v.getSourcedNumberArray(key);
    if (c.size() < minTerms)
        v.get(key).fail("expected at least " + std::to_string(minTerms) + " coefficients");
    return c;
}
}  // namespace

Tsianos2012LumpedRecruitment Tsianos2012LumpedRecruitment::parse(const std::string& jsonText,
                                                                 const std::string& origin) {
    const detail::JsonView root = detail::parseJson(jsonText, origin);
    detail::checkFormat(root, "vo2sim.recruitment", 1);
    Tsianos2012LumpedRecruitment r;
    const detail::JsonView d = root.get("natural_discrete");
    r.m_discreteMinThreshold = d.getSourcedNumber("min_threshold");
    if (!(r.m_discreteMinThreshold >= 0 && r.m_discreteMinThreshold < 1))
        d.get("min_threshold").fail("must be in [0, 1)");
    const detail::JsonView l = root.get("lumped");
    r.m_U1 = l.getSourcedNumber("slow_threshold_U1");
    if (!(r.m_U1 >= 0 && r.m_U1 < 1)) l.get("slow_threshold_U1").fail("must be in [0, 1)");
    const std::vector<double> range = l.getSourcedNumberArray("valid_U2_range");
    if (range.size() != 2 || !(range[0] < range[1]))
        l.get("valid_U2_range").fail("expected [low, high] with low < high");
    r.m_U2Range = {range[0], range[1]};
    r.m_Trise = readPoly(l, "T_rise_poly_s", 1);
    r.m_TriseBase = l.getSourcedNumber("T_rise_base_factor_per_s");
    if (!(r.m_TriseBase > 0)) l.get("T_rise_base_factor_per_s").fail("must be > 0");
    r.m_Tfall = readPoly(l, "T_fall_poly_s", 1);
    r.m_WsRecruit = readPoly(l, "W_slow_recruiting_poly", 1);
    r.m_WsA = readPoly(l, "W_slow_A_poly", 1);
    r.m_WsTau = l.getSourcedNumber("W_slow_tau");
    if (!(r.m_WsTau > 0)) l.get("W_slow_tau").fail("must be > 0");
    r.m_WfOffset = l.getSourcedNumber("W_fast_offset");
    r.m_WfB = readPoly(l, "W_fast_B_poly", 1);
    r.m_WfC = readPoly(l, "W_fast_C_poly", 1);
    r.m_WfSaturation = l.getSourcedNumber("W_fast_saturation");
    r.m_WfTau = readPoly(l, "W_fast_tau_poly", 1);
    return r;
}

Tsianos2012LumpedRecruitment Tsianos2012LumpedRecruitment::load(const std::string& path) {
    return parse(detail::readTextFile(path), path);
}

const Tsianos2012LumpedRecruitment& Tsianos2012LumpedRecruitment::getDefault() {
    static const Tsianos2012LumpedRecruitment r =
        parse(detail::getEmbeddedDataFile("recruitment/tsianos2012_lumped.json"),
              detail::embeddedOrigin("recruitment/tsianos2012_lumped.json"));
    return r;
}

double Tsianos2012LumpedRecruitment::calcExcitationTimeConstant(double U, double Ueff,
                                                                double U2) const {
    if (U >= Ueff) {
        const double Trise = horner(m_Trise, U2);
        // Large errors are tracked faster: T_U falls from T_rise (small error) to
        // 1/base (error of 1), so a step of excitation is followed within milliseconds.
        return Trise * std::pow(m_TriseBase * Trise, -(U - Ueff));
    }
    return horner(m_Tfall, U2);
}

bool Tsianos2012LumpedRecruitment::hasClosedFormResponse(double U2) const {
    return m_TriseBase * horner(m_Trise, U2) > 1.0;
}

Tsianos2012LumpedRecruitment::ConstantExcitationResponse
Tsianos2012LumpedRecruitment::calcConstantExcitationResponse(double U, double Ueff0, double U2) const {
    if (!hasClosedFormResponse(U2))
        throw InvalidParameter("lumped recruitment", "T_rise_base_factor_per_s x T_rise(U2)", m_TriseBase * horner(m_Trise, U2),
                               "must be > 1 for the closed-form effective excitation");
    ConstantExcitationResponse r;
    r.m_U = U;
    r.m_Ueff0 = Ueff0;
    r.m_rising = U >= Ueff0;
    if (r.m_rising) {
        const double Trise = horner(m_Trise, U2);
        r.m_a = std::log(m_TriseBase * Trise);
        r.m_inverseTrise = 1.0 / Trise;
        r.m_E1at0 = detail::calcE1(r.m_a * (U - Ueff0));  // infinite when U_eff = U: it stays there
    } else {
        r.m_inverseTfall = 1.0 / horner(m_Tfall, U2);
    }
    return r;
}

double Tsianos2012LumpedRecruitment::ConstantExcitationResponse::calcValue(double dt) const {
    if (!m_rising) return m_U + (m_Ueff0 - m_U) * std::exp(-dt * m_inverseTfall);
    if (dt <= 0) return m_Ueff0;
    return m_U - detail::invertE1(m_E1at0 + dt * m_inverseTrise) / m_a;
}

double Tsianos2012LumpedRecruitment::calcSlowWeight(double U, double U2) const {
    if (U < m_U1) return 0.0;
    const double Uc = std::min(U, U2);
    double W = horner(m_WsRecruit, Uc);
    if (U > U2) W += horner(m_WsA, U2) * (1.0 - std::exp(-(U - U2) / m_WsTau));
    return W;
}

double Tsianos2012LumpedRecruitment::calcFastWeight(double U, double U2, double Ur) const {
    if (U < U2) return 0.0;
    const double B = horner(m_WfB, U2);
    const double C = horner(m_WfC, U2);
    const double Uc = std::min(U, Ur);
    const double q = (Uc - B) / C;
    double W = q * q + m_WfOffset;
    if (U >= Ur) W += m_WfSaturation * (1.0 - std::exp(-(U - Ur) / horner(m_WfTau, U2)));
    return W;
}

}  // namespace vo2sim
