#include "numerics/Breakpoints.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {
namespace detail {

std::vector<double> findThresholdCrossings(const Excitation& excitation, const std::vector<double>& thresholds,
                                           const std::vector<double>& breaks, double t0) {
    std::vector<double> crossings;
    double a = t0;
    for (double b : breaks) {
        if (!(b > a)) continue;
        const double ua = excitation.getValueOnInterval(a, a, b);
        const double ub = excitation.getValueOnInterval(b, a, b);
        if (ua != ub) {
            auto lo = std::upper_bound(thresholds.begin(), thresholds.end(), std::min(ua, ub));
            for (auto it = lo; it != thresholds.end() && *it < std::max(ua, ub); ++it) {
                const double c = a + (*it - ua) * (b - a) / (ub - ua);
                if (c > a && c < b) crossings.push_back(c);
            }
        }
        a = b;
    }
    return crossings;
}

void mergeBreakpoints(std::vector<double>& breaks, double t0) {
    std::sort(breaks.begin(), breaks.end());
    std::vector<double> merged;
    for (double b : breaks) {
        const double tol = 1e-10 * (1.0 + std::fabs(b));
        if (!merged.empty() && b - merged.back() <= tol) merged.back() = b;
        else if (b - t0 > tol) merged.push_back(b);
    }
    breaks.swap(merged);
}

}  // namespace detail
}  // namespace vo2sim
