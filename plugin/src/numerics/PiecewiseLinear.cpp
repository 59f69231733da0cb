#include "numerics/PiecewiseLinear.h"

#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {
namespace detail {

PiecewiseLinear::PiecewiseLinear(std::vector<double> t, std::vector<double> y, double period,
                                 const std::string& where)
    : m_t(std::move(t)), m_y(std::move(y)), m_period(period) {
    if (m_t.empty()) throw InvalidParameter(where, "number of samples", 0.0, "must be >= 1");
    if (m_t.size() != m_y.size())
        throw InvalidParameter(where, "number of values", double(m_y.size()),
                               "must equal the number of times (" + std::to_string(m_t.size()) + ")");
    if (!(std::isfinite(period) && period >= 0))
        throw InvalidParameter(where, "period_s", period, "must be finite and >= 0");
    for (std::size_t k = 0; k < m_t.size(); ++k) {
        if (!std::isfinite(m_t[k]))
            throw InvalidParameter(where, "time[" + std::to_string(k) + "]", m_t[k], "must be finite");
        if (!std::isfinite(m_y[k]))
            throw InvalidParameter(where, "value[" + std::to_string(k) + "]", m_y[k], "must be finite");
        if (k > 0 && m_t[k] < m_t[k - 1])
            throw InvalidParameter(where, "time[" + std::to_string(k) + "]", m_t[k],
                                   "times must be non-decreasing");
        if (k > 1 && m_t[k] == m_t[k - 2])
            throw InvalidParameter(where, "time[" + std::to_string(k) + "]", m_t[k],
                                   "a time may appear at most twice (once on each side of a jump)");
        if (period > 0 && (m_t[k] < 0 || m_t[k] > period))
            throw InvalidParameter(where, "time[" + std::to_string(k) + "]", m_t[k],
                                   "knots of a periodic function must lie in [0, period]");
    }
}

double PiecewiseLinear::reduce(double t, double& offset) const {
    offset = m_period > 0 ? std::floor(t / m_period) * m_period : 0.0;
    return t - offset;
}

int PiecewiseLinear::findPiece(double tau) const {
    // last knot with t_k <= tau; the next knot is then strictly later (right-continuity).
    auto it = std::upper_bound(m_t.begin(), m_t.end(), tau);
    return int(it - m_t.begin()) - 1;
}

double PiecewiseLinear::evalPiece(int k, double tau) const {
    const int n = int(m_t.size());
    if (k < 0) return m_y.front();
    if (k >= n - 1) return m_y.back();
    const double dt = m_t[k + 1] - m_t[k];
    return m_y[k] + (m_y[k + 1] - m_y[k]) * (tau - m_t[k]) / dt;
}

double PiecewiseLinear::slopePiece(int k) const {
    const int n = int(m_t.size());
    if (k < 0 || k >= n - 1) return 0.0;
    return (m_y[k + 1] - m_y[k]) / (m_t[k + 1] - m_t[k]);
}

double PiecewiseLinear::getValue(double t) const {
    double off;
    const double tau = reduce(t, off);
    return evalPiece(findPiece(tau), tau);
}

double PiecewiseLinear::getSlope(double t) const {
    double off;
    return slopePiece(findPiece(reduce(t, off)));
}

double PiecewiseLinear::getValueOnInterval(double t, double a, double b) const {
    double off;
    const double mid = reduce(0.5 * (a + b), off);
    return evalPiece(findPiece(mid), t - off);
}

double PiecewiseLinear::getSlopeOnInterval(double, double a, double b) const {
    double off;
    return slopePiece(findPiece(reduce(0.5 * (a + b), off)));
}

std::vector<double> PiecewiseLinear::getBreakpoints(double t0, double t1) const {
    std::vector<double> out;
    if (m_t.size() < 2 && m_period == 0) return out;
    if (m_period > 0) {
        const double first = std::floor(t0 / m_period);
        for (double p = first; p * m_period <= t1; p += 1.0)
            for (double tk : m_t) {
                const double tb = p * m_period + tk;
                if (tb > t0 && tb < t1) out.push_back(tb);
            }
    } else {
        for (double tk : m_t)
            if (tk > t0 && tk < t1) out.push_back(tk);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    // Keep only real breaks: where the pieces on the two sides differ in value or slope (a
    // periodic function's period boundary usually is not one).
    std::vector<double> kept;
    for (std::size_t j = 0; j < out.size(); ++j) {
        const double tb = out[j];
        const double prev = j > 0 ? out[j - 1] : t0, next = j + 1 < out.size() ? out[j + 1] : t1;
        const double vl = getValueOnInterval(tb, prev, tb), vr = getValueOnInterval(tb, tb, next);
        const double sl = getSlopeOnInterval(tb, prev, tb), sr = getSlopeOnInterval(tb, tb, next);
        const double scale = 1.0 + std::fabs(vl) + std::fabs(vr);
        if (std::fabs(vl - vr) > 1e-14 * scale || std::fabs(sl - sr) > 1e-12 * (1.0 + std::fabs(sl)))
            kept.push_back(tb);
    }
    return kept;
}

double PiecewiseLinear::getMinValue() const { return *std::min_element(m_y.begin(), m_y.end()); }
double PiecewiseLinear::getMaxValue() const { return *std::max_element(m_y.begin(), m_y.end()); }

}  // namespace detail
}  // namespace vo2sim
