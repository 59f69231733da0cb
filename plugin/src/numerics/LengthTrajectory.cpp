#include "vo2sim/LengthTrajectory.h"

#include "numerics/PiecewiseLinear.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>

namespace vo2sim {

namespace {
const double kTwoPi = 6.283185307179586;
void checkLength(const char* where, const char* name, double L) {
    if (!(std::isfinite(L) && L > 0)) throw InvalidParameter(where, name, L, "must be finite and > 0");
}
}  // namespace

LengthTrajectory::LengthTrajectory(detail::PiecewiseLinear p, double amplitude, double frequency,
                                   double phase)
    : m_p(std::make_unique<detail::PiecewiseLinear>(std::move(p))), m_amplitude(amplitude),
      m_omega(kTwoPi * frequency), m_phase(phase) {
    if (!(getMinLength() > 0))
        throw InvalidParameter("length trajectory", "minimum length_m", getMinLength(), "must be > 0");
}
LengthTrajectory::LengthTrajectory(const LengthTrajectory& o)
    : m_p(std::make_unique<detail::PiecewiseLinear>(*o.m_p)), m_amplitude(o.m_amplitude),
      m_omega(o.m_omega), m_phase(o.m_phase) {}
LengthTrajectory& LengthTrajectory::operator=(const LengthTrajectory& o) {
    m_p = std::make_unique<detail::PiecewiseLinear>(*o.m_p);
    m_amplitude = o.m_amplitude;
    m_omega = o.m_omega;
    m_phase = o.m_phase;
    return *this;
}
LengthTrajectory::~LengthTrajectory() = default;

LengthTrajectory LengthTrajectory::constant(double L) {
    checkLength("constant length", "length_m", L);
    return LengthTrajectory(detail::PiecewiseLinear({0.0}, {L}, 0.0, "constant length"), 0, 0, 0);
}

LengthTrajectory LengthTrajectory::ramp(double start, double t0, double end, double t1) {
    checkLength("length ramp", "start length_m", start);
    checkLength("length ramp", "end length_m", end);
    if (!(std::isfinite(t0) && std::isfinite(t1) && t1 > t0))
        throw InvalidParameter("length ramp", "end time_s", t1, "must be finite and after the start time");
    return LengthTrajectory(detail::PiecewiseLinear({t0, t1}, {start, end}, 0.0, "length ramp"), 0, 0, 0);
}

LengthTrajectory LengthTrajectory::sinusoid(double mean, double amplitude, double frequency,
                                            double phase) {
    const char* w = "sinusoidal length";
    checkLength(w, "mean length_m", mean);
    if (!(std::isfinite(amplitude) && amplitude >= 0 && amplitude < mean))
        throw InvalidParameter(w, "amplitude_m", amplitude, "must be >= 0 and below the mean length");
    if (!(std::isfinite(frequency) && frequency > 0))
        throw InvalidParameter(w, "frequency_Hz", frequency, "must be finite and > 0");
    if (!std::isfinite(phase)) throw InvalidParameter(w, "phase_rad", phase, "must be finite");
    return LengthTrajectory(detail::PiecewiseLinear({0.0}, {mean}, 0.0, w), amplitude, frequency, phase);
}

LengthTrajectory LengthTrajectory::sampled(const std::vector<double>& t, const std::vector<double>& L) {
    for (std::size_t k = 0; k < L.size(); ++k)
        if (!(std::isfinite(L[k]) && L[k] > 0))
            throw InvalidParameter("sampled length", "length_m[" + std::to_string(k) + "]", L[k],
                                   "must be finite and > 0");
    for (std::size_t k = 1; k < t.size(); ++k)
        if (!(t[k] > t[k - 1]))
            throw InvalidParameter("sampled length", "time_s[" + std::to_string(k) + "]", t[k],
                                   "sample times must be strictly increasing");
    return LengthTrajectory(detail::PiecewiseLinear(t, L, 0.0, "sampled length"), 0, 0, 0);
}

double LengthTrajectory::getLength(double t) const {
    return m_p->getValue(t) + m_amplitude * std::cos(m_omega * t + m_phase);
}
double LengthTrajectory::getSpeed(double t) const {
    return m_p->getSlope(t) - m_amplitude * m_omega * std::sin(m_omega * t + m_phase);
}
double LengthTrajectory::getLengthOnInterval(double t, double a, double b) const {
    return m_p->getValueOnInterval(t, a, b) + m_amplitude * std::cos(m_omega * t + m_phase);
}
double LengthTrajectory::getSpeedOnInterval(double t, double a, double b) const {
    return m_p->getSlopeOnInterval(t, a, b) - m_amplitude * m_omega * std::sin(m_omega * t + m_phase);
}
std::vector<double> LengthTrajectory::getBreakpoints(double t0, double t1) const {
    return m_p->getBreakpoints(t0, t1);
}
double LengthTrajectory::getMinLength() const { return m_p->getMinValue() - m_amplitude; }

}  // namespace vo2sim
