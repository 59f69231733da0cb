"""The prediction pipeline (vo2sim predict) end to end on tiny budgets: schema-valid results, the
winners re-simulated at a tight tolerance, the search's tolerance and margin, an established
energetics model, the costs and the report (its images load in headless Chromium)."""

import json
import os

import numpy as np
import pytest

import vo2sim
from conftest import assert_images_load_in_chromium
from vo2sim.evaluate import TaskSpec
from vo2sim.predict import PredictSettings, predict
from vo2sim.study import vo2_from_rates
from predict_helpers import TINY, tiny_run, validate  # noqa: F401 (tiny_run: a fixture)


def test_vo2_conversion_is_the_studys():
    # 335 W per L/min; +0.115 L/min outside the leg; +0.07 L/min resting knee extensors.
    pul, ke = vo2_from_rates(335.0, 67.0)
    assert pul == pytest.approx(1.115) and ke == pytest.approx(0.27)


def test_results_are_schema_valid_and_consistent(tiny_run):
    out, doc = tiny_run
    on_disk = json.loads((out / "results.json").read_text())
    validate(on_disk)
    assert [l["load_W"] for l in on_disk["loads"]] == [0.0, 23.5]
    for l in on_disk["loads"]:
        assert len(l["trials"]) == 2 and len(l["parameters"]) == 39
        assert l["metabolic_rate_W"] == pytest.approx(sum(m["metabolic_rate_W"] for m in l["per_muscle"].values()))
        quad = sum(l["per_muscle"][c]["metabolic_rate_W"] for c in ("VL", "VI", "VM", "RF"))
        assert l["vo2_knee_extensors_L_min"] == pytest.approx(quad / 335 + 0.07)
        assert l["vo2_pulmonary_rise_L_min"] == pytest.approx(l["metabolic_rate_W"] / 335 + 0.115)
        ok = [t for t in l["trials"] if t["acceptable"]]
        win = next(t for t in l["trials"] if t["trial"] == l["winning_trial"])
        if ok:  # the lowest-energy acceptable trial wins
            assert win["metabolic_rate_W"] == min(t["metabolic_rate_W"] for t in ok)
        else:   # none acceptable: the closest, flagged
            assert not l["search"]["acceptable"]
            assert win["movement_error_deg2s"] == min(t["movement_error_deg2s"] for t in l["trials"])
        for t in l["trials"]:
            # Population 4 per generation, and the start (the typical set) evaluated as given.
            assert t["evaluations"] == 4 * t["generations"] + 1 and t["generations"] == 2
    # Distinct seeds per trial and load.
    seeds = [t["seed"] for l in on_disk["loads"] for t in l["trials"]]
    assert len(set(seeds)) == len(seeds)


def test_the_prediction_is_the_winner_simulated_at_a_tight_tolerance_beside_the_searchs_numbers(tiny_run):
    """A load's rates come from its winner re-simulated at 1e-8 (an independent call of the
    engine here), not the search's tolerance; the search's numbers are kept in `search`."""
    from vo2sim import KneeTask
    _, doc = tiny_run
    task = KneeTask()
    for l in doc["loads"]:
        win = next(t for t in l["trials"] if t["trial"] == l["winning_trial"])
        assert l["winner_tolerance"] == 1e-8
        assert l["search"] == {"metabolic_rate_W": win["metabolic_rate_W"],
                               "movement_error_deg2s": win["movement_error_deg2s"], "acceptable": win["acceptable"]}
        tight = task.simulate(np.asarray(l["parameters"]), load_W=l["load_W"], num_cycles=TINY.num_cycles,
                              relative_tolerance=1e-8, absolute_tolerance=1e-8)
        assert l["metabolic_rate_W"] == pytest.approx(tight.metabolic_rate_W, rel=1e-9)
        assert l["movement_error_deg2s_per_cycle"] == pytest.approx(list(tight.movement_error_deg2s_per_cycle),
                                                                    rel=1e-9)
        # Acceptable as the study judges it, on the prediction's own motion: its last cycle's
        # error against the study's 5 deg^2 s, whatever the search saw.
        assert l["acceptable"] is bool(tight.movement_error_deg2s_per_cycle[-1] <= 5.0)
        # The search's own rate is the same motion at the task's tolerance: close, not equal.
        assert win["metabolic_rate_W"] == pytest.approx(tight.metabolic_rate_W, rel=0.02)


def test_the_search_runs_at_its_search_tolerance(tmp_path):
    """search_tolerance sets CVODE's tolerances of the search's simulations: the winner's search
    rate is an independent simulation of it at that tolerance (to round-off), not at the
    engine's default, and the prediction is still its 1e-8 re-simulation."""
    from vo2sim import KneeTask
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4, max_generations=1,
                        num_cycles=1, start="typical", sigma0=0.05, search_tolerance=1e-6)
    doc = predict(s, str(tmp_path / "out"), log=open(os.devnull, "w"))
    validate(json.loads((tmp_path / "out" / "results.json").read_text()))
    assert doc["settings"]["search_tolerance"] == 1e-6
    l = doc["loads"][0]
    p = np.asarray(l["parameters"])
    task = KneeTask()
    at = {tol: task.simulate(p, load_W=23.5, num_cycles=1, relative_tolerance=tol, absolute_tolerance=tol,
                             output_interval_s=0) for tol in (1e-6, 3e-5, 1e-8)}
    assert l["search"]["metabolic_rate_W"] == pytest.approx(at[1e-6].metabolic_rate_W, rel=1e-12)
    assert l["search"]["metabolic_rate_W"] != at[3e-5].metabolic_rate_W  # the engine's default was not used
    assert l["metabolic_rate_W"] == pytest.approx(at[1e-8].metabolic_rate_W, rel=1e-12)


def test_the_acceptance_margin_tightens_the_searchs_limit_only():
    """With acceptance_margin m the search's constrained cost counts a set acceptable up to
    (1 - m) x 5 deg^2 s: of errors 4.0, 4.6 and 5.2 deg^2 s at m = 0.1 (limit 4.5) only the first
    costs its rate, the others 1e6 + their error; at m = 0 the study's 5.0 keeps the second."""
    from vo2sim.predict.objective import TrialObjective

    def evaluate(X, settings):
        n = len(X)
        return {"movement_error": np.array([[4.0], [4.6], [5.2]])[:n], "metabolic_rate_W": np.array([50.0, 40.0, 30.0])[:n],
                "muscle_metabolic_rate_W": np.zeros((n, 13)), "ergometer_mean_power_W": np.zeros(n),
                "status": np.zeros(n, dtype=int), "errors": [""] * n}
    X = np.zeros((3, 12))
    cost, _ = TrialObjective(evaluate, PredictSettings(acceptance_margin=0.1), 23.5, [0, 1, 2, 3])(X)
    np.testing.assert_array_equal(cost, [50.0, 1e6 + 4.6, 1e6 + 5.2])
    cost, _ = TrialObjective(evaluate, PredictSettings(), 23.5, [0, 1, 2, 3])(X)
    np.testing.assert_array_equal(cost, [50.0, 40.0, 1e6 + 5.2])


@pytest.mark.parametrize("name,value", [("search_tolerance", 0.0), ("search_tolerance", 1.0),
                                        ("search_tolerance", "1e-6"), ("acceptance_margin", -0.01),
                                        ("acceptance_margin", 0.6), ("acceptance_margin", float("nan"))])
def test_search_tolerance_and_acceptance_margin_out_of_range_are_refused(name, value):
    with pytest.raises(vo2sim.InvalidParameterError, match=f"predict: invalid {name} = "):
        PredictSettings(**{name: value}).validate()


def test_an_established_energetics_model_is_what_is_minimized_and_reported(tmp_path):
    """--energetics bhargava2004: the trials' energies, the prediction and its VO2 are the
    Bhargava 2004 rates, checked against a separate simulation of the winner (C++ quadrature)
    and the model evaluated after the fact on its sampled states (within 1 %)."""
    from vo2sim.energetics_models import evaluate_task_result
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4, max_generations=1,
                        num_cycles=1, start="typical", sigma0=0.05)
    doc = predict(s, str(tmp_path / "out"), spec=TaskSpec(established="bhargava2004"),
                  log=open(os.devnull, "w"))
    validate(json.loads((tmp_path / "out" / "results.json").read_text()))
    l = doc["loads"][0]
    assert l["energetics_model"] == "bhargava2004" and doc["settings"]["established_energetics"] == "bhargava2004"
    task = vo2sim.KneeTask()
    r = task.simulate(np.asarray(l["parameters"]), load_W=23.5, num_cycles=1, output_interval_s=1e-3,
                      relative_tolerance=1e-8, absolute_tolerance=1e-8)  # the winner's tolerance
    post_hoc = evaluate_task_result(task, r, models=("bhargava2004",)).total_W["bhargava2004"]
    assert l["metabolic_rate_W"] == pytest.approx(post_hoc, rel=0.01)
    assert l["tsianos2012_metabolic_rate_W"] == pytest.approx(r.metabolic_rate_W, rel=1e-6)
    assert l["metabolic_rate_W"] != pytest.approx(l["tsianos2012_metabolic_rate_W"], rel=1e-3)
    win = l["trials"][0]  # what the search minimized: the same model at the task's tolerance
    assert win["metabolic_rate_W"] == l["search"]["metabolic_rate_W"]
    assert win["metabolic_rate_W"] == pytest.approx(l["metabolic_rate_W"], rel=0.02)
    assert l["vo2_pulmonary_rise_L_min"] == pytest.approx(l["metabolic_rate_W"] / 335 + 0.115)


def test_every_report_image_loads_in_headless_chromium(tiny_run, tmp_path):
    out, _ = tiny_run
    assert_images_load_in_chromium((out / "report.html").read_text(), tmp_path, at_least=6)


def test_the_report_opens_with_the_answer(tiny_run):
    """VO2 against load with the measured data first, then the table of loads, then how it was
    computed and the detail."""
    out, doc = tiny_run
    page = (out / "report.html").read_text()
    first_image = page.index("<img ")
    assert page[first_image:].startswith("<img alt='Knee-extensor VO2 against load'")
    at = [page.index(t) for t in ("Pulmonary VO2 rise against load", "<h2>The prediction per load</h2>",
                                  "<h2>How it was computed</h2>", "<h2>Trials per load</h2>", "Convergence per load")]
    assert first_image < at[0] and at == sorted(at)
    table = page[at[1]:at[2]]
    for l in doc["loads"]:
        assert f"<td>{l['vo2_knee_extensors_L_min']:.3f}</td>" in table


def test_quadriceps_only_leaves_the_other_nine_muscles_unexcited(tmp_path):
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4, max_generations=2,
                        num_cycles=1, start="typical", sigma0=0.05, quadriceps_only=True)
    doc = predict(s, str(tmp_path / "q"), log=open(os.devnull, "w"))
    validate(json.loads((tmp_path / "q" / "results.json").read_text()))
    task = vo2sim.KneeTask()
    p = np.asarray(doc["loads"][0]["parameters"])
    assert p.shape == (39,)
    amplitudes = dict(zip(task.muscle_codes, p[0::3]))
    assert all(amplitudes[c] == 0.0 for c in task.muscle_codes if c not in ("VL", "VI", "VM", "RF"))
    assert all(amplitudes[c] > 0.0 for c in ("VL", "VI", "VM", "RF"))
    # Re-simulating the winner (39 parameters, nine zero amplitudes) gives the recorded rates:
    # the search's (12 parameters) at the task's tolerance, the prediction at the winner's.
    r = task.simulate(p, load_W=23.5, num_cycles=1)
    assert doc["loads"][0]["search"]["metabolic_rate_W"] == pytest.approx(r.metabolic_rate_W, rel=1e-9)
    r = task.simulate(p, load_W=23.5, num_cycles=1, relative_tolerance=1e-8, absolute_tolerance=1e-8)
    assert doc["loads"][0]["metabolic_rate_W"] == pytest.approx(r.metabolic_rate_W, rel=1e-9)


def test_the_weighted_cost_is_movement_error_plus_ew_times_energy(tmp_path):
    """The study's form, checked on every trial's recorded numbers: cost = error + Ew x rate."""
    s = PredictSettings(loads_W=(23.5,), trials=2, optimizer="cmaes", population_size=4, max_generations=2,
                        num_cycles=1, start="typical", sigma0=0.05, cost="weighted", energy_weight=0.05)
    doc = predict(s, str(tmp_path / "w"), log=open(os.devnull, "w"))
    for t in doc["loads"][0]["trials"]:
        assert t["cost"] == pytest.approx(t["movement_error_deg2s"] + 0.05 * t["metabolic_rate_W"], rel=1e-12)
        assert t["best_cost_per_generation"][-1] == pytest.approx(t["cost"], rel=1e-12)


def test_a_trials_engine_settings_are_made_once_and_carry_the_search_tolerance():
    """The objective hands every population the same typed KneeTaskSettings, made and checked once
    for its trial: the load, the run's cycles and the search tolerance as CVODE's tolerances."""
    from vo2sim.predict.objective import TrialObjective
    from vo2sim.task import KneeTaskSettings
    seen = []

    def evaluate(X, settings):
        seen.append(settings)
        n = len(X)
        return {"movement_error": np.full((n, 1), 4.0), "metabolic_rate_W": np.full(n, 50.0),
                "muscle_metabolic_rate_W": np.zeros((n, 13)), "ergometer_mean_power_W": np.zeros(n),
                "status": np.zeros(n, dtype=int), "errors": [""] * n}
    objective = TrialObjective(evaluate, PredictSettings(num_cycles=2, search_tolerance=3e-6), 35.5, [0, 1, 2, 3])
    objective(np.zeros((2, 12)))
    objective(np.zeros((3, 12)))
    assert len(seen) == 2 and seen[0] is seen[1] and isinstance(seen[0], KneeTaskSettings)
    s = seen[0]
    assert (s.load_W, s.num_cycles, s.relative_tolerance, s.absolute_tolerance) == (35.5, 2, 3e-6, 3e-6)
    assert TrialObjective(evaluate, PredictSettings(), 0.0, [0]).task_settings.relative_tolerance == \
        KneeTaskSettings().relative_tolerance  # no search tolerance: the engine's default
