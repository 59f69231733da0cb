#pragma once
/** @file
 * A scalar function of one generalized coordinate, as OpenSim's TransformAxis and
 * MovingPathPoint use: constant, linear, or a SIMM cubic spline. */
#include "vo2sim/SimmSpline.h"

#include <memory>

namespace vo2sim {

/** f(q): Constant(c), Linear(slope q + intercept) or SimmSpline. Cheap to copy (the spline is
 * shared and immutable). */
class CoordinateFunction {
public:
    enum class Kind { Constant, Linear, Spline };

    static CoordinateFunction constant(double value);
    static CoordinateFunction linear(double slope, double intercept);
    static CoordinateFunction spline(const SimmSpline& s);

    Kind getKind() const { return m_kind; }
    double calcValue(double q) const;
    double calcDerivative(double q) const;
    void calcValueAndDerivative(double q, double& value, double& derivative) const;
    /// d^2f/dq^2 (0 for constant and linear functions; the spline's piecewise-linear second
    /// derivative).
    double calcSecondDerivative(double q) const;
    /// True if it does not depend on q.
    bool isConstant() const { return m_kind == Kind::Constant || (m_kind == Kind::Linear && m_slope == 0); }
    double getConstantValue() const { return m_value; }
    double getSlope() const { return m_slope; }
    double getIntercept() const { return m_value; }
    const SimmSpline* getSpline() const { return m_spline.get(); }
    /// A new SimTK::Function of one argument with the same values (caller owns it).
    SimTK::Function* createSimTKFunction() const;

private:
    Kind m_kind = Kind::Constant;
    double m_value = 0, m_slope = 0;
    std::shared_ptr<const SimmSpline> m_spline;
};

}  // namespace vo2sim
