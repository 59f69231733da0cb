// Internal: a piecewise-linear function of time with optional jumps (repeated knot times) and
// optional periodic repetition; shared by Excitation and LengthTrajectory.
#pragma once

#include <string>
#include <vector>

namespace vo2sim {
namespace detail {

class PiecewiseLinear {
public:
    PiecewiseLinear() = default;
    /// Knot times must be finite and non-decreasing; a time repeated twice is a jump (the value
    /// after the jump is the later knot's). Outside [t_0, t_n] the end values continue. With
    /// period > 0 the knots must lie in [0, period] and the function repeats.
    PiecewiseLinear(std::vector<double> t, std::vector<double> y, double period,
                    const std::string& where);

    /// Right-continuous value at t.
    double getValue(double t) const;
    /// Slope at t (right derivative).
    double getSlope(double t) const;
    /// The value at t of the linear piece that covers the middle of (a, b): inside an interval
    /// with no knot, this is the function's smooth continuation, used up to and including the
    /// interval's ends so that an integrator never sees the jump.
    double getValueOnInterval(double t, double a, double b) const;
    double getSlopeOnInterval(double t, double a, double b) const;
    /// Knot times strictly inside (t0, t1), over all periods, sorted and unique.
    std::vector<double> getBreakpoints(double t0, double t1) const;
    double getMinValue() const;
    double getMaxValue() const;
    double getPeriod() const { return m_period; }
    bool isEmpty() const { return m_t.empty(); }

private:
    // Index k of the piece [t_k, t_{k+1}) containing tau (in one period), or -1 before the
    // first knot, or n-1 at/after the last one.
    int findPiece(double tau) const;
    double evalPiece(int k, double tau) const;
    double slopePiece(int k) const;
    double reduce(double t, double& offset) const;
    std::vector<double> m_t, m_y;
    double m_period = 0;
};

}  // namespace detail
}  // namespace vo2sim
