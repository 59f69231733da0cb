#include "vo2sim/Excitation.h"

#include "numerics/PiecewiseLinear.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>
#include <vector>

namespace vo2sim {

namespace {
void checkUnit(const char* where, const char* name, double u) {
    if (!(u >= 0 && u <= 1)) throw InvalidParameter(where, name, u, "must be in [0, 1]");
}
}  // namespace

Excitation::Excitation(detail::PiecewiseLinear f)
    : m_f(std::make_unique<detail::PiecewiseLinear>(std::move(f))) {}
Excitation::Excitation(const Excitation& o)
    : m_f(o.m_f ? std::make_unique<detail::PiecewiseLinear>(*o.m_f) : nullptr), m_fn(o.m_fn) {}
Excitation& Excitation::operator=(const Excitation& o) {
    if (this != &o) {
        m_f = o.m_f ? std::make_unique<detail::PiecewiseLinear>(*o.m_f) : nullptr;
        m_fn = o.m_fn;
    }
    return *this;
}
Excitation::~Excitation() = default;

Excitation Excitation::constant(double u) {
    checkUnit("constant excitation", "excitation", u);
    return Excitation(detail::PiecewiseLinear({0.0}, {u}, 0.0, "constant excitation"));
}

Excitation Excitation::ramp(double t0, double u0, double t1, double u1) {
    checkUnit("excitation ramp", "start excitation", u0);
    checkUnit("excitation ramp", "end excitation", u1);
    if (!(std::isfinite(t0) && std::isfinite(t1) && t1 > t0))
        throw InvalidParameter("excitation ramp", "end time_s", t1, "must be finite and after the start time");
    return Excitation(detail::PiecewiseLinear({t0, t1}, {u0, u1}, 0.0, "excitation ramp"));
}

Excitation Excitation::pulse(double A, double phase, double duration, double T) {
    const char* w = "pulse excitation";
    checkUnit(w, "amplitude", A);
    if (!(std::isfinite(T) && T > 0)) throw InvalidParameter(w, "period_s", T, "must be finite and > 0");
    if (!(phase > -0.5 * T && phase <= 0.5 * T))
        throw InvalidParameter(w, "phase_s", phase, "must be in (-T/2, T/2] for period T = " + std::to_string(T));
    if (!(duration >= 0 && duration <= T))
        throw InvalidParameter(w, "duration_s", duration, "must be in [0, T] for period T = " + std::to_string(T));
    if (duration == 0 || A == 0) return constant(0.0);
    if (duration == T) return constant(A);
    const double s = phase < 0 ? phase + T : phase;  // onset within [0, T)
    const double e = s + duration;
    std::vector<double> t, u;
    auto knot = [&](double tk, double uk) { t.push_back(tk); u.push_back(uk); };
    if (e <= T) {
        if (s > 0) { knot(0, 0); knot(s, 0); }
        knot(s, A);
        knot(e, A);
        if (e < T) { knot(e, 0); knot(T, 0); }
    } else {  // the pulse wraps past the period's end
        const double ew = e - T;
        knot(0, A); knot(ew, A); knot(ew, 0); knot(s, 0); knot(s, A); knot(T, A);
    }
    return Excitation(detail::PiecewiseLinear(t, u, T, w));
}

Excitation Excitation::sampled(const std::vector<double>& t, const std::vector<double>& u) {
    for (std::size_t k = 0; k < u.size(); ++k)
        if (!(u[k] >= 0 && u[k] <= 1))
            throw InvalidParameter("sampled excitation", "excitation[" + std::to_string(k) + "]",
                                   u[k], "must be in [0, 1]");
    for (std::size_t k = 1; k < t.size(); ++k)
        if (!(t[k] > t[k - 1]))
            throw InvalidParameter("sampled excitation", "time_s[" + std::to_string(k) + "]", t[k],
                                   "sample times must be strictly increasing");
    return Excitation(detail::PiecewiseLinear(t, u, 0.0, "sampled excitation"));
}

Excitation Excitation::function(std::function<double(double)> f) {
    if (!f) throw InvalidParameter("function excitation", "function", "empty", "must be callable");
    Excitation e(detail::PiecewiseLinear({0.0}, {0.0}, 0.0, "function excitation"));
    e.m_f.reset();
    e.m_fn = std::make_shared<const std::function<double(double)>>(std::move(f));
    return e;
}

double Excitation::callFunction(double t) const {
    const double u = (*m_fn)(t);
    if (!(u >= 0 && u <= 1))
        throw InvalidParameter("function excitation", "value at t = " + std::to_string(t) + " s", u,
                               "must be in [0, 1]");
    return u;
}

double Excitation::getValue(double t) const { return m_fn ? callFunction(t) : m_f->getValue(t); }
double Excitation::getValueOnInterval(double t, double a, double b) const {
    return m_fn ? callFunction(t) : m_f->getValueOnInterval(t, a, b);
}
std::vector<double> Excitation::getBreakpoints(double t0, double t1) const {
    return m_fn ? std::vector<double>{} : m_f->getBreakpoints(t0, t1);
}
double Excitation::getMaxValue() const { return m_fn ? 1.0 : m_f->getMaxValue(); }

}  // namespace vo2sim
