"""Every option of every vo2sim subcommand says in --help what it means and what it defaults to."""
import argparse
import os
import subprocess
import sys

import pytest

from vo2sim.cli import build_parser
from vo2sim.cli.common import HelpFormatter


def _parsers():
    """(command path, parser) for the top-level parser and every subparser, recursively."""
    out = []

    def walk(path, parser):
        out.append((path, parser))
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(path + (name,), sub)

    walk(("vo2sim",), build_parser())
    return out


PARSERS = _parsers()
IDS = [" ".join(path) for path, _ in PARSERS]


def _options(parser):
    """The parser's options, without -h/--help and --version."""
    return [a for a in parser._actions if a.option_strings
            and not isinstance(a, (argparse._HelpAction, argparse._VersionAction))]


def _flat(text):
    return " ".join(text.split())


def _required_group_members(parser):
    return {id(a) for g in parser._mutually_exclusive_groups if g.required for a in g._group_actions}


def test_the_walk_finds_every_subcommand():
    names = set(IDS)
    for expected in ("vo2sim muscle isometric", "vo2sim muscle isovelocity", "vo2sim muscle ramp",
                     "vo2sim muscle workloop", "vo2sim muscle info", "vo2sim muscle curves", "vo2sim model info",
                     "vo2sim model geometry", "vo2sim model inverse", "vo2sim simulate", "vo2sim bench",
                     "vo2sim predict", "vo2sim compare-energetics", "vo2sim sensitivity"):
        assert expected in names
    assert sum(len(_options(p)) for _, p in PARSERS) > 150


@pytest.mark.parametrize("path,parser", PARSERS, ids=IDS)
def test_every_parser_uses_the_shared_formatter(path, parser):
    assert parser.formatter_class is HelpFormatter


@pytest.mark.parametrize("path,parser", PARSERS, ids=IDS)
def test_every_option_has_a_help(path, parser):
    missing = [a.option_strings[-1] for a in _options(parser) if not (a.help or "").strip()
               or a.help == argparse.SUPPRESS]
    assert not missing, f"{' '.join(path)}: options without help: {missing}"


@pytest.mark.parametrize("path,parser", PARSERS, ids=IDS)
def test_every_default_is_shown(path, parser):
    text = _flat(parser.format_help())
    for a in _options(parser):
        if a.default is None or a.default is False or a.default == argparse.SUPPRESS:
            continue
        assert f"(default: {a.default})" in text, f"{' '.join(path)} {a.option_strings[-1]}: default {a.default!r} " \
                                                  f"not shown"


@pytest.mark.parametrize("path,parser", PARSERS, ids=IDS)
def test_options_without_a_value_say_where_their_default_comes_from(path, parser):
    """An option defaulting to None (a preset's, the model's or the task's value, or "not
    written") names its default; only flags and the members of a required either-or group need not."""
    required = _required_group_members(parser)
    for a in _options(parser):
        if a.default is not None or a.nargs == 0 or a.required or id(a) in required:
            continue
        assert "default" in a.help, f"{' '.join(path)} {a.option_strings[-1]}: help does not give the default"


@pytest.mark.parametrize("path,parser", PARSERS, ids=IDS)
def test_choices_are_listed(path, parser):
    text = parser.format_help()
    for a in _options(parser):
        if a.choices:
            assert "{" + ",".join(a.choices) + "}" in text


def _option(path, flag):
    parser = dict(PARSERS)[tuple(path.split())]
    return next(a for a in _options(parser) if flag in a.option_strings)


def test_predict_preset_help_describes_every_preset():
    from vo2sim.predict import PRESETS
    text = _flat(_option("vo2sim predict", "--preset").help)
    for name in PRESETS:
        assert f"{name}: " in text, name
    assert "quick: a few minutes, one CMA-ES trial per load" in text
    assert f"paper: the study's protocol, {PRESETS['paper'].trials} GA trials per load" in text
    assert "8 min" not in text  # the stale estimate


@pytest.mark.parametrize("flag,field", [("--trials", "trials"), ("--max-generations", "max_generations"),
                                        ("--sigma0", "sigma0"), ("--stall-generations", "stall_generations"),
                                        ("--optimizer", "optimizer"), ("--start", "start")])
def test_predict_preset_driven_defaults_come_from_the_presets(flag, field):
    from vo2sim.predict import PRESETS
    text = _flat(_option("vo2sim predict", flag).help)
    values = {n: (f"{v:g}" if isinstance(v, float) else str(v)) for n, v in
              ((n, getattr(s, field)) for n, s in PRESETS.items())}
    assert len(set(values.values())) > 1  # else the test would not tell the presets apart
    assert "default: the preset's (" + ", ".join(f"{n} {v}" for n, v in values.items()) + ")" in text


def test_sensitivity_preset_driven_defaults_come_from_its_presets():
    from vo2sim.analyses.sensitivity import SENSITIVITY_PRESETS
    text = _flat(_option("vo2sim sensitivity", "--trials").help)
    assert "default: the preset's (" + ", ".join(f"{n} {s.trials}" for n, s in SENSITIVITY_PRESETS.items()) + ")" \
        in text
    text = _flat(_option("vo2sim sensitivity", "--max-generations").help)
    assert ", ".join(f"{n} {s.max_generations}" for n, s in SENSITIVITY_PRESETS.items()) in text


def test_task_defaults_come_from_the_task():
    from vo2sim.task import DEFAULT_SETTINGS
    for path in ("vo2sim simulate", "vo2sim bench"):
        assert f"default: the task's, {DEFAULT_SETTINGS['num_cycles']}" in _option(path, "--cycles").help
    assert f"{DEFAULT_SETTINGS['relative_tolerance']:g}" in _option("vo2sim simulate", "--rtol").help


def _run_help(*args):
    env = {**os.environ, "COLUMNS": "100"}
    r = subprocess.run([sys.executable, "-m", "vo2sim", *args, "--help"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return _flat(r.stdout)


def test_predict_help_runs_and_shows_defaults():
    from vo2sim.predict import PRESETS
    text = _run_help("predict")
    assert "--preset {" + ",".join(sorted(PRESETS)) + "}" in text
    assert "(default: converged)" in text
    assert "default: the preset's (quick 1, " in text               # --trials
    assert "default: the preset's (quick 45, " in text              # --max-generations
    assert "default: 0, every preset's" in text                     # --seed
    assert "default: constrained, every preset's" in text           # --cost
    assert "(default: 60)" in text                                  # --worker-timeout-s
    assert "--no-report do not write report.html" in text


def test_muscle_isometric_help_runs_and_shows_defaults():
    text = _run_help("muscle", "isometric")
    assert "--duration-s DURATION_S simulated time from rest (s) (default: 1.5)" in text
    assert "--excitation EXCITATION excitation U, 0..1 (default: 1.0)" in text
    assert "(default: VL)" in text
    assert "--recruitment {lumped,natural_discrete}" in text and "(default: lumped)" in text
    assert "(default: 1e-06)" in text                              # --rtol
    assert "default: 0.001 for isometric" in text                  # --output-interval-s
    assert "VL 1870" in text                                       # --F0-N from Table 1
