"""The Python API of the energetic muscle: NumPy arrays, the C++ results bound once, clear errors."""
import math

import numpy as np
import pytest

import vo2sim


def test_vastus_lateralis_from_table_derives_mass_tendon_and_lmax():
    vl = vo2sim.Muscle.from_table("VL")
    info = vl.info()
    assert info["F0_N"] == 1870.0 and info["L0_m"] == pytest.approx(0.084)
    # mass = rho F0 L0 / sigma = 1.06 g/cm^3 x (1870 N / 31.8 N/cm^2) x 8.4 cm
    assert info["mass_kg"] == pytest.approx(1.06 * 1870 / 31.8 * 8.4 / 1000, rel=1e-12)
    assert info["tendon_length_at_F0_m"] == pytest.approx(1.05 * 0.157)
    # Lmax from the OpenSim path maximum 0.274207 m: (Lpath,max - L0T L_SE*) / L0, L_SE* 0.9569
    assert info["Lmax"] == pytest.approx((0.274207 - 1.05 * 0.157 * 0.95688) / 0.084, abs=2e-4)
    assert info["num_states"] == 9


def test_isometric_returns_numpy_arrays_and_summary():
    run = vo2sim.Muscle.from_table("VL").isometric(excitation=1.0, duration_s=1.5)
    assert isinstance(run, vo2sim.MuscleTrajectory)
    # Every time series of the C++ result, at the samples; the final state is no series.
    series = run.series()
    assert {"time_s", "tendon_force_N", "activation_slow", "initial_energy_fast_J"} <= set(series)
    assert "final_state" not in series and all(a.shape == run.time_s.shape for a in series.values())
    assert isinstance(run.time_s, np.ndarray) and run.time_s.shape == run.tendon_force_N.shape
    assert run.time_s[0] == 0 and run.time_s[-1] == pytest.approx(1.5)
    s = run.summary()
    # Section 9: a fully excited lumped VL does not reach F0 (0.96 at steady state).
    assert 0.94 < s["steady_force_F0"] < 0.97
    assert s["steady_force_N"] == pytest.approx(s["steady_force_F0"] * 1870)
    assert abs(s["fascicle_length_norm"] - 1.0) < 0.01
    terms = s["activation_W"] + s["cross_bridge_W"] + s["recovery_W"] + s["basal_W"]
    assert s["metabolic_rate_W"] == pytest.approx(terms, rel=1e-12)
    assert run.muscle["energetics"] == "tsianos2012_human"
    # ~1.2 kW/kg for a fully excited 50/50 muscle with the transcribed coefficients
    # (docs/muscle_model.md, "Numeric checks").
    t = vo2sim.Muscle.from_table("VL", energetics="tsianos2012_transcribed").isometric(excitation=1.0, duration_s=1.5)
    assert t.summary()["specific_metabolic_rate_W_per_kg"] == pytest.approx(1200, rel=0.05)


def test_isovelocity_shortening_force_follows_force_velocity():
    vl = vo2sim.Muscle.from_table("VL")
    iso = vl.isometric(excitation=1.0, duration_s=2.0).summary()["steady_force_F0"]
    s = vl.isovelocity(-1.0, excitation=1.0).summary()
    assert s["reached_target_length"]
    # Fascicle shortens at about the imposed speed once the force is steady.
    assert s["fascicle_velocity_L0_per_s"] == pytest.approx(-1.0, abs=0.15)
    # Independent check: at V = -1 L0/s, FV is 0.500 (slow) and 0.645 (fast)
    # (docs/muscle_model.md, "Numeric checks").
    expected = iso * (0.5 * 0.500 + 0.5 * 0.645) / 1.0
    assert s["force_F0"] == pytest.approx(expected, rel=0.12)
    assert s["mechanical_power_W"] > 0 and 0 < s["initial_efficiency"] < 0.642  # the set's peak (0.641)


def test_workloop_summary_energy_terms_add_up():
    s = vo2sim.Muscle.from_table("VL").workloop(cycles=3).summary()["last_cycle"]
    parts = s["activation_energy_J"] + s["cross_bridge_energy_J"] + s["recovery_energy_J"]
    assert s["metabolic_energy_J"] == pytest.approx(parts, rel=1e-9)
    assert s["mechanical_work_J"] > 0
    assert s["overall_efficiency"] < s["initial_efficiency"] < 1


def test_workloop_recovery_follows_the_published_ratios():
    # Instantaneous recovery: E = (1 + r_S) E_init,S + (1 + r_F) E_init,F with r_S = 1.5 and
    # r_F = 1.0 (the transcribed set: HBPNeurorobotics/mouse_locomotion fiber.py @ 1acff0a).
    run = vo2sim.Muscle.from_table("VL", energetics="tsianos2012_transcribed").workloop(cycles=2)
    E = run.metabolic_energy_J[-1]
    assert E == pytest.approx(2.5 * run.initial_energy_slow_J[-1] + 2.0 * run.initial_energy_fast_J[-1], rel=1e-6)
    assert run.initial_energy_slow_J[-1] > 0 and run.initial_energy_fast_J[-1] > 0


def test_ramp_force_rises_with_excitation():
    s = vo2sim.Muscle.from_table("VL").ramp(ramp_duration_s=5.0).summary()
    F = np.array(s["force_F0"])
    assert np.all(np.diff(F) > -1e-3) and F[-1] > 0.8 and F[0] < 0.01


@pytest.mark.parametrize("kwargs,parameter,value", [
    (dict(F0_N=-5), "F0_N", "-5"),
    (dict(L0_m=0.0), "L0_m", "0"),
    (dict(slow_fraction=1.5), "slow_fraction", "1.5"),
    (dict(slow_fraction=-0.2), "slow_fraction", "-0.2"),
    (dict(tendon_slack_length_m=math.nan), "tendon_slack_length_m", "nan"),
])
def test_invalid_parameters_raise_value_error_naming_them(kwargs, parameter, value):
    with pytest.raises(ValueError) as err:
        vo2sim.Muscle.from_table("VL", **kwargs)
    assert isinstance(err.value, vo2sim.InvalidParameterError)
    assert err.value.parameter == parameter
    assert parameter in str(err.value) and value in str(err.value)


def test_invalid_inputs():
    vl = vo2sim.Muscle.from_table("VL")
    with pytest.raises(vo2sim.InvalidParameterError, match="excitation = nan"):
        vo2sim.Excitation.constant(math.nan)
    with pytest.raises(vo2sim.InvalidParameterError, match="excitation = nan"):
        vl.isometric(excitation=math.nan)
    with pytest.raises(vo2sim.InvalidParameterError, match="too long"):
        vl.core.calc_passive_equilibrium_fascicle_length(0.45)
    with pytest.raises(vo2sim.InvalidParameterError, match="fascicle_length_norm = 2"):
        vl.isometric(fascicle_length_norm=2.0)
    with pytest.raises(vo2sim.InvalidParameterError, match="recruitment = continuous"):
        vo2sim.Muscle.from_table("VL", recruitment="continuous")
    with pytest.raises(vo2sim.InvalidParameterError, match="muscle code = XX"):
        vo2sim.Muscle.from_table("XX")


def test_leaving_the_valid_length_range_is_an_integration_error_with_time_and_state():
    vl = vo2sim.Muscle.from_table("VL")
    with pytest.raises(vo2sim.IntegrationError) as err:
        vl.simulate(vo2sim.Excitation.constant(0.0), vo2sim.LengthTrajectory.ramp(0.25, 0.0, 0.40, 0.5), 0.6, 0.01)
    assert "valid range" in str(err.value)
    assert 0 < err.value.time_s < 0.6 and len(err.value.state) == len(err.value.state_names)


def test_missing_data_file_is_a_data_file_error():
    with pytest.raises(vo2sim.DataFileError) as err:
        vo2sim.Muscle.from_table("VL", energetics="/nonexistent/set.json")
    assert err.value.file == "/nonexistent/set.json"


def test_one_muscle_serves_many_threads_with_identical_results():
    from concurrent.futures import ThreadPoolExecutor
    vl = vo2sim.Muscle.from_table("VL")
    serial = [vl.isometric(excitation=u, duration_s=0.5).tendon_force_N for u in (0.2, 0.5, 0.8, 1.0)]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda u: vl.isometric(excitation=u, duration_s=0.5).tendon_force_N,
                                 (0.2, 0.5, 0.8, 1.0)))
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a, b)


def test_fast_fibres_with_yield_run_with_either_linear_solver(tmp_path):
    """Yield in both fibre types gives a standalone muscle five global states (x, v, U_eff and two
    yields), one more than the structured solver once allowed: both solvers run it and agree."""
    import json
    from conftest import ROOT
    db = json.loads((ROOT / "models/fiber_types/human_vm401.json").read_text())
    fast = db["fiber_types"]["fast"]
    assert fast["cY"]["value"] == 0.0
    fast["cY"] = {"value": 0.2, "source": "test: a fast yield, to exercise the fifth global state"}
    path = tmp_path / "fast_yield.json"
    path.write_text(json.dumps(db))
    m = vo2sim.Muscle.from_table("VL", fiber_types=str(path))  # lumped: x, v, U_eff, two yields
    assert "yield_fast" in m.core.state_names and "effective_excitation" in m.core.state_names
    runs = [m.isometric(excitation=0.6, duration_s=0.4, linear_solver=s) for s in ("structured_krylov", "dense")]
    a, b = (r.summary()["steady_force_N"] for r in runs)
    assert 0 < a < 1870
    assert a == pytest.approx(b, rel=1e-4)
