"""The predictions as files OpenSim opens (vo2sim.reports.opensim_files): OpenSim 4.6 itself, in
its own process, reads every file vo2sim predict writes under OUT/opensim/, against the gait2392
right leg as OpenSim reads it (written as a .osim from tests/data by knee_osim.py): the motion's
columns are the model's coordinates and drive it, the controls' columns its muscles; and the
metabolic rates written per sample average, over the averaging cycle, to the rates the
simulation reports."""
import json
import subprocess
import sys

import numpy as np
import pytest

import knee_osim
import vo2sim
from conftest import data_json, require_opensim, run_cli, run_cli_in_process
from predict_helpers import TINY_CLI
from vo2sim.reports.opensim_files import SAMPLE_INTERVAL_S, opensim_tables, write_storage

#: Run by OpenSim's Python in its own process (it bundles its own Simbody).
OPENSIM_READER = r"""
import json, math, sys
import opensim
osim, files = sys.argv[1], sys.argv[2:]
model = opensim.Model(osim)
state = model.initSystem()
coordinates, muscles = model.getCoordinateSet(), model.getMuscles()
out = {"coordinates": [coordinates.get(i).getName() for i in range(coordinates.getSize())],
       "muscles": [muscles.get(i).getName() for i in range(muscles.getSize())], "files": {}}
for f in files:
    t = opensim.TimeSeriesTable(f)
    labels, n = list(t.getColumnLabels()), t.getNumRows()
    row = lambda k: [t.getRowAtIndex(k)[i] for i in range(len(labels))]
    d = {"labels": labels, "rows": n, "time": list(t.getIndependentColumn()), "first": row(0), "last": row(n - 1),
         "in_degrees": t.getTableMetaDataAsString("inDegrees") if t.hasTableMetaDataKey("inDegrees") else ""}
    if f.endswith(".mot"):  # the model posed at the last row: its vastus lateralis' path length
        for name, value in zip(labels, d["last"]):
            coordinates.get(name).setValue(state, math.radians(value), False)
        model.realizePosition(state)
        d["posed_vas_lat_r_length_m"] = muscles.get("vas_lat_r").getLength(state)
    out["files"][f] = d
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("opensim") / "run"
    r = run_cli(*TINY_CLI, "--loads", "0,23.5", "--out", out)
    assert r.returncode == 0, r.stderr
    return out


def test_predict_writes_four_opensim_files_per_load(run):
    doc = json.loads((run / "results.json").read_text())
    names = sorted(p.name for p in (run / "opensim").iterdir())
    want = sorted(f"load_{l['load_W']:g}W_{k}" for l in doc["loads"]
                  for k in ("motion.mot", "controls.sto", "tendon_forces.sto", "metabolic_rates.sto"))
    assert names == want


def test_opensim_reads_every_file_against_the_leg_it_belongs_to(run, tmp_path):
    require_opensim()
    osim = knee_osim.write(knee_osim.leg_from_opensim_reading(data_json("opensim_gait2392_right_leg.json")),
                           tmp_path / "gait2392_right_leg.osim")
    files = sorted(str(p) for p in (run / "opensim").iterdir())
    proc = subprocess.run([sys.executable, "-c", OPENSIM_READER, str(osim), *files], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    seen = json.loads(proc.stdout.strip().splitlines()[-1])  # after OpenSim's own [info] lines
    task = vo2sim.KneeTask()
    muscles = [task.model.muscle(c)["osim_name"] for c in task.muscle_codes]
    assert set(muscles) <= set(seen["muscles"])
    for f, t in seen["files"].items():
        assert t["rows"] == len(t["time"]) > 100 and t["time"][1] - t["time"][0] == pytest.approx(SAMPLE_INTERVAL_S), f
        if f.endswith(".mot"):
            assert t["in_degrees"] == "yes" and set(t["labels"]) <= set(seen["coordinates"]), f
            knee = t["last"][t["labels"].index("knee_angle_r")]
            assert -120 < knee < 0 and t["first"][t["labels"].index("hip_flexion_r")] == pytest.approx(70.0)
            # OpenSim posed by the file's last row puts the vastus lateralis' path where vo2sim's
            # geometry has it at that knee angle (the two agree within 5e-7 m: test_knee_geometry).
            vl = vo2sim.Leg().geometry(knee_angle_deg=[180.0 + knee]).muscles["VL"].length_m[0]
            assert t["posed_vas_lat_r_length_m"] == pytest.approx(vl, abs=2e-6), f
        else:
            expected = muscles + (["total"] if f.endswith("metabolic_rates.sto") else [])
            assert t["labels"] == expected and t["in_degrees"] == "no", f
        if f.endswith("controls.sto"):
            assert 0 <= min(t["first"] + t["last"]) and max(t["first"] + t["last"]) <= 1, f


def test_the_metabolic_rates_written_average_to_the_rates_reported():
    """Each muscle's rate at 1 ms samples, averaged over the last cycle by the trapezoid rule,
    is the mean the simulation integrates (within the rule's error), and the total is their sum."""
    task = vo2sim.KneeTask()
    tables = opensim_tables(task, task.typical_parameters(), 23.5, 2, sample_interval_s=1e-3)
    r = task.simulate(task.typical_parameters(), load_W=23.5, num_cycles=2, relative_tolerance=1e-8,
                      absolute_tolerance=1e-8, output_interval_s=0)
    t = np.asarray(tables["metabolic_rates"]["time"])
    last = t >= t[-1] - task.period_s - 1e-9
    cols = tables["metabolic_rates"]["columns"]
    for code in task.muscle_codes:
        name = task.model.muscle(code)["osim_name"]
        mean = np.trapezoid(np.asarray(cols[name])[last], t[last]) / task.period_s
        assert mean == pytest.approx(r.per_muscle[code].metabolic_rate_W, rel=2e-3, abs=1e-3), code
    total = np.trapezoid(np.asarray(cols["total"])[last], t[last]) / task.period_s
    assert total == pytest.approx(r.metabolic_rate_W, rel=2e-3)


def test_a_table_with_a_value_that_is_not_finite_is_refused_before_it_is_written(tmp_path):
    path = tmp_path / "bad.sto"
    with pytest.raises(ValueError, match="not finite"):
        write_storage(str(path), "bad", [0.0, 0.01], {"a": [1.0, float("nan")]}, in_degrees=False)
    assert not path.exists()


def _read_storage(path):
    """A storage file read independently of vo2sim's writer: {label: column} after endheader."""
    lines = path.read_text().splitlines()
    k = lines.index("endheader")
    labels = lines[k + 1].split("\t")
    rows = np.array([[float(v) for v in line.split("\t")] for line in lines[k + 2:]])
    return dict(zip(labels, rows.T))


def test_simulate_writes_the_same_files_for_one_excitation_set(tmp_path):
    """vo2sim simulate --opensim-dir writes the four files of its own simulation: the motion's knee
    column is the JSON summary's knee angle in OpenSim's convention (study angle - 180 deg), the
    controls are the summary's excitations; a bad folder or no time series is refused before the
    simulation, and nothing is written."""
    out = tmp_path / "osim"
    r = run_cli_in_process("simulate", "--zero", "--cycles", "1", "--json", "--opensim-dir", out)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert sorted(p.name for p in out.iterdir()) == [f"simulation_0W_{k}" for k in (
        "controls.sto", "metabolic_rates.sto", "motion.mot", "tendon_forces.sto")]
    motion, controls = _read_storage(out / "simulation_0W_motion.mot"), _read_storage(out / "simulation_0W_controls.sto")
    np.testing.assert_allclose(motion["knee_angle_r"], np.asarray(summary["knee_angle_deg"]) - 180.0, atol=1e-12)
    np.testing.assert_array_equal(motion["time"], summary["time_s"])
    np.testing.assert_array_equal(controls["vas_lat_r"], summary["per_muscle"]["VL"]["excitation"])
    (tmp_path / "file").write_text("x")
    for args, named in ((["--opensim-dir", tmp_path / "file"], "exists and is not a directory"),
                        (["--opensim-dir", tmp_path / "new", "--output-interval-s", "0"], "need time series")):
        bad = run_cli_in_process("simulate", "--zero", "--cycles", "1", *args)
        assert bad.returncode == 2 and named in bad.stderr, bad.stderr
    assert not (tmp_path / "new").exists()
