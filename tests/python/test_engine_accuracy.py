"""The engine's accuracy bar (vo2sim.benchmarks.accuracy), measured on a sample of its sets:
the defaults meet it, a loose tolerance does not, and its rank statistic is Kendall's tau."""
import numpy as np
import pytest
import scipy.stats

from vo2sim.benchmarks import accuracy
from vo2sim.task import KneeTask


@pytest.fixture(scope="module")
def task():
    return KneeTask()


@pytest.fixture(scope="module")
def sample(task):
    """The typical set, two uniform draws and three sets near acceptable kinematics, their
    references, and a population of 12 with its reference costs."""
    sets = accuracy.accuracy_sets(task, n_random=2, n_near=3)
    pop = accuracy.population(task, size=12)
    base = accuracy.measure(task, sets, {}, pop=pop)
    return sets, pop, base


def test_the_default_settings_meet_the_accuracy_bar(sample):
    sets, pop, base = sample
    assert base["num_compared"] == len(sets.labels) == 6 and base["num_failed"] == 0
    assert base["meets"] == {"movement_error": True, "metabolic_rate": True, "rms_knee_angle": True,
                             "no_failures": True, "ranking": True}
    w = base["worst"]
    assert w["movement_error_relative_error"] < accuracy.BAR["movement_error_relative"]
    assert abs(w["metabolic_rate_relative_error"]) < accuracy.BAR["metabolic_rate_relative"]
    assert w["rms_knee_angle_error_deg"] < accuracy.BAR["rms_knee_angle_deg"]
    assert base["population"]["same_order"] and base["population"]["kendall_tau"] == 1.0


def test_a_loose_tolerance_misses_it(task, sample):
    """The bar is not vacuous: at 1e-3 the same sets miss it."""
    sets, pop, base = sample
    loose = accuracy.measure(task, sets, {"relative_tolerance": 1e-3, "absolute_tolerance": 1e-3},
                             reference=base["reference"], pop=pop, pop_reference=base["population_reference"])
    assert not loose["meets_bar"]
    assert loose["worst"]["movement_error_relative_error"] > base["worst"]["movement_error_relative_error"]


def test_the_rank_statistic_is_kendalls_tau():
    rng = np.random.default_rng(3)
    a, b = rng.random(30), rng.random(30)
    tau, discordant = accuracy.kendall_tau(a, b)
    assert tau == pytest.approx(scipy.stats.kendalltau(a, b).statistic, abs=1e-12)
    assert accuracy.kendall_tau(a, a) == (1.0, 0)


def test_the_constrained_cost_ranks_acceptable_sets_by_rate_and_failures_last():
    from vo2sim.study import constrained_cost
    cost = constrained_cost([4.0, 6.0, 2.0, np.nan], [120.0, 90.0, 150.0, 80.0])
    assert list(np.argsort(cost)) == [0, 2, 1, 3]
    # On the 5 deg^2 s limit itself a set is acceptable.
    assert list(constrained_cost([5.0, 5.0 + 1e-12], [100.0, 100.0])) == [100.0, 1e6 + 5.0 + 1e-12]
