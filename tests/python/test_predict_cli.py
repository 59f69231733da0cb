"""`vo2sim predict` on the command line: the regression guard (--compare and the committed
baselines), bad input refused before anything is written, the options that reach the optimizers,
and the default preset."""

import json

import numpy as np
import pytest

from conftest import ROOT, run_cli, run_cli_in_process
from vo2sim.predict import compare_results
from predict_helpers import TINY_CLI, tiny_run  # noqa: F401 (tiny_run: a fixture)


def test_compare_reports_differences_and_fails_beyond_tolerance(tiny_run, tmp_path):
    out, doc = tiny_run
    ok, lines = compare_results(doc, doc)
    assert ok and all(line.endswith("ok") for line in lines)
    worse = json.loads(json.dumps(doc))
    worse["loads"][1]["metabolic_rate_W"] *= 1.1
    ok, lines = compare_results(doc, worse)
    assert not ok and any("BEYOND TOLERANCE" in line and "23.5 W metabolic_rate_W" in line for line in lines)
    # A load the baseline has and the run lacks is a failure, not a silent pass.
    extra = json.loads(json.dumps(doc))
    extra["loads"].append({**extra["loads"][0], "load_W": 99.0})
    ok, lines = compare_results(doc, extra)
    assert not ok and any(line.startswith("99 W: in the baseline, not in this run") for line in lines)
    # Differing settings are a note, not a failure.
    other = json.loads(json.dumps(doc))
    other["settings"]["seed"] = doc["settings"]["seed"] + 1
    ok, lines = compare_results(doc, other)
    assert ok and lines[0] == (f"note: settings differ from the baseline's: seed {doc['settings']['seed']!r} vs "
                               f"{other['settings']['seed']!r}")  # and nothing else (tuples read back as lists)


@pytest.mark.parametrize("content,match", [
    ("[1, 2]", "[1, 2] is not of type 'object' (not a valid vo2sim predict results.json)"),
    ('{"loads": [{"load_W": 23.5, "metabolic_rate_W": 100.0}]}', "'format' is a required property"),
    # Every key compare_results reads is checked (the schema), here a load's VO2 given as text.
    (json.dumps({**json.loads((ROOT / "tests/data/predict_baseline.json").read_text()), "loads": [
        {**json.loads((ROOT / "tests/data/predict_baseline.json").read_text())["loads"][0],
         "vo2_pulmonary_rise_L_min": "0.5"}]}), "loads[0].vo2_pulmonary_rise_L_min: '0.5' is not of type 'number'"),
])
def test_a_bad_baseline_is_refused_before_the_run(tmp_path, content, match):
    base = tmp_path / "base.json"
    base.write_text(content)
    out = tmp_path / "run"
    r = run_cli(*TINY_CLI, "--max-generations", "1", "--out", str(out), "--compare", str(base))
    assert r.returncode == 2 and f"--compare {base}: {match}" in r.stderr, r.stderr
    assert not out.exists()


@pytest.mark.parametrize("name,args", [
    ("predict_baseline.json", [*TINY_CLI, "--max-generations", "2"]),
    # The GA, three loads and the continuation start (order, winners' and interpolated starts).
    ("predict_baseline_ga_continuation.json",
     ["predict", "--preset", "quick", "--loads", "0,11,23.5", "--trials", "1", "--optimizer", "ga", "--population-size", "6", "--cycles", "2",
      "--start", "continuation", "--no-report", "--quiet", "--max-generations", "2"]),
])
def test_the_committed_baseline_still_holds(tmp_path, name, args):
    """The project's own regression guard: small seeded runs against tests/data/ (README there)."""
    base = ROOT / "tests" / "data" / name
    r = run_cli(*args, "--out", str(tmp_path / "run"), "--compare", str(base))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "BEYOND" not in r.stdout and "NOT COMPARED" not in r.stdout
    ok_lines = [line for line in r.stdout.splitlines() if line.endswith(" ok")]
    assert len(ok_lines) == 4 * len(json.loads(base.read_text())["loads"])  # every number of every load compared


@pytest.mark.parametrize("args,match", [
    (["--loads", "0,,x"], "--loads"),
    (["--trials", "-2"], "invalid trials = -2: must be an integer in [1, 1000]"),
    (["--trials", "0"], "invalid trials = 0"),
    (["--trials", "1001"], "invalid trials = 1001: must be an integer in [1, 1000]"),
    (["--population-size", "1"], "population_size"),
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler"),
    (["--energetics", "umberger2003"], "--energetics umberger2003: unknown"),
    (["--sigma0", "0"], "invalid sigma0 = 0.0: must be a finite number in (0, 1]"),
    (["--sigma0", "nan"], "invalid sigma0 = nan"),
    (["--cycles", "0"], "invalid num_cycles = 0: must be an integer in [1, 1000]"),
    (["--ga-option", "crossover_fraction"], "--ga-option 'crossover_fraction': expected NAME=VALUE"),
    (["--optimizer", "ga", "--ga-option", "crossovr=scattered"], "invalid ga_options = 'crossovr': not a GA option"),
    (["--optimizer", "ga", "--ga-option", "crossover_fraction=2"], "crossover_fraction = 2: must be a finite number in [0, 1]"),
    (["--optimizer", "cmaes", "--ga-option", "mutation=gaussian"], "apply only to optimizer ga"),
    # Checked before the first byte is written (the seed failed after checkpoints/settings.json).
    (["--seed", "50000"], "invalid seed = 50000: must be an integer in [0, 42948]"),
    (["--population-size", "100000000"], "invalid population_size = 100000000: must be an integer in [2, 10000]"),
    (["--max-generations", "1000000"], "invalid max_generations = 1000000: must be an integer in [1, 100000]"),
    (["--population-size", "10000", "--max-generations", "1000"], "at most 2,000,000 evaluations per trial"),
    # The GA's default population (200) counts too; and a whole run is bounded.
    (["--preset", "paper", "--trials", "1", "--max-generations", "20000"],
     "200 x 20000: at most 2,000,000 evaluations per trial"),
    (["--loads", "1,2,3", "--trials", "1000", "--max-generations", "100000"],
     "at most 100,000,000 evaluations in a run"),
    (["--optimizer", "ga", "--ga-option", "gaussian_scale=-1"], "invalid gaussian_scale = -1"),
    (["--optimizer", "ga", "--ga-option", "stall_generations=-3"], "invalid stall_generations = -3"),
    (["--optimizer", "ga", "--ga-option", "time_limit_s=-1"], "invalid time_limit_s = -1"),
    (["--loads", "1e300"], "predict: invalid load_W = 1e+300: must be in [0, 1000] W"),
    (["--loads", "nan"], "predict: invalid load_W = nan"),
    (["--energy-weight", "inf"], "invalid energy_weight = inf"),
])
def test_bad_input_is_a_clear_error_with_no_output(tmp_path, args, match):
    out = tmp_path / "out"
    r = run_cli_in_process("predict", "--preset", "quick", "--out", str(out), "--loads", "23.5", "--max-generations", "1",
                           *args)
    assert r.returncode == 2 and "vo2sim: error:" in r.stderr and match in r.stderr, r.stderr
    assert not out.exists() or not any(out.rglob("*.json"))


def test_an_unwritable_out_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = run_cli("predict", "--out", str(f / "sub"), "--loads", "23.5")
    assert r.returncode == 2 and "--out" in r.stderr


def test_ga_options_on_the_command_line_reach_the_ga(tmp_path):
    """--ga-option sets MATLAB ga options: recorded in the settings, and they change the search
    (the same seed with the shrinking Gaussian and no crossover gives other generations)."""
    base = ["predict", "--preset", "quick", "--loads", "23.5", "--trials", "1", "--optimizer", "ga", "--population-size", "6",
            "--max-generations", "2", "--cycles", "1", "--start", "typical", "--no-report", "--quiet"]
    outs = {}
    for name, extra in (("default", []), ("gaussian", ["--ga-option", "mutation=gaussian",
                                                        "--ga-option", "crossover_fraction=0"])):
        out = tmp_path / name
        r = run_cli(*base, *extra, "--out", str(out))
        assert r.returncode == 0, r.stderr
        outs[name] = json.loads((out / "results.json").read_text())
    assert outs["gaussian"]["settings"]["ga_options"] == [["mutation", "gaussian"], ["crossover_fraction", 0]]
    assert outs["default"]["settings"]["ga_options"] == []
    pops = {k: d["loads"][0]["trials"][0]["populations"][-1]["movement_error_deg2s"] for k, d in outs.items()}
    assert pops["gaussian"] != pops["default"]


def test_sigma0_on_the_command_line_reaches_cma_es(tmp_path):
    """--sigma0 overrides the preset's step: recorded in the settings, and a larger step spreads
    the first generation's movement errors further around the same start (same seed)."""
    spread = {}
    for sigma in (0.02, 0.2):
        out = tmp_path / f"s{sigma}"
        r = run_cli(*TINY_CLI, "--max-generations", "1", "--sigma0", str(sigma), "--out", str(out))
        assert r.returncode == 0, r.stderr
        doc = json.loads((out / "results.json").read_text())
        assert doc["settings"]["sigma0"] == sigma
        err = np.array(doc["loads"][0]["trials"][0]["populations"][0]["movement_error_deg2s"], dtype=float)
        spread[sigma] = float(np.nanmax(err) - np.nanmin(err))
    assert spread[0.2] > 3 * spread[0.02]


def test_predict_without_a_preset_runs_the_converged_one():
    """The main command is the one to trust: `vo2sim predict --out D` is the converged preset;
    the smoke run has to be asked for by name."""
    from vo2sim.cli import build_parser
    assert build_parser().parse_args(["predict", "--out", "d"]).preset == "converged"
    assert build_parser().parse_args(["predict", "--out", "d", "--preset", "quick"]).preset == "quick"


def test_every_setting_is_an_option_or_a_presets_own_and_reaches_the_settings():
    """The command line's settings come from PredictSettings' fields (declared once): each field
    is an option of its name, a renamed one, or one of the presets' own; what a command line
    gives reaches the settings, and nothing it leaves out."""
    import dataclasses
    from vo2sim.cli import build_parser
    from vo2sim.cli.predict import PRESET_ONLY, RENAMED_OPTIONS, settings_overrides
    from vo2sim.predict import PredictSettings
    parser = build_parser()
    predict_parser = parser._subparsers._group_actions[0].choices["predict"]
    dests = {a.dest for a in predict_parser._actions}
    for f in dataclasses.fields(PredictSettings):
        assert f.name in PRESET_ONLY or RENAMED_OPTIONS.get(f.name, (f.name,))[0] in dests, f.name
    a = parser.parse_args(["predict", "--out", "d", "--loads", "0,11", "--cycles", "2", "--trials", "3",
                           "--quadriceps-only", "--ga-option", "elite_count=4", "--resting-offset", "study"])
    assert settings_overrides(a) == {"loads_W": (0.0, 11.0), "num_cycles": 2, "trials": 3, "quadriceps_only": True,
                                     "ga_options": (("elite_count", 4),), "resting_offset": "study"}
    assert settings_overrides(parser.parse_args(["predict", "--out", "d"])) == {}
