"""The optimizers on standard functions with bounds: the known optimum within stated tolerances,
reproducible from the seed, bounds respected, and a run interrupted and resumed from its
checkpoint ends exactly as an uninterrupted one."""
import numpy as np
import pytest

from vo2sim.optimize import CMAES, Bounds, CMAOptions, GAOptions, GeneticAlgorithm, OptimizerError
from vo2sim.optimize.ga import rank_scaling, stochastic_uniform

LO, HI = -5.12, 5.12


class Recorder:
    """A batch objective that remembers every point it was given."""

    def __init__(self, f):
        self.f, self.points = f, []

    def __call__(self, X):
        self.points.append(np.array(X))
        return self.f(X), {"norm": np.linalg.norm(X, axis=1)}


def sphere(X):  # optimum 0 at x = 0.3
    return ((X - 0.3) ** 2).sum(axis=1)


def rastrigin(X):  # optimum 0 at x = 0, many local minima at integers
    return 10 * X.shape[1] + (X ** 2 - 10 * np.cos(2 * np.pi * X)).sum(axis=1)


def bounds(d):
    return Bounds.of([LO] * d, [HI] * d)


def test_ga_finds_the_sphere_optimum_within_bounds():
    rec = Recorder(sphere)
    r = GeneticAlgorithm(bounds(5), GAOptions(max_generations=200), seed=3).run(rec)
    assert r.cost_best < 1e-8
    np.testing.assert_allclose(r.x_best, 0.3, atol=1e-4)
    allx = np.vstack(rec.points)
    assert allx.min() >= LO and allx.max() <= HI
    assert r.extras_best["norm"] == pytest.approx(np.linalg.norm(r.x_best))


def test_ga_finds_the_rastrigin_global_optimum():
    r = GeneticAlgorithm(bounds(5), GAOptions(population_size=100, max_generations=300), seed=3).run(Recorder(rastrigin))
    assert r.cost_best < 1e-6
    np.testing.assert_allclose(r.x_best, 0.0, atol=1e-4)


def shifted_sphere(X):  # unconstrained optimum at x = 7 in every coordinate: outside [LO, HI]
    return ((X - 7.0) ** 2).sum(axis=1)


@pytest.mark.parametrize("make", [
    lambda b: GeneticAlgorithm(b, GAOptions(max_generations=150), seed=2),
    lambda b: CMAES(b, CMAOptions(), seed=2),
], ids=["ga", "cmaes"])
def test_an_optimum_on_the_bounds_is_reached_without_leaving_them(make):
    """With the minimum outside the box the bounded optimum is the upper corner, x = HI in every
    coordinate, cost 5 (7 - 5.12)^2 = 17.672; the optimizers must reach it from inside and never
    evaluate outside (a method that clipped nothing would find x = 7)."""
    rec = Recorder(shifted_sphere)
    r = make(bounds(5)).run(rec)
    np.testing.assert_allclose(r.x_best, HI, atol=1e-3)
    assert r.cost_best == pytest.approx(5 * (7.0 - HI) ** 2, rel=1e-3)
    allx = np.vstack(rec.points)
    assert allx.min() >= LO and allx.max() <= HI


def test_ga_gaussian_mutation_and_intermediate_crossover_also_converge():
    o = GAOptions(max_generations=200, mutation="gaussian", crossover="intermediate")
    r = GeneticAlgorithm(bounds(3), o, seed=1).run(Recorder(sphere))
    assert r.cost_best < 1e-3


def test_cmaes_finds_the_sphere_and_rastrigin_optima():
    r = CMAES(bounds(5), CMAOptions(), seed=3).run(Recorder(sphere))
    assert r.cost_best < 1e-10
    np.testing.assert_allclose(r.x_best, 0.3, atol=1e-5)
    # Rastrigin needs a large population for CMA-ES to see past the local minima.
    r = CMAES(bounds(3), CMAOptions(population_size=200, sigma0=0.3), seed=2).run(Recorder(rastrigin))
    assert r.cost_best < 1e-8
    np.testing.assert_allclose(r.x_best, 0.0, atol=1e-4)


@pytest.mark.parametrize("make", [
    lambda seed: GeneticAlgorithm(bounds(4), GAOptions(population_size=20, max_generations=15), seed=seed),
    lambda seed: CMAES(bounds(4), CMAOptions(max_generations=15), seed=seed),
])
def test_same_seed_same_result_and_another_seed_another_path(make):
    a = make(5).run(Recorder(rastrigin))
    b = make(5).run(Recorder(rastrigin))
    c = make(6).run(Recorder(rastrigin))
    assert a.cost_best == b.cost_best and np.array_equal(a.x_best, b.x_best)
    assert not np.array_equal(a.x_best, c.x_best)


class Interrupt(Exception):
    pass


@pytest.mark.parametrize("make", [
    lambda: GeneticAlgorithm(bounds(4), GAOptions(population_size=20, max_generations=12), seed=7),
    lambda: CMAES(bounds(4), CMAOptions(max_generations=12), seed=7),
])
def test_a_resumed_run_ends_as_an_uninterrupted_one(make, tmp_path):
    whole = make().run(Recorder(rastrigin))
    ck = str(tmp_path / "ck.json")

    def stop_at_5(rec):
        if rec.generation == 5:
            raise Interrupt()
    with pytest.raises(Interrupt):
        make().run(Recorder(rastrigin), checkpoint=ck, progress=stop_at_5)
    rec = Recorder(rastrigin)
    resumed = make().run(rec, checkpoint=ck, resume=True)
    assert resumed.cost_best == whole.cost_best and np.array_equal(resumed.x_best, whole.x_best)
    assert resumed.generations == whole.generations and resumed.evaluations == whole.evaluations
    assert len(rec.points) == whole.generations - 5  # no completed generation was repeated
    assert [h.best_cost for h in resumed.history] == [h.best_cost for h in whole.history]
    # The same history either way: every generation's costs and extras, the population only for
    # the last (so that the checkpoint grows by costs, not by parameter vectors).
    for a, b in zip(resumed.history, whole.history):
        assert np.array_equal(a.costs, b.costs) and np.array_equal(a.extras["norm"], b.extras["norm"])
        assert np.array_equal(a.population, b.population)
    assert all(h.population.size == 0 for h in whole.history[:-1])
    assert whole.history[-1].population.shape[1] == 4
    import json
    doc = json.loads(open(ck).read())
    assert [len(h["population"]) for h in doc["history"]][:-1] == [0] * (len(doc["history"]) - 1)


def test_a_checkpoint_from_other_settings_is_refused(tmp_path):
    ck = str(tmp_path / "ck.json")
    GeneticAlgorithm(bounds(2), GAOptions(population_size=10, max_generations=2), seed=1).run(Recorder(sphere), checkpoint=ck)
    with pytest.raises(OptimizerError, match="other settings"):
        GeneticAlgorithm(bounds(2), GAOptions(population_size=12, max_generations=2), seed=1).run(
            Recorder(sphere), checkpoint=ck, resume=True)


def test_matlab_rank_scaling_and_stochastic_uniform_selection():
    s = rank_scaling(np.array([3.0, 1.0, 2.0]), 6.0)
    raw = np.array([1 / np.sqrt(3), 1.0, 1 / np.sqrt(2)])
    np.testing.assert_allclose(s, raw * 6 / raw.sum())
    # Equal expectations pick each individual equally often.
    picks = stochastic_uniform(np.ones(5), 10, np.random.default_rng(0))
    assert np.bincount(picks, minlength=5).tolist() == [2] * 5


def test_a_cmaes_start_is_evaluated_first_so_a_run_never_ends_worse():
    """Rastrigin in 6 dimensions from its global optimum with a large step: every sampled point
    is worse than the start, and the start is still the result."""
    x0 = np.zeros(6)
    rec = Recorder(rastrigin)
    r = CMAES(bounds(6), CMAOptions(population_size=6, sigma0=0.5, max_generations=2), seed=1).run(rec, x0=x0)
    assert any(np.all(p == 0.0) for p in rec.points[0])
    assert r.cost_best == 0.0


def test_a_cmaes_start_near_the_bounds_is_evaluated_as_given():
    """pycma's BoundTransform does not map an injected point near the bounds back exactly; the
    start is evaluated as given anyway, so a start at the optimum is the result, exactly."""
    b = bounds(6)
    x0 = b.lower + np.array([1e-3, 0.999, 0.5, 2e-4, 0.9995, 0.3]) * b.width
    rec = Recorder(lambda X: np.sum((X - x0) ** 2, axis=1))
    r = CMAES(b, CMAOptions(population_size=6, sigma0=0.05, max_generations=2), seed=1).run(rec, x0=x0)
    assert any(np.array_equal(p, x0) for p in rec.points[0])
    assert r.cost_best == 0.0 and np.array_equal(r.x_best, x0)
    assert r.evaluations == 2 * 6 + 1  # one more than the two generations: the start


@pytest.mark.parametrize("options,match", [
    (GAOptions(population_size=1), "population_size"),
    (GAOptions(population_size=10, elite_count=10), "elite_count"),
    (GAOptions(crossover_fraction=1.5), "crossover_fraction"),
    (GAOptions(crossover="single"), "crossover"),
    (GAOptions(mutation="uniform"), "mutation"),
])
def test_bad_ga_options_are_named(options, match):
    with pytest.raises(OptimizerError, match=match):
        GeneticAlgorithm(bounds(2), options)


def test_bad_bounds_and_seeds_are_named():
    with pytest.raises(OptimizerError, match="bounds"):
        Bounds.of([0, 1], [1, 0])
    with pytest.raises(OptimizerError, match="seed"):
        CMAES(bounds(2), seed=-1)
    with pytest.raises(OptimizerError, match="sigma0"):
        CMAES(bounds(2), CMAOptions(sigma0=2.0))


def test_cmaes_stops_where_its_best_stops_improving_by_the_stall_tolerance():
    """On 1 + 0.1 |x - 0.3|^2 the best falls by percents, then by less: a run with
    stall_generations = 8 and stall_tolerance = 0.5 % is the run without the rule, generation
    for generation, up to the first generation whose best is within 0.5 % of the best 8
    generations before (found here in the free run's history), where it stops."""
    def shallow(X):
        return 1.0 + 0.1 * sphere(X)
    b = bounds(4)
    free = CMAES(b, CMAOptions(max_generations=80, function_tolerance=0), seed=5).run(Recorder(shallow))
    best = [h.best_cost for h in free.history]
    expected = next(g for g in range(9, len(best) + 1) if best[g - 9] - best[g - 1] <= 0.005 * best[g - 1])
    assert 20 < expected < free.generations, "the test needs a stall well inside the free run"
    r = CMAES(b, CMAOptions(max_generations=80, function_tolerance=0, stall_generations=8, stall_tolerance=0.005),
              seed=5).run(Recorder(shallow))
    assert r.stop_reason.startswith("stalled") and r.generations == expected
    assert [h.best_cost for h in r.history] == best[:expected]


def test_an_infeasible_cost_stalls_on_its_violation_not_on_its_offset():
    """A constrained cost offset + violation, never feasible: measured against the offset 1e6
    every improvement is below 0.5 % and the run stalls at the first window; measured on the
    violation (infeasible_offset = 1e6) the falling violation is progress and the run goes on."""
    def violated(X):
        return 1e6 + 1.0 + 100 * sphere(X)
    b = bounds(4)
    o = dict(max_generations=60, function_tolerance=0, stall_generations=10, stall_tolerance=0.005)
    raw = CMAES(b, CMAOptions(**o), seed=2).run(Recorder(violated))
    assert raw.stop_reason.startswith("stalled") and raw.generations == 11
    on_violation = CMAES(b, CMAOptions(**o, infeasible_offset=1e6), seed=2).run(Recorder(violated))
    v = np.array([h.best_cost for h in on_violation.history]) - 1e6
    assert on_violation.generations > 11
    # Wherever it ran on past a full window, the violation had fallen by more than 0.5 %.
    for g in range(11, on_violation.generations):
        assert v[g - 11] - v[g - 1] > 0.005 * v[g - 1]


def test_becoming_feasible_within_the_window_is_progress():
    """Infeasible (1e6 + a violation that never moves) until the first point inside a ball,
    then feasible: the window that spans the change does not stop the run."""
    def step(X):
        d = sphere(X)
        return np.where(d < 0.5, d + 10.0, 1e6 + 3.0)
    b = bounds(3)
    r = CMAES(b, CMAOptions(max_generations=200, function_tolerance=0, stall_generations=5, infeasible_offset=1e6),
              seed=1).run(Recorder(step))
    best = np.array([h.best_cost for h in r.history])
    feasible_from = int(np.argmax(best < 1e6))
    assert best[0] >= 1e6 and feasible_from > 0, "the test needs a run that starts infeasible"
    # The violation never moves, so without the feasibility exception the run would have stopped
    # at generation 6 whenever it became feasible later than that.
    assert r.generations > feasible_from + 1
