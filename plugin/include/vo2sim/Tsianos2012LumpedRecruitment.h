#pragma once
/** @file
 * The "new lumped" recruitment model of Tsianos, Rustin & Loeb (2012): one lumped motor unit per
 * fiber type whose recruited cross-section and frequency-distribution weight follow an effective
 * excitation U_eff, reproducing a pool of naturally recruited motor units at a fraction of the
 * cost. Reconstructed from A. Nagamori's re-implementation (anagamori/Afferented-Muscle-Development,
 * muscleModel_Tsianos.m @ 2be89809), with the capped recruited fraction; see docs/muscle_model.md,
 * "Recruitment". */
#include <array>
#include <string>
#include <vector>

namespace vo2sim {

/** Coefficients and relations of the Tsianos 2012 lumped recruitment model.
 *
 * Notation: U is the excitation (0..1), U_eff the effective excitation state, Ur the excitation
 * at which all motor units are recruited, Fs the slow PCSA fraction, U1 the slow recruitment
 * threshold and U2 = Ur Fs the fast one.
 *
 * - Effective excitation: dU_eff/dt = (U - U_eff)/T_U with
 *   T_U = T_rise(U2) (1000 T_rise)^-(U - U_eff) when rising, T_fall(U2) when falling (s).
 * - Recruited PCSA fraction (the exact recruited cross-section of natural recruitment, capped):
 *   R_S,raw = Fs clip((U_eff - U1)/(U2 - U1), 0, 1), R_F,raw = Ff clip((U_eff - U2)/(Ur - U2), 0, 1).
 * - Frequency-distribution weights W_S(U_eff), W_F(U_eff) correct for the lumped unit firing at
 *   the first-recruited unit's (highest) rate; R_i = W_i R_i,raw weights force and energy.
 *
 * Coefficients are loaded from models/recruitment/tsianos2012_lumped.json. */
class Tsianos2012LumpedRecruitment {
public:
    /// The built-in coefficients, compiled in from models/recruitment/tsianos2012_lumped.json.
    static const Tsianos2012LumpedRecruitment& getDefault();
    static Tsianos2012LumpedRecruitment load(const std::string& path);
    static Tsianos2012LumpedRecruitment parse(const std::string& jsonText, const std::string& origin);

    /// Slow recruitment threshold U1 used by the lumped model.
    double getSlowThreshold() const { return m_U1; }
    /// Minimum threshold of a discrete motor unit (Virtual Muscle: 0.001).
    double getDiscreteMinThreshold() const { return m_discreteMinThreshold; }
    /// The range of U2 = Ur x slow fraction over which the weighting polynomials hold.
    const std::array<double, 2>& getValidFastThresholdRange() const { return m_U2Range; }

    /// Time constant T_U (s) of the effective excitation for the current error U - U_eff.
    double calcExcitationTimeConstant(double U, double Ueff, double U2) const;

    /** U_eff(t0 + dt) while the excitation U stays constant, in closed form: the exact solution
     * of dU_eff/dt = (U - U_eff)/T_U from U_eff(t0).
     *
     * Rising (U >= U_eff), with E = U - U_eff and a = ln(b T_rise) (b: the base factor, 1000/s),
     * T_U = T_rise e^(-a E), so d(aE)/dt = -(aE) e^(aE) / T_rise, which separates into
     *     E1(a E(t0 + dt)) = E1(a E(t0)) + dt / T_rise,
     * E1 the exponential integral; aE is recovered by inverting E1. Falling (U < U_eff),
     *     U_eff(t0 + dt) = U + (U_eff(t0) - U) exp(-dt / T_fall).
     * U_eff approaches U without crossing it, so the branch holds for the whole interval. A
     * piecewise-constant excitation (the study's pulses) thus needs no U_eff state: the
     * knee task imposes it (docs/knee_task.md). Checked against a 1e-12 solution of the ODE
     * over the whole amplitude range, rising and falling (tests/cpp/test_effective_excitation.cpp). */
    class ConstantExcitationResponse {
    public:
        /// U_eff (0..1) after dt >= 0 s.
        double calcValue(double dt) const;
        double getExcitation() const { return m_U; }
        bool isRising() const { return m_rising; }
    private:
        friend class Tsianos2012LumpedRecruitment;
        double m_U = 0, m_Ueff0 = 0;
        bool m_rising = false;
        double m_a = 1, m_E1at0 = 0, m_inverseTrise = 0, m_inverseTfall = 0;
    };
    /// True if the rising time constant falls with the error (b T_rise(U2) > 1), as the closed
    /// form needs; false only for coefficient files far from the published ones.
    bool hasClosedFormResponse(double U2) const;
    /// The response from U_eff = Ueff0 to a constant excitation U, for fast threshold U2;
    /// requires hasClosedFormResponse(U2) (throws InvalidParameter otherwise).
    ConstantExcitationResponse calcConstantExcitationResponse(double U, double Ueff0, double U2) const;
    /// Frequency-distribution weight of the slow lumped unit.
    double calcSlowWeight(double Ueff, double U2) const;
    /// Frequency-distribution weight of the fast lumped unit.
    double calcFastWeight(double Ueff, double U2, double Ur) const;

private:
    double m_discreteMinThreshold = 0;
    double m_U1 = 0;
    std::array<double, 2> m_U2Range{{0, 0}};
    std::vector<double> m_Trise, m_Tfall, m_WsRecruit, m_WsA, m_WfB, m_WfC, m_WfTau;
    double m_TriseBase = 0, m_WsTau = 0, m_WfOffset = 0, m_WfSaturation = 0;
};

}  // namespace vo2sim
