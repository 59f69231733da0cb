// Internal: LU factorization with partial pivoting of a small dense matrix of run-time size
// n <= Max, in fixed storage (no heap, no blocking): the muscle blocks (9 x 9) and the globals'
// Schur complement (2 x 2) of BlockArrowheadJacobian, factored thousands of times per
// simulation, for which a general dynamic-size LU spends most of its time on set-up.
#pragma once

#include <cmath>
#include <utility>

namespace vo2sim {
namespace detail {

template <int Max>
class SmallLU {
public:
    /// The matrix to factor: fill a[i][j], i, j < n, then call factor().
    double a[Max][Max];

    /// P A = L U in place (L unit lower, U upper), choosing the largest remaining pivot in each
    /// column. A zero pivot leaves the factors singular: solve() then yields non-finite values,
    /// which the caller tests.
    void factor(int n) {
        m_n = n;
        // The sizes that occur (a lumped muscle's 8 states, 9 when both fibre types yield, 11
        // with lagged recovery; a motor unit's 2 or 3; the knee's 2 globals) get loops the
        // compiler unrolls.
        switch (n) {
        case 2: return factorN<2>();
        case 3: return factorN<3>();
        case 8: return factorN<8>();
        case 9: return factorN<9>();
        case 11: return factorN<11>();
        default: return factorAny(n);
        }
    }
    /// x <- A^-1 x.
    void solve(double* x) const {
        switch (m_n) {
        case 2: return solveN<2>(x);
        case 3: return solveN<3>(x);
        case 8: return solveN<8>(x);
        case 9: return solveN<9>(x);
        case 11: return solveN<11>(x);
        default: return solveAny(m_n, x);
        }
    }

private:
    // Sizes above Max never reach these (factor() is given n <= Max); the guard keeps the
    // compiler from instantiating loops past the storage.
    template <int N>
    void factorN() {
        if constexpr (N <= Max) factorAny(N);
    }
    template <int N>
    void solveN(double* x) const {
        if constexpr (N <= Max) solveAny(N, x);
    }

    // Inlined into the fixed-size versions above, where n is a constant.
    inline __attribute__((always_inline)) void factorAny(int n) {
        for (int k = 0; k < n; ++k) {
            int p = k;
            double best = std::fabs(a[k][k]);
            for (int i = k + 1; i < n; ++i)
                if (std::fabs(a[i][k]) > best) {
                    best = std::fabs(a[i][k]);
                    p = i;
                }
            m_perm[k] = p;
            if (p != k)
                for (int j = 0; j < n; ++j) std::swap(a[k][j], a[p][j]);
            // A muscle block is sparse: only the pivot row's nonzeros update the rows below it,
            // and only the rows with a nonzero in the pivot column (skipping exact zeros leaves
            // every result as the dense elimination's).
            int nz[Max], count = 0;
            for (int j = k + 1; j < n; ++j)
                if (a[k][j] != 0.0) nz[count++] = j;
            const double inv = 1.0 / a[k][k];
            for (int i = k + 1; i < n; ++i) {
                if (a[i][k] == 0.0) continue;
                const double l = a[i][k] * inv;
                a[i][k] = l;
                for (int c = 0; c < count; ++c) a[i][nz[c]] -= l * a[k][nz[c]];
            }
        }
        recordPattern(n);
    }
    inline __attribute__((always_inline)) void solveAny(int n, double* x) const {
        for (int k = 0; k < n; ++k)
            if (m_perm[k] != k) std::swap(x[k], x[m_perm[k]]);
        // The factors' nonzeros only (recorded by factor()): the same sums as the dense loops
        // without their zero terms.
        for (int i = 1; i < n; ++i) {
            double s = x[i];
            for (int c = m_lStart[i]; c < m_lStart[i + 1]; ++c) s -= a[i][m_index[c]] * x[m_index[c]];
            x[i] = s;
        }
        for (int i = n - 1; i >= 0; --i) {
            double s = x[i];
            for (int c = m_uStart[i]; c < m_uStart[i + 1]; ++c) s -= a[i][m_index[c]] * x[m_index[c]];
            x[i] = s / a[i][i];
        }
    }
    // Where the nonzeros of each row of L (left of the diagonal) and U (right of it) are.
    void recordPattern(int n) {
        int c = 0;
        for (int i = 0; i < n; ++i) {
            m_lStart[i] = c;
            for (int j = 0; j < i; ++j)
                if (a[i][j] != 0.0) m_index[c++] = j;
        }
        m_lStart[n] = c;
        for (int i = 0; i < n; ++i) {
            m_uStart[i] = c;
            for (int j = i + 1; j < n; ++j)
                if (a[i][j] != 0.0) m_index[c++] = j;
        }
        m_uStart[n] = c;
    }

    int m_n = 0;
    int m_perm[Max] = {};
    int m_lStart[Max + 1] = {}, m_uStart[Max + 1] = {};
    int m_index[Max * Max] = {};
};

}  // namespace detail
}  // namespace vo2sim
