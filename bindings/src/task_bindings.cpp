// Bindings of the knee-extension task: one simulation, or a batch on all cores with the GIL
// released.
#include "bindings.h"

#include "vo2sim/KneeExtensionTask.h"

#include <memory>

namespace vo2sim_py {

using namespace vo2sim;

namespace {

KneeExtensionTask::Settings makeSettings(double load, int cycles, int averagingCycle, const std::string& integrator,
                                         double rtol, double atol, double accuracy, double maxStep, double dt,
                                         long maxSteps, double velocityFactor, double restartStep,
                                         const std::string& rhs, const std::string& effectiveExcitation,
                                         bool locateRiseFall) {
    KneeExtensionTask::Settings s;
    s.locateRiseFallSwitches = locateRiseFall;
    s.restartStep_s = restartStep;
    s.rightHandSide = KneeExtensionTask::parseRightHandSide(rhs);
    s.effectiveExcitation = KneeExtensionTask::parseEffectiveExcitation(effectiveExcitation);
    s.maxStepsPerSegment = maxSteps;
    s.fascicleVelocityToleranceFactor = velocityFactor;
    s.load_W = load;
    s.numCycles = cycles;
    s.averagingCycle = averagingCycle;
    s.integrator = KneeExtensionTask::parseIntegrator(integrator);
    s.relativeTolerance = rtol;
    s.absoluteTolerance = atol;
    s.accuracy = accuracy;
    s.maxStep_s = maxStep;
    s.outputInterval_s = dt;
    return s;
}

py::dict resultToDict(const KneeExtensionTask::Result& r) {
    py::dict d;
    d["time_s"] = toArray(r.time_s);
    d["knee_angle_deg"] = toArray(r.kneeAngle_deg);
    d["knee_speed_deg_s"] = toArray(r.kneeSpeed_deg_s);
    d["target_angle_deg"] = toArray(r.targetAngle_deg);
    d["movement_error_deg2s_per_cycle"] = toArray(r.movementError_deg2s);
    d["total_movement_error_deg2s"] = r.totalMovementError_deg2s;
    d["averaging_cycle"] = r.averagingCycle;
    d["metabolic_rate_W"] = r.metabolicRate_W;
    d["established_metabolic_rate_W"] = r.establishedMetabolicRate_W;
    d["activation_W"] = r.activation_W;
    d["cross_bridge_W"] = r.crossBridge_W;
    d["recovery_W"] = r.recovery_W;
    d["basal_W"] = r.basal_W;
    d["cycle_metabolic_rate_W"] = toArray(r.cycleMetabolicRate_W);
    d["musculotendon_work_J"] = r.musculotendonWork_J;
    d["ergometer_load_W"] = r.ergometerLoad_W;
    d["ergometer_mean_power_W"] = r.ergometerMeanPower_W;
    d["cycle_musculotendon_work_J"] = toArray(r.cycleMusculotendonWork_J);
    d["cycle_mechanical_energy_change_J"] = toArray(r.cycleMechanicalEnergyChange_J);
    d["cycle_ergometer_work_J"] = toArray(r.cycleErgometerWork_J);
    py::dict muscles;
    for (const auto& m : r.muscles) {
        py::dict e;
        e["metabolic_rate_W"] = m.metabolicRate_W;
        e["activation_W"] = m.activation_W;
        e["cross_bridge_W"] = m.crossBridge_W;
        e["recovery_W"] = m.recovery_W;
        e["basal_W"] = m.basal_W;
        e["musculotendon_work_J"] = m.musculotendonWork_J;
        e["active_work_J"] = m.activeWork_J;
        e["established_metabolic_rate_W"] = m.establishedMetabolicRate_W;
        e["excitation"] = toArray(m.excitation);
        e["tendon_force_N"] = toArray(m.tendonForce_N);
        e["fascicle_length_norm"] = toArray(m.fascicleLength_norm);
        e["activation"] = toArray(m.activation);
        e["fascicle_velocity_L0_per_s"] = toArray(m.fascicleVelocity_L0_per_s);
        e["fiber_force_N"] = toArray(m.fiberForce_N);
        e["active_force_N"] = toArray(m.activeForce_N);
        e["force_length_multiplier"] = toArray(m.forceLengthMultiplier);
        muscles[m.code.c_str()] = e;
    }
    d["per_muscle"] = muscles;
    py::dict stats;
    stats["steps"] = r.numSteps;
    stats["rhs_evaluations"] = r.numRhsEvaluations;
    stats["jacobian_evaluations"] = r.numJacobianEvaluations;
    stats["restarts"] = r.numRestarts;
    stats["imposed_effective_excitations"] = r.numImposedEffectiveExcitations;
    d["integrator_statistics"] = stats;
    return d;
}

py::array_t<double> matrix(const std::vector<double>& v, int rows, int cols) {
    py::array_t<double> a({rows, cols});
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
}

/// A Python callable as an Excitation. The GIL is taken for each call and for the release of
/// the Python object, which may happen on a thread that does not hold it.
Excitation callableExcitation(py::function f) {
    std::shared_ptr<py::object> fn(new py::object(std::move(f)), [](py::object* o) {
        py::gil_scoped_acquire gil;
        delete o;
    });
    return Excitation::function([fn](double t) {
        py::gil_scoped_acquire gil;
        return (*fn)(t).cast<double>();
    });
}

}  // namespace

void bindTask(py::module_& m) {
    // Excitation.function lives here because it needs the GIL handling above.
    py::class_<Excitation> exc = py::reinterpret_borrow<py::class_<Excitation>>(m.attr("Excitation"));
    exc.def_static("function", &callableExcitation, py::arg("f"),
                   "u(t) = f(t) for a Python callable: the slow path (called with the GIL at every "
                   "right-hand side, no breakpoints known to the integrator)");

    m.def("knee_task_default_settings", []() {
        const KneeExtensionTask::Settings s;
        py::dict d;
        d["load_W"] = s.load_W;
        d["num_cycles"] = s.numCycles;
        d["averaging_cycle"] = s.averagingCycle;
        d["integrator"] = KneeExtensionTask::getIntegratorName(s.integrator);
        d["relative_tolerance"] = s.relativeTolerance;
        d["absolute_tolerance"] = s.absoluteTolerance;
        d["accuracy"] = s.accuracy;
        d["max_step_s"] = s.maxStep_s;
        d["max_steps_per_segment"] = s.maxStepsPerSegment;
        d["fascicle_velocity_tolerance_factor"] = s.fascicleVelocityToleranceFactor;
        d["restart_step_s"] = s.restartStep_s;
        d["right_hand_side"] = KneeExtensionTask::getRightHandSideName(s.rightHandSide);
        d["effective_excitation"] = KneeExtensionTask::getEffectiveExcitationName(s.effectiveExcitation);
        d["locate_rise_fall_switches"] = s.locateRiseFallSwitches;
        return d;
    }, "The C++ defaults of the knee task's settings (the Python API's defaults)");

    py::class_<KneeExtensionTask, std::shared_ptr<KneeExtensionTask>>(m, "KneeExtensionTask")
        .def(py::init([](const KneeModel& model, const Tsianos2012Energetics& energetics, const std::string& recruitment,
                         int units, const std::string& activationScaling, const std::string& lengthening,
                         const std::string& recovery, const std::string& velocityNormalization, bool basal,
                         const std::string& established) {
                 std::optional<EstablishedMuscleEnergetics::Model> est;
                 if (!established.empty()) est = EstablishedMuscleEnergetics::parseModel(established);
                 return std::make_shared<KneeExtensionTask>(
                     model, makeMuscleOptions(recruitment, units, activationScaling, lengthening, recovery,
                                              velocityNormalization, basal),
                     energetics, est);
             }),
             py::arg("model") = KneeModel::getDefault(), py::arg("energetics") = Tsianos2012Energetics::getDefault(),
             py::arg("recruitment") = "lumped", py::arg("units_per_fiber_type") = 100,
             py::arg("activation_scaling") = "af_at_optimal_length", py::arg("lengthening") = "from_coefficients",
             py::arg("recovery") = "instantaneous", py::arg("velocity_normalization") = "from_coefficients",
             py::arg("include_basal") = false, py::arg("established_energetics") = "")
        .def_property_readonly("established_energetics", [](const KneeExtensionTask& t) -> std::string {
            const auto e = t.getEstablishedEnergetics();
            return e ? EstablishedMuscleEnergetics::getModelName(*e) : "";
        })
        .def_property_readonly("muscle_codes", &KneeExtensionTask::getMuscleCodes)
        .def_property_readonly("quadriceps_indices", &KneeExtensionTask::getQuadricepsIndices)
        .def_property_readonly("period_s", &KneeExtensionTask::getPeriod)
        .def_property_readonly("model", &KneeExtensionTask::getModel, py::return_value_policy::copy)
        .def("muscle", &KneeExtensionTask::getMuscle, py::arg("index"), py::return_value_policy::copy)
        .def("parse_parameter_set", [](const KneeExtensionTask& t, const std::string& text, const std::string& origin) {
            return toArray(t.parseParameterSet(text, origin));
        }, py::arg("json_text"), py::arg("origin"))
        .def("load_parameter_set", [](const KneeExtensionTask& t, const std::string& path) {
            return toArray(t.loadParameterSet(path));
        }, py::arg("path"))
        .def("typical_parameter_set", [](const KneeExtensionTask& t) { return toArray(t.getTypicalParameterSet()); })
        .def("simulate", [](const KneeExtensionTask& t, py::object input, double load, int cycles, int avg,
                            const std::string& integrator, double rtol, double atol, double accuracy, double maxStep,
                            double dt, long maxSteps, double velocityFactor, double restartStep, const std::string& rhs,
                            const std::string& effectiveExcitation, bool locateRiseFall) {
            const KneeExtensionTask::Settings s =
                makeSettings(load, cycles, avg, integrator, rtol, atol, accuracy, maxStep, dt, maxSteps, velocityFactor,
                             restartStep, rhs, effectiveExcitation, locateRiseFall);
            std::vector<Excitation> excitations;
            const bool isExcitations = py::isinstance<py::list>(input) || py::isinstance<py::tuple>(input)
                                           ? py::len(input) > 0 && py::isinstance<Excitation>(input[py::int_(0)])
                                           : false;
            if (isExcitations) {
                excitations = input.cast<std::vector<Excitation>>();
            } else {
                excitations = t.makeExcitations(toVector(input.cast<Array>(), "parameters"));
            }
            KneeExtensionTask::Result r;
            {
                py::gil_scoped_release release;
                r = t.simulate(excitations, s);
            }
            return resultToDict(r);
        }, py::arg("parameters"), py::arg("load_W") = 0.0, py::arg("num_cycles") = KneeExtensionTask::Settings().numCycles,
           py::arg("averaging_cycle") = -1, py::arg("integrator") = "cvode",
           py::arg("relative_tolerance") = KneeExtensionTask::Settings().relativeTolerance,
           py::arg("absolute_tolerance") = KneeExtensionTask::Settings().absoluteTolerance,
           py::arg("accuracy") = KneeExtensionTask::Settings().accuracy, py::arg("max_step_s") = 0.0,
           py::arg("output_interval_s") = KneeExtensionTask::Settings().outputInterval_s,
           py::arg("max_steps_per_segment") = KneeExtensionTask::Settings().maxStepsPerSegment,
           py::arg("fascicle_velocity_tolerance_factor") = KneeExtensionTask::Settings().fascicleVelocityToleranceFactor,
           py::arg("restart_step_s") = KneeExtensionTask::Settings().restartStep_s,
           py::arg("right_hand_side") = KneeExtensionTask::getRightHandSideName(KneeExtensionTask::Settings().rightHandSide),
           py::arg("effective_excitation") =
               KneeExtensionTask::getEffectiveExcitationName(KneeExtensionTask::Settings().effectiveExcitation),
           py::arg("locate_rise_fall_switches") = KneeExtensionTask::Settings().locateRiseFallSwitches,
           "Simulate one parameter set (39 or 12 values) or a list of one Excitation per muscle; "
           "returns a dict of NumPy arrays and numbers (the GIL is released)")
        .def("simulate_batch", [](const KneeExtensionTask& t, py::array_t<double, py::array::c_style | py::array::forcecast> P,
                                  double load, int cycles, int avg, const std::string& integrator, double rtol,
                                  double atol, double accuracy, double maxStep, long maxSteps, double velocityFactor,
                                  double restartStep, const std::string& rhs, const std::string& effectiveExcitation,
                                  bool locateRiseFall, int threads) {
            if (P.ndim() != 2)
                throw InvalidParameter("simulate_batch", "parameters dimensions", double(P.ndim()),
                                       "must be a 2-D array (sets x 39, or sets x 12)");
            const KneeExtensionTask::Settings s =
                makeSettings(load, cycles, avg, integrator, rtol, atol, accuracy, maxStep, 0.0, maxSteps, velocityFactor,
                             restartStep, rhs, effectiveExcitation, locateRiseFall);
            const int n = int(P.shape(0)), cols = int(P.shape(1));
            KneeExtensionTask::BatchResult r;
            {
                py::gil_scoped_release release;
                r = t.simulateBatch(P.data(), n, cols, s, threads);
            }
            py::dict d;
            d["movement_error_deg2s_per_cycle"] = matrix(r.movementError_deg2s, n, r.numCycles);
            d["total_movement_error_deg2s"] = toArray(r.totalMovementError_deg2s);
            d["metabolic_rate_W"] = toArray(r.metabolicRate_W);
            d["ergometer_mean_power_W"] = toArray(r.ergometerMeanPower_W);
            d["activation_W"] = toArray(r.activation_W);
            d["cross_bridge_W"] = toArray(r.crossBridge_W);
            d["recovery_W"] = toArray(r.recovery_W);
            d["basal_W"] = toArray(r.basal_W);
            d["musculotendon_work_J"] = toArray(r.musculotendonWork_J);
            d["muscle_metabolic_rate_W"] = matrix(r.muscleMetabolicRate_W, n, r.numMuscles);
            d["muscle_activation_W"] = matrix(r.muscleActivation_W, n, r.numMuscles);
            d["muscle_cross_bridge_W"] = matrix(r.muscleCrossBridge_W, n, r.numMuscles);
            d["muscle_recovery_W"] = matrix(r.muscleRecovery_W, n, r.numMuscles);
            d["established_metabolic_rate_W"] = toArray(r.establishedMetabolicRate_W);
            d["muscle_established_metabolic_rate_W"] = matrix(r.muscleEstablishedMetabolicRate_W, n, r.numMuscles);
            py::array_t<int> status(n);
            std::copy(r.status.begin(), r.status.end(), status.mutable_data());
            d["status"] = status;
            d["errors"] = r.errors;
            return d;
        }, py::arg("parameters"), py::arg("load_W") = 0.0,
           py::arg("num_cycles") = KneeExtensionTask::Settings().numCycles, py::arg("averaging_cycle") = -1,
           py::arg("integrator") = "cvode", py::arg("relative_tolerance") = KneeExtensionTask::Settings().relativeTolerance,
           py::arg("absolute_tolerance") = KneeExtensionTask::Settings().absoluteTolerance,
           py::arg("accuracy") = KneeExtensionTask::Settings().accuracy, py::arg("max_step_s") = 0.0,
           py::arg("max_steps_per_segment") = KneeExtensionTask::Settings().maxStepsPerSegment,
           py::arg("fascicle_velocity_tolerance_factor") = KneeExtensionTask::Settings().fascicleVelocityToleranceFactor,
           py::arg("restart_step_s") = KneeExtensionTask::Settings().restartStep_s,
           py::arg("right_hand_side") = KneeExtensionTask::getRightHandSideName(KneeExtensionTask::Settings().rightHandSide),
           py::arg("effective_excitation") =
               KneeExtensionTask::getEffectiveExcitationName(KneeExtensionTask::Settings().effectiveExcitation),
           py::arg("locate_rise_fall_switches") = KneeExtensionTask::Settings().locateRiseFallSwitches,
           py::arg("threads") = 0,
           "Summaries of many parameter sets on `threads` threads (0 = all cores), GIL released; "
           "a failed set is reported in status/errors and does not stop the batch");
}

}  // namespace vo2sim_py
