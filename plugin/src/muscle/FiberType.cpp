#include "vo2sim/FiberType.h"

#include "vo2sim/InvalidParameter.h"

#include <cmath>
#include <limits>

namespace vo2sim {

double FiberType::calcForceLength(double L) const {
    return std::exp(-std::pow(std::fabs((std::pow(L, FL_beta) - 1.0) / FL_omega), FL_rho));
}

double FiberType::calcForceVelocity(double V, double L) const {
    if (V <= 0) {
        const double den = Vmax + (cV0 + cV1 * L) * V;
        // Vmax < 0, so a valid denominator is negative. For fast fibers below L = 0.51 the
        // relation has a pole inside the shortening range: shortening force is bounded by the
        // isometric one (FV <= 1), and past the pole the fiber cannot hold force.
        if (!(den < 0)) return 0.0;
        const double fv = (Vmax - V) / den;
        return fv > 1 ? 1.0 : (fv > 0 ? fv : 0.0);
    }
    return (bV - (aV0 + aV1 * L + aV2 * L * L) * V) / (bV + V);
}

double FiberType::calcActivationExponent(double L) const { return nf0 + nf1 * (1.0 / L - 1.0); }

double FiberType::calcActivation(double feff, double L, double Y, double S) const {
    return calcActivationFromDrive(Y * S * feff, calcActivationExponent(L));
}

double FiberType::calcActivationFromDrive(double drive, double nf) const {
    return drive > 0 ? 1.0 - std::exp(-std::pow(drive / (af * nf), nf)) : 0.0;
}

double FiberType::calcRiseFallTime(bool rising, double L, double fenv, double Af) const {
    return rising ? Tf1 * L * L + Tf2 * fenv : (Tf3 + Tf4 * Af) / L;
}

double FiberType::calcYieldTarget(double V) const {
    return 1.0 - cY * (1.0 - std::exp(-std::fabs(V) / VY));
}

double FiberType::calcActivationLengthLimit() const {
    return nf1 > nf0 ? nf1 / (nf1 - nf0) : std::numeric_limits<double>::infinity();
}

void FiberType::validate(const std::string& where) const {
    const std::string w = where + " fiber type '" + name + "'";
    auto positive = [&](const char* n, double v) {
        if (!(std::isfinite(v) && v > 0)) throw InvalidParameter(w, n, v, "must be finite and > 0");
    };
    auto finite = [&](const char* n, double v) {
        if (!std::isfinite(v)) throw InvalidParameter(w, n, v, "must be finite");
    };
    positive("f05_pps", f05_pps);
    positive("fmin_f05", fmin);
    positive("fmax_f05", fmax);
    if (!(fmax >= fmin)) throw InvalidParameter(w, "fmax_f05", fmax, "must be >= fmin_f05");
    positive("FL_omega", FL_omega);
    positive("FL_beta", FL_beta);
    positive("FL_rho", FL_rho);
    if (!(std::isfinite(Vmax) && Vmax < 0))
        throw InvalidParameter(w, "Vmax_L0_per_s", Vmax, "must be finite and < 0 (shortening)");
    finite("cV0", cV0);
    finite("cV1", cV1);
    finite("aV0", aV0);
    finite("aV1", aV1);
    finite("aV2", aV2);
    positive("bV_L0_per_s", bV);
    if (!(std::isfinite(V05) && V05 < 0 && V05 > Vmax))
        throw InvalidParameter(w, "V05_L0_per_s", V05, "must lie between Vmax and 0");
    positive("af", af);
    positive("nf0", nf0);
    finite("nf1", nf1);
    if (!(Tf1 >= 0 && std::isfinite(Tf1))) throw InvalidParameter(w, "Tf1_ms", Tf1 * 1e3, "must be >= 0");
    if (!(Tf2 >= 0 && std::isfinite(Tf2))) throw InvalidParameter(w, "Tf2_ms", Tf2 * 1e3, "must be >= 0");
    positive("Tf3_ms", Tf3 * 1e3);
    if (!(Tf4 >= 0 && std::isfinite(Tf4))) throw InvalidParameter(w, "Tf4_ms", Tf4 * 1e3, "must be >= 0");
    if (!(Tf1 > 0 || Tf2 > 0))
        throw InvalidParameter(w, "Tf1_ms", Tf1 * 1e3, "Tf1 and Tf2 cannot both be 0");
    positive("aS1", aS1);
    positive("aS2", aS2);
    if (hasSag()) {
        positive("TS_ms", TS * 1e3);
        positive("sag_threshold_f05", sagThreshold);
    }
    if (!(cY >= 0 && cY < 1)) throw InvalidParameter(w, "cY", cY, "must be in [0, 1)");
    if (hasYield()) {
        positive("VY_L0_per_s", VY);
        positive("TY_ms", TY * 1e3);
    }
}

}  // namespace vo2sim
