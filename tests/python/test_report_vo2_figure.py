"""The held-in check the report draws: its knee-extensor VO2 figure shows the prediction of a
committed run and the measured thigh VO2, both as the committed files hold them. The measured
points are read here straight from models/experimental/thigh_vo2_knee_extension.csv (mL/min, SD)
and the prediction from docs/data_converged_runs.json (the default command's seed-0 run), and
both are found in the figure's plotted data, so the figure cannot show other numbers than the
files it cites."""
import csv
import json

import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer

from conftest import ROOT
from vo2sim.reports import report


def _measured():
    with open(ROOT / "models" / "experimental" / "thigh_vo2_knee_extension.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["measure"] == "thigh_VO2"]
    return sorted((float(r["ergometer_power_W"]), float(r["value_mL_min"]) / 1000, float(r["spread_mL_min"]) / 1000)
                  for r in rows)


@pytest.fixture
def figures(monkeypatch):
    kept = []

    def keep(fig):
        kept.append(fig)
        return ""
    monkeypatch.setattr(report, "png_base64", keep)
    return kept


def test_knee_extensor_vo2_figure_shows_the_committed_prediction_and_the_measured_thigh_vo2(figures):
    run = json.loads((ROOT / "docs" / "data_converged_runs.json").read_text())["runs"][0]
    report._vo2_figures(run)
    ax = figures[0].axes[0]
    (line,) = [l for l in ax.get_lines() if l.get_label() == "vo2sim: knee-extensor VO2"]
    np.testing.assert_array_equal(line.get_xdata(), [l["load_W"] for l in run["loads"]])
    np.testing.assert_array_equal(line.get_ydata(), [l["vo2_knee_extensors_L_min"] for l in run["loads"]])
    drawn = []
    for c in ax.containers:
        assert isinstance(c, ErrorbarContainer)
        points, _, (bars,) = c.lines
        for x, y, seg in zip(points.get_xdata(), points.get_ydata(), bars.get_segments()):
            assert seg[0][0] == seg[1][0] == x
            drawn.append((float(x), float(y), float(seg[1][1] - y)))
            assert seg[1][1] - y == pytest.approx(y - seg[0][1])  # symmetric: +- SD
    measured = _measured()
    assert len(measured) == 4  # 10, 30, 50 W (Krustrup 2004), 43 W (Ferguson 2006)
    np.testing.assert_allclose(sorted(drawn), measured, rtol=1e-12)
    # Every load of the committed run is acceptable, so no point is drawn as not acceptable.
    assert all(l["acceptable"] for l in run["loads"])
    assert not [l for l in ax.get_lines() if l.get_marker() == "o" and l.get_markerfacecolor() == "white"]


def test_the_vo2_figure_draws_chosen_variants_beside_the_default(figures):
    run = json.loads((ROOT / "docs" / "data_converged_runs.json").read_text())["runs"][0]
    loads = [l["load_W"] for l in run["loads"]]
    variant = {"name": "offset_thigh_baseline", "loads_W": loads, "vo2_knee_extensors_L_min": [0.1, 0.2, 0.3, 0.4, 0.5],
               "acceptable": [True, True, False, True, True]}
    report._vo2_figures(run, [variant])
    ax = figures[0].axes[0]
    (line,) = [l for l in ax.get_lines() if l.get_label() == "variant: offset_thigh_baseline"]
    np.testing.assert_array_equal(line.get_ydata(), variant["vo2_knee_extensors_L_min"])
    # Its one load without acceptable kinematics is drawn open, in the variant's colour.
    (open_point,) = [l for l in ax.get_lines() if l.get_markerfacecolor() == "white"]
    assert open_point.get_xdata()[0] == 23.5 and open_point.get_markeredgecolor() == line.get_color()
    # The default is still drawn as the committed run holds it.
    (default,) = [l for l in ax.get_lines() if l.get_label() == "vo2sim: knee-extensor VO2"]
    np.testing.assert_array_equal(default.get_ydata(), [l["vo2_knee_extensors_L_min"] for l in run["loads"]])


def test_the_vo2_figure_shows_each_data_sets_resting_baseline_and_the_offset_the_prediction_adds(figures):
    # Read straight from the files: the rows' resting baselines (mL/min) and the run's conversion.
    with open(ROOT / "models" / "experimental" / "thigh_vo2_knee_extension.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    run = json.loads((ROOT / "docs" / "data_converged_runs.json").read_text())["runs"][0]
    report._vo2_figures(run)
    ax = figures[0].axes[0]
    lines = {l.get_label(): l for l in ax.get_lines()}
    krustrup = [(float(r["ergometer_power_W"]), float(r["resting_baseline_mL_min"]) / 1000) for r in rows
                if r["source"].startswith("Krustrup")]
    assert [b for _, b in krustrup] == [0.026, 0.024, 0.027]  # Table 2's three bouts
    dashes = lines["Krustrup Hellsten Bangsbo 2004: its resting baseline"]
    np.testing.assert_allclose(np.c_[dashes.get_xdata(), dashes.get_ydata()], krustrup, rtol=1e-12)
    # The source without a baseline in the data says so in its legend entry, and draws none.
    assert not [k for k in lines if k.startswith("Ferguson")]
    (ferguson,) = [c for c in ax.containers if c.get_label().startswith("Ferguson")]
    assert ferguson.get_label().endswith("resting baseline not available")
    offset = lines[[k for k in lines if k.startswith("vo2sim: resting offset added")][0]]
    assert offset.get_ydata()[0] == run["vo2_conversion"]["knee_extensor_resting_L_min"]
