// Internal: the times where an integrator must stop and restart because an input jumps.
#pragma once

#include "vo2sim/Excitation.h"

#include <vector>

namespace vo2sim {
namespace detail {

/// Times in (t0, t1) where a sloped piece of the excitation crosses one of the (sorted)
/// recruitment thresholds: a unit's firing envelope jumps from 0 to fmin there. `breaks` are the
/// excitation's own breakpoints in (t0, t1], sorted, ending with t1.
std::vector<double> findThresholdCrossings(const Excitation& excitation, const std::vector<double>& thresholds,
                                           const std::vector<double>& breaks, double t0);

/// Sort and merge breaks closer than 1e-10 (1 + |t|) (0.1 + 0.2 against 0.3), keeping the later
/// one, and drop those within that distance of t0: CVODE cannot take a step of a few ulps.
void mergeBreakpoints(std::vector<double>& breaks, double t0);

}  // namespace detail
}  // namespace vo2sim
