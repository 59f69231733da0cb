#include "numerics/CvodeSolver.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace vo2sim {
namespace detail {

struct CvodeSolver::Impl {
    SUNContext ctx = nullptr;
    N_Vector y = nullptr;
    N_Vector atol = nullptr;
    N_Vector scratch = nullptr;  // interpolated states
    SUNMatrix A = nullptr;
    SUNLinearSolver LS = nullptr;
    void* mem = nullptr;
    // CVODE's counters restart with CVodeReInit; keep running totals.
    long steps = 0, rhs = 0, jac = 0;
};

namespace {
void check(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string("CVODE setup failed in ") + what);
}

// The serial vector's hot operations, compiled with the library's optimization. Debian 12 builds
// SUNDIALS 6.4.1 without optimization (its N_VWSqrSumLocal_Serial, for one, keeps every
// intermediate in memory: about 22 instructions per element), which made CVODE's vector
// operations a third of the knee task's instructions. These do the same arithmetic in the same
// order as SUNDIALS' serial kernels (nvector_serial.c: the same special cases of a and b, the
// same sequential sums), so the results are the same to the bit; docs/benchmarks.md has the
// measurement. The vectors keep the serial content and the other operations.
namespace fastvec {
// Each kernel is also compiled for AVX2 (four doubles per instruction against SSE2's two) and
// chosen at load time where the processor has it. AVX2 alone brings no fused multiply-add, so
// both clones do the same operations in the same order: the same results to the bit (checked
// against a build without the clones: every output of the typical set, the Simbody path, 3e-6,
// 1e-7 and the constant input).
#if defined(__GNUC__) && defined(__x86_64__)
#define VO2SIM_WIDE __attribute__((target_clones("avx2", "default")))
#else
#define VO2SIM_WIDE
#endif
inline sunindextype size(N_Vector v) { return NV_LENGTH_S(v); }
inline realtype* data(N_Vector v) { return NV_DATA_S(v); }

VO2SIM_WIDE void axpy(realtype a, N_Vector xv, N_Vector yv) {  // y <- a x + y
    const sunindextype n = size(xv);
    const realtype* x = data(xv);
    realtype* y = data(yv);
    if (a == 1.0) {
        for (sunindextype i = 0; i < n; ++i) y[i] += x[i];
    } else if (a == -1.0) {
        for (sunindextype i = 0; i < n; ++i) y[i] -= x[i];
    } else {
        for (sunindextype i = 0; i < n; ++i) y[i] += a * x[i];
    }
}

VO2SIM_WIDE void linearSum(realtype a, N_Vector xv, realtype b, N_Vector yv, N_Vector zv) {
    if (b == 1.0 && zv == yv) return axpy(a, xv, yv);
    if (a == 1.0 && zv == xv) return axpy(b, yv, xv);
    const sunindextype n = size(xv);
    const realtype *x = data(xv), *y = data(yv);
    realtype* z = data(zv);
    if (a == 1.0 && b == 1.0) {
        for (sunindextype i = 0; i < n; ++i) z[i] = x[i] + y[i];
    } else if ((a == 1.0 && b == -1.0) || (a == -1.0 && b == 1.0)) {
        const realtype* plus = a == 1.0 ? x : y;
        const realtype* minus = a == 1.0 ? y : x;
        for (sunindextype i = 0; i < n; ++i) z[i] = plus[i] - minus[i];
    } else if (a == 1.0 || b == 1.0) {
        const realtype c = a == 1.0 ? b : a;
        const realtype* scaled = a == 1.0 ? y : x;
        const realtype* other = a == 1.0 ? x : y;
        for (sunindextype i = 0; i < n; ++i) z[i] = (c * scaled[i]) + other[i];
    } else if (a == -1.0 || b == -1.0) {
        const realtype c = a == -1.0 ? b : a;
        const realtype* scaled = a == -1.0 ? y : x;
        const realtype* other = a == -1.0 ? x : y;
        for (sunindextype i = 0; i < n; ++i) z[i] = (c * scaled[i]) - other[i];
    } else if (a == b) {
        for (sunindextype i = 0; i < n; ++i) z[i] = a * (x[i] + y[i]);
    } else if (a == -b) {
        for (sunindextype i = 0; i < n; ++i) z[i] = a * (x[i] - y[i]);
    } else {
        for (sunindextype i = 0; i < n; ++i) z[i] = (a * x[i]) + (b * y[i]);
    }
}

VO2SIM_WIDE void constant(realtype c, N_Vector zv) {
    const sunindextype n = size(zv);
    realtype* z = data(zv);
    for (sunindextype i = 0; i < n; ++i) z[i] = c;
}

VO2SIM_WIDE void scale(realtype c, N_Vector xv, N_Vector zv) {
    const sunindextype n = size(xv);
    const realtype* x = data(xv);
    realtype* z = data(zv);
    if (zv == xv) {
        for (sunindextype i = 0; i < n; ++i) z[i] *= c;
    } else if (c == 1.0) {
        for (sunindextype i = 0; i < n; ++i) z[i] = x[i];
    } else if (c == -1.0) {
        for (sunindextype i = 0; i < n; ++i) z[i] = -x[i];
    } else {
        for (sunindextype i = 0; i < n; ++i) z[i] = c * x[i];
    }
}

VO2SIM_WIDE realtype wrmsNorm(N_Vector xv, N_Vector wv) {
    const sunindextype n = size(xv);
    const realtype *x = data(xv), *w = data(wv);
    realtype sum = 0;
    for (sunindextype i = 0; i < n; ++i) {
        const realtype p = x[i] * w[i];
        sum += p * p;
    }
    return std::sqrt(sum / realtype(n));
}

VO2SIM_WIDE realtype maxNorm(N_Vector xv) {
    const sunindextype n = size(xv);
    const realtype* x = data(xv);
    realtype m = 0;
    for (sunindextype i = 0; i < n; ++i)
        if (std::fabs(x[i]) > m) m = std::fabs(x[i]);
    return m;
}

VO2SIM_WIDE void product(N_Vector xv, N_Vector yv, N_Vector zv) {
    const sunindextype n = size(xv);
    const realtype *x = data(xv), *y = data(yv);
    realtype* z = data(zv);
    for (sunindextype i = 0; i < n; ++i) z[i] = x[i] * y[i];
}

/// CVODE's error weights w_i = scale_i / (rtol_i |y_i| + atol_i) (CvodeSolver::setTolerances).
VO2SIM_WIDE void errorWeights(int n, const double* __restrict scale, const double* __restrict rtol,
                              const double* __restrict atol, const double* __restrict y, double* __restrict w) {
    for (int i = 0; i < n; ++i) w[i] = scale[i] / (rtol[i] * std::fabs(y[i]) + atol[i]);
}

/// A serial vector of length n with the operations above.
N_Vector create(sunindextype n, SUNContext ctx) {
    N_Vector v = N_VNew_Serial(n, ctx);
    if (!v) return v;
    v->ops->nvlinearsum = linearSum;
    v->ops->nvconst = constant;
    v->ops->nvscale = scale;
    v->ops->nvwrmsnorm = wrmsNorm;
    v->ops->nvmaxnorm = maxNorm;
    v->ops->nvprod = product;
    return v;
}
}  // namespace fastvec
}  // namespace

int CvodeSolver::rhsTrampoline(double t, void* y, void* ydot, void* selfp) {
    auto* self = static_cast<CvodeSolver*>(selfp);
    try {
        return self->m_rhs(t, N_VGetArrayPointer(static_cast<N_Vector>(y)),
                           N_VGetArrayPointer(static_cast<N_Vector>(ydot)));
    } catch (...) {
        // C++ exceptions must not unwind through the C library.
        self->m_pending = std::current_exception();
        return -1;
    }
}

int CvodeSolver::precSetupTrampoline(double t, void* y, void* fy, int jok, int* jcur, double gamma,
                                     void* selfp) {
    auto* self = static_cast<CvodeSolver*>(selfp);
    try {
        bool recomputed = false;
        const int flag = self->m_prec.setup(t, N_VGetArrayPointer(static_cast<N_Vector>(y)),
                                            N_VGetArrayPointer(static_cast<N_Vector>(fy)), jok != 0, recomputed,
                                            gamma);
        *jcur = recomputed ? SUNTRUE : SUNFALSE;
        if (recomputed) ++self->m_precSetups;
        return flag;
    } catch (...) {
        self->m_pending = std::current_exception();
        return -1;
    }
}

int CvodeSolver::precSolveTrampoline(double, void*, void*, void* r, void* z, double gamma, double, int,
                                     void* selfp) {
    auto* self = static_cast<CvodeSolver*>(selfp);
    try {
        return self->m_prec.solve(N_VGetArrayPointer(static_cast<N_Vector>(r)),
                                  N_VGetArrayPointer(static_cast<N_Vector>(z)), gamma);
    } catch (...) {
        self->m_pending = std::current_exception();
        return -1;
    }
}

namespace {

// A SUNLinearSolver whose solve is one application of an exact preconditioner. It declares
// itself iterative so that CVODE keeps its preconditioner protocol: the setup heuristics (when
// the saved Jacobian may be reused) and the current gamma at every solve. It replaces SPGMR
// preconditioned by the same solve with the same structured J x v, which converged in about one
// iteration per Newton iteration but paid for it in Gram-Schmidt and scaling vector operations
// and a J x v product, and whose inexact solves (to CVODE's linear tolerance) had once ended a
// 1e-7 run at twice the right movement error (docs/knee_task.md).
struct StructuredDirect {
    void* pdata = nullptr;
    SUNPSetupFn psetup = nullptr;
    SUNPSolveFn psolve = nullptr;
    int lastFlag = 0;
};

StructuredDirect* content(SUNLinearSolver S) { return static_cast<StructuredDirect*>(S->content); }

}  // namespace

void CvodeSolver::setPreconditioner() {
    check(CVodeSetPreconditioner(
              m_impl->mem,
              [](realtype t, N_Vector y, N_Vector fy, booleantype jok, booleantype* jcur, realtype gamma, void* u) {
                  return precSetupTrampoline(t, y, fy, jok, jcur, gamma, u);
              },
              [](realtype t, N_Vector y, N_Vector fy, N_Vector r, N_Vector z, realtype gamma, realtype delta,
                 int lr, void* u) { return precSolveTrampoline(t, y, fy, r, z, gamma, delta, lr, u); }),
          "CVodeSetPreconditioner");
}

void* CvodeSolver::newStructuredDirectSolver(void* ctx) {
    SUNLinearSolver S = SUNLinSolNewEmpty(static_cast<SUNContext>(ctx));
    if (!S) throw std::runtime_error("CVODE: linear solver allocation failed");
    S->content = new StructuredDirect;
    S->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_ITERATIVE; };
    S->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
    S->ops->setatimes = [](SUNLinearSolver, void*, SUNATimesFn) { return 0; };  // J v is never needed
    S->ops->setpreconditioner = [](SUNLinearSolver s, void* p, SUNPSetupFn setup, SUNPSolveFn solve) {
        content(s)->pdata = p;
        content(s)->psetup = setup;
        content(s)->psolve = solve;
        return 0;
    };
    S->ops->initialize = [](SUNLinearSolver s) { return content(s)->psolve ? 0 : SUNLS_MEM_NULL; };
    S->ops->setup = [](SUNLinearSolver s, SUNMatrix) {
        StructuredDirect* c = content(s);
        c->lastFlag = c->psetup ? c->psetup(c->pdata) : 0;
        return c->lastFlag == 0 ? 0 : (c->lastFlag > 0 ? SUNLS_PSET_FAIL_REC : SUNLS_PSET_FAIL_UNREC);
    };
    S->ops->solve = [](SUNLinearSolver s, SUNMatrix, N_Vector x, N_Vector b, realtype tol) {
        StructuredDirect* c = content(s);
        c->lastFlag = c->psolve(c->pdata, b, x, tol, SUN_PREC_LEFT);
        return c->lastFlag == 0 ? 0 : (c->lastFlag > 0 ? SUNLS_PSOLVE_FAIL_REC : SUNLS_PSOLVE_FAIL_UNREC);
    };
    S->ops->numiters = [](SUNLinearSolver) { return 1; };
    S->ops->resnorm = [](SUNLinearSolver) { return realtype(0); };
    S->ops->lastflag = [](SUNLinearSolver s) { return sunindextype(content(s)->lastFlag); };
    S->ops->free = [](SUNLinearSolver s) {
        if (!s) return 0;
        delete content(s);
        s->content = nullptr;
        SUNLinSolFreeEmpty(s);
        return 0;
    };
    return S;
}

void CvodeSolver::setRootFunction(int n, RootFunction g) {
    m_root = std::move(g);
    m_numRoots = n;
    m_gLo.assign(n, 0.0);
    m_gHi = m_gMid = m_gLo;
    m_rootDirections.assign(n, 0);
    m_rootPending = false;
}

bool CvodeSolver::locateRoot(double tLo, double tHi, double& tRoot) {
    // The root nearest tLo of any function that changes sign in (tLo, tHi] (or is zero at tHi):
    // the Illinois variant of the secant method on the function whose sign change lies
    // nearest tLo by its own secant, on CVODE's interpolating polynomial, to a bracket of 100
    // roundoffs of t (as CVODE's own rootfinding, which is compiled without optimization in
    // Debian's SUNDIALS and cost 5 % of the knee task's instructions; docs/benchmarks.md).
    const int n = m_numRoots;
    std::vector<double>& gLo = m_gLo;
    std::vector<double>& gHi = m_gHi;
    // The function to follow: the largest |g(tHi) / (g(tHi) - g(tLo))| among sign changes.
    auto scan = [&](const std::vector<double>& g, int& follow, bool& zero) {
        double largest = 0;
        bool change = false;
        zero = false;
        for (int i = 0; i < n; ++i) {
            if (g[i] == 0.0) {
                zero = zero || gLo[i] != 0.0;
            } else if ((gLo[i] < 0) != (g[i] < 0) && gLo[i] != 0.0) {
                const double f = std::fabs(g[i] / (g[i] - gLo[i]));
                if (f > largest) {
                    largest = f;
                    follow = i;
                    change = true;
                }
            }
        }
        return change;
    };
    int follow = 0;
    bool zero = false;
    const bool change = scan(gHi, follow, zero);
    if (!change && !zero) return false;
    if (change) {  // (else a function is zero at tHi: the root is there)
        const double tol = 100.0 * std::numeric_limits<double>::epsilon() * (std::fabs(tHi) + std::fabs(getLastStep()));
        double weight = 1.0;
        int side = 0, lastSide = -1;
        while (std::fabs(tHi - tLo) > tol) {
            // Two searches in a row on the same side of the bracket: weight the stuck end's
            // value (doubled on the high side, halved on the low), so the bracket shrinks from
            // both ends.
            weight = lastSide == side ? (side == 2 ? 2.0 * weight : 0.5 * weight) : 1.0;
            double tMid = tHi - (tHi - tLo) * gHi[follow] / (gHi[follow] - weight * gLo[follow]);
            // Not within half the tolerance of either end: moved inward by a tenth of the
            // bracket, or half of it when the bracket is within five tolerances.
            const double inward = std::fabs(tHi - tLo) / tol > 5.0 ? 0.1 : 0.5 / (std::fabs(tHi - tLo) / tol);
            if (std::fabs(tMid - tLo) < 0.5 * tol) tMid = tLo + inward * (tHi - tLo);
            if (std::fabs(tHi - tMid) < 0.5 * tol) tMid = tHi - inward * (tHi - tLo);
            interpolate(tMid, m_rootState.data());
            m_root(tMid, m_rootState.data(), m_gMid.data());
            lastSide = side;
            int next = follow;
            bool zeroMid = false;
            const bool change = scan(m_gMid, next, zeroMid);
            if (zeroMid && !change) {  // a zero at tMid, and no sign change before it
                tHi = tMid;
                gHi = m_gMid;
                break;
            }
            if (change) {  // the root lies in (tLo, tMid]
                tHi = tMid;
                gHi = m_gMid;
                follow = next;
                side = 1;
            } else {  // in (tMid, tHi]
                tLo = tMid;
                gLo = m_gMid;
                side = 2;
            }
        }
    }
    tRoot = tHi;
    for (int i = 0; i < n; ++i) {
        const bool crossed = gHi[i] == 0.0 ? gLo[i] != 0.0 : (gLo[i] < 0) != (gHi[i] < 0) && gLo[i] != 0.0;
        m_rootDirections[i] = crossed ? (gLo[i] > 0 ? -1 : 1) : 0;
    }
    return true;
}

void CvodeSolver::setTolerances(const std::vector<double>& relTol, const std::vector<double>& absTol,
                                const std::vector<bool>& excluded) {
    if (int(relTol.size()) != m_n || int(absTol.size()) != m_n || !(excluded.empty() || int(excluded.size()) == m_n))
        throw std::invalid_argument("CvodeSolver::setTolerances: vectors must have one entry per state (" +
                                    std::to_string(m_n) + ")");
    m_relTol = relTol;
    m_absTol = absTol;
    // CVODE's norms are root-mean-squares over all n components. Excluded components get
    // weights 1e8 times smaller (not zero: the Krylov solver divides by the weights), and the
    // others are scaled by sqrt(n / n_included), so that the norm is the RMS over the included
    // components alone: adding or removing quadratures then leaves the steps unchanged.
    std::size_t included = 0;
    for (int i = 0; i < m_n; ++i) included += excluded.empty() || !excluded[i];
    const double in = std::sqrt(double(m_n) / double(std::max<std::size_t>(1, included)));
    m_weightScale.assign(m_n, in);
    for (int i = 0; i < m_n && !excluded.empty(); ++i)
        if (excluded[i]) m_weightScale[i] = 1e-8;
    check(CVodeWFtolerances(m_impl->mem,
                            [](N_Vector y, N_Vector ewt, void* u) -> int {
                                const auto* self = static_cast<const CvodeSolver*>(u);
                                fastvec::errorWeights(self->m_n, self->m_weightScale.data(), self->m_relTol.data(),
                                                      self->m_absTol.data(), N_VGetArrayPointer(y),
                                                      N_VGetArrayPointer(ewt));
                                return 0;
                            }),
          "CVodeWFtolerances");
}

std::vector<int> CvodeSolver::getRootDirections() const { return m_rootDirections; }

void CvodeSolver::errorHandler(int, const char*, const char* function, char* msg, void* selfp) {
    auto* self = static_cast<CvodeSolver*>(selfp);
    self->m_lastMessage = std::string(function) + ": " + msg;
}

CvodeSolver::CvodeSolver(int n, Rhs rhs, double relTol, const std::vector<double>& absTol,
                         double maxStep, long maxSteps, const Preconditioner* preconditioner)
    : m_impl(new Impl), m_rhs(std::move(rhs)), m_n(n) {
    if (preconditioner) {
        m_prec = *preconditioner;
        m_krylov = true;
    }
    try {
        check(SUNContext_Create(nullptr, &m_impl->ctx), "SUNContext_Create");
        // CVODE makes its own vectors by cloning y, and clones keep these operations.
        m_impl->y = fastvec::create(n, m_impl->ctx);
        m_impl->atol = fastvec::create(n, m_impl->ctx);
        m_impl->scratch = fastvec::create(n, m_impl->ctx);
        if (!m_impl->y || !m_impl->atol || !m_impl->scratch) throw std::runtime_error("CVODE: out of memory");
        m_rootState.assign(n, 0.0);
        double* a = N_VGetArrayPointer(m_impl->atol);
        for (int i = 0; i < n; ++i) a[i] = absTol[i];
        N_VConst(0.0, m_impl->y);
        m_impl->mem = CVodeCreate(CV_BDF, m_impl->ctx);
        if (!m_impl->mem) throw std::runtime_error("CVODE: CVodeCreate failed");
        check(CVodeInit(m_impl->mem,
                        [](realtype t, N_Vector y, N_Vector yd, void* u) {
                            return rhsTrampoline(t, y, yd, u);
                        },
                        0.0, m_impl->y),
              "CVodeInit");
        check(CVodeSetUserData(m_impl->mem, this), "CVodeSetUserData");
        check(CVodeSetErrHandlerFn(m_impl->mem, &CvodeSolver::errorHandler, this),
              "CVodeSetErrHandlerFn");
        check(CVodeSVtolerances(m_impl->mem, relTol, m_impl->atol), "CVodeSVtolerances");
        if (m_krylov && m_prec.exact) {
            m_impl->LS = static_cast<SUNLinearSolver>(newStructuredDirectSolver(m_impl->ctx));
            check(CVodeSetLinearSolver(m_impl->mem, m_impl->LS, nullptr), "CVodeSetLinearSolver");
            // As for any iterative solver, CVODE skips the solve when the residual is already
            // below its linear tolerance (eplifac = 0.05 of the Newton tolerance) and takes the
            // residual itself as the correction. Measured on 21 VL-onset shifts (0.5 ms apart) of
            // the typical set: forcing every solve (eplifac 1e-12) left the default-tolerance
            // results as smooth and made the 1e-7 references scatter 3x more (largest metabolic
            // rate deviation 0.30 against 0.06 W), so CVODE's default stays.
            setPreconditioner();
        } else if (m_krylov) {
            // A few Krylov vectors suffice: the preconditioner is nearly the exact Newton matrix.
            m_impl->LS = SUNLinSol_SPGMR(m_impl->y, SUN_PREC_LEFT, 10, m_impl->ctx);
            if (!m_impl->LS) throw std::runtime_error("CVODE: SPGMR allocation failed");
            check(CVodeSetLinearSolver(m_impl->mem, m_impl->LS, nullptr), "CVodeSetLinearSolver");
            check(CVodeSetEpsLin(m_impl->mem, 1e-3), "CVodeSetEpsLin");
            setPreconditioner();
        } else {
            m_impl->A = SUNDenseMatrix(n, n, m_impl->ctx);
            m_impl->LS = SUNLinSol_Dense(m_impl->y, m_impl->A, m_impl->ctx);
            if (!m_impl->A || !m_impl->LS) throw std::runtime_error("CVODE: dense solver allocation failed");
            check(CVodeSetLinearSolver(m_impl->mem, m_impl->LS, m_impl->A), "CVodeSetLinearSolver");
        }
        check(CVodeSetMaxNumSteps(m_impl->mem, maxSteps), "CVodeSetMaxNumSteps");
        if (maxStep > 0) check(CVodeSetMaxStep(m_impl->mem, maxStep), "CVodeSetMaxStep");
    } catch (...) {
        release();
        throw;
    }
}

CvodeSolver::~CvodeSolver() { release(); }

void CvodeSolver::release() {
    if (!m_impl) return;
    if (m_impl->mem) CVodeFree(&m_impl->mem);
    if (m_impl->LS) SUNLinSolFree(m_impl->LS);
    if (m_impl->A) SUNMatDestroy(m_impl->A);
    if (m_impl->y) N_VDestroy(m_impl->y);
    if (m_impl->atol) N_VDestroy(m_impl->atol);
    if (m_impl->scratch) N_VDestroy(m_impl->scratch);
    if (m_impl->ctx) SUNContext_Free(&m_impl->ctx);
    delete m_impl;
    m_impl = nullptr;
}

void CvodeSolver::restart(double t0, const double* y0, double initialStep) {
    // Bank the counters of the segment that ends here.
    m_impl->steps = getNumSteps();
    m_impl->rhs = getNumRhsEvaluations();
    m_impl->jac = getNumJacobianEvaluations();
    double* y = N_VGetArrayPointer(m_impl->y);
    for (int i = 0; i < m_n; ++i) y[i] = y0[i];
    check(CVodeReInit(m_impl->mem, t0, m_impl->y), "CVodeReInit");
    check(CVodeSetInitStep(m_impl->mem, initialStep > 0 ? initialStep : 0.0), "CVodeSetInitStep");
    ++m_restarts;
    if (m_numRoots > 0) {
        m_tLo = t0;
        m_root(t0, y0, m_gLo.data());
        m_rootPending = false;
    }
}

int CvodeSolver::call(double tout, double tstop, bool oneStep, double* yout, double& tReached) {
    m_lastMessage.clear();  // report only what this call says
    if (m_numRoots > 0 && !oneStep) throw std::logic_error("CvodeSolver: root functions are looked for by step() only");
    // A root returned inside CVODE's last step leaves the rest of that step to search first.
    auto rootIn = [&](double tHi, const double* yHi) {
        m_root(tHi, yHi, m_gHi.data());
        double tRoot = tHi;
        if (locateRoot(m_tLo, tHi, tRoot)) {
            if (tRoot != tHi) interpolate(tRoot, yout);
            else if (yout != yHi) std::copy(yHi, yHi + m_n, yout);
            m_root(tRoot, yout, m_gLo.data());
            m_tLo = tReached = tRoot;
            m_rootPending = true;
            return true;
        }
        m_tLo = tHi;
        std::swap(m_gLo, m_gHi);
        m_rootPending = false;
        return false;
    };
    if (m_numRoots > 0 && m_rootPending) {
        const double tn = getCurrentTime();
        interpolate(tn, m_rootState.data());
        if (m_tLo < tn && rootIn(tn, m_rootState.data())) return 1;
        m_rootPending = false;
    }
    check(CVodeSetStopTime(m_impl->mem, tstop), "CVodeSetStopTime");
    realtype t = 0;
    const int flag = CVode(m_impl->mem, tout, m_impl->y, &t, oneStep ? CV_ONE_STEP : CV_NORMAL);
    tReached = t;
    const double* y = N_VGetArrayPointer(m_impl->y);
    for (int i = 0; i < m_n; ++i) yout[i] = y[i];
    if (flag < 0) return flag;
    if (m_numRoots > 0 && rootIn(t, yout)) return 1;
    if (flag == CV_TSTOP_RETURN) return 2;
    return 0;
}

int CvodeSolver::advance(double tout, double tstop, double* yout, double& tReached) {
    const int flag = call(tout, tstop, false, yout, tReached);
    return flag == 2 ? 0 : flag;
}

int CvodeSolver::step(double tstop, double* yout, double& tReached) {
    return call(tstop, tstop, true, yout, tReached);
}

void CvodeSolver::interpolate(double t, double* yout) const {
    const int flag = CVodeGetDky(m_impl->mem, t, 0, m_impl->scratch);
    const double* y = N_VGetArrayPointer(m_impl->scratch);
    for (int i = 0; i < m_n; ++i) yout[i] = y[i];
    check(flag, "CVodeGetDky");
}

std::string CvodeSolver::describeFailure(int flag) const {
    // CVodeGetReturnFlagName returns a string it allocated, for the caller to free.
    char* name = CVodeGetReturnFlagName(flag);
    std::string s = name ? name : ("flag " + std::to_string(flag));
    std::free(name);
    if (!m_lastMessage.empty()) s += ": " + m_lastMessage;
    return s;
}

void CvodeSolver::rethrowPending() {
    if (m_pending) {
        std::exception_ptr p = m_pending;
        m_pending = nullptr;
        std::rethrow_exception(p);
    }
}

std::string CvodeSolver::describeStatistics() const {
    long nst = 0, nfe = 0, netf = 0, ncfn = 0, nni = 0, nsetups = 0, nli = 0;
    int qlast = 0;
    realtype hlast = 0;
    CVodeGetNumSteps(m_impl->mem, &nst);
    CVodeGetNumRhsEvals(m_impl->mem, &nfe);
    CVodeGetNumErrTestFails(m_impl->mem, &netf);
    CVodeGetNumNonlinSolvConvFails(m_impl->mem, &ncfn);
    CVodeGetNumNonlinSolvIters(m_impl->mem, &nni);
    CVodeGetNumLinSolvSetups(m_impl->mem, &nsetups);
    CVodeGetNumLinIters(m_impl->mem, &nli);
    CVodeGetLastOrder(m_impl->mem, &qlast);
    CVodeGetLastStep(m_impl->mem, &hlast);
    std::string worst;
    {
        N_Vector ele = N_VClone(m_impl->y), ewt = N_VClone(m_impl->y);
        CVodeGetEstLocalErrors(m_impl->mem, ele);
        CVodeGetErrWeights(m_impl->mem, ewt);
        const double* e = N_VGetArrayPointer(ele);
        const double* w = N_VGetArrayPointer(ewt);
        int imax = 0;
        for (int i = 1; i < m_n; ++i)
            if (std::fabs(e[i] * w[i]) > std::fabs(e[imax] * w[imax])) imax = i;
        worst = ", largest weighted local error " + std::to_string(e[imax] * w[imax]) + " in y[" + std::to_string(imax) + "]";
        N_VDestroy(ele);
        N_VDestroy(ewt);
    }
    return "steps " + std::to_string(nst) + ", rhs " + std::to_string(nfe) + ", error-test failures " +
           std::to_string(netf) + ", Newton iterations " + std::to_string(nni) + ", convergence failures " +
           std::to_string(ncfn) + ", linear iterations " + std::to_string(nli) + ", setups " +
           std::to_string(nsetups) + ", last order " + std::to_string(qlast) + ", last step " + std::to_string(hlast) + worst;
}

double CvodeSolver::getLastStep() const {
    realtype h = 0;
    CVodeGetLastStep(m_impl->mem, &h);
    return h;
}

double CvodeSolver::getCurrentTime() const {
    realtype t = 0;
    CVodeGetCurrentTime(m_impl->mem, &t);
    return t;
}

long CvodeSolver::getNumSteps() const {
    long n = 0;
    CVodeGetNumSteps(m_impl->mem, &n);
    return m_impl->steps + n;
}
long CvodeSolver::getNumRhsEvaluations() const {
    long n = 0, nfeLS = 0;
    CVodeGetNumRhsEvals(m_impl->mem, &n);
    CVodeGetNumLinRhsEvals(m_impl->mem, &nfeLS);
    return m_impl->rhs + n + nfeLS;
}
long CvodeSolver::getNumJacobianEvaluations() const {
    if (m_krylov) return m_precSetups;
    long n = 0;
    CVodeGetNumJacEvals(m_impl->mem, &n);
    return m_impl->jac + n;
}

}  // namespace detail
}  // namespace vo2sim
