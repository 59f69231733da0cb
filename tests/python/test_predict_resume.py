"""A prediction stopped and resumed: kill -9 and --resume to the uninterrupted result, a resume
refused under another continuation rule, checkpoints from before a setting was recorded, and the
progress line's ETA."""

import dataclasses
import json
import math
import os
import subprocess
import sys

import pytest

import vo2sim
from conftest import kill_at_generation, run_cli, run_outcome
from vo2sim.evaluate import TaskSpec
from vo2sim.predict import PredictSettings, predict
from predict_helpers import TINY, TINY_CLI, validate


@pytest.mark.parametrize("optimizer,extra,killed_trial", [
    ("cmaes", [], 0), ("ga", [], 0),
    # the converged strategy, killed in its second restart (the first one finished)
    ("cmaes", ["--strategy", "converged", "--trials", "2", "--restart-agreement", "0"], 1)])
@pytest.mark.slow
def test_a_run_killed_with_sigkill_resumes_to_the_same_result(tmp_path, optimizer, extra, killed_trial):
    args = [*TINY_CLI, "--optimizer", optimizer, "--max-generations", "6", *extra]
    whole = tmp_path / "whole"
    assert run_cli(*args, "--out", str(whole)).returncode == 0
    cut = tmp_path / "cut"
    proc = subprocess.Popen([sys.executable, "-m", "vo2sim", *args, "--out", str(cut)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = cut / "checkpoints" / f"load0_trial{killed_trial}.json"
    kill_at_generation(proc, ck, 2)
    assert not (cut / "results.json").exists(), "the run finished before it could be killed"
    generation = json.loads(ck.read_text())["generation"]
    assert 2 <= generation < 6
    # The checkpoint left by the kill is plain data of its published schema (no pickle).
    validate(json.loads(ck.read_text()), f"checkpoint_{optimizer}")
    validate(json.loads((cut / "checkpoints" / "settings.json").read_text()), "run_settings")
    # Without --resume the directory is refused; with it the run continues.
    r = run_cli(*args, "--out", str(cut))
    assert r.returncode == 2 and "--resume" in r.stderr
    assert run_cli(*args, "--out", str(cut), "--resume").returncode == 0
    assert run_outcome(cut / "results.json") == run_outcome(whole / "results.json")
    # The trial's wall time counts the generations run before the kill: at least the optimizer
    # time its final checkpoint has summed over both processes.
    trial = json.loads((cut / "results.json").read_text())["loads"][0]["trials"][killed_trial]
    assert trial["wall_time_s"] >= json.loads(ck.read_text())["wall_time_s"] > 0


def test_a_continuation_run_records_its_rule_so_a_resume_refuses_another():
    from vo2sim.predict import CONTINUATION_RULE
    from vo2sim.predict.documents import settings_document
    assert settings_document(PredictSettings(start="continuation"), TaskSpec())["continuation_rule"] == CONTINUATION_RULE
    assert "continuation_rule" not in settings_document(PredictSettings(start="typical"), TaskSpec())


def test_the_eta_is_an_estimate_from_the_units_timed_in_this_process():
    """The progress line's ETA: nothing before a unit is timed; then the mean of the timed units
    for each one left, less the current one's time so far; a unit resumed in part is counted but
    not timed (its time here is not its cost)."""
    from vo2sim.predict import Eta
    now = [0.0]
    eta = Eta("load", 5, clock=lambda: now[0])
    eta.start()
    now[0] = 30.0
    assert math.isnan(eta.remaining_s()) and eta.describe() == "ETA after the first load"
    eta.finish()  # 30 s
    eta.start()
    eta.resumed_part()
    now[0] = 35.0
    eta.finish()  # counted, not timed
    eta.start()
    now[0] = 45.0  # 10 s into the third load: 20 s left of it, then 2 loads at 30 s
    assert eta.remaining_s() == pytest.approx(80.0)
    assert eta.describe() == "ETA ~1 min (estimate from the 1 load timed)"
    now[0] = 100.0  # past the mean: the current one is taken as nearly done
    assert eta.remaining_s() == pytest.approx(60.0)
    eta.finish()  # 65 s
    assert eta.remaining_s() == pytest.approx(2 * 47.5)  # two loads left, at the mean of 30 and 65 s


def test_checkpoints_from_before_the_ergometer_record_resume_where_the_leg_is_unchanged(tmp_path):
    """Settings written before results recorded the ergometer constant imply the built-in leg's of
    then (the study's 2.62): they resume where the built-in leg still gives it, and are refused,
    naming the key, where it gives another; so is a recorded constant the leg does not give."""
    from vo2sim.files import record_settings
    from vo2sim.predict.documents import settings_document
    s = dataclasses.replace(TINY, loads_W=(23.5,), trials=1)
    today = vo2sim.Leg().system.ergometer_constant
    for recorded in (None, today, today + 0.5):
        out = tmp_path / str(recorded)
        doc = settings_document(s, TaskSpec())
        doc.pop("ergometer_constant")
        if recorded is not None:
            doc["ergometer_constant"] = recorded
        (out / "checkpoints").mkdir(parents=True)
        record_settings(str(out / "checkpoints" / "settings.json"), doc, False, "test")
        quiet = open(os.devnull, "w")
        if (2.62 if recorded is None else recorded) == today:
            assert predict(s, str(out), resume=True, log=quiet)["settings"]["ergometer_constant"] == today
        else:
            with pytest.raises(vo2sim._core.InvalidParameterError, match=r"differing: ergometer_constant\)"):
                predict(s, str(out), resume=True, log=quiet)
