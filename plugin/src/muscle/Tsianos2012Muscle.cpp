#include "vo2sim/Tsianos2012Muscle.h"

#include "core/OptionNames.h"
#include "vo2sim/InvalidParameter.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace vo2sim {

namespace {
const char* kTypeNames[2] = {"slow", "fast"};
double clip01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }
}  // namespace

namespace {
const detail::OptionName<Tsianos2012Muscle::Recruitment> kRecruitments[] = {
    {Tsianos2012Muscle::Recruitment::Lumped, "lumped"}, {Tsianos2012Muscle::Recruitment::NaturalDiscrete, "natural_discrete"}};
}  // namespace

Tsianos2012Muscle::Recruitment parseRecruitment(const std::string& name) {
    return detail::parseOptionName(kRecruitments, name, "Tsianos2012Muscle", "recruitment");
}
std::vector<std::string> getRecruitmentNames() { return detail::listOptionNames(kRecruitments); }
std::string getOptionName(Tsianos2012Muscle::Recruitment value) { return detail::getOptionName(kRecruitments, value); }

Tsianos2012Muscle::Tsianos2012Muscle(const MuscleParameters& parameters)
    : Tsianos2012Muscle(parameters, Options()) {}

Tsianos2012Muscle::Tsianos2012Muscle(const MuscleParameters& parameters, const Options& options,
                                     const FiberTypeDatabase& fiberTypes,
                                     const Tsianos2012Energetics& energetics,
                                     const Tsianos2012LumpedRecruitment& lumped)
    : m_params(parameters), m_options(options), m_db(fiberTypes), m_energetics(energetics),
      m_lumped(lumped) {
    m_db.validate();
    m_energetics.validate();
    const MuscleTissue& tissue = m_db.getTissue();
    m_params.validate(tissue);

    const std::string where = "muscle '" + (m_params.name.empty() ? "unnamed" : m_params.name) + "'";
    const bool lumpedMode = options.recruitment == Recruitment::Lumped;
    if (!lumpedMode && !(options.unitsPerFiberType >= 1 && options.unitsPerFiberType <= 100000))
        throw InvalidParameter(where, "units_per_fiber_type", double(options.unitsPerFiberType),
                               "must be in [1, 100000]");
    if (!(options.minFascicleLength > 0 && options.minFascicleLength < 1))
        throw InvalidParameter(where, "min_fascicle_length", options.minFascicleLength,
                               "must be in (0, 1)");
    if (!(options.maxLengthFactor > 0 && options.maxLengthFactor <= 1))
        throw InvalidParameter(where, "max_length_factor", options.maxLengthFactor,
                               "must be in (0, 1]");

    m_F0 = m_params.maxIsometricForce;
    m_L0 = m_params.optimalFiberLength;
    m_L0T = m_params.calcTendonLengthAtF0();
    m_mass = m_params.calcMass(tissue);
    m_massEff = m_params.effectiveMassFraction * m_mass;
    m_Lmax = m_params.calcMaxFascicleLength(tissue);
    m_Lvalid[0] = options.minFascicleLength;
    m_Lvalid[1] = options.maxLengthFactor * std::min(type(0).calcActivationLengthLimit(),
                                                     type(1).calcActivationLengthLimit());
    if (!(m_Lvalid[1] > 1.0))
        throw InvalidParameter(where, "max_length_factor", options.maxLengthFactor,
                               "leaves no valid length above L0 (limit " +
                                   std::to_string(m_Lvalid[1]) + ")");
    m_Fpcsa[0] = m_params.slowFraction;
    m_Fpcsa[1] = 1.0 - m_params.slowFraction;
    m_Ur = m_params.fullRecruitmentExcitation;
    m_U1 = m_lumped.getSlowThreshold();
    m_U2 = m_Ur * m_Fpcsa[0];
    if (lumpedMode) {
        // The lumped weighting polynomials were fitted to mixed pools over this range of the fast
        // threshold U2 = Ur x slow_fraction; outside it they diverge (C(U2) crosses zero at 0.69).
        const double lo = m_lumped.getValidFastThresholdRange()[0];
        const double hi = m_lumped.getValidFastThresholdRange()[1];
        if (!(m_U2 >= lo - 1e-12 && m_U2 <= hi + 1e-12 && m_U2 > m_U1)) {
            std::ostringstream req;
            req << "the lumped recruitment model is valid for Ur x slow_fraction in [" << lo << ", "
                << hi << "] (here " << m_U2 << "); use recruitment natural_discrete";
            throw InvalidParameter(where, "slow_fraction", m_params.slowFraction, req.str());
        }
    }

    using VN = Tsianos2012Energetics::VelocityNormalization;
    VN vn = options.energetics.velocityNormalization;
    if (vn == VN::FromCoefficientSet) vn = m_energetics.getDeclaredVelocityNormalization();
    if (vn != m_energetics.getDeclaredVelocityNormalization() && m_energetics.isVelocityNormalizationFixed())
        throw InvalidParameter(where, "velocity_normalization", vn == VN::V05 ? "V05" : vn == VN::Vmax ? "Vmax" : "L0_per_s",
                               "the energetics set " + m_energetics.getName() +
                                   " holds only in its declared unit (its shortening heat and work are "
                                   "per L0/s); use from_coefficients");
    for (int i = 0; i < 2; ++i) {
        m_velocityRef[i] = vn == VN::V05    ? std::fabs(type(i).V05)
                           : vn == VN::Vmax ? std::fabs(type(i).Vmax)
                                            : 1.0;
        m_eActTet[i] = m_energetics.calcTetanicActivationRate(i);
        m_crossBridge[i] = m_energetics.getCrossBridgeCurve(i, options.energetics.lengthening);
    }

    // State layout.
    auto add = [&](const std::string& n, double scale) {
        m_stateNames.push_back(n);
        m_stateScales.push_back(scale);
        return int(m_stateNames.size()) - 1;
    };
    // Scale of x: the fascicle displacement that changes the tendon force by about F0 near F0
    // (L0T/cT), so that absolute tolerances bound the force error, not just the length. Scale
    // of v: one optimal length per second (a tenth of the slow fibres' Vmax), so they bound the
    // error of force-velocity and energetics. (A scale of L0T/cT per second, 0.6 mm/s for VL,
    // made CVODE resolve the fascicle mass's fast oscillation in passive muscles.)
    const double xScale = std::min(m_L0, m_L0T / tissue.cT);
    add("fascicle_length_m", xScale);
    add("fascicle_velocity_m_per_s", m_L0);
    if (lumpedMode) m_iUeff = add("effective_excitation", 1.0);
    for (int i = 0; i < 2; ++i)
        if (type(i).hasYield()) m_iY[i] = add(std::string("yield_") + kTypeNames[i], 1.0);
    const double minThreshold = m_lumped.getDiscreteMinThreshold();
    for (int i = 0; i < 2; ++i) {
        const int n = lumpedMode ? 1 : options.unitsPerFiberType;
        if (!lumpedMode && m_Fpcsa[i] == 0) continue;
        for (int j = 0; j < n; ++j) {
            Unit u;
            u.type = i;
            if (lumpedMode) {
                u.weight = 0;
                u.threshold = i == 0 ? m_U1 : m_U2;
            } else {
                u.weight = m_Fpcsa[i] / n;
                // Cumulative PCSA up to and including this unit, from the index (a running sum
                // drifts past 1 and would leave the last unit unrecruitable when Ur = 1).
                const double cumulative = (i == 0 ? 0.0 : m_Fpcsa[0]) + m_Fpcsa[i] * (j + 1) / n;
                u.threshold = std::max(std::min(m_Ur * cumulative, m_Ur), minThreshold);
            }
            const std::string tag = lumpedMode ? std::string(kTypeNames[i])
                                               : std::string(kTypeNames[i]) + std::to_string(j);
            u.offset = add("f_int_" + tag, 1.0);
            add("f_eff_" + tag, 1.0);
            if (type(i).hasSag()) add("sag_" + tag, 1.0);
            m_units.push_back(u);
        }
    }
    for (const Unit& u : m_units) m_thresholds.push_back(u.threshold);
    std::sort(m_thresholds.begin(), m_thresholds.end());
    m_thresholds.erase(std::unique(m_thresholds.begin(), m_thresholds.end()), m_thresholds.end());
    if (options.energetics.recovery == Tsianos2012Energetics::Recovery::FirstOrderLag)
        for (int i = 0; i < 2; ++i)
            m_iErec[i] = add(std::string("recovery_rate_") + kTypeNames[i] + "_W",
                             std::max(1.0, 100.0 * m_mass));
}

std::vector<int> Tsianos2012Muscle::getGlobalStateIndices() const {
    std::vector<int> g = {0, 1};
    if (m_iUeff >= 0) g.push_back(m_iUeff);
    for (int i = 0; i < 2; ++i)
        if (m_iY[i] >= 0) g.push_back(m_iY[i]);
    return g;
}

std::vector<std::pair<int, int>> Tsianos2012Muscle::getUnitStateBlocks() const {
    std::vector<std::pair<int, int>> b;
    for (const Unit& u : m_units) b.emplace_back(u.offset, type(u.type).hasSag() ? 3 : 2);
    return b;
}

std::vector<std::vector<int>> Tsianos2012Muscle::getStateDependents() const {
    const int n = getNumStates();
    std::vector<std::vector<bool>> depends(n, std::vector<bool>(n, false));  // [derivative][state]
    auto on = [&](int row, int state) {
        if (row >= 0 && state >= 0) depends[row][state] = true;
    };
    on(0, 1);  // dx/dt = v
    // dv/dt: tendon (x), parallel elements (x, v), force-length-velocity (x, v), and every
    // unit's activation through its drive Y S f_eff and the lumped weights R(U_eff).
    on(1, 0);
    on(1, 1);
    on(1, m_iUeff);
    on(m_iUeff, m_iUeff);
    for (int i = 0; i < 2; ++i) {
        on(1, m_iY[i]);
        on(m_iY[i], 1);  // the yield target of V
        on(m_iY[i], m_iY[i]);
    }
    for (const Unit& u : m_units) {
        const bool sag = type(u.type).hasSag();
        const int fint = u.offset, feff = u.offset + 1, S = sag ? u.offset + 2 : -1;
        on(1, feff);
        on(1, S);
        // f_int, f_eff: their time constant, rising Tf1 L^2 + Tf2 f_env, falling (Tf3 + Tf4 Af)/L
        // with Af from the drive Y S f_eff and nf(L).
        for (int row : {fint, feff})
            for (int state : {0, fint, feff, m_iY[u.type], S}) on(row, state);
        on(S, S);
        on(S, feff);  // the sag target's step at the threshold
    }
    // Lagged recovery: its target is the type's initial rate, from everything the activation
    // and cross-bridge rates read.
    for (int i = 0; i < 2; ++i) {
        if (m_iErec[i] < 0) continue;
        for (int state : {0, 1, m_iUeff, m_iY[i], m_iErec[i]}) on(m_iErec[i], state);
        for (const Unit& u : m_units)
            if (u.type == i)
                for (int k = u.offset + 1; k < u.offset + (type(i).hasSag() ? 3 : 2); ++k) on(m_iErec[i], k);
    }
    std::vector<std::vector<int>> dependents(n);
    for (int state = 0; state < n; ++state)
        for (int row = 0; row < n; ++row)
            if (depends[row][state]) dependents[state].push_back(row);
    return dependents;
}

bool Tsianos2012Muscle::calcUnitActiveForces(const Inputs& in, const double* y, double* c) const {
    const double L = y[0] / m_L0, V = y[1] / m_L0;
    LumpedWeights lw;
    if (m_iUeff >= 0) lw = calcLumpedWeights(std::isnan(in.effectiveExcitation) ? y[m_iUeff] : in.effectiveExcitation);
    const double* R = lw.R;
    double Y[2] = {1, 1}, gain[2], nf[2];
    const double PE2 = m_db.getTissue().calcCompressionForce(L);
    for (int i = 0; i < 2; ++i) {
        if (m_iY[i] >= 0) Y[i] = y[m_iY[i]];
        gain[i] = type(i).calcForceLength(L) * type(i).calcForceVelocity(V, L) + PE2;
        nf[i] = type(i).calcActivationExponent(L);
    }
    double active = 0;
    for (std::size_t j = 0; j < m_units.size(); ++j) {
        const Unit& u = m_units[j];
        const FiberType& ft = type(u.type);
        const double S = ft.hasSag() ? y[u.offset + 2] : 1.0;
        const double Af = ft.calcActivationFromDrive(Y[u.type] * S * y[u.offset + 1], nf[u.type]);
        c[j] = (m_iUeff >= 0 ? R[u.type] : u.weight) * Af * gain[u.type];
        active += c[j];
    }
    return m_db.getTissue().calcParallelElasticForce(L, V, m_Lmax) + active > 0;
}

double Tsianos2012Muscle::calcFiringEnvelope(int unit, double U) const {
    const Unit& u = m_units.at(std::size_t(unit));
    return calcEnvelope(type(u.type), U, u.threshold);
}

double Tsianos2012Muscle::calcEnvelope(const FiberType& ft, double U, double threshold) const {
    if (U < threshold) return 0.0;
    if (threshold >= 1.0) return ft.fmax;
    return ft.fmin + (ft.fmax - ft.fmin) * (U - threshold) / (1.0 - threshold);
}

Tsianos2012Muscle::LumpedWeights Tsianos2012Muscle::calcLumpedWeights(double Ueff) const {
    LumpedWeights w;
    const double U = clip01(Ueff);
    w.raw[0] = m_Fpcsa[0] > 0 ? m_Fpcsa[0] * clip01((U - m_U1) / (m_U2 - m_U1)) : 0.0;
    w.raw[1] = m_Fpcsa[1] > 0 ? m_Fpcsa[1] * clip01((U - m_U2) / (m_Ur - m_U2)) : 0.0;
    w.R[0] = w.raw[0] > 0 ? w.raw[0] * m_lumped.calcSlowWeight(U, m_U2) : 0.0;
    w.R[1] = w.raw[1] > 0 ? w.raw[1] * m_lumped.calcFastWeight(U, m_U2, m_Ur) : 0.0;
    return w;
}

std::string Tsianos2012Muscle::describeInvalidState(const double* y) const {
    for (int k = 0; k < getNumStates(); ++k)
        if (!std::isfinite(y[k])) return "state " + m_stateNames[k] + " is not finite";
    const double L = y[0] / m_L0;
    if (!(L >= m_Lvalid[0] && L <= m_Lvalid[1])) {
        std::ostringstream s;
        s << "fascicle length " << L << " L0 is outside the model's valid range [" << m_Lvalid[0]
          << ", " << m_Lvalid[1] << "]";
        return s.str();
    }
    return "";
}

void Tsianos2012Muscle::validateInputs(const Inputs& in, const std::string& where) const {
    if (!(in.excitation >= 0 && in.excitation <= 1))
        throw InvalidParameter(where, "excitation", in.excitation, "must be in [0, 1]");
    if (!(std::isfinite(in.musculotendonLength) && in.musculotendonLength > 0))
        throw InvalidParameter(where, "musculotendon_length_m", in.musculotendonLength,
                               "must be finite and > 0");
}

int Tsianos2012Muscle::calcDerivatives(const Inputs& in, const double* y, double* ydot,
                                       Outputs* out) const {
    // Lagged recovery integrates the energy rates, so they are computed without the caller's
    // Outputs too: into a local one made here, since one made below was cleared (200 bytes) on
    // every evaluation, also where the caller's is given.
    if (!out && m_iErec[0] >= 0) {
        Outputs local;
        return calcDerivatives(in, y, ydot, &local);
    }
    const MuscleTissue& tissue = m_db.getTissue();
    const double x = y[0], v = y[1];
    const double L = x / m_L0, V = v / m_L0;
    if (!(L >= m_Lvalid[0] && L <= m_Lvalid[1]) || !std::isfinite(V)) return 1;
    const double U = in.excitation;
    const bool lumpedMode = m_iUeff >= 0;
    const Tsianos2012Energetics::Options& eo = m_options.energetics;

    LumpedWeights lw;
    double Ueff = U;
    if (lumpedMode) {
        if (std::isnan(in.effectiveExcitation)) {
            Ueff = y[m_iUeff];
            if (!std::isfinite(Ueff)) return 1;
            ydot[m_iUeff] = (U - Ueff) / m_lumped.calcExcitationTimeConstant(U, Ueff, m_U2);
        } else {
            Ueff = in.effectiveExcitation;  // imposed: the state entry holds still
            ydot[m_iUeff] = 0.0;
        }
        lw = in.lumpedWeights && !std::isnan(in.effectiveExcitation) ? *in.lumpedWeights : calcLumpedWeights(Ueff);
    }
    const double* R = lw.R;
    const double* Rraw = lw.raw;

    double Y[2] = {1, 1}, FL[2], FV[2], nf[2];
    for (int i = 0; i < 2; ++i) {
        const FiberType& ft = type(i);
        if (m_iY[i] >= 0) {
            Y[i] = y[m_iY[i]];
            if (!std::isfinite(Y[i])) return 1;
            ydot[m_iY[i]] = (ft.calcYieldTarget(V) - Y[i]) / ft.TY;
        }
        nf[i] = ft.calcActivationExponent(L);
    }
    const double PE2 = tissue.calcCompressionForce(L);

    // Sums over units of weight x Af (force, cross-bridge energy) and weight x the activation
    // measure that scales activation energy; recruited PCSA per type.
    double sumAf[2] = {0, 0}, sumAfE[2] = {0, 0}, recruited[2] = {0, 0};
    const bool needEnergy = out != nullptr;
    for (std::size_t k = 0; k < m_units.size(); ++k) {
        const Unit& u = m_units[k];
        const FiberType& ft = type(u.type);
        const int t = u.type;
        const double fint = y[u.offset], feff = y[u.offset + 1];
        const double S = ft.hasSag() ? y[u.offset + 2] : 1.0;
        if (!std::isfinite(fint + feff + S)) return 1;
        const double fenv = calcEnvelope(ft, U, u.threshold);
        const double drive = Y[t] * S * feff;
        const double Af = ft.calcActivationFromDrive(drive, nf[t]);
        const bool rising = in.riseFall ? in.riseFall[k] > 0 : fint >= feff;
        const double Tf = ft.calcRiseFallTime(rising, L, fenv, Af);
        ydot[u.offset] = (fenv - fint) / Tf;
        ydot[u.offset + 1] = (fint - feff) / Tf;
        if (ft.hasSag()) ydot[u.offset + 2] = (ft.calcSagTarget(feff) - S) / ft.TS;

        const double w = lumpedMode ? R[t] : u.weight;
        sumAf[t] += w * Af;
        if (!lumpedMode && U >= u.threshold) recruited[t] += u.weight;
        if (needEnergy && w != 0) {
            double AfE = Af;
            using AS = Tsianos2012Energetics::ActivationScaling;
            if (eo.activationScaling == AS::AfAtOptimalLength)
                AfE = ft.calcActivationFromDrive(drive, ft.nf0);  // nf(L = 1) = nf0
            else if (eo.activationScaling == AS::FiringRate)
                AfE = feff > 0 ? feff / ft.fmax : 0.0;
            sumAfE[t] += w * AfE;
        }
    }

    // The force-length and force-velocity factors of a type without active units multiply 0:
    // not computed (a quarter of the muscle's arithmetic while a pulse is off).
    double active = 0;
    for (int i = 0; i < 2; ++i) {
        FL[i] = FV[i] = 0.0;
        if (sumAf[i] == 0) continue;
        FL[i] = type(i).calcForceLength(L);
        FV[i] = type(i).calcForceVelocity(V, L);
        active += sumAf[i] * (FL[i] * FV[i] + PE2);
    }
    const double PE1 = tissue.calcParallelElasticForce(L, V, m_Lmax);
    // The contractile element cannot push (VM clips F_CE at 0). The active element always
    // develops `active`; while the sum is clipped, the passive (viscous) part takes up exactly
    // -active. So the active power -active v stays continuous through the clip.
    const double Fce = std::max(0.0, PE1 + active);
    const double LSE = (in.musculotendonLength - x) / m_L0T;
    const double Fse = tissue.calcTendonForce(LSE);
    ydot[0] = v;
    ydot[1] = m_F0 * (Fse - Fce) / m_massEff;

    if (!needEnergy) return 0;
    Outputs& o = *out;
    o.activationRate = o.crossBridgeRate = o.recoveryRate = 0;
    for (int i = 0; i < 2; ++i) {
        FiberTypeOutputs& f = o.fiberTypes[i];
        const double vArg = V / m_velocityRef[i];
        f.activationRate = m_mass * sumAfE[i] * m_eActTet[i];
        f.crossBridgeRate = sumAf[i] == 0 ? 0.0
                                          : m_mass * sumAf[i] * FL[i] * m_crossBridge[i].calcRate(vArg);
        const double target = m_energetics.getCoefficients(i).recoveryRatio * f.initialRate();
        if (m_iErec[i] >= 0) {
            f.recoveryRate = y[m_iErec[i]];
            if (!std::isfinite(f.recoveryRate)) return 1;
            ydot[m_iErec[i]] = (target - f.recoveryRate) /
                               m_energetics.getCoefficients(i).recoveryTimeConstant_s;
        } else {
            f.recoveryRate = target;
        }
        f.activation = m_Fpcsa[i] > 0 ? sumAf[i] / m_Fpcsa[i] : 0.0;
        f.recruitedFraction =
            m_Fpcsa[i] > 0 ? (lumpedMode ? Rraw[i] : recruited[i]) / m_Fpcsa[i] : 0.0;
        o.activationRate += f.activationRate;
        o.crossBridgeRate += f.crossBridgeRate;
        o.recoveryRate += f.recoveryRate;
    }
    o.fascicleLength = L;
    o.fascicleVelocity = V;
    o.tendonLength = LSE;
    o.effectiveExcitation = Ueff;
    o.tendonForce = m_F0 * Fse;
    o.fiberForce = m_F0 * Fce;
    o.activeForce = m_F0 * active;
    o.parallelElasticForce = o.fiberForce - o.activeForce;
    o.basalRate = eo.includeBasal ? m_energetics.getBasalRate() * m_mass : 0.0;
    o.metabolicRate = o.activationRate + o.crossBridgeRate + o.recoveryRate + o.basalRate;
    o.mechanicalPower = -o.activeForce * v;
    o.heatRate = o.metabolicRate - o.mechanicalPower;
    return 0;
}

Tsianos2012Muscle::Outputs Tsianos2012Muscle::calcOutputs(const Inputs& in, const double* y) const {
    std::vector<double> ydot(m_stateNames.size());
    Outputs out;
    if (calcDerivatives(in, y, ydot.data(), &out) != 0)
        throw InvalidParameter("muscle '" + m_params.name + "'", "state", describeInvalidState(y),
                               "outputs need a valid state");
    return out;
}

double Tsianos2012Muscle::calcPassiveEquilibriumFascicleLength(double musculotendonLength) const {
    const MuscleTissue& tissue = m_db.getTissue();
    auto g = [&](double L) {
        return tissue.calcTendonForce((musculotendonLength - m_L0 * L) / m_L0T) -
               tissue.calcParallelElasticForceElastic(L, m_Lmax);
    };
    double lo = m_Lvalid[0], hi = m_Lvalid[1];
    const std::string where = "muscle '" + m_params.name + "' passive equilibrium";
    if (!(std::isfinite(musculotendonLength) && musculotendonLength > 0))
        throw InvalidParameter(where, "musculotendon_length_m", musculotendonLength,
                               "must be finite and > 0");
    // g decreases with L: the tendon unloads and PE1 loads as the fascicle lengthens.
    if (g(lo) < 0)
        throw InvalidParameter(where, "musculotendon_length_m", musculotendonLength,
                               "too short: the passive fascicle would be shorter than the valid "
                               "minimum " + std::to_string(lo) + " L0");
    if (g(hi) > 0)
        throw InvalidParameter(where, "musculotendon_length_m", musculotendonLength,
                               "too long: the passive fascicle would be longer than the valid "
                               "maximum " + std::to_string(hi) + " L0");
    for (int k = 0; k < 200 && hi - lo > 1e-15; ++k) {
        const double mid = 0.5 * (lo + hi);
        (g(mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

void Tsianos2012Muscle::calcRestingState(double musculotendonLength, double* y) const {
    std::fill(y, y + getNumStates(), 0.0);
    y[0] = m_L0 * calcPassiveEquilibriumFascicleLength(musculotendonLength);
    for (int i = 0; i < 2; ++i)
        if (m_iY[i] >= 0) y[m_iY[i]] = 1.0;
    for (const Unit& u : m_units)
        if (type(u.type).hasSag()) y[u.offset + 2] = type(u.type).aS1;
}

void Tsianos2012Muscle::calcSteadyIsometricState(double U, double L, double* y) const {
    validateInputs({U, 1.0}, "muscle '" + m_params.name + "' steady isometric state");
    if (!(L >= m_Lvalid[0] && L <= m_Lvalid[1]))
        throw InvalidParameter("muscle '" + m_params.name + "' steady isometric state",
                               "fascicle_length_norm", L,
                               "outside the valid range [" + std::to_string(m_Lvalid[0]) + ", " +
                                   std::to_string(m_Lvalid[1]) + "]");
    std::fill(y, y + getNumStates(), 0.0);
    y[0] = L * m_L0;
    if (m_iUeff >= 0) y[m_iUeff] = U;
    for (int i = 0; i < 2; ++i)
        if (m_iY[i] >= 0) y[m_iY[i]] = 1.0;  // yield target at V = 0
    for (const Unit& u : m_units) {
        const FiberType& ft = type(u.type);
        const double fenv = calcEnvelope(ft, U, u.threshold);
        y[u.offset] = y[u.offset + 1] = fenv;
        if (ft.hasSag()) y[u.offset + 2] = ft.calcSagTarget(fenv);
    }
    if (m_iErec[0] >= 0) {
        const Outputs o = calcOutputs({U, y[0] + m_L0T}, y);
        for (int i = 0; i < 2; ++i)
            y[m_iErec[i]] =
                m_energetics.getCoefficients(i).recoveryRatio * o.fiberTypes[i].initialRate();
    }
}

double Tsianos2012Muscle::calcActiveState(const Outputs& o) const {
    return m_Fpcsa[0] * o.fiberTypes[0].activation + m_Fpcsa[1] * o.fiberTypes[1].activation;
}

double Tsianos2012Muscle::calcForceLengthFactor(double L) const {
    return m_Fpcsa[0] * type(0).calcForceLength(L) + m_Fpcsa[1] * type(1).calcForceLength(L);
}

double Tsianos2012Muscle::calcSteadyIsometricForce(double U, double L) const {
    std::vector<double> y(getNumStates());
    calcSteadyIsometricState(U, L, y.data());
    return calcOutputs({U, y[0] + m_L0T}, y.data()).fiberForce / m_F0;
}

double Tsianos2012Muscle::calcIsometricMusculotendonLength(double U, double L) const {
    const double F = calcSteadyIsometricForce(U, L);
    if (!(F > 0))
        throw InvalidParameter("muscle '" + m_params.name + "' isometric length", "fascicle_length_norm", L,
                               "the steady fiber force at excitation " + std::to_string(U) +
                                   " is 0 there (thick-filament compression cancels the active "
                                   "force), so no tendon length holds the fascicle at this length");
    return L * m_L0 + m_L0T * m_db.getTissue().calcTendonLength(F);
}

}  // namespace vo2sim
