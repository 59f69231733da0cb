#include "vo2sim/SimmSpline.h"

#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>

namespace vo2sim {

SimmSpline::SimmSpline(std::vector<double> x, std::vector<double> y, const std::string& where)
    : m_x(std::move(x)), m_y(std::move(y)) {
    const std::size_t n = m_x.size();
    if (n < 2) throw InvalidParameter(where, "number of knots", double(n), "must be >= 2");
    if (m_y.size() != n)
        throw InvalidParameter(where, "number of y values", double(m_y.size()),
                               "must equal the number of x knots (" + std::to_string(n) + ")");
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(m_x[i])) throw InvalidParameter(where, "x[" + std::to_string(i) + "]", m_x[i], "must be finite");
        if (!std::isfinite(m_y[i])) throw InvalidParameter(where, "y[" + std::to_string(i) + "]", m_y[i], "must be finite");
        if (i > 0 && !(m_x[i] > m_x[i - 1]))
            throw InvalidParameter(where, "x[" + std::to_string(i) + "]", m_x[i],
                                   "knots must be strictly increasing (x[" + std::to_string(i - 1) +
                                       "] = " + std::to_string(m_x[i - 1]) + ")");
    }
    m_b.assign(n, 0.0);
    m_c.assign(n, 0.0);
    m_d.assign(n, 0.0);
    if (n == 2) {
        m_b[0] = m_b[1] = (m_y[1] - m_y[0]) / (m_x[1] - m_x[0]);
        return;
    }
    // Unknowns sigma_i = s''(x_i)/6. Interior rows:
    //   h_{i-1} sigma_{i-1} + 2 (h_{i-1} + h_i) sigma_i + h_i sigma_{i+1} = D_i - D_{i-1},
    // end rows: sigma_1 - sigma_0 = h_0 f[x0..x3] (third derivative of the end cubic), likewise
    // at the right end, written as -h sigma + h sigma so the system stays symmetric.
    std::vector<double> h(n - 1), D(n - 1), diag(n), rhs(n);
    for (std::size_t i = 0; i + 1 < n; ++i) {
        h[i] = m_x[i + 1] - m_x[i];
        D[i] = (m_y[i + 1] - m_y[i]) / h[i];
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        rhs[i] = D[i] - D[i - 1];
    }
    diag[0] = -h[0];
    diag[n - 1] = -h[n - 2];
    rhs[0] = rhs[n - 1] = 0.0;
    if (n > 3) {
        auto third = [&](std::size_t k) {  // third divided difference f[x_k .. x_{k+3}]
            const double d2a = (D[k + 1] - D[k]) / (m_x[k + 2] - m_x[k]);
            const double d2b = (D[k + 2] - D[k + 1]) / (m_x[k + 3] - m_x[k + 1]);
            return (d2b - d2a) / (m_x[k + 3] - m_x[k]);
        };
        rhs[0] = h[0] * h[0] * third(0);
        rhs[n - 1] = -h[n - 2] * h[n - 2] * third(n - 4);
    }
    // Symmetric tridiagonal solve (off-diagonals h_i), forward elimination then back substitution.
    std::vector<double> sigma(n);
    for (std::size_t i = 1; i < n; ++i) {
        const double t = h[i - 1] / diag[i - 1];
        diag[i] -= t * h[i - 1];
        rhs[i] -= t * rhs[i - 1];
    }
    sigma[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) sigma[i] = (rhs[i] - h[i] * sigma[i + 1]) / diag[i];
    for (std::size_t i = 0; i + 1 < n; ++i) {
        m_b[i] = D[i] - h[i] * (sigma[i + 1] + 2.0 * sigma[i]);
        m_c[i] = 3.0 * sigma[i];
        m_d[i] = (sigma[i + 1] - sigma[i]) / h[i];
    }
    // Slope at the last knot, for linear continuation beyond it.
    const std::size_t k = n - 2;
    m_b[n - 1] = m_b[k] + 2.0 * m_c[k] * h[k] + 3.0 * m_d[k] * h[k] * h[k];
    m_c[n - 1] = 3.0 * sigma[n - 1];
    m_d[n - 1] = 0.0;
}

int SimmSpline::findInterval(double x) const {
    const int n = int(m_x.size());
    if (x < m_x[0]) return -1;             // before the first knot: tangent line
    if (x > m_x[n - 1]) return n - 1;      // after the last knot: tangent line
    if (x == m_x[n - 1]) return n - 2;     // the end knots belong to the end cubics
    return int(std::upper_bound(m_x.begin(), m_x.end(), x) - m_x.begin()) - 1;
}

void SimmSpline::calcValueAndDerivative(double x, double& v, double& dv) const {
    const int i = findInterval(x);
    if (i < 0) {
        dv = m_b[0];
        v = m_y[0] + m_b[0] * (x - m_x[0]);
        return;
    }
    if (i == int(m_x.size()) - 1) {
        dv = m_b[i];
        v = m_y[i] + m_b[i] * (x - m_x[i]);
        return;
    }
    const double t = x - m_x[i];
    v = m_y[i] + t * (m_b[i] + t * (m_c[i] + t * m_d[i]));
    dv = m_b[i] + t * (2.0 * m_c[i] + 3.0 * t * m_d[i]);
}

double SimmSpline::calcValue(double x) const {
    double v, dv;
    calcValueAndDerivative(x, v, dv);
    return v;
}

double SimmSpline::calcFirstDerivative(double x) const {
    double v, dv;
    calcValueAndDerivative(x, v, dv);
    return dv;
}

double SimmSpline::calcSecondDerivative(double x) const {
    const int i = findInterval(x);
    if (i < 0 || i == int(m_x.size()) - 1) return 0.0;
    return 2.0 * m_c[i] + 6.0 * m_d[i] * (x - m_x[i]);
}

SimTK::Real SimmSpline::calcValue(const SimTK::Vector& x) const { return calcValue(x[0]); }

SimTK::Real SimmSpline::calcDerivative(const SimTK::Array_<int>& derivComponents,
                                       const SimTK::Vector& x) const {
    switch (derivComponents.size()) {
        case 0: return calcValue(x[0]);
        case 1: return calcFirstDerivative(x[0]);
        case 2: return calcSecondDerivative(x[0]);
        case 3: {
            const int i = findInterval(x[0]);
            return (i < 0 || i == int(m_x.size()) - 1) ? 0.0 : 6.0 * m_d[i];
        }
        default: return 0.0;
    }
}

}  // namespace vo2sim
