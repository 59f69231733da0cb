#include "numerics/ExponentialIntegral.h"

#include <cmath>
#include <limits>
#include <vector>

namespace vo2sim {
namespace detail {

namespace {

constexpr double kEulerGamma = 0.57721566490153286061;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// x(y) by Newton's method on ln x from a starting guess: F(s) = E1(e^s) - y, F'(s) = -e^-x.
double newtonInverse(double y, double x) {
    double s = std::log(x);
    for (int k = 0; k < 100; ++k) {
        const double xk = std::exp(s);
        const double step = (calcE1(xk) - y) * std::exp(xk);
        s += step;
        if (std::fabs(step) < 4 * kEps) break;
    }
    return std::exp(s);
}

// A starting guess good enough for Newton's method everywhere: the large-y asymptote
// exp(-gamma - y) for y >= 0.5 (x <= 0.56), and E1(x) ~ e^-x / (x + 1) solved by fixed point
// below.
double roughInverse(double y) {
    if (y >= 0.5) return std::exp(-kEulerGamma - y);
    double x = -std::log(y);
    for (int k = 0; k < 50; ++k) x = -std::log(y * (x + 1.0));
    return x;
}

// Quintic Hermite pieces of w(sigma) = ln x + gamma + y, sigma = ln y, on a uniform grid, from
// the nodes' values and their exact first and second derivatives. w is the smooth remainder of
// the large-y asymptote (E1 = -gamma - ln x + x - x^2/4 + ..., so w = x - x^2/4 + ... -> 0), and
// x = exp(w - gamma - y) then has the relative error of w's absolute error. From
// dE1/dx = -e^-x / x: dx/dsigma = -y x e^x, so
//     dw/dsigma = y (1 - e^x),   d2w/dsigma2 = y (1 - e^x) + y^2 x e^(2x).
class InverseTable {
public:
    InverseTable() {
        const int n = int(std::ceil((kSigmaHi - kSigmaLo) / kStep));
        m_coefficients.resize(std::size_t(n) * 6);
        double prev[3];
        node(kSigmaLo, prev);
        for (int i = 0; i < n; ++i) {
            double next[3];
            node(kSigmaLo + (i + 1) * kStep, next);
            const double h = kStep;
            const double c0 = prev[0], c1 = h * prev[1], c2 = 0.5 * h * h * prev[2];
            const double A = next[0] - c0 - c1 - c2, B = h * next[1] - c1 - 2 * c2, C = h * h * next[2] - 2 * c2;
            double* c = &m_coefficients[std::size_t(i) * 6];
            c[0] = c0;
            c[1] = c1;
            c[2] = c2;
            c[3] = 10 * A - 4 * B + 0.5 * C;
            c[4] = -15 * A + 7 * B - C;
            c[5] = 6 * A - 3 * B + 0.5 * C;
            for (int k = 0; k < 3; ++k) prev[k] = next[k];
        }
        m_count = n;
    }
    // The table covers x from about 3e-22 (y = 50) to 30 (y = E1(30), about 3e-15).
    static constexpr double kSigmaLo = -33.4;
    static constexpr double kSigmaHi = 3.912;  // ln 50
    static constexpr double kStep = 0.025;

    bool covers(double sigma) const { return sigma >= kSigmaLo && sigma < kSigmaLo + m_count * kStep; }
    /// x at y = e^sigma.
    double evaluate(double sigma, double y) const {
        const double u = (sigma - kSigmaLo) / kStep;
        int i = int(u);
        if (i >= m_count) i = m_count - 1;
        const double t = u - i;
        const double* c = &m_coefficients[std::size_t(i) * 6];
        const double w = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        return std::exp(w - kEulerGamma - y);
    }

private:
    static void node(double sigma, double* f) {
        const double y = std::exp(sigma);
        const double x = newtonInverse(y, roughInverse(y));
        const double ex = std::exp(x);
        f[0] = std::log(x) + kEulerGamma + y;
        f[1] = y * (1.0 - ex);
        f[2] = y * (1.0 - ex) + y * y * x * ex * ex;
    }
    std::vector<double> m_coefficients;
    int m_count = 0;
};

const InverseTable& inverseTable() {
    static const InverseTable table;
    return table;
}

}  // namespace

double calcE1(double x) {
    if (!(x > 0)) return x == 0 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
    if (x <= 1.0) {
        // -gamma - ln x + x - x^2/(2 2!) + x^3/(3 3!) - ...
        double sum = 0, power = 1;  // power = (-1)^(k+1) x^k / k!
        for (int k = 1; k < 60; ++k) {
            power *= (k == 1 ? x : -x / k);
            const double term = power / k;
            sum += term;
            if (std::fabs(term) < kEps * std::fabs(sum)) break;
        }
        return -kEulerGamma - std::log(x) + sum;
    }
    // Continued fraction by the modified Lentz method: b_0 = x + 1, a_i = -i^2, b_i = x + 2i + 1.
    const double tiny = 1e-300;
    double b = x + 1.0, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < 200; ++i) {
        const double a = -double(i) * double(i);
        b += 2.0;
        d = 1.0 / (a * d + b);
        c = b + a / c;
        const double delta = c * d;
        h *= delta;
        if (std::fabs(delta - 1.0) < kEps) break;
    }
    return h * std::exp(-x);
}

double invertE1(double y) {
    if (!(y > 0)) return y == 0 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
    if (std::isinf(y)) return 0.0;
    const double sigma = std::log(y);
    const InverseTable& table = inverseTable();
    if (sigma >= InverseTable::kSigmaHi) {
        // E1(x) = -gamma - ln x + x - ..., so x = exp(-gamma - y + x - ...): x < 1e-21 here, and
        // the correction exp(x) - 1 is below the last bit.
        return std::exp(-kEulerGamma - y);
    }
    if (table.covers(sigma)) return table.evaluate(sigma, y);
    return newtonInverse(y, roughInverse(y));  // x > 30: outside any physiological use
}

}  // namespace detail
}  // namespace vo2sim
