#include "vo2sim/PulseParameterLayout.h"

#include "task/KneeTaskSimulator.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>

namespace vo2sim {

PulseParameterLayout::PulseParameterLayout(std::vector<std::string> muscleCodes, std::vector<int> muscleIndices,
                                           int numModelMuscles, double period_s)
    : m_codes(std::move(muscleCodes)), m_indices(std::move(muscleIndices)), m_numModelMuscles(numModelMuscles),
      m_period(period_s) {
    const char* w = "pulse parameter layout";
    if (m_codes.size() != m_indices.size())
        throw InvalidParameter(w, "muscle indices", double(m_indices.size()),
                               "must be one per muscle code (" + std::to_string(m_codes.size()) + ")");
    for (int j : m_indices)
        if (j < 0 || j >= numModelMuscles)
            throw InvalidParameter(w, "muscle index", double(j),
                                   "must be in [0, " + std::to_string(numModelMuscles) + ")");
    if (!(period_s > 0 && std::isfinite(period_s))) throw InvalidParameter(w, "period_s", period_s, "must be finite and > 0");
}

std::vector<std::string> PulseParameterLayout::getParameterNames() const {
    std::vector<std::string> n;
    for (const auto& c : m_codes)
        for (const char* p : {" amplitude", " phase_s", " duration_s"}) n.push_back(c + p);
    return n;
}

std::vector<double> PulseParameterLayout::getLowerBounds() const {
    std::vector<double> b;
    for (int j = 0; j < getNumMuscles(); ++j) b.insert(b.end(), {0.0, -0.5 * m_period, 0.0});
    return b;
}

std::vector<double> PulseParameterLayout::getUpperBounds() const {
    std::vector<double> b;
    for (int j = 0; j < getNumMuscles(); ++j) b.insert(b.end(), {1.0, 0.5 * m_period, m_period});
    return b;
}

std::vector<double> PulseParameterLayout::getSearchLowerBounds() const {
    std::vector<double> b = getLowerBounds();
    for (int j = 0; j < getNumMuscles(); ++j) b[ParametersPerMuscle * j + Phase] += PhaseMargin * m_period;
    return b;
}

void PulseParameterLayout::checkParameters(const std::vector<double>& p, const std::string& where) const {
    if (int(p.size()) != getNumParameters())
        throw InvalidParameter(where, "number of excitation parameters", double(p.size()),
                               "must be " + std::to_string(getNumParameters()));
    const double T = m_period;
    for (int f = 0; f < getNumMuscles(); ++f) {
        const double A = p[3 * f + Amplitude], phase = p[3 * f + Phase], d = p[3 * f + Duration];
        auto bad = [&](int i, const char* name, double v, const std::string& req) {
            throw InvalidParameter(where, m_codes[f] + " " + name + " (parameters[" + std::to_string(3 * f + i) + "])",
                                   v, req);
        };
        if (!(A >= 0 && A <= 1)) bad(Amplitude, "amplitude", A, "must be in [0, 1]");
        if (!(phase > -0.5 * T && phase <= 0.5 * T))
            bad(Phase, "phase_s", phase, "must be in (-T/2, T/2] with T = " + detail::formatValue(T) + " s");
        if (!(d >= 0 && d <= T))
            bad(Duration, "duration_s", d, "must be in [0, T] with T = " + detail::formatValue(T) + " s");
    }
}

std::vector<double> PulseParameterLayout::expand(const std::vector<double>& p) const {
    if (int(p.size()) != getNumParameters())
        throw InvalidParameter("pulse parameter layout", "number of parameters", double(p.size()),
                               "must be " + std::to_string(getNumParameters()));
    std::vector<double> full(std::size_t(ParametersPerMuscle * m_numModelMuscles), 0.0);
    for (int f = 0; f < getNumMuscles(); ++f)
        for (int i = 0; i < ParametersPerMuscle; ++i)
            full[std::size_t(ParametersPerMuscle * m_indices[f] + i)] = p[std::size_t(ParametersPerMuscle * f + i)];
    return full;
}

std::vector<double> PulseParameterLayout::select(const std::vector<double>& full) const {
    if (int(full.size()) != ParametersPerMuscle * m_numModelMuscles)
        throw InvalidParameter("pulse parameter layout", "number of parameters", double(full.size()),
                               "must be " + std::to_string(ParametersPerMuscle * m_numModelMuscles) +
                                   " (all model muscles)");
    std::vector<double> p;
    for (int j : m_indices)
        for (int i = 0; i < ParametersPerMuscle; ++i) p.push_back(full[std::size_t(ParametersPerMuscle * j + i)]);
    return p;
}

}  // namespace vo2sim
