#include "vo2sim/CoordinateFunction.h"

namespace vo2sim {

CoordinateFunction CoordinateFunction::constant(double value) {
    CoordinateFunction f;
    f.m_kind = Kind::Constant;
    f.m_value = value;
    return f;
}

CoordinateFunction CoordinateFunction::linear(double slope, double intercept) {
    CoordinateFunction f;
    f.m_kind = Kind::Linear;
    f.m_slope = slope;
    f.m_value = intercept;
    return f;
}

CoordinateFunction CoordinateFunction::spline(const SimmSpline& s) {
    CoordinateFunction f;
    f.m_kind = Kind::Spline;
    f.m_spline = std::make_shared<const SimmSpline>(s);
    return f;
}

void CoordinateFunction::calcValueAndDerivative(double q, double& v, double& dv) const {
    switch (m_kind) {
        case Kind::Constant: v = m_value; dv = 0; return;
        case Kind::Linear: v = m_slope * q + m_value; dv = m_slope; return;
        case Kind::Spline: m_spline->calcValueAndDerivative(q, v, dv); return;
    }
}

double CoordinateFunction::calcSecondDerivative(double q) const {
    return m_kind == Kind::Spline ? m_spline->calcSecondDerivative(q) : 0.0;
}

double CoordinateFunction::calcValue(double q) const {
    double v, dv;
    calcValueAndDerivative(q, v, dv);
    return v;
}

double CoordinateFunction::calcDerivative(double q) const {
    double v, dv;
    calcValueAndDerivative(q, v, dv);
    return dv;
}

SimTK::Function* CoordinateFunction::createSimTKFunction() const {
    switch (m_kind) {
        case Kind::Constant: return new SimTK::Function::Constant(m_value, 1);
        case Kind::Linear: {
            SimTK::Vector c(2);
            c[0] = m_slope;
            c[1] = m_value;
            return new SimTK::Function::Linear(c);
        }
        case Kind::Spline: return m_spline->clone();
    }
    return nullptr;
}

}  // namespace vo2sim
