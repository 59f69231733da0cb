"""The continuation start (docs/predict.md, "The pipeline"): the order the loads are visited in,
each load's start among the typical set, the finished winners and their interpolation, and what
a continuation run records."""

import io
import json
import math
import os

import numpy as np
import pytest

import vo2sim
from conftest import ROOT
from vo2sim.evaluate import TaskSpec
from vo2sim.predict import PredictSettings, predict
from vo2sim.reports.report import write_report
from predict_helpers import validate


class _StubEvaluator:
    """An evaluator with designed outcomes: set i gets movement error err[i] and rate E[i]."""

    def __init__(self, err, E):
        self.err, self.E = np.asarray(err, float), np.asarray(E, float)

    def __call__(self, X, settings):
        n = len(X)
        return {"movement_error": np.tile(self.err[:n, None], (1, 2)), "metabolic_rate_W": self.E[:n],
                "muscle_metabolic_rate_W": np.zeros((n, 13)), "ergometer_mean_power_W": np.zeros(n),
                "status": np.zeros(n, dtype=int), "errors": [""] * n}


@pytest.mark.parametrize("err,E,chosen", [
    ([12.0, 3.0, 4.0], [90.0, 150.0, 120.0], 2),   # the acceptable ones first, then the cheaper
    ([12.0, 30.0, 7.0], [90.0, 50.0, 200.0], 2),   # none acceptable: the smallest movement error
    ([3.0, 4.0, 2.0], [100.0, 100.0, 100.0], 0),   # a tie: the typical set
])
def test_a_continuation_start_is_the_cheapest_candidate_at_the_load(err, E, chosen):
    """choose_start scores the typical set and the earlier winners with the constrained cost
    (acceptable, <= 5 deg^2 s, before not; then energy) and starts from the best."""
    from vo2sim.predict import choose_start
    task = vo2sim.KneeTask()
    winners = [(0.0, np.full(39, 0.1)), (11.0, np.full(39, 0.2))]
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", start="continuation")
    x, record = choose_start(task, _StubEvaluator(err, E), s, 23.5, winners)
    assert [c["start"] for c in record["candidates"]] == ["typical", "winner at 0 W", "winner at 11 W"]
    assert record["chosen"] == record["candidates"][chosen]["start"]
    np.testing.assert_array_equal(x, [task.typical_parameters(), winners[0][1], winners[1][1]][chosen])


class _LoadStub:
    """An evaluator whose movement error depends only on the load (err_at[load]), recording
    every set it is given."""

    def __init__(self, err_at):
        self.err_at, self.seen = err_at, []

    def __call__(self, X, settings):
        self.seen.append((settings.load_W, np.array(X)))
        return _StubEvaluator(np.full(len(X), self.err_at[settings.load_W]), np.full(len(X), 100.0))(X, settings)


@pytest.mark.parametrize("loads,err_at,expected", [
    # The typical set does best at 23.5 W: there first, then the extremes, then each middle:
    # 35.5 W lies nearer the middle of 23.5-47 (0.25 W off) than 11 W does of 0-23.5 (0.75 W off).
    ((0.0, 11.0, 23.5, 35.5, 47.0), {0.0: 207.0, 11.0: 36.0, 23.5: 12.7, 35.5: 28.0, 47.0: 50.0},
     [23.5, 0.0, 47.0, 35.5, 11.0]),
    # Best at an extreme: after both extremes, 23.5 W halves 0-47 exactly, then as above.
    ((0.0, 11.0, 23.5, 35.5, 47.0), {0.0: 3.0, 11.0: 36.0, 23.5: 12.7, 35.5: 28.0, 47.0: 50.0},
     [0.0, 47.0, 23.5, 35.5, 11.0]),
    # The sensitivity loads, in any order given; a tie goes to the lower load.
    ((23.5, 0.0, 11.0), {0.0: 20.0, 11.0: 36.0, 23.5: 12.7}, [23.5, 0.0, 11.0]),
    ((0.0, 11.0, 23.5), {0.0: 12.7, 11.0: 12.7, 23.5: 12.7}, [0.0, 23.5, 11.0]),
    ((23.5,), {23.5: 12.7}, [23.5]),
    # Equal fractions of their gaps (10 and 30 W both mid-gap): the lower load first.
    ((0.0, 10.0, 20.0, 30.0, 40.0), {0.0: 50.0, 10.0: 40.0, 20.0: 10.0, 30.0: 40.0, 40.0: 50.0},
     [20.0, 0.0, 40.0, 10.0, 30.0]),
])
def test_continuation_visits_the_typical_sets_best_load_then_the_extremes_then_the_middles(loads, err_at, expected):
    from vo2sim.predict import continuation_order
    task = vo2sim.KneeTask()
    s = PredictSettings(loads_W=loads, trials=1, optimizer="cmaes", start="continuation")
    stub = _LoadStub(err_at)
    order, record = continuation_order(task, stub, s)
    assert [loads[i] for i in order] == expected == record["order_W"]
    assert record["order"] == order
    # The constrained cost: the rate (100 W here) if acceptable (<= 5 deg^2 s), else 1e6 + error.
    assert record["typical_set_cost"] == [100.0 if err_at[w] <= 5 else 1e6 + err_at[w] for w in loads]
    assert all(np.array_equal(X, [task.typical_parameters()]) for _, X in stub.seen)


def test_the_study_loads_are_visited_from_23p5_W_outward():
    """The order docs/predict.md reports for the study's loads, from the typical set's own
    simulations: it scores best at 23.5 W (12.7 deg^2 s; scripts/benchmarks/time_knee_task.cpp
    prints the same C++ simulation's 12.72)."""
    from vo2sim.evaluate import make_evaluator
    from vo2sim.predict import continuation_order
    ev = make_evaluator(None, TaskSpec())
    try:
        order, record = continuation_order(vo2sim.KneeTask(), ev, PredictSettings(start="continuation"))
    finally:
        ev.close()
    assert record["order_W"] == [23.5, 0.0, 47.0, 35.5, 11.0]
    assert record["typical_set_cost"][2] == pytest.approx(1e6 + 12.72, abs=0.01)


def test_a_load_between_two_finished_loads_may_start_from_their_interpolation():
    from vo2sim.predict import choose_start, interpolate_parameters
    task = vo2sim.KneeTask()
    p0, p47, p23 = np.full(39, 0.1), np.full(39, 0.3), np.full(39, 0.2)
    s = PredictSettings(loads_W=(11.0,), trials=1, optimizer="cmaes", start="continuation")
    stub = _StubEvaluator([12.0, 30.0, 7.0, 40.0, 2.0], [100.0] * 5)  # the interpolation scores best
    x, record = choose_start(task, stub, s, 11.0, [(0.0, p0), (47.0, p47), (23.5, p23)])
    # Between the nearest finished loads on either side, 0 and 23.5 W.
    assert [c["start"] for c in record["candidates"]] == [
        "typical", "winner at 0 W", "winner at 47 W", "winner at 23.5 W",
        "interpolated between the winners at 0 and 23.5 W"]
    assert record["chosen"] == record["candidates"][4]["start"]
    np.testing.assert_array_equal(x, interpolate_parameters(p0, p23, 11.0 / 23.5, task.period_s))
    # No interpolation without finished loads on both sides.
    _, record = choose_start(task, stub, s, 50.0, [(0.0, p0), (47.0, p47)])
    assert not any(c["start"].startswith("interpolated") for c in record["candidates"])


def test_interpolating_the_quick_presets_winners_makes_the_task_at_11_W():
    """The measurement behind the interpolated start (docs/predict.md): at 11 W the winners of
    0 and 23.5 W each miss the task, their interpolation makes it."""
    from vo2sim.predict import interpolate_parameters
    task = vo2sim.KneeTask()
    w = json.loads((ROOT / "tests" / "data" / "quick_preset_winners.json").read_text())["winners"]
    p0, p23 = np.array(w["0"]), np.array(w["23.5"])
    X = np.array([p0, p23, interpolate_parameters(p0, p23, 11.0 / 23.5, task.period_s)])
    err = task.simulate_batch(X, load_W=11.0).movement_error_deg2s_per_cycle[:, -1]
    assert err[0] > 40 and err[1] > 20, err   # 45.9 and 24.0 deg^2 s when measured
    assert err[2] <= 5.0, err                  # 2.4 deg^2 s: acceptable


def test_interpolated_parameters_take_the_shorter_way_round_the_cycle():
    from vo2sim.predict import interpolate_parameters
    a, b = [0.2, 0.45, 0.3], [0.4, -0.45, 0.5]  # onsets 0.1 s apart across the wrap at T/2
    np.testing.assert_allclose(interpolate_parameters(a, b, 0.5, 1.0), [0.3, 0.5, 0.4], atol=1e-15)
    np.testing.assert_allclose(interpolate_parameters(a, b, 0.25, 1.0), [0.25, 0.475, 0.35], atol=1e-15)
    np.testing.assert_allclose(interpolate_parameters(a, b, 0.75, 1.0), [0.35, -0.475, 0.45], atol=1e-15)
    np.testing.assert_allclose(interpolate_parameters(a, b, 0.0, 1.0), a, atol=1e-15)
    np.testing.assert_allclose(interpolate_parameters(a, b, 1.0, 1.0), b, atol=1e-15)
    # Without the wrap: plain linear; and amplitude and duration stay within their bounds.
    np.testing.assert_allclose(interpolate_parameters([0.8, 0.1, 0.9], [1.0, 0.3, 1.0], 0.5, 1.0), [0.9, 0.2, 0.95])
    np.testing.assert_allclose(interpolate_parameters([0.8, 0.1, 0.9], [1.0, 0.3, 1.0], 2.0, 1.0), [1.0, 0.5, 1.0])
    np.testing.assert_allclose(interpolate_parameters([0.1, 0.0, 0.1], [0.0, 0.0, 0.0], 3.0, 2.0), [0.0, 0.0, 0.0])


def test_continuation_candidates_are_scored_by_their_own_simulation():
    """The recorded movement errors are those of independent simulations of the candidates."""
    from vo2sim.evaluate import make_evaluator
    from vo2sim.predict import choose_start
    task = vo2sim.KneeTask()
    shifted = task.typical_parameters().copy()
    shifted[2::3] = np.minimum(shifted[2::3] * 1.5, 1.0)
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", num_cycles=2, start="continuation")
    ev = make_evaluator(None, TaskSpec())
    try:
        _, record = choose_start(task, ev, s, 23.5, [(0.0, shifted)])
    finally:
        ev.close()
    r = task.simulate_batch(np.array([task.typical_parameters(), shifted]), load_W=23.5, num_cycles=2)
    np.testing.assert_array_equal([c["movement_error_deg2s"] for c in record["candidates"]],
                                  r.movement_error_deg2s_per_cycle[:, -1])


@pytest.mark.parametrize("optimizer", ["cmaes", "ga"])
@pytest.mark.slow
def test_continuation_trials_record_their_start_in_the_results(tmp_path, optimizer):
    s = PredictSettings(loads_W=(23.5, 0.0, 11.0), trials=1, optimizer=optimizer, population_size=4,
                        max_generations=1, num_cycles=1, start="continuation")
    doc = predict(s, str(tmp_path), log=open(os.devnull, "w"))
    validate(doc)
    assert [l["load_W"] for l in doc["loads"]] == list(s.loads_W)  # reported in the order given
    # The first load visited is the one where the typical set scores best.
    cost = [math.inf if c is None else c for c in doc["continuation"]["typical_set_cost"]]
    order = doc["continuation"]["order_W"]
    assert sorted(order) == sorted(s.loads_W) and cost[s.loads_W.index(order[0])] == min(cost)
    by_load = {l["load_W"]: l for l in doc["loads"]}
    starts = [by_load[w]["trials"][0]["start"] for w in order]
    for k, (w, st) in enumerate(zip(order, starts)):
        names = [c["start"] for c in st["candidates"]]
        done = order[:k]
        expected = ["typical"] + [f"winner at {d:g} W" for d in done]
        if any(d < w for d in done) and any(d > w for d in done):
            a, b = max(d for d in done if d < w), min(d for d in done if d > w)
            expected.append(f"interpolated between the winners at {a:g} and {b:g} W")
        assert names == expected
    assert starts[0]["candidates"][0]["cost"] == cost[s.loads_W.index(order[0])]
    # The report says the order and, per load, where the winning trial started.
    page = open(write_report(doc, str(tmp_path / "report"))).read()
    assert "visited in the order " + ", ".join(f"{w:g}" for w in order) + " W" in page
    for st in starts:
        assert f"<td>{st['chosen']}</td>" in page
    # Either optimizer evaluates the start as given in its first generation.
    for load, st in zip((by_load[w] for w in order), starts):
        c = next(c for c in st["candidates"] if c["start"] == st["chosen"])
        assert c["movement_error_deg2s"] in load["trials"][0]["populations"][0]["movement_error_deg2s"]


def test_a_continuation_run_simulates_the_typical_set_once_per_load(tmp_path, monkeypatch):
    """The order and the start candidates both score the typical set at each load; the run
    simulates it once per load and answers the second time from memory (the same numbers)."""
    import vo2sim.predict as pr
    import vo2sim.predict.pipeline as pipeline
    from vo2sim.evaluate import LocalEvaluator
    seen = []

    class Spy(LocalEvaluator):
        def __call__(self, P, settings):
            seen.extend((settings.load_W, np.asarray(x, dtype=float).tobytes()) for x in P)
            return super().__call__(P, settings)

    monkeypatch.setattr(pipeline, "make_evaluator", lambda scheduler, spec, **options: Spy(spec))
    s = PredictSettings(loads_W=(0.0, 23.5), trials=1, optimizer="cmaes", population_size=4, max_generations=1,
                        start="continuation", sigma0=0.05)
    doc = pr.predict(s, str(tmp_path / "out"), log=io.StringIO())
    typical = vo2sim.KneeTask().typical_parameters().tobytes()
    # Once for the start selection, and once more where a trial starts from it (CMA-ES evaluates
    # its start exactly, in its first generation); before, the selection simulated it twice.
    expected = sorted(load["load_W"] for load in doc["loads"]
                      for _ in range(1 + (load["trials"][0]["start"]["chosen"] == "typical")))
    assert sorted(w for w, x in seen if x == typical) == expected
    # The remembered scores are the simulated ones: the order's record and the candidates agree.
    for li, load in enumerate(doc["loads"]):
        cand = {c["start"]: c["cost"] for c in load["trials"][0]["start"]["candidates"]}
        assert cand["typical"] == doc["continuation"]["typical_set_cost"][li]
