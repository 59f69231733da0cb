"""The decomposition of a knee-task simulation (vo2sim.analyses.decomposition, docs/validity.md) against the
physics the simulation integrates on its own: its parts add up to the task's integrated rates,
work and energy balance over the cycle, co-contraction needs an opposing muscle that spends
energy, and the fascicle ranges are in L0 and L0/s. One load, two cycles."""
import pytest

import vo2sim
from vo2sim.analyses import decomposition as dc
from vo2sim.reports.report import _decomposition_section
from vo2sim.task import QUADRICEPS

LOAD_W = 23.5
CYCLES = 2


@pytest.fixture(scope="module")
def task():
    return vo2sim.KneeTask()


def _doc(parameters, loads_W=(LOAD_W,)):
    """The parts of a results document the decomposition reads."""
    return {"settings": {"num_cycles": CYCLES, "model": None, "energetics": None, "model_json": None},
            "loads": [{"load_W": w, "parameters": list(parameters), "metabolic_rate_W": 1.0} for w in loads_W]}


@pytest.fixture(scope="module")
def typical(task):
    """The typical set (all 13 muscles excited), through the results-document path."""
    return dc.decompose_results(_doc(task.typical_parameters()), task, loads_W=(LOAD_W,))[0]


@pytest.fixture(scope="module")
def quadriceps_only(task):
    p = task.typical_parameters().reshape(-1, 3).copy()
    for j, code in enumerate(task.muscle_codes):
        if code not in QUADRICEPS:
            p[j] = 0.0
    return dc.decompose(task, p.ravel(), LOAD_W, num_cycles=CYCLES)


def test_the_decomposition_is_of_the_simulation_the_run_made(task, typical):
    tol = dc.DECOMPOSITION_TOLERANCE
    r = task.simulate(task.typical_parameters(), load_W=LOAD_W, num_cycles=CYCLES,
                      output_interval_s=dc.OUTPUT_INTERVAL_S, relative_tolerance=tol, absolute_tolerance=tol)
    assert typical.metabolic_rate_W == r.metabolic_rate_W
    assert typical.ergometer_mean_power_W == r.ergometer_mean_power_W
    assert typical.averaging_cycle == CYCLES - 1


def test_the_parts_per_muscle_fibre_type_and_term_add_up_to_the_tasks_integrated_rates(typical):
    # The slow/fast split comes from each muscle replayed alone on its simulated path length and
    # sampled every 1 ms; the task integrated its rates with the whole leg's state. They agree
    # only if the replay is the same muscle, excitation, length and start.
    assert typical.slow_W + typical.fast_W == pytest.approx(typical.metabolic_rate_W, rel=1e-3)
    spending = [m for m in typical.muscles.values() if m.metabolic_rate_W > 0.01]
    assert len(spending) >= 8  # the typical set excites every muscle, flexors too
    for m in spending:
        for term in ("activation_W", "cross_bridge_W", "recovery_W"):
            parts = getattr(m.slow, term) + getattr(m.fast, term)
            assert parts == pytest.approx(getattr(m.metabolic, term), rel=2e-3, abs=1e-3), (m.code, term)
        assert m.replay_metabolic_rate_W == pytest.approx(m.metabolic_rate_W, rel=1e-3), m.code
    # Both fibre types work in the vasti at this load (fast units are recruited above U2).
    assert typical.muscles["VL"].slow.total_W > 0 and typical.muscles["VL"].fast.total_W > 0


def test_the_muscles_work_equals_the_ergometers_plus_the_legs_energy_change(typical):
    # Work on the leg from the sampled tendon force, the path's moment arm and the knee speed,
    # against the task's integrals of the ergometer's power and the leg's energy.
    net = typical.knee_work_positive_J + typical.knee_work_negative_J
    expected = typical.ergometer_work_J + typical.mechanical_energy_change_J
    assert typical.ergometer_work_J > 5  # a loaded cycle, so the balance is not 0 = 0
    assert net == pytest.approx(expected, abs=0.01)
    for m in typical.muscles.values():
        sampled = m.musculotendon_work_positive_J + m.musculotendon_work_negative_J
        assert sampled == pytest.approx(m.musculotendon_work_J, abs=5e-3), m.code
        assert m.active_work_positive_J + m.active_work_negative_J == pytest.approx(m.active_work_J, abs=5e-3), m.code


def test_each_muscle_conserves_energy_between_its_elements(typical):
    # Work on the leg = active element + parallel element - change of the tendon's strain energy
    # and of the fascicle mass' kinetic energy: the passive parts computed here (PE1 power, the
    # tissue's strain-energy function) against the task's integrals of the first two.
    for m in typical.muscles.values():
        inside = (m.active_work_J + m.passive_element_work_J - m.tendon_energy_change_J
                  - m.fascicle_kinetic_energy_change_J)
        assert m.musculotendon_work_J == pytest.approx(inside, abs=5e-3), m.code
        assert m.viscous_work_J <= 0.0  # viscosity only dissipates


def test_co_contraction_needs_an_excited_opposing_muscle(typical, quadriceps_only):
    # Quadriceps alone: the flexors, unexcited, are still stretched and do passive work on the
    # leg, but spend no metabolic energy, so nothing is spent against the extending knee.
    flexors = [m for m in quadriceps_only.muscles.values() if m.code not in QUADRICEPS]
    assert sum(abs(m.musculotendon_work_J) for m in flexors) > 0.01
    assert quadriceps_only.antagonist_energy_J == 0.0
    # With every muscle excited, the flexors spend energy while the knee extends, and no more
    # than they spend in the whole cycle.
    flexor_energy = sum(m.metabolic_rate_W for m in typical.muscles.values() if m.code not in QUADRICEPS) * \
        typical.period_s
    assert 0.1 < typical.antagonist_energy_J <= flexor_energy
    # A muscle whose moment opposes the motion takes energy from the leg.
    for m in typical.muscles.values():
        assert m.opposing_musculotendon_work_J <= 1e-12, m.code


def test_fascicle_ranges_are_in_optimal_lengths_and_optimal_lengths_per_second(typical):
    for code in dc.FASCICLE_MUSCLES[:3]:  # the vasti shorten and lengthen every cycle
        m = typical.muscles[code]
        lo, hi = m.fascicle_length_range_L0
        vlo, vhi = m.fascicle_velocity_range_L0_per_s
        assert 0.3 <= lo < hi <= 1.64, code  # within the model's valid fascicle lengths
        assert vlo < 0 < vhi, code
        # Over one cycle the fascicle rises from its shortest to its longest at a speed of at
        # most vhi, in less than a period: velocities in m/s (0.08-0.09 m per L0) would fail.
        assert hi - lo <= vhi * typical.period_s, code
        assert hi - lo >= 0.05, code


def test_the_report_section_is_there_only_with_the_three_loads(task):
    assert _decomposition_section(_doc(task.typical_parameters(), loads_W=(23.5, 47.0)), task) == ""
    broken = _decomposition_section(_doc([0.5] * 7, loads_W=dc.DECOMPOSITION_LOADS_W), task)
    assert "The decomposition failed" in broken and "number of excitation parameters = 7: must be 39" in broken


@pytest.mark.slow
def test_the_report_section_names_the_tolerance_the_search_simulated_at(task):
    """A converged run searches at its own search_tolerance (3e-6), tighter than its engine's
    (3e-5): the section names the search's."""
    doc = _doc(task.typical_parameters(), loads_W=dc.DECOMPOSITION_LOADS_W)
    doc["settings"].update(search_tolerance=3e-6, task_engine={"relative_tolerance": 3e-5})
    section = _decomposition_section(doc, task)
    assert "the run's search simulated at 3e-06;" in section and "3e-05" not in section
