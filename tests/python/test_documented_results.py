"""The results documented in docs/ can be re-made by the code as it is: the committed converged
runs' winners (docs/data_converged_runs.json, docs/data_converged_reference.json, written by
scripts/summarize_converged.py; their numbers are docs/predict.md's; and
docs/data_converged_runs_search3e-5.json, the first runs, whose seed 0 docs/validity.md
compares with today's) re-simulated here give the documented rates and VO2. So a documented number cannot
drift from the code unnoticed.

The older docs/data_*.json files record runs of earlier engines, as docs/predict.md says beside
each; they are history, not claims about today's code, and are not re-checked."""
import json

import numpy as np
import pytest

from conftest import ROOT
from vo2sim.predict.documents import spec_for_results, task_for_results
from vo2sim.predict.documents import WINNER_ERROR_ACCURACY, WINNER_RATE_ACCURACY
from vo2sim.study import ERROR_LIMIT_DEG2S, vo2_from_rates
from vo2sim.task import QUADRICEPS

DOCS = ROOT / "docs"


def _documented_winners():
    """(name, load document, the run) for every load of the default command's run (seed 0), of
    the first runs' seed 0 (searched at 3e-5) and the reference's 23.5 W winner."""
    out = []
    for name, what in (("data_converged_runs.json", "seed"), ("data_converged_runs_search3e-5.json", "3e-5 seed")):
        first = json.loads((DOCS / name).read_text())["runs"][0]
        for load in first["loads"]:
            out.append((f"{what} {first['settings']['seed']}, {load['load_W']:g} W", load, first))
    ref = json.loads((DOCS / "data_converged_reference.json").read_text())
    load = next(l for l in ref["loads"] if l["load_W"] == 23.5)
    out.append(("reference, 23.5 W", load, ref))
    return out


WINNERS = _documented_winners()


@pytest.mark.parametrize("name,load,run", WINNERS, ids=[w[0] for w in WINNERS])
def test_a_documented_converged_winner_resimulates_to_its_documented_numbers(name, load, run):
    # The run's own leg (spec_for_results: the runs made before results recorded the ergometer
    # constant used the built-in leg of their day, the study's 2.62).
    task = task_for_results(run)
    doc = load["resimulated"]
    r = task.simulate(np.asarray(load["parameters"]), load_W=load["load_W"], num_cycles=run["settings"]["num_cycles"],
                      relative_tolerance=doc["tolerance"], absolute_tolerance=doc["tolerance"])
    # Each number within its own accuracy at the winner tolerance (WINNER_RATE_ACCURACY and
    # WINNER_ERROR_ACCURACY, measured), not bit for bit: the engine of the day made them.
    assert r.metabolic_rate_W == pytest.approx(doc["metabolic_rate_W"], rel=WINNER_RATE_ACCURACY)
    quad = sum(r.per_muscle[c].metabolic_rate_W for c in QUADRICEPS)
    pul, ke = vo2_from_rates(r.metabolic_rate_W, quad, run["vo2_conversion"])
    assert ke == pytest.approx(doc["vo2_knee_extensors_L_min"], rel=WINNER_RATE_ACCURACY)
    assert pul == pytest.approx(doc["vo2_pulmonary_rise_L_min"], rel=WINNER_RATE_ACCURACY)
    assert r.movement_error_deg2s_per_cycle[-1] == pytest.approx(doc["movement_error_deg2s"], rel=WINNER_ERROR_ACCURACY)
    # And the documented winner makes the movement at the tight tolerance too, as its run judged.
    assert load["acceptable"] and r.movement_error_deg2s_per_cycle[-1] <= ERROR_LIMIT_DEG2S


def test_a_run_is_re_simulated_with_the_ergometer_constant_it_used():
    from vo2sim import _core
    from vo2sim.leg import Leg
    run = json.loads((DOCS / "data_converged_runs.json").read_text())["runs"][0]
    # Made before results recorded the constant, on the built-in leg of its day: the study's 2.62.
    assert "ergometer_constant" not in run["settings"] and run["settings"]["model_json"] is None
    assert Leg(spec_for_results(run).knee_model()).system.ergometer_constant == 2.62
    # Recorded: the built-in leg as it is when it still gives it, else refused naming both.
    today = Leg().system.ergometer_constant
    run["settings"]["ergometer_constant"] = today
    assert spec_for_results(run).model_json is None
    run["settings"]["ergometer_constant"] = today + 0.5
    with pytest.raises(_core.InvalidParameterError, match=f"settings.ergometer_constant = {today + 0.5!r}"):
        spec_for_results(run)
