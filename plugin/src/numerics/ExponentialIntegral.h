// Internal: the exponential integral E1 and its inverse, for closed-form solutions of
// first-order laws whose time constant falls exponentially with the error (the lumped
// recruitment model's effective excitation, Tsianos2012LumpedRecruitment).
#pragma once

namespace vo2sim {
namespace detail {

/// E1(x) = integral from x to infinity of e^-t / t dt, x > 0 (infinite at 0), to a few ulps:
/// the power series E1 = -gamma - ln x - sum_k (-x)^k / (k k!) for x <= 1, the continued
/// fraction E1 = e^-x / (x + 1 - 1/(x + 3 - 4/(x + 5 - ...))) (modified Lentz) above.
double calcE1(double x);

/// The x > 0 with E1(x) = y, for y > 0 (E1 falls monotonically from infinity to 0). Relative
/// error below 1e-13 (tests/cpp/test_effective_excitation.cpp): for y in the table's range
/// (x from about 3e-22 to 30) a quintic Hermite interpolant in ln y of the remainder
/// ln x + gamma + y, between nodes solved by Newton's method and with its exact first and
/// second derivatives there; beyond it the asymptote x = exp(-gamma - y) (large y), or Newton's
/// method on calcE1 (small y).
double invertE1(double y);

}  // namespace detail
}  // namespace vo2sim
