"""The knee task from Python and the command line: vo2sim.KneeTask, ``vo2sim simulate`` and
``vo2sim bench``. The physics is tested in tests/cpp/test_knee_task.cpp; here: the API's shapes
and types, user functions as excitations, batch input checks, the CLI's JSON and errors."""
import json

import numpy as np
import pytest
from scipy.integrate import simpson

import knee_osim
import vo2sim
from conftest import ROOT, data_json, require_opensim
from vo2sim import _core
from vo2sim.task import DEFAULT_SETTINGS, QUADRICEPS


@pytest.fixture(scope="module")
def task():
    return vo2sim.KneeTask()


def test_simulate_returns_a_dataclass_of_arrays(task):
    p = task.typical_parameters()
    assert p.shape == (39,)
    r = task.simulate(p, load_W=23.5, num_cycles=2, output_interval_s=0.02)
    assert isinstance(r, vo2sim.TaskResult)
    n = int(round(2 * task.period_s / 0.02)) + 1
    for a in (r.time_s, r.knee_angle_deg, r.knee_speed_deg_s, r.target_angle_deg):
        assert isinstance(a, np.ndarray) and a.shape == (n,)
    assert r.knee_angle_deg[0] == pytest.approx(90.0) and r.target_angle_deg[0] == pytest.approx(90.0)
    assert r.target_angle_deg.max() == pytest.approx(170.0)
    assert r.movement_error_deg2s_per_cycle.shape == (2,)
    assert r.averaging_cycle == 1
    assert set(r.per_muscle) == set(task.muscle_codes)
    vl = r.per_muscle["VL"]
    assert isinstance(vl, vo2sim.MuscleTaskResult) and vl.fascicle_length_norm.shape == (n,)
    assert r.metabolic_rate_W == pytest.approx(sum(m.metabolic_rate_W for m in r.per_muscle.values()), rel=1e-12)
    assert r.metabolic_rate_W == pytest.approx(r.activation_W + r.cross_bridge_W + r.recovery_W, rel=1e-12)
    assert r.ergometer_load_W == 23.5 and r.ergometer_mean_power_W > 5


@pytest.mark.parametrize("which,acceptable", [("quick_preset_winner", True), ("typical", False)])
def test_acceptable_is_the_studys_limit_on_the_last_cycles_movement_error(task, which, acceptable):
    """Tsianos & MacFadden 2016: a motion is acceptable when its movement error, the integral over
    a cycle of (knee angle - target)^2, is at most 5 deg^2 s. Integrated here from the returned
    time series (Simpson's rule, 1 ms), cycle by cycle: the reported errors agree within 0.2 %,
    and the verdict on the last (averaging) cycle is the limit's. The quick preset's winner at
    23.5 W (tests/data/quick_preset_winners.json) makes it (measured: 3.9 deg^2 s in the last
    cycle), the built-in typical motion does not (12.7)."""
    p = np.array(data_json("quick_preset_winners.json")["winners"]["23.5"]) if acceptable else task.typical_parameters()
    r = task.simulate(p, load_W=23.5, output_interval_s=0.001)
    n = int(round(task.period_s / 0.001))
    assert r.movement_error_deg2s_per_cycle.shape == (4,) and r.averaging_cycle == 3 and len(r.time_s) == 4 * n + 1
    squared = (r.knee_angle_deg - r.target_angle_deg) ** 2
    per_cycle = np.array([simpson(squared[k * n:(k + 1) * n + 1], x=r.time_s[k * n:(k + 1) * n + 1]) for k in range(4)])
    np.testing.assert_allclose(r.movement_error_deg2s_per_cycle, per_cycle, rtol=2e-3)
    assert bool(per_cycle[-1] <= 5.0) is acceptable  # the case is what it is meant to be, by the limit
    assert r.acceptable is acceptable
    assert vo2sim.task.summary(r, include_series=False)["acceptable_kinematics"] is acceptable


def test_the_published_defaults_are_what_a_bare_simulation_runs_with(task):
    """DEFAULT_SETTINGS, as Python publishes them, are the settings a simulation given none
    runs with (bit for bit), and changing one of them changes the result; the study's protocol:
    4 cycles from rest, the last averaged."""
    p = task.typical_parameters()
    bare = task.simulate(p, output_interval_s=0)
    explicit = task.simulate(p, output_interval_s=0, **DEFAULT_SETTINGS)
    assert explicit.metabolic_rate_W == bare.metabolic_rate_W
    assert list(explicit.movement_error_deg2s_per_cycle) == list(bare.movement_error_deg2s_per_cycle)
    looser = task.simulate(p, output_interval_s=0, relative_tolerance=10 * DEFAULT_SETTINGS["relative_tolerance"])
    assert looser.metabolic_rate_W != bare.metabolic_rate_W
    assert DEFAULT_SETTINGS["num_cycles"] == 4 and len(bare.movement_error_deg2s_per_cycle) == 4
    assert bare.averaging_cycle == 3


def test_parameters_from_pulses_and_the_quadriceps_form(task):
    p = task.parameters_from_pulses({"VL": (0.5, -0.1, 0.4), "RF": {"amplitude": 0.2, "phase_s": 0.0, "duration_s": 0.3}})
    assert p[0:3].tolist() == [0.5, -0.1, 0.4] and p[9:12].tolist() == [0.2, 0.0, 0.3] and p[3:9].sum() == 0
    q = task.parameters_from_pulses({c: (0.3, 0.0, 0.4) for c in QUADRICEPS}, quadriceps_only=True)
    assert q.shape == (12,)
    full = np.zeros(39)
    for c in QUADRICEPS:
        i = task.muscle_codes.index(c)
        full[3 * i:3 * i + 3] = (0.3, 0.0, 0.4)
    a = task.simulate(q, num_cycles=1, output_interval_s=0)
    b = task.simulate(full, num_cycles=1, output_interval_s=0)
    assert a.metabolic_rate_W == b.metabolic_rate_W
    with pytest.raises(vo2sim.InvalidParameterError, match="XX"):
        task.parameters_from_pulses({"XX": (0, 0, 0)})


def test_a_python_function_is_an_excitation(task):
    """The slow path: a callable u(t). A constant function reproduces the built-in constant
    bit for bit when U_eff is integrated for both (a function's breakpoints are unknown, so its
    U_eff is always integrated), and within the accuracy bar against the constant's exact U_eff;
    a value outside [0, 1] is an error naming the time."""
    const = {c: _core.Excitation.constant(0.1) for c in QUADRICEPS}
    func = {c: (lambda t: 0.1) for c in QUADRICEPS}
    a = task.simulate(excitations=const, num_cycles=1, output_interval_s=0, effective_excitation="integrated")
    b = task.simulate(excitations=func, num_cycles=1, output_interval_s=0, effective_excitation="integrated")
    assert a.metabolic_rate_W == b.metabolic_rate_W > 0
    # By default only the built-in (piecewise-constant) excitations get U_eff in closed form: the
    # nine unexcited muscles here, not the four functions.
    exact = task.simulate(excitations=const, num_cycles=1, output_interval_s=0)
    mixed = task.simulate(excitations=func, num_cycles=1, output_interval_s=0)
    assert exact.integrator_statistics["imposed_effective_excitations"] == 13
    assert mixed.integrator_statistics["imposed_effective_excitations"] == 9
    assert exact.metabolic_rate_W == pytest.approx(b.metabolic_rate_W, rel=5e-3)
    assert mixed.metabolic_rate_W == pytest.approx(b.metabolic_rate_W, rel=5e-3)
    with pytest.raises(vo2sim.InvalidParameterError, match=r"value at t = .* must be in \[0, 1\]"):
        task.simulate(excitations={"VL": lambda t: 2.0 if t > 0.2 else 0.0}, num_cycles=1, output_interval_s=0)
    with pytest.raises(vo2sim.InvalidParameterError, match="exactly one"):
        task.simulate()


def test_batch_is_independent_of_the_thread_count(task):
    P = np.tile(task.typical_parameters(), (3, 1))
    P[:, 0] = [0.5, 0.7, 0.9]
    one = task.simulate_batch(P, num_cycles=1, threads=1)
    two = task.simulate_batch(P, num_cycles=1, threads=2)
    assert isinstance(one, vo2sim.BatchResult) and one.ok.all()
    assert one.metabolic_rate_W.shape == (3,) and one.muscle_metabolic_rate_W.shape == (3, 13)
    assert one.movement_error_deg2s_per_cycle.shape == (3, 1)
    np.testing.assert_array_equal(one.metabolic_rate_W, two.metabolic_rate_W)
    np.testing.assert_array_equal(one.muscle_metabolic_rate_W, two.muscle_metabolic_rate_W)
    assert len(set(one.metabolic_rate_W)) == 3
    # Every summary of a batch row is the single simulation's, bit for bit, per muscle and term:
    # each value column the task's table lists, against the single result's field of that name.
    r = task.simulate(P[1], num_cycles=1, output_interval_s=0)
    columns = vo2sim.BatchResult.value_columns
    assert len(columns) == 14
    for name in columns:
        if name.startswith("muscle_"):
            single = [getattr(r.per_muscle[code], name[len("muscle_"):]) for code in task.muscle_codes]
            np.testing.assert_array_equal(getattr(one, name)[1], single, err_msg=name)
        else:
            np.testing.assert_array_equal(getattr(one, name)[1], getattr(r, name), err_msg=name)
    for j, code in enumerate(task.muscle_codes):
        m = r.per_muscle[code]
        assert (one.muscle_activation_W[1, j], one.muscle_cross_bridge_W[1, j], one.muscle_recovery_W[1, j]) == \
            (m.activation_W, m.cross_bridge_W, m.recovery_W)
    # Filled in, not left at zero (its sign is no check: converged, at 1e-8, the cycle's work is
    # -0.0133 J, the shank's energy change at 0 W, which the default tolerance resolves to about 0.01 J).
    assert one.musculotendon_work_J[1] == r.musculotendon_work_J != 0
    assert (one.basal_W[1], one.recovery_W[1]) == (r.basal_W, r.recovery_W)
    np.testing.assert_array_equal(one.muscle_recovery_W, two.muscle_recovery_W)


@pytest.mark.parametrize("bad,match", [
    (np.zeros(39), "shape"),
    (np.zeros((2, 7)), "knee task batch: invalid number of columns = 7: must be 39"),
    (np.zeros((0, 7)), "invalid number of columns = 7"),  # empty, but of a shape no row could have
    (np.array([[np.nan] + [0.0] * 38]), r"parameter set 0.*VL amplitude"),
    (np.array([[0.0] * 39, [0.5, 0.6] + [0.0] * 37]), r"parameter set 1.*VL phase_s"),
])
def test_batch_input_errors_name_the_set_and_parameter(task, bad, match):
    with pytest.raises(vo2sim.InvalidParameterError, match=match):
        task.simulate_batch(bad, num_cycles=1)


def test_unknown_settings_are_rejected(task):
    with pytest.raises(TypeError, match="num_cycle"):
        task.simulate(np.zeros(39), num_cycle=2)
    with pytest.raises(vo2sim.InvalidParameterError, match="integrator"):
        task.simulate(np.zeros(39), integrator="euler")


def test_the_looser_fascicle_velocity_tolerance_takes_fewer_steps_to_nearly_the_same_answer(task):
    """The option relaxes CVODE's tolerance on the fascicle velocities only (default x100): fewer
    steps than x1, and the mean metabolic rate within 1 % (measured: 0.02 % on 2 cycles)."""
    p = task.typical_parameters()
    assert DEFAULT_SETTINGS["fascicle_velocity_tolerance_factor"] == 100
    a = task.simulate(p, load_W=23.5, num_cycles=2, output_interval_s=0, fascicle_velocity_tolerance_factor=1)
    b = task.simulate(p, load_W=23.5, num_cycles=2, output_interval_s=0)
    assert b.integrator_statistics["steps"] < 0.95 * a.integrator_statistics["steps"]
    assert b.metabolic_rate_W == pytest.approx(a.metabolic_rate_W, rel=1e-2)
    with pytest.raises(vo2sim.InvalidParameterError, match="fascicle_velocity_tolerance_factor"):
        task.simulate(p, num_cycles=1, fascicle_velocity_tolerance_factor=0.5)


# -- the command line ------------------------------------------------------------------------------

def test_cli_simulate_json_has_the_documented_keys(cli):
    s = json.loads(cli("simulate", "--load-W", "23.5", "--zero", "--cycles", "1", "--json", check=True).stdout)
    for key in ("movement_error_deg2s_per_cycle", "metabolic_rate_W", "ergometer_mean_power_W", "per_muscle",
                "time_s", "knee_angle_deg"):
        assert key in s, key
    assert set(s["per_muscle"]) == {"VL", "VI", "VM", "RF", "SM", "BFlh", "BFsh", "ST", "GRA", "TFL", "SAR", "LG", "MG"}
    for key in ("metabolic_rate_W", "activation_W", "cross_bridge_W", "recovery_W", "fascicle_length_norm"):
        assert key in s["per_muscle"]["VL"], key
    assert len(s["per_muscle"]["VL"]["fascicle_length_norm"]) == len(s["time_s"]) == 101
    assert s["metabolic_rate_W"] == 0.0  # nothing excited, nothing recruited
    assert s["knee_angle_deg"][0] == pytest.approx(90.0)


def test_cli_simulate_params_file(cli, tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"pulses": {"VL": {"amplitude": 0.4, "phase_s": -0.1, "duration_s": 0.4}}}))
    out = tmp_path / "out.json"
    s = json.loads(cli("simulate", "--params", str(f), "--cycles", "1", "--no-series", "--json",
                       "--out", str(out), check=True).stdout)
    assert s["per_muscle"]["VL"]["metabolic_rate_W"] > 0 and s["per_muscle"]["VI"]["metabolic_rate_W"] == 0
    assert "time_s" not in s and json.loads(out.read_text()) == s


@pytest.mark.parametrize("content,match", [
    ("{not json", "p.json:1"),
    ('{"pulses": {"VX": [1, 0, 0.5]}}', "unknown muscle 'VX'"),
    ('{"pulses": {"VL": {"amplitude": 0.5, "phase_s": 0.0}}}', "duration_s"),
    ('{"parameters": [1, 2, 3]}', "3 values"),
    ('{"pulses": {"VL": [1.5, 0, 0.5]}}', "VL amplitude"),
    ('{"parameters": [], "pulses": {}}', "exactly one"),
])
def test_cli_simulate_bad_params_name_the_file_and_key(cli, tmp_path, content, match):
    f = tmp_path / "p.json"
    f.write_text(content)
    out = tmp_path / "out.json"
    p = cli("simulate", "--params", str(f), "--cycles", "1", "--out", str(out))
    assert p.returncode == 2
    assert "vo2sim: error:" in p.stderr and match in p.stderr and str(f) in p.stderr
    assert not out.exists()


@pytest.mark.slow
def test_cli_bench_reports_speed_and_accuracy(cli):
    s = json.loads(cli("bench", "--json", "--cycles", "1", "--repeats", "1", "--batch-sets", "2", "--no-opensim",
                       check=True).stdout)
    assert s["real_time_factor"] > 0 and s["simulated_s"] == 1.0
    assert s["accuracy"]["rms_knee_angle_error_deg"] < 0.05
    assert abs(s["accuracy"]["metabolic_rate_relative_error"]) < 0.005
    assert s["batch"]["sets"] == 2 and s["batch"]["failed_sets"] == 0
    assert s["opensim_ratio"] is None and s["opensim"]["status"].startswith("skipped")


@pytest.mark.slow
def test_cli_bench_runs_the_opensim_baseline(cli, tmp_path):
    """OpenSim 4.6 runs in a subprocess on the 13 muscles (Thelen 2003: two states each, 26 z)
    of the leg the model file describes (written as a .osim by tests/python/knee_osim.py, with
    gait2392's own muscle parameters), and the ratio is formed from the two real-time factors on
    the same input. The knee ends where OpenSim's run ended when the reference data were made
    (tests/data/opensim_knee_forward_gait2392.json), and within 0.001 deg of where it ends on
    gait2392 itself (measured: 2e-4 deg): the model file is gait2392's leg to OpenSim too."""
    require_opensim()
    ref = data_json("opensim_knee_forward_gait2392.json")["runs"]
    model = json.loads((ROOT / "models/knee/tsianos2016_knee.json").read_text())
    osim = knee_osim.write(knee_osim.leg_from_model_file(model, data_json("opensim_gait2392_right_leg.json")),
                           tmp_path / "knee.osim")
    s = json.loads(cli("bench", "--json", "--cycles", "1", "--repeats", "1", "--batch-sets", "2", "--osim", str(osim),
                       "--opensim-rounds", "2", check=True).stdout)
    o = s["opensim"]
    assert o["status"] == "ok" and o["software"] == "opensim 4.6" and o["n_z"] == 26
    assert o["final_time_s"] == pytest.approx(1.0) and o["knee_angle_initial_deg"] == pytest.approx(90.0)
    assert o["knee_angle_final_deg"] == pytest.approx(ref["written_from_the_model_file"]["knee_angle_final_deg"], abs=1e-6)
    assert o["knee_angle_final_deg"] == pytest.approx(ref["gait2392"]["knee_angle_final_deg"], abs=1e-3)
    # Two alternating rounds; the ratio is the median of theirs, each formed in its own round.
    assert o["rounds"] == 2 and len(o["ratio_per_round"]) == 2
    per_round = np.divide(o["vo2sim_real_time_factor_per_round"], o["real_time_factor_per_round"])
    np.testing.assert_allclose(o["ratio_per_round"], per_round, rtol=1e-12)
    assert s["opensim_ratio"] == pytest.approx(float(np.median(per_round)), rel=1e-12)
    assert s["opensim_ratio"] > 1


def test_the_opensim_baseline_is_never_imported_with_vo2sim():
    """OpenSim bundles its own Simbody: its script runs only as a separate process."""
    with pytest.raises(ImportError, match="own process"):
        import vo2sim.benchmarks.opensim_knee_forward  # noqa: F401


def test_a_failed_simulation_raises_with_time_and_state_and_a_batch_reports_it(task):
    """Full quadriceps drive on the unloaded ergometer hyperextends the knee past the vasti's
    valid range (the C++ tests cover the integrators); from Python the error carries the time,
    state and state names, and in a batch only that row fails."""
    full = np.zeros(39)
    for j, code in enumerate(task.muscle_codes):
        if code in QUADRICEPS:
            full[3 * j], full[3 * j + 2] = 1.0, 1.0
    with pytest.raises(vo2sim.IntegrationError) as err:
        task.simulate(full, load_W=0.0, output_interval_s=0)
    e = err.value
    assert 0 < e.time_s < 3.0 and len(e.state) == len(e.state_names) and e.state_names[0] == "knee_angle_r"
    assert "valid" in str(e)  # says why: a fascicle left its valid range
    b = task.simulate_batch(np.vstack([task.typical_parameters(), full]), load_W=0.0)
    assert list(b.status) == [0, 1] and np.isnan(b.metabolic_rate_W[1]) and "valid" in b.errors[1]
    for name in vo2sim.BatchResult.value_columns:  # a failed row holds no number
        assert np.isnan(getattr(b, name)[1]).all(), name
    assert np.isfinite(b.metabolic_rate_W[0])


@pytest.fixture(scope="module")
def discrete_task():
    return vo2sim.KneeTask(recruitment="natural_discrete", units_per_fiber_type=10)


def test_natural_discrete_recruitment_runs_in_the_compiled_cvode_path(discrete_task, task):
    """The default path is CVODE with the compiled right-hand side for a pool of motor units too,
    and a batch gives its serial runs' numbers bit for bit. The pool is another model than the
    lumped one: the typical set drives the knee differently (last-cycle movement error 94.8
    against 12.7 deg^2 s, measured)."""
    assert (DEFAULT_SETTINGS["integrator"], DEFAULT_SETTINGS["right_hand_side"]) == ("cvode", "compiled")
    assert discrete_task._core.muscle(0).num_states == 53  # x, v, Y, 10 slow units x 2, 10 fast x 3
    p = discrete_task.typical_parameters()
    r = discrete_task.simulate(p, load_W=23.5, output_interval_s=0.0)
    assert r.integrator_statistics["jacobian_evaluations"] > 0
    assert r.movement_error_deg2s_per_cycle[-1] == pytest.approx(94.8, rel=0.01)
    lumped = task.simulate(p, load_W=23.5, output_interval_s=0.0)
    assert lumped.movement_error_deg2s_per_cycle[-1] == pytest.approx(12.7, rel=0.01)
    P = np.stack([p, np.where(np.arange(p.size) % 3 == 0, 0.9 * p, p)])
    b = discrete_task.simulate_batch(P, load_W=23.5, threads=2)
    assert list(b.status) == [0, 0]
    assert b.metabolic_rate_W[0] == r.metabolic_rate_W
    assert np.array_equal(b.movement_error_deg2s_per_cycle[0], r.movement_error_deg2s_per_cycle)
    second = discrete_task.simulate(P[1], load_W=23.5, output_interval_s=0.0)
    assert b.metabolic_rate_W[1] == second.metabolic_rate_W


@pytest.mark.parametrize("units, match", [
    (0, r"units_per_fiber_type = 0: must be in \[1, 100000\]"),
    (100001, r"units_per_fiber_type = 100001: must be in \[1, 100000\]"),
    (2.5, r"units_per_fiber_type = 2.5: must be an integer"),
    ("10", r"units_per_fiber_type = '10': must be an integer"),
    (True, r"units_per_fiber_type = True: must be an integer"),
])
def test_a_bad_pool_size_is_named(units, match):
    with pytest.raises(_core.InvalidParameterError, match=match):
        vo2sim.KneeTask(recruitment="natural_discrete", units_per_fiber_type=units)


def test_a_sets_size_gives_its_layout_and_the_study_counts_come_from_the_built_in_leg():
    """full_parameters expands a quadriceps-only set to the model's vector and passes a full one
    through; any other size is refused naming both sizes. The study's counts are its pulse layout's:
    3 values per muscle of the built-in model file (13 muscles), or per quadriceps muscle (4)."""
    from vo2sim.task import study_parameter_count
    task = vo2sim.KneeTask()
    muscles = json.loads((ROOT / "models/knee/tsianos2016_knee.json").read_text())["muscles"]
    assert study_parameter_count() == 3 * len(muscles) == 39
    assert study_parameter_count(True) == 3 * len(QUADRICEPS) == 12
    quad = np.tile([0.5, 0.1, 0.3], 4)
    full = task.full_parameters(quad)
    for j, code in enumerate(task.muscle_codes):
        want = [0.5, 0.1, 0.3] if code in QUADRICEPS else [0, 0, 0]
        assert list(full[3 * j:3 * j + 3]) == want, code
    assert np.array_equal(task.full_parameters(full), full)
    with pytest.raises(vo2sim.InvalidParameterError, match=r"= 38: must be 39 .* or 12 \(quadriceps VL VI VM RF only\)"):
        task.full_parameters(np.zeros(38))
    for q in (False, True):  # the layout of a model, without a task, is the task's
        a, b = _core.KneeExtensionTask.pulse_layout_of_model(task.model, q), task.pulse_layout(q)
        assert (a.muscle_codes, a.muscle_indices, a.num_parameters, a.period_s) == \
            (b.muscle_codes, b.muscle_indices, b.num_parameters, b.period_s)


def test_settings_travel_by_value_and_a_batch_takes_them_whole(task):
    """A KneeTaskSettings survives the transport to a Dask worker (pickle: what Dask does with a
    task's arguments) with every field, and a batch given it whole simulates as one given the
    same values by keyword; given both it is refused."""
    import pickle
    from vo2sim.task import make_settings
    s = make_settings(load_W=11.0, num_cycles=1, relative_tolerance=3e-6, absolute_tolerance=3e-6)
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.as_dict() == s.as_dict() and back is not s
    assert back != make_settings(load_W=11.0, num_cycles=1)
    P = np.tile(task.typical_parameters(), (2, 1))
    whole = task.simulate_batch(P, settings=back, threads=1)
    keywords = task.simulate_batch(P, load_W=11.0, num_cycles=1, relative_tolerance=3e-6, absolute_tolerance=3e-6,
                                   threads=1)
    np.testing.assert_array_equal(whole.metabolic_rate_W, keywords.metabolic_rate_W)
    with pytest.raises(TypeError, match="not both"):
        task.simulate_batch(P, settings=s, load_W=11.0)


def test_the_simulate_summary_reports_bound_fields_only(task):
    """vo2sim simulate --json's fields are named once, beside the bound fields: each name is a
    property of its class, and the summary carries its value (the series only when asked)."""
    from vo2sim.task import MuscleTaskResult, TaskResult, summary
    named = {TaskResult: TaskResult.summary_fields + TaskResult.summary_series + TaskResult.energy_balance_fields,
             MuscleTaskResult: MuscleTaskResult.summary_fields + MuscleTaskResult.summary_series}
    for cls, names in named.items():
        assert len(set(names)) == len(names)
        for name in names:
            assert isinstance(vars(cls).get(name), property), f"{cls.__name__}.{name}"
    r = task.simulate(task.typical_parameters(), num_cycles=1, output_interval_s=0.1)
    d, short = summary(r), summary(r, include_series=False)
    assert d["metabolic_rate_W"] == r.metabolic_rate_W and d["acceptable_kinematics"] == r.acceptable
    assert np.array_equal(d["energy_balance_J"]["ergometer_work"], r.cycle_ergometer_work_J)
    assert np.array_equal(d["per_muscle"]["VL"]["excitation"], r.per_muscle["VL"].excitation)
    assert "time_s" in d and "time_s" not in short and "excitation" not in short["per_muscle"]["VL"]
