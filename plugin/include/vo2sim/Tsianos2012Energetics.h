#pragma once
/** @file
 * The energetics of Tsianos, Rustin & Loeb (2012): metabolic energy rate of each fiber type split
 * into activation (ion pumping), cross-bridge cycling (actomyosin ATPase) and ATP/PCr recovery.
 * Equations as reconstructed from the only public implementation (HBPNeurorobotics/mouse_locomotion,
 * fiber.py @ 1acff0a; docs/muscle_model.md, "Energetics"); coefficients from a data file. */
#include <array>
#include <string>
#include <vector>

namespace vo2sim {

/** A coefficient set of the Tsianos 2012 energetics structure, and the per-fiber-type rate
 * relations. Rates are specific: W per kg of the fiber type's muscle mass (= mW/g).
 *
 * For each fiber type i (0 slow, 1 fast), with the velocity argument v = V / V_ref:
 * - tetanic initial rate at full activation and L = L0 (shortening, v <= 0):
 *   e_init,tet(v) = (e1 v^2 + e2 v + e3)/(e4 - v)                       [W/kg]
 * - activation part: e_a,tet = a e_init,tet(0), a constant share of the isometric rate;
 * - cross-bridge part: e_xb,tet(v) = e_init,tet(v) - e_a,tet for v <= 0; for lengthening
 *   (v > 0) the C1 linear continuation e_xb,tet(0) + v e'_init,tet(0), where
 *   e'_init,tet(0) = (e2 e4 + e3)/e4^2, which falls to 0 at a small lengthening speed. It is
 *   clamped at 0 (LengtheningModel::LinearClamped) or held above a fraction of the isometric
 *   cross-bridge rate (LengtheningModel::LinearWithFloor); each set declares its model.
 *   Never negative.
 * - recovery: E_rec = r E_init, instantaneous or through a first-order lag of time constant
 *   tau_rec (Recovery option); r is 1.5 for oxidative slow and 1.0 for glycolytic fast fibers
 *   in the transcribed set.
 *
 * The muscle (Tsianos2012Muscle) scales these with mass x recruited weight x activation (and FL
 * for the cross-bridge term). The velocity unit V_ref is part of the coefficient set
 * ("velocity_normalization": L0/s, |V0.5| or |Vmax| of the fiber type) and can be overridden. */
class Tsianos2012Energetics {
public:
    /// How the velocity argument of e_init,tet is normalized.
    enum class VelocityNormalization {
        FromCoefficientSet,  ///< use the unit the coefficient file declares (default)
        L0PerSecond,         ///< v = V in L0/s
        V05,                 ///< v = V / |V0.5| of the fiber type
        Vmax                 ///< v = V / |Vmax| of the fiber type
    };
    /// What the activation energy scales with (docs/muscle_model.md, "Energetics").
    enum class ActivationScaling {
        AfAtOptimalLength,  ///< Af evaluated at the current f_eff, Y, S but L = 1 (default):
                            ///< ion pumping depends on activation, not on filament overlap
        AfAtCurrentLength,  ///< Af at the actual fascicle length
        FiringRate          ///< f_eff / fmax: Ca2+ released per pulse times pulse rate
    };
    /// Cross-bridge energy while lengthening (docs/muscle_model.md, "Energetics").
    enum class LengtheningModel {
        FromCoefficientSet,  ///< the model the coefficient set declares (default)
        LinearClamped,       ///< linear continuation, clamped at 0
        LinearWithFloor      ///< linear continuation, floored at a fraction of the isometric rate
    };
    /// Time course of recovery energy (docs/muscle_model.md, "Energetics").
    enum class Recovery {
        Instantaneous,  ///< E_rec = r E_init at every instant: steady-state average (default)
        FirstOrderLag   ///< dE_rec/dt = (r E_init - E_rec)/tau_rec (extra states)
    };

    struct Options {
        VelocityNormalization velocityNormalization = VelocityNormalization::FromCoefficientSet;
        ActivationScaling activationScaling = ActivationScaling::AfAtOptimalLength;
        LengtheningModel lengthening = LengtheningModel::FromCoefficientSet;
        Recovery recovery = Recovery::Instantaneous;
        /// Add the resting (basal) rate from the coefficient set; the model is net otherwise.
        bool includeBasal = false;
    };

    /// Coefficients of one fiber type.
    struct Coefficients {
        double e1 = 0, e2 = 0, e3 = 0, e4 = 0;  ///< see the class comment; units per the file
        double activationFraction = 0;          ///< a
        double recoveryRatio = 0;               ///< r
        double recoveryTimeConstant_s = 0;      ///< tau_rec, used with Recovery::FirstOrderLag
    };

    /// The default set: the human one (models/energetics/tsianos2012_human.json), derived from
    /// human muscle data by scripts/models/derive_human_energetics.py (docs/human_energetics.md).
    static const Tsianos2012Energetics& getDefault();
    /// The human set (the default).
    static const Tsianos2012Energetics& getHuman();
    /// The transcribed set (models/energetics/tsianos2012_transcribed.json), compiled in: the
    /// coefficients of the only public implementation, written for mouse muscle.
    static const Tsianos2012Energetics& getTranscribed();
    /// A built-in set by name: "tsianos2012_human" (the default), "tsianos2012_human_barclay96"
    /// (the same human data with the peak initial efficiency of mouse soleus in vitro, 0.425,
    /// for sensitivity studies) or "tsianos2012_transcribed".
    static const Tsianos2012Energetics& getBuiltin(const std::string& name);
    /// The names getBuiltin accepts, the default first.
    static std::vector<std::string> getBuiltinNames();
    static Tsianos2012Energetics load(const std::string& path);
    static Tsianos2012Energetics parse(const std::string& jsonText, const std::string& origin);

    const std::string& getName() const { return m_name; }
    /// The unit the coefficient set declares for velocity (L0PerSecond, V05 or Vmax).
    VelocityNormalization getDeclaredVelocityNormalization() const { return m_velocityUnit; }
    /// True when the set's coefficients hold only in its declared velocity unit (a set derived
    /// per L0/s against the model's own force-velocity relation): the muscle then refuses an
    /// override of Options::velocityNormalization ("velocity_normalization": {"fixed": true}).
    bool isVelocityNormalizationFixed() const { return m_velocityUnitFixed; }
    /// The lengthening model the set declares (LinearClamped or LinearWithFloor).
    LengtheningModel getDeclaredLengtheningModel() const { return m_lengthening; }
    const Coefficients& getCoefficients(int fiberType) const { return m_coef.at(fiberType); }
    Coefficients& updCoefficients(int fiberType) { return m_coef.at(fiberType); }
    /// Floor of lengthening cross-bridge rate as a fraction of the isometric one.
    double getLengtheningFloorFraction() const { return m_lengtheningFloor; }
    /// Resting metabolic rate (W per kg of muscle), used only with Options::includeBasal.
    double getBasalRate() const { return m_basal; }

    /// e_init,tet(v) for v <= 0 (W/kg); the formula is only meaningful for shortening.
    double calcTetanicInitialRate(int fiberType, double v) const;
    /// d e_init,tet / dv at v = 0.
    double calcTetanicInitialRateSlopeAtZero(int fiberType) const;
    /// e_a,tet = a e_init,tet(0) (W/kg).
    double calcTetanicActivationRate(int fiberType) const;
    /// e_xb,tet(v) >= 0 (W/kg), for shortening and lengthening (FromCoefficientSet resolves to
    /// the declared model).
    double calcTetanicCrossBridgeRate(int fiberType, double v, LengtheningModel model) const;

    /// e_xb,tet(v) of one fibre type and lengthening model with the terms that do not depend on
    /// v evaluated once (getCrossBridgeCurve): calcTetanicCrossBridgeRate's value, for a
    /// muscle's right-hand side.
    class CrossBridgeCurve {
    public:
        double calcRate(double v) const {
            double rate;
            if (v <= 0) {
                rate = (m_e1 * v * v + m_e2 * v + m_e3) / (m_e4 - v) - m_activation;
            } else {
                rate = m_isometric + v * m_slope;
                if (m_floored && rate < m_floor) rate = m_floor;
            }
            return rate > 0 ? rate : 0.0;
        }

    private:
        friend class Tsianos2012Energetics;
        double m_e1 = 0, m_e2 = 0, m_e3 = 0, m_e4 = 1, m_activation = 0, m_isometric = 0, m_slope = 0, m_floor = 0;
        bool m_floored = false;
    };
    CrossBridgeCurve getCrossBridgeCurve(int fiberType, LengtheningModel model) const;

    void validate() const;

private:
    std::string m_name;
    VelocityNormalization m_velocityUnit = VelocityNormalization::L0PerSecond;
    bool m_velocityUnitFixed = false;
    LengtheningModel m_lengthening = LengtheningModel::LinearClamped;
    std::array<Coefficients, 2> m_coef;
    double m_lengtheningFloor = 0;
    double m_basal = 0;
};

/// Parse an option name ("L0_per_s", "V05", "Vmax", "from_coefficients"); throws
/// InvalidParameter naming `parameter` if unknown. Same for the other options below.
Tsianos2012Energetics::VelocityNormalization
parseVelocityNormalization(const std::string& name, const std::string& parameter);
Tsianos2012Energetics::ActivationScaling parseActivationScaling(const std::string& name);
Tsianos2012Energetics::LengtheningModel parseLengtheningModel(const std::string& name);
Tsianos2012Energetics::Recovery parseRecovery(const std::string& name);
/// The names each parser above accepts, in the enum's order (the command line's and the
/// bindings' choices), and the name of a value.
std::vector<std::string> getVelocityNormalizationNames();
std::vector<std::string> getActivationScalingNames();
std::vector<std::string> getLengtheningModelNames();
std::vector<std::string> getRecoveryNames();
std::string getOptionName(Tsianos2012Energetics::VelocityNormalization value);
std::string getOptionName(Tsianos2012Energetics::ActivationScaling value);
std::string getOptionName(Tsianos2012Energetics::LengtheningModel value);
std::string getOptionName(Tsianos2012Energetics::Recovery value);

}  // namespace vo2sim
