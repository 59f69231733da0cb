// Bindings of the energetic muscle: fiber types, energetics, parameters, the muscle, experiments.
#include "bindings.h"

#include "vo2sim/DataFileError.h"
#include "vo2sim/Excitation.h"
#include "vo2sim/LengthTrajectory.h"
#include "vo2sim/MuscleExperiment.h"
#include "vo2sim/Tsianos2012Muscle.h"

#include <algorithm>
#include <array>

namespace vo2sim_py {

using namespace vo2sim;

namespace {

// Each field of the results named once, here, with its unit.
void bindResults(py::module_& m) {
    using T = MuscleTrajectory;
    py::class_<T> t(m, "MuscleTrajectory",
                    "The C++ result of one virtual experiment, sampled at time_s (vo2sim/MuscleTrajectory.h): "
                    "forces N, rates W, energies J (time integrals from t = 0, integrated with the state); "
                    "lengths in L0 (fascicle) or L0T (tendon) where the name ends in _norm; fascicle velocity "
                    "in L0/s, negative shortening. vo2sim.MuscleTrajectory adds the protocol and the muscle.");
    auto series = [&t](const char* name, std::vector<double> T::*field, const char* doc) {
        t.def_property_readonly(name, [field](const T& r) { return toArray(r.*field); }, doc);
    };
    auto perType = [&t](const std::string& prefix, const std::string& suffix, std::array<std::vector<double>, 2> T::*field,
                        const char* doc) {
        const char* types[2] = {"slow", "fast"};
        for (int i = 0; i < 2; ++i)
            t.def_property_readonly((prefix + types[i] + suffix).c_str(),
                                    [field, i](const T& r) { return toArray((r.*field)[i]); }, doc);
    };
    series("time_s", VO2SIM_FIELD(MuscleTrajectory, time));
    series("excitation", VO2SIM_FIELD(MuscleTrajectory, excitation));
    series("effective_excitation", VO2SIM_FIELD(MuscleTrajectory, effectiveExcitation));
    series("musculotendon_length_m", VO2SIM_FIELD(MuscleTrajectory, musculotendonLength));
    series("musculotendon_speed_m_per_s", VO2SIM_FIELD(MuscleTrajectory, musculotendonSpeed));
    series("tendon_force_N", VO2SIM_FIELD(MuscleTrajectory, tendonForce));
    series("fiber_force_N", VO2SIM_FIELD(MuscleTrajectory, fiberForce));
    series("active_force_N", VO2SIM_FIELD(MuscleTrajectory, activeForce));
    series("fascicle_length_norm", VO2SIM_FIELD(MuscleTrajectory, fascicleLength));
    series("fascicle_velocity_L0_per_s", VO2SIM_FIELD(MuscleTrajectory, fascicleVelocity));
    series("tendon_length_norm", VO2SIM_FIELD(MuscleTrajectory, tendonLength));
    perType("activation_", "", VO2SIM_FIELD(MuscleTrajectory, activation));
    perType("recruited_fraction_", "", VO2SIM_FIELD(MuscleTrajectory, recruitedFraction));
    perType("activation_rate_", "_W", VO2SIM_FIELD(MuscleTrajectory, activationRate));
    perType("cross_bridge_rate_", "_W", VO2SIM_FIELD(MuscleTrajectory, crossBridgeRate));
    perType("recovery_rate_", "_W", VO2SIM_FIELD(MuscleTrajectory, recoveryRate));
    series("activation_rate_W", VO2SIM_FIELD(MuscleTrajectory, activationRateTotal));
    series("cross_bridge_rate_W", VO2SIM_FIELD(MuscleTrajectory, crossBridgeRateTotal));
    series("recovery_rate_W", VO2SIM_FIELD(MuscleTrajectory, recoveryRateTotal));
    series("basal_rate_W", VO2SIM_FIELD(MuscleTrajectory, basalRate));
    series("metabolic_rate_W", VO2SIM_FIELD(MuscleTrajectory, metabolicRate));
    series("mechanical_power_W", VO2SIM_FIELD(MuscleTrajectory, mechanicalPower));
    series("heat_rate_W", VO2SIM_FIELD(MuscleTrajectory, heatRate));
    series("metabolic_energy_J", VO2SIM_FIELD(MuscleTrajectory, metabolicEnergy));
    series("activation_energy_J", VO2SIM_FIELD(MuscleTrajectory, activationEnergy));
    series("cross_bridge_energy_J", VO2SIM_FIELD(MuscleTrajectory, crossBridgeEnergy));
    series("recovery_energy_J", VO2SIM_FIELD(MuscleTrajectory, recoveryEnergy));
    series("basal_energy_J", VO2SIM_FIELD(MuscleTrajectory, basalEnergy));
    perType("initial_energy_", "_J", VO2SIM_FIELD(MuscleTrajectory, initialEnergy));
    series("mechanical_work_J", VO2SIM_FIELD(MuscleTrajectory, mechanicalWork));
    series("positive_work_J", VO2SIM_FIELD(MuscleTrajectory, positiveWork));
    series("heat_J", VO2SIM_FIELD(MuscleTrajectory, heat));
    series("final_state", VO2SIM_FIELD(MuscleTrajectory, finalState));
    t.def_property_readonly("solver_stats", [](const T& r) {
        return integratorStatistics(r.numSteps, r.numRhsEvaluations, r.numJacobianEvaluations, r.numRestarts);
    }, "CVODE's steps, right-hand sides, Jacobians and restarts");

    using F = Tsianos2012Muscle::FiberTypeOutputs;
    py::class_<F>(m, "FiberTypeOutputs", "One fibre type's part of MuscleOutputs")
        .def_readonly("recruited_fraction", VO2SIM_FIELD(Tsianos2012Muscle::FiberTypeOutputs, recruitedFraction))
        .def_readonly("activation", VO2SIM_FIELD(Tsianos2012Muscle::FiberTypeOutputs, activation))
        .def_readonly("activation_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::FiberTypeOutputs, activationRate))
        .def_readonly("cross_bridge_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::FiberTypeOutputs, crossBridgeRate))
        .def_readonly("recovery_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::FiberTypeOutputs, recoveryRate));
    using O = Tsianos2012Muscle::Outputs;
    py::class_<O>(m, "MuscleOutputs", "The muscle's outputs at one state and input (Tsianos2012Muscle::calcOutputs)")
        .def_readonly("fascicle_length_norm", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, fascicleLength))
        .def_readonly("fascicle_velocity_L0_per_s", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, fascicleVelocity))
        .def_readonly("tendon_length_norm", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, tendonLength))
        .def_readonly("effective_excitation", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, effectiveExcitation))
        .def_readonly("tendon_force_N", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, tendonForce))
        .def_readonly("fiber_force_N", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, fiberForce))
        .def_readonly("active_force_N", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, activeForce))
        .def_readonly("parallel_elastic_force_N", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, parallelElasticForce))
        .def_property_readonly("slow", [](const O& o) { return o.fiberTypes[0]; }, "the slow fibres' part")
        .def_property_readonly("fast", [](const O& o) { return o.fiberTypes[1]; }, "the fast fibres' part")
        .def_readonly("activation_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, activationRate))
        .def_readonly("cross_bridge_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, crossBridgeRate))
        .def_readonly("recovery_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, recoveryRate))
        .def_readonly("basal_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, basalRate))
        .def_readonly("metabolic_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, metabolicRate))
        .def_readonly("mechanical_power_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, mechanicalPower))
        .def_readonly("heat_rate_W", VO2SIM_FIELD(Tsianos2012Muscle::Outputs, heatRate));
}

}  // namespace

namespace {

// An integer option from Python: a bool or a float is refused by name, not by pybind11's signature
// message.
int toOptionInteger(py::handle value, const char* name) {
    if (PyBool_Check(value.ptr()) || !PyIndex_Check(value.ptr()))
        throw InvalidParameter("muscle options", name, std::string(py::str(py::repr(value))), "must be an integer");
    return value.cast<int>();
}

// The options of every muscle a binding builds (a Tsianos2012Muscle, a knee task's 13), one class
// whose defaults are the C++ struct's: Tsianos2012Muscle::Options and its energetics options,
// flattened, each enumerated option by its name (vo2sim/Tsianos2012Muscle.h, Tsianos2012Energetics.h).
void bindMuscleOptions(py::module_& m) {
    using O = Tsianos2012Muscle::Options;
    py::class_<O> o(m, "MuscleOptions",
                    "The energetic muscle's modelling options (Tsianos2012Muscle::Options and its energetics "
                    "options; docs/muscle_model.md): MuscleOptions(**fields), every field defaulting to the C++ "
                    "struct's. `choices` lists each enumerated option's names, `fields` every field in order.");
    auto named = [&o](const char* name, auto get, auto set, const char* doc) {
        o.def_property(name, [get](const O& x) { return getOptionName(get(x)); },
                       [set](O& x, const std::string& value) { set(x, value); }, doc);
    };
    named("recruitment", [](const O& x) { return x.recruitment; },
          [](O& x, const std::string& v) { x.recruitment = parseRecruitment(v); },
          "lumped (Tsianos 2012: one unit per fibre type, the default) or natural_discrete (units_per_fiber_type "
          "equal-PCSA motor units per type, Virtual Muscle 4's)");
    o.def_property("units_per_fiber_type", [](const O& x) { return x.unitsPerFiberType; },
                   [](O& x, py::handle v) { x.unitsPerFiberType = toOptionInteger(v, "units_per_fiber_type"); },
                   "motor units per fibre type with natural_discrete recruitment");
    named("activation_scaling", [](const O& x) { return x.energetics.activationScaling; },
          [](O& x, const std::string& v) { x.energetics.activationScaling = parseActivationScaling(v); },
          "what the activation energy scales with: af_at_optimal_length (default), af_at_current_length, firing_rate");
    named("lengthening", [](const O& x) { return x.energetics.lengthening; },
          [](O& x, const std::string& v) { x.energetics.lengthening = parseLengtheningModel(v); },
          "cross-bridge energy while lengthening: from_coefficients (the set's declared model, default), "
          "linear_clamped, linear_with_floor");
    named("recovery", [](const O& x) { return x.energetics.recovery; },
          [](O& x, const std::string& v) { x.energetics.recovery = parseRecovery(v); },
          "recovery energy: instantaneous (r x the initial energy at every instant, default) or first_order_lag");
    named("velocity_normalization", [](const O& x) { return x.energetics.velocityNormalization; },
          [](O& x, const std::string& v) {
              x.energetics.velocityNormalization = parseVelocityNormalization(v, "velocity_normalization");
          },
          "the velocity unit of the cross-bridge rate: from_coefficients (the set's, default), L0_per_s, V05, Vmax");
    o.def_property("include_basal", [](const O& x) { return x.energetics.includeBasal; },
                   [](O& x, bool v) { x.energetics.includeBasal = v; },
                   "add the coefficient set's resting (basal) rate; False (default): the net cost");
    o.def_readwrite("min_fascicle_length", &O::minFascicleLength,
                    "the shortest valid fascicle length (L0 units), away from the 1/L terms' pole");
    o.def_readwrite("max_length_factor", &O::maxLengthFactor,
                    "the longest valid fascicle length as a fraction of the smallest nf1/(nf1 - nf0)");
    o.def_property_readonly_static("fields", [](const py::handle& cls) { return py::tuple(py::cast(boundFieldNames(cls))); },
                                   "the fields, in order");
    o.def_property_readonly_static("choices", [](py::handle) {
        py::dict d;
        d["recruitment"] = getRecruitmentNames();
        d["activation_scaling"] = getActivationScalingNames();
        d["lengthening"] = getLengtheningModelNames();
        d["recovery"] = getRecoveryNames();
        d["velocity_normalization"] = getVelocityNormalizationNames();
        return d;
    }, "each enumerated option's names (the C++ tables), the command line's choices");
    o.def(py::init([](const py::kwargs& kw) {
        py::object x = py::cast(O());
        const std::vector<std::string> fields = boundFieldNames(py::type::of(x));
        for (const auto& item : kw) {
            const std::string key = py::str(item.first);
            if (std::find(fields.begin(), fields.end(), key) == fields.end()) {
                std::string known;
                for (const auto& f : fields) known += " " + f;
                throw InvalidParameter("muscle options", key, std::string(py::str(py::repr(item.second))),
                                       "is not an option (options:" + known + ")");
            }
            py::setattr(x, key.c_str(), item.second);
        }
        return x.cast<O>();
    }), "MuscleOptions(**fields): the defaults, with the given fields set (each checked)");
    o.def("as_dict", &boundFields, "{field: value}, in order");
    o.def("__eq__", [](const py::object& a, const py::object& b) {
        return py::isinstance<O>(b) && boundFields(a).equal(boundFields(b));
    });
    o.def("__repr__", [](const py::object& self) { return boundFieldsRepr(self, "MuscleOptions"); });
}

}  // namespace

void bindMuscle(py::module_& m) {
    bindResults(m);
    bindMuscleOptions(m);
    // ---- fiber types and tissue -----------------------------------------------------------
    py::class_<FiberType>(m, "FiberType", "One Virtual Muscle fiber type (SI; times in s)")
        .def_readonly("name", &FiberType::name)
        .def_readonly("recruitment_rank", &FiberType::recruitmentRank)
        .def_readonly("f05_pps", &FiberType::f05_pps)
        .def_readonly("fmin_f05", &FiberType::fmin)
        .def_readonly("fmax_f05", &FiberType::fmax)
        .def_readonly("FL_omega", &FiberType::FL_omega)
        .def_readonly("FL_beta", &FiberType::FL_beta)
        .def_readonly("FL_rho", &FiberType::FL_rho)
        .def_readonly("Vmax_L0_per_s", &FiberType::Vmax)
        .def_readonly("cV0", &FiberType::cV0)
        .def_readonly("cV1", &FiberType::cV1)
        .def_readonly("aV0", &FiberType::aV0)
        .def_readonly("aV1", &FiberType::aV1)
        .def_readonly("aV2", &FiberType::aV2)
        .def_readonly("bV_L0_per_s", &FiberType::bV)
        .def_readonly("V05_L0_per_s", &FiberType::V05)
        .def_readonly("af", &FiberType::af)
        .def_readonly("nf0", &FiberType::nf0)
        .def_readonly("nf1", &FiberType::nf1)
        .def_readonly("Tf1_s", &FiberType::Tf1)
        .def_readonly("Tf2_s", &FiberType::Tf2)
        .def_readonly("Tf3_s", &FiberType::Tf3)
        .def_readonly("Tf4_s", &FiberType::Tf4)
        .def_readonly("aS1", &FiberType::aS1)
        .def_readonly("aS2", &FiberType::aS2)
        .def_readonly("TS_s", &FiberType::TS)
        .def_readonly("sag_threshold_f05", &FiberType::sagThreshold)
        .def_readonly("cY", &FiberType::cY)
        .def_readonly("VY_L0_per_s", &FiberType::VY)
        .def_readonly("TY_s", &FiberType::TY)
        .def("calc_force_length", [](const FiberType& f, Array L) {
            return py::vectorize([&f](double l) { return f.calcForceLength(l); })(L);
        }, py::arg("L"), "FL(L), L in L0")
        .def("calc_force_velocity", [](const FiberType& f, Array V, Array L) {
            return py::vectorize([&f](double v, double l) { return f.calcForceVelocity(v, l); })(V, L);
        }, py::arg("V"), py::arg("L"), "FV(V, L), V in L0/s (negative shortening)")
        .def("calc_activation", [](const FiberType& f, Array feff, Array L, Array Y, Array S) {
            return py::vectorize([&f](double fe, double l, double y, double s) {
                return f.calcActivation(fe, l, y, s);
            })(feff, L, Y, S);
        }, py::arg("f_eff"), py::arg("L"), py::arg("Y") = 1.0, py::arg("S") = 1.0,
           "Af(f_eff, L, Y, S), f_eff in units of f0.5");

    py::class_<MuscleTissue>(m, "MuscleTissue", "Fiber-type independent constants (SI)")
        .def_readonly("specific_tension_Pa", &MuscleTissue::specificTension_Pa)
        .def_readonly("density_kg_per_m3", &MuscleTissue::density_kg_per_m3)
        .def_readonly("eta", &MuscleTissue::eta)
        .def_readonly("c1", &MuscleTissue::c1)
        .def_readonly("k1", &MuscleTissue::k1)
        .def_readonly("Lr1", &MuscleTissue::Lr1)
        .def_readonly("c2", &MuscleTissue::c2)
        .def_readonly("k2", &MuscleTissue::k2)
        .def_readonly("Lr2", &MuscleTissue::Lr2)
        .def_readonly("cT", &MuscleTissue::cT)
        .def_readonly("kT", &MuscleTissue::kT)
        .def_readonly("LrT", &MuscleTissue::LrT)
        .def("calc_parallel_elastic_force", [](const MuscleTissue& t, Array L, Array V, double Lmax) {
            return py::vectorize([&t, Lmax](double l, double v) {
                return t.calcParallelElasticForce(l, v, Lmax);
            })(L, V);
        }, py::arg("L"), py::arg("V"), py::arg("Lmax"))
        .def("calc_compression_force", [](const MuscleTissue& t, Array L) {
            return py::vectorize([&t](double l) { return t.calcCompressionForce(l); })(L);
        }, py::arg("L"))
        .def("calc_tendon_force", [](const MuscleTissue& t, Array L) {
            return py::vectorize([&t](double l) { return t.calcTendonForce(l); })(L);
        }, py::arg("L_SE"))
        .def("calc_tendon_length", [](const MuscleTissue& t, Array F) {
            return py::vectorize([&t](double f) { return t.calcTendonLength(f); })(F);
        }, py::arg("F"))
        .def("calc_tendon_strain_energy", [](const MuscleTissue& t, Array L) {
            return py::vectorize([&t](double l) { return t.calcTendonStrainEnergy(l); })(L);
        }, py::arg("L_SE"), "stored energy in units of F0 L0T");

    py::class_<FiberTypeDatabase>(m, "FiberTypeDatabase")
        .def_static("human_vm401", &FiberTypeDatabase::getHumanVM401, py::return_value_policy::copy)
        .def_static("load", &FiberTypeDatabase::load, py::arg("path"))
        .def_property_readonly("name", &FiberTypeDatabase::getName)
        .def_property_readonly("tissue", &FiberTypeDatabase::getTissue, py::return_value_policy::copy)
        .def_property_readonly("slow", &FiberTypeDatabase::getSlow, py::return_value_policy::copy)
        .def_property_readonly("fast", &FiberTypeDatabase::getFast, py::return_value_policy::copy);

    // ---- energetics -------------------------------------------------------------------------
    py::class_<Tsianos2012Energetics>(m, "Tsianos2012Energetics")
        .def_static("default", &Tsianos2012Energetics::getDefault, py::return_value_policy::copy)
        .def_static("human", &Tsianos2012Energetics::getHuman, py::return_value_policy::copy)
        .def_static("transcribed", &Tsianos2012Energetics::getTranscribed, py::return_value_policy::copy)
        .def_static("builtin_names", &Tsianos2012Energetics::getBuiltinNames,
                    "Names of the built-in coefficient sets, the default first.")
        .def_static("builtin", &Tsianos2012Energetics::getBuiltin, py::arg("name"),
                    py::return_value_policy::copy)
        .def_static("load", &Tsianos2012Energetics::load, py::arg("path"))
        .def_property_readonly("name", &Tsianos2012Energetics::getName)
        .def_property_readonly("velocity_normalization", [](const Tsianos2012Energetics& e) {
            using VN = Tsianos2012Energetics::VelocityNormalization;
            const VN v = e.getDeclaredVelocityNormalization();
            return std::string(v == VN::V05 ? "V05" : v == VN::Vmax ? "Vmax" : "L0_per_s");
        })
        .def_property_readonly("lengthening_floor_fraction", &Tsianos2012Energetics::getLengtheningFloorFraction)
        .def_property_readonly("lengthening_model", [](const Tsianos2012Energetics& e) {
            return std::string(e.getDeclaredLengtheningModel() == Tsianos2012Energetics::LengtheningModel::LinearWithFloor
                                   ? "linear_with_floor" : "linear_clamped");
        })
        .def_property_readonly("basal_rate_W_per_kg", &Tsianos2012Energetics::getBasalRate)
        .def("coefficients", [](const Tsianos2012Energetics& e, int i) {
            if (i < 0 || i > 1) throw InvalidParameter("coefficients", "fiber_type", double(i), "must be 0 (slow) or 1 (fast)");
            const auto& c = e.getCoefficients(i);
            py::dict d;
            d["e1"] = c.e1; d["e2"] = c.e2; d["e3"] = c.e3; d["e4"] = c.e4;
            d["activation_fraction_a"] = c.activationFraction;
            d["recovery_ratio_r"] = c.recoveryRatio;
            d["recovery_time_constant_s"] = c.recoveryTimeConstant_s;
            return d;
        }, py::arg("fiber_type"))
        .def("calc_tetanic_initial_rate", [](const Tsianos2012Energetics& e, int i, Array v) {
            if (i < 0 || i > 1) throw InvalidParameter("calc_tetanic_initial_rate", "fiber_type", double(i), "must be 0 or 1");
            return py::vectorize([&e, i](double x) { return e.calcTetanicInitialRate(i, x); })(v);
        }, py::arg("fiber_type"), py::arg("v"), "e_init,tet(v) (W/kg), shortening")
        .def("calc_tetanic_activation_rate", &Tsianos2012Energetics::calcTetanicActivationRate,
             py::arg("fiber_type"))
        .def("calc_tetanic_cross_bridge_rate", [](const Tsianos2012Energetics& e, int i, Array v,
                                                  const std::string& lengthening) {
            if (i < 0 || i > 1) throw InvalidParameter("calc_tetanic_cross_bridge_rate", "fiber_type", double(i), "must be 0 or 1");
            const auto lm = parseLengtheningModel(lengthening);
            return py::vectorize([&e, i, lm](double x) { return e.calcTetanicCrossBridgeRate(i, x, lm); })(v);
        }, py::arg("fiber_type"), py::arg("v"), py::arg("lengthening") = "from_coefficients");

    // ---- muscle parameters ----------------------------------------------------------------
    py::class_<MuscleParameters>(m, "MuscleParameters",
                                 "Musculotendon parameters in SI; NaN means 'derive'")
        .def(py::init<>())
        .def_static("tsianos2016", &MuscleParameters::getTsianos2016, py::arg("code"))
        .def_static("tsianos2016_codes", &MuscleParameters::getTsianos2016Codes)
        .def_readwrite("name", VO2SIM_FIELD(MuscleParameters, name))
        .def_readwrite("F0_N", VO2SIM_FIELD(MuscleParameters, maxIsometricForce))
        .def_readwrite("L0_m", VO2SIM_FIELD(MuscleParameters, optimalFiberLength))
        .def_readwrite("tendon_slack_length_m", VO2SIM_FIELD(MuscleParameters, tendonSlackLength))
        .def_readwrite("tendon_length_at_F0_over_slack", VO2SIM_FIELD(MuscleParameters, tendonLengthAtF0OverSlack))
        .def_readwrite("tendon_length_at_F0_m", VO2SIM_FIELD(MuscleParameters, tendonLengthAtF0))
        .def_readwrite("slow_fraction", VO2SIM_FIELD(MuscleParameters, slowFraction))
        .def_readwrite("Ur", VO2SIM_FIELD(MuscleParameters, fullRecruitmentExcitation))
        .def_readwrite("Lmax", VO2SIM_FIELD(MuscleParameters, maxFascicleLength))
        .def_readwrite("path_length_max_m", VO2SIM_FIELD(MuscleParameters, maxPathLength))
        .def_readwrite("mass_kg", VO2SIM_FIELD(MuscleParameters, mass))
        .def_readwrite("effective_mass_fraction", VO2SIM_FIELD(MuscleParameters, effectiveMassFraction));

    // ---- the muscle -------------------------------------------------------------------------
    py::class_<Tsianos2012Muscle>(m, "Tsianos2012Muscle")
        .def(py::init([](const MuscleParameters& p, const Tsianos2012Muscle::Options& o, const FiberTypeDatabase& db,
                         const Tsianos2012Energetics& energetics) { return Tsianos2012Muscle(p, o, db, energetics); }),
             py::arg("parameters"), py::arg("options") = Tsianos2012Muscle::Options(),
             py::arg("fiber_types") = FiberTypeDatabase::getHumanVM401(),
             py::arg("energetics") = Tsianos2012Energetics::getDefault())
        .def_property_readonly("options", &Tsianos2012Muscle::getOptions, py::return_value_policy::copy,
                               "the modelling options it was built with (MuscleOptions)")
        .def_property_readonly("name", &Tsianos2012Muscle::getName)
        .def_property_readonly("parameters", &Tsianos2012Muscle::getParameters, py::return_value_policy::copy)
        .def_property_readonly("fiber_types", &Tsianos2012Muscle::getFiberTypes, py::return_value_policy::copy)
        .def_property_readonly("energetics", &Tsianos2012Muscle::getEnergetics, py::return_value_policy::copy)
        .def_property_readonly("F0_N", &Tsianos2012Muscle::getMaxIsometricForce)
        .def_property_readonly("L0_m", &Tsianos2012Muscle::getOptimalFiberLength)
        .def_property_readonly("tendon_length_at_F0_m", &Tsianos2012Muscle::getTendonLengthAtF0)
        .def_property_readonly("mass_kg", &Tsianos2012Muscle::getMass)
        .def_property_readonly("Lmax", &Tsianos2012Muscle::getMaxFascicleLength)
        .def_property_readonly("valid_fascicle_length_range", [](const Tsianos2012Muscle& mu) {
            return py::make_tuple(mu.getMinValidFascicleLength(), mu.getMaxValidFascicleLength());
        })
        .def_property_readonly("slow_fraction", [](const Tsianos2012Muscle& mu) { return mu.getFiberTypeFraction(0); })
        .def_property_readonly("num_states", &Tsianos2012Muscle::getNumStates)
        .def_property_readonly("num_units", &Tsianos2012Muscle::getNumUnits)
        .def_property_readonly("state_names", &Tsianos2012Muscle::getStateNames)
        .def_property_readonly("state_scales", [](const Tsianos2012Muscle& mu) { return toArray(mu.getStateScales()); })
        .def("calc_passive_equilibrium_fascicle_length", &Tsianos2012Muscle::calcPassiveEquilibriumFascicleLength,
             py::arg("musculotendon_length_m"))
        .def("calc_resting_state", [](const Tsianos2012Muscle& mu, double lmt) {
            std::vector<double> y(mu.getNumStates());
            mu.calcRestingState(lmt, y.data());
            return toArray(y);
        }, py::arg("musculotendon_length_m"))
        .def("calc_steady_isometric_state", [](const Tsianos2012Muscle& mu, double U, double L) {
            std::vector<double> y(mu.getNumStates());
            mu.calcSteadyIsometricState(U, L, y.data());
            return toArray(y);
        }, py::arg("excitation"), py::arg("fascicle_length_norm"))
        .def("calc_steady_isometric_force", &Tsianos2012Muscle::calcSteadyIsometricForce,
             py::arg("excitation"), py::arg("fascicle_length_norm"), "F_CE/F0 in steady state")
        .def("calc_isometric_musculotendon_length", &Tsianos2012Muscle::calcIsometricMusculotendonLength,
             py::arg("excitation"), py::arg("fascicle_length_norm"))
        .def("calc_derivatives", [](const Tsianos2012Muscle& mu, double U, double lmt, Array y) {
            const std::vector<double> yy = toVector(y, "state");
            if (int(yy.size()) != mu.getNumStates())
                throw InvalidParameter("calc_derivatives", "state size", double(yy.size()),
                                       "must be " + std::to_string(mu.getNumStates()));
            mu.validateInputs({U, lmt}, "calc_derivatives");
            std::vector<double> yd(yy.size());
            if (mu.calcDerivatives({U, lmt}, yy.data(), yd.data()) != 0)
                throw InvalidParameter("calc_derivatives", "state", mu.describeInvalidState(yy.data()), "invalid");
            return toArray(yd);
        }, py::arg("excitation"), py::arg("musculotendon_length_m"), py::arg("state"))
        .def("calc_outputs", [](const Tsianos2012Muscle& mu, double U, double lmt, Array y) {
            const std::vector<double> yy = toVector(y, "state");
            if (int(yy.size()) != mu.getNumStates())
                throw InvalidParameter("calc_outputs", "state size", double(yy.size()),
                                       "must be " + std::to_string(mu.getNumStates()));
            mu.validateInputs({U, lmt}, "calc_outputs");
            return mu.calcOutputs({U, lmt}, yy.data());
        }, py::arg("excitation"), py::arg("musculotendon_length_m"), py::arg("state"));

    // ---- experiments ------------------------------------------------------------------------
    py::class_<Excitation>(m, "Excitation")
        .def_static("constant", &Excitation::constant, py::arg("u"))
        .def_static("ramp", &Excitation::ramp, py::arg("t0_s"), py::arg("u0"), py::arg("t1_s"), py::arg("u1"))
        .def_static("pulse", &Excitation::pulse, py::arg("amplitude"), py::arg("phase_s"),
                    py::arg("duration_s"), py::arg("period_s"))
        .def_static("sampled", [](Array t, Array u) {
            return Excitation::sampled(toVector(t, "time_s"), toVector(u, "excitation"));
        }, py::arg("time_s"), py::arg("excitation"))
        .def("value", [](const Excitation& e, Array t) {
            return py::vectorize([&e](double x) { return e.getValue(x); })(t);
        }, py::arg("t_s"))
        .def("breakpoints", &Excitation::getBreakpoints, py::arg("t0_s"), py::arg("t1_s"));

    py::class_<LengthTrajectory>(m, "LengthTrajectory")
        .def_static("constant", &LengthTrajectory::constant, py::arg("length_m"))
        .def_static("ramp", &LengthTrajectory::ramp, py::arg("start_m"), py::arg("t0_s"),
                    py::arg("end_m"), py::arg("t1_s"))
        .def_static("sinusoid", &LengthTrajectory::sinusoid, py::arg("mean_m"), py::arg("amplitude_m"),
                    py::arg("frequency_Hz"), py::arg("phase_rad") = 0.0)
        .def_static("sampled", [](Array t, Array L) {
            return LengthTrajectory::sampled(toVector(t, "time_s"), toVector(L, "length_m"));
        }, py::arg("time_s"), py::arg("length_m"))
        .def("length", [](const LengthTrajectory& l, Array t) {
            return py::vectorize([&l](double x) { return l.getLength(x); })(t);
        }, py::arg("t_s"))
        .def("speed", [](const LengthTrajectory& l, Array t) {
            return py::vectorize([&l](double x) { return l.getSpeed(x); })(t);
        }, py::arg("t_s"))
        .def("breakpoints", &LengthTrajectory::getBreakpoints, py::arg("t0_s"), py::arg("t1_s"));

    py::class_<IntegratorSettings>(m, "IntegratorSettings")
        .def(py::init([](double rtol, double atol, double maxStep, long maxSteps,
                         const std::string& linearSolver) {
                 IntegratorSettings s;
                 s.relativeTolerance = rtol;
                 s.absoluteTolerance = atol;
                 s.maxStepSize = maxStep;
                 s.maxStepsPerOutput = maxSteps;
                 using LS = IntegratorSettings::LinearSolver;
                 if (linearSolver == "auto") s.linearSolver = LS::Automatic;
                 else if (linearSolver == "dense") s.linearSolver = LS::Dense;
                 else if (linearSolver == "structured_krylov") s.linearSolver = LS::StructuredKrylov;
                 else
                     throw InvalidParameter("IntegratorSettings", "linear_solver", linearSolver,
                                            "expected one of auto, dense, structured_krylov");
                 return s;
             }),
             py::arg("relative_tolerance") = IntegratorSettings().relativeTolerance,
             py::arg("absolute_tolerance") = IntegratorSettings().absoluteTolerance,
             py::arg("max_step_s") = IntegratorSettings().maxStepSize,
             py::arg("max_steps_per_output") = IntegratorSettings().maxStepsPerOutput,
             py::arg("linear_solver") = "auto")
        .def_readwrite("relative_tolerance", &IntegratorSettings::relativeTolerance)
        .def_readwrite("absolute_tolerance", &IntegratorSettings::absoluteTolerance)
        .def_readwrite("max_step_s", &IntegratorSettings::maxStepSize)
        .def_readwrite("max_steps_per_output", &IntegratorSettings::maxStepsPerOutput);

    py::class_<MuscleExperiment>(m, "MuscleExperiment")
        .def(py::init<const Tsianos2012Muscle&, const Excitation&, const LengthTrajectory&>(),
             py::arg("muscle"), py::arg("excitation"), py::arg("length"))
        .def("set_initial_state", [](MuscleExperiment& e, Array y) {
            e.setInitialState(toVector(y, "initial state"));
        }, py::arg("state"))
        .def("simulate", [](const MuscleExperiment& e, double duration, double dt,
                            const IntegratorSettings& s) {
            py::gil_scoped_release release;
            return e.simulate(duration, dt, s);
        }, py::arg("duration_s"), py::arg("output_interval_s"),
           py::arg("settings") = IntegratorSettings(),
           "Integrate with CVODE; returns a MuscleTrajectory (the GIL is released)");

}

}  // namespace vo2sim_py
