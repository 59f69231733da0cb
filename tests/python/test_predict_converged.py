"""The converged strategy (docs/predict.md, "Converged predictions"): restarts in the quadriceps,
the refinement in all muscles, the warm start, and the settings it cannot run."""

import dataclasses
import os

import numpy as np
import pytest

import vo2sim
from vo2sim.predict import PredictSettings, predict
from vo2sim.reports.report import write_report
from predict_helpers import validate


def test_the_converged_strategy_restarts_in_the_quadriceps_then_refines_in_all_muscles(tmp_path):
    """On a small budget (docs/predict.md, "The converged preset"): restarts in the 12
    quadriceps parameters, each with a population twice the last (IPOP) and its own seed, then
    one run in all 39 parameters that starts from the best restart's parameters, evaluated as
    given, so that it can only end as well or better; the winner is the best of them all; the
    report shows every trial against its simulations and the stopping reasons."""
    s = PredictSettings(loads_W=(23.5,), trials=2, optimizer="cmaes", strategy="converged", population_size=4,
                        max_generations=3, num_cycles=1, start="typical", restart_agreement=0.0,
                        stall_generations=2, stall_tolerance=0.5, refine_sigma0=0.01)
    doc = predict(s, str(tmp_path), log=open(os.devnull, "w"))
    write_report(doc, str(tmp_path))
    validate(doc)
    load = doc["loads"][0]
    trials = load["trials"]
    assert [t["stage"] for t in trials] == ["quadriceps", "quadriceps", "all muscles"]
    assert [t["trial"] for t in trials] == [0, 1, 2]
    assert len({t["seed"] for t in trials}) == 3
    # Generation sizes: the given start once, then 4, 8 per generation; the refinement pycma's 14.
    for t, pop in zip(trials, (4, 8, 14)):
        n = np.diff([0] + t["cumulative_evaluations"])
        assert n[0] == pop + 1 and all(n[1:] == pop) and t["cumulative_evaluations"][-1] == t["evaluations"]
        assert len(t["best_cost_per_generation"]) == t["generations"]
    task = vo2sim.KneeTask()
    others = [i for i, c in enumerate(task.muscle_codes) if c not in ("VL", "VI", "VM", "RF")]
    for t in trials[:2]:
        assert all(t["parameters"][3 * i] == 0.0 for i in others)
        assert t["stop_reason"]
    quad_best = min(trials[:2], key=lambda t: t["cost"])
    assert trials[2]["start"]["chosen"] == f"the best quadriceps run (trial {quad_best['trial']})"
    assert trials[2]["cost"] <= quad_best["cost"]
    # Its first generation holds the start, whose movement error is the best restart's.
    assert quad_best["movement_error_deg2s"] in trials[2]["populations"][0]["movement_error_deg2s"]
    ok = [t for t in trials if t["acceptable"]]
    expected = min(ok, key=lambda t: t["metabolic_rate_W"]) if ok else min(trials, key=lambda t: t["movement_error_deg2s"])
    assert load["winning_trial"] == expected["trial"]
    page = (tmp_path / "report.html").read_text()
    assert "Convergence per load" in page and "Trials per load" in page
    for t in trials:
        assert f"<td>{t['stage']} {t['trial']}</td><td>{t['evaluations']}</td>" in page


@pytest.mark.slow
def test_a_warm_started_restart_takes_the_nearest_finished_loads_step_and_covariance(tmp_path):
    """warm_start (docs/predict.md): each load's first restart after the first load begins with the
    final step size (times warm_sigma_factor, capped at sigma0) and covariance of the best restart
    at the nearest finished load; its first generation is drawn from that covariance. refine off:
    no run in all muscles."""
    s = PredictSettings(loads_W=(23.5, 11.0, 0.0), trials=2, optimizer="cmaes", strategy="converged",
                        population_size=4, max_generations=3, num_cycles=1, start="continuation", sigma0=0.1,
                        restart_agreement=0.0, stall_generations=2, stall_tolerance=0.5, refine=False,
                        warm_start=True, warm_sigma_factor=3.0)
    doc = predict(s, str(tmp_path), log=open(os.devnull, "w"))
    validate(doc)
    by_load = {l["load_W"]: l for l in doc["loads"]}
    assert all(t["stage"] == "quadriceps" for l in doc["loads"] for t in l["trials"])
    order = doc["continuation"]["order_W"]
    for i, load in enumerate(order):
        first, second = by_load[load]["trials"][:2]
        assert "warm_start" not in second
        if i == 0:
            assert "warm_start" not in first
            continue
        near = min(order[:i], key=lambda w: (abs(w - load), w))
        restarts = by_load[near]["trials"]
        ok = [t for t in restarts if t["acceptable"]]
        best = min(ok, key=lambda t: t["metabolic_rate_W"]) if ok else min(restarts, key=lambda t: t["movement_error_deg2s"])
        assert first["warm_start"]["from"] == f"trial {best['trial']} at {near:g} W"
        assert first["warm_start"]["sigma"] == min(0.1, 3.0 * best["final_state"]["sigma"])
    # The covariance reaches pycma: a CMA-ES run warm-started with a strongly correlated matrix
    # draws a first generation with that correlation (2000 samples).
    from vo2sim.optimize import CMAES, Bounds, CMAOptions
    C = [[1.0, 0.9], [0.9, 1.0]]
    seen = {}

    def objective(X):
        seen.setdefault("X", np.array(X))
        return np.sum((np.asarray(X) - 0.5) ** 2, axis=1), {}
    CMAES(Bounds.of([0.0, 0.0], [1.0, 1.0]), CMAOptions(population_size=2000, sigma0=0.02, max_generations=1,
                                                          initial_covariance=tuple(map(tuple, C))), seed=3).run(objective)
    X = seen["X"]
    assert np.corrcoef(X.T)[0, 1] == pytest.approx(0.9, abs=0.02)
    assert np.std(X[:, 0]) == pytest.approx(0.02, rel=0.05)


@pytest.mark.parametrize("change,match", [
    (dict(optimizer="ga"), "optimizer"), (dict(quadriceps_only=True), "quadriceps_only"),
    (dict(refine=1), "refine"), (dict(warm_start="yes"), "warm_start"), (dict(warm_sigma_factor=0.0), "warm_sigma_factor"),
    (dict(resting_offset="thigh_baseline"), "resting_offset"),
    (dict(start="random"), "start"), (dict(trials=1000), "trials"), (dict(restart_population_growth=0.5), "growth"),
    (dict(stall_generations=-1), "stall_generations"), (dict(refine_sigma0=0.0), "refine_sigma0")])
def test_a_converged_strategy_it_cannot_run_is_refused_with_the_setting_named(change, match):
    from vo2sim.predict import PRESETS
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(PRESETS["converged"], **change).validate()
