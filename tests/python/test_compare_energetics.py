"""vo2sim compare-energetics: predictions made with different energetics models side by side,
every winner priced by every model, where they differ; a schema of keys that could fail, and a
report whose images load."""
import json
import os

import pytest

from conftest import assert_images_load_in_chromium, run_cli
from vo2sim.analyses.compare_energetics import ALL_MODELS, compare, read_results
from vo2sim.reports.energetics_report import write_comparison_report
from vo2sim.evaluate import TaskSpec
from vo2sim.predict import PredictSettings, predict

TINY = PredictSettings(loads_W=(0.0, 23.5), trials=1, optimizer="cmaes", population_size=4, max_generations=1,
                       num_cycles=1, start="typical", sigma0=0.05)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("cmp")
    out = {}
    for name, spec in (("tsianos2012", TaskSpec()), ("uchida2016", TaskSpec(established="uchida2016"))):
        predict(TINY, str(base / name), spec=spec, log=open(os.devnull, "w"))
        out[name] = base / name
    return base, out


def test_each_run_priced_by_its_own_model_reproduces_its_prediction(runs):
    """Re-simulating a winner and pricing it with the run's own model gives the run's number
    (the run's in-simulation integral; Tsianos exactly, an established model within 1 %: the
    pricing samples the fibre states every 1 ms)."""
    base, dirs = runs
    doc = compare([read_results(str(dirs["tsianos2012"])), read_results(str(dirs["uchida2016"]))])
    assert [r["energetics_model"] for r in doc["runs"]] == ["tsianos2012", "uchida2016"]
    for run, rel in zip(doc["runs"], (1e-3, 1e-2)):
        for l in run["loads"]:
            own = l["priced_by"][run["energetics_model"]]
            assert own["total_W"] == pytest.approx(l["metabolic_rate_W"], rel=rel)
            assert own["vo2_knee_extensors_L_min"] == pytest.approx(l["vo2_knee_extensors_L_min"], rel=rel)
            assert set(l["priced_by"]) == set(ALL_MODELS)
    for d, l in zip(doc["differences"], doc["runs"][0]["loads"]):
        assert d["muscle_spread_W"][d["largest_spread_muscle"]] == max(d["muscle_spread_W"].values())
        # The heat/work split against an independent path: the models that count negative work
        # (Bhargava, Uchida) must count the work the simulation integrated for Tsianos' active
        # element (CVODE quadrature), within 1 %; Umberger 2010 leaves out the negative part.
        assert d["work_W"]["bhargava2004"] == pytest.approx(d["work_W"]["tsianos2012"], rel=0.01, abs=0.05)
        assert d["work_W"]["uchida2016"] == pytest.approx(d["work_W"]["tsianos2012"], rel=0.01, abs=0.05)
        assert d["work_W"]["umberger2010"] >= d["work_W"]["tsianos2012"] - 0.05
        for m in d["total_W"]:
            assert d["heat_W"][m] + d["work_W"][m] == pytest.approx(l["priced_by"][m]["total_W"], rel=1e-12)
    paths = write_comparison_report(doc, str(base / "report"))
    from vo2sim import jsonfile
    written = json.loads(open(paths[0]).read())
    assert written["format"] == "vo2sim.energetics_comparison"
    jsonfile.validate(written, "energetics_comparison", paths[0])  # its published schema


def test_the_report_is_self_contained_and_its_images_load(runs, tmp_path):
    base, dirs = runs
    r = run_cli("compare-energetics", str(dirs["tsianos2012"]), str(dirs["uchida2016"]), "--out", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr
    assert "uchida2016" in r.stdout
    assert_images_load_in_chromium((tmp_path / "c" / "comparison.html").read_text(), tmp_path, at_least=4)


def test_bad_inputs_are_named_and_nothing_is_written(runs, tmp_path):
    base, dirs = runs
    (tmp_path / "other.json").write_text(json.dumps({"format": "something"}))
    for args, match in (([str(tmp_path / "missing")], "cannot read"),
                        ([str(tmp_path / "other.json")], "not a valid vo2sim predict results.json")):
        r = run_cli("compare-energetics", *args, "--out", str(tmp_path / "o"))
        assert r.returncode == 2 and match in r.stderr, r.stderr
        assert not (tmp_path / "o").exists()
    one_load = json.loads((dirs["tsianos2012"] / "results.json").read_text())
    one_load["loads"] = one_load["loads"][:1]
    (tmp_path / "one.json").write_text(json.dumps(one_load))
    r = run_cli("compare-energetics", str(dirs["tsianos2012"]), str(tmp_path / "one.json"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "loads" in r.stderr and not (tmp_path / "o").exists()


def test_a_model_variant_run_is_priced_on_its_own_leg(tmp_path):
    """A run on a model variant (a sensitivity case) records its model, and compare-energetics
    re-simulates the winner on that leg: its own-model price is the run's number."""
    from vo2sim import _core
    from vo2sim.analyses.sensitivity import model_variant
    variant = model_variant(_core.builtin_data_file("knee/tsianos2016_knee.json"), hip_flexion_deg=60.0)
    s = PredictSettings(loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4, max_generations=1,
                        num_cycles=1, start="typical", sigma0=0.05)
    predict(s, str(tmp_path / "v"), spec=TaskSpec(model_json=variant), log=open(os.devnull, "w"))
    doc = compare([read_results(str(tmp_path / "v"))])
    l = doc["runs"][0]["loads"][0]
    assert l["priced_by"]["tsianos2012"]["total_W"] == pytest.approx(l["metabolic_rate_W"], rel=1e-3)
