"""Knee geometry against OpenSim 4.6 (its lengths, moment arms and composite shank on gait2392,
committed in tests/data), the SIMM spline, and the default model's reproducibility."""
import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import knee_osim
import vo2sim
from conftest import DATA, ROOT, data_json


@pytest.mark.parametrize("hip_flexion_deg", [0.0, 70.0])
def test_lengths_and_moment_arms_match_opensim(hip_flexion_deg):
    """OpenSim 4.6 on gait2392 (tests/data/opensim_gait2392_knee_paths.csv: every other
    coordinate 0, knee flexion 0..120 deg; moment arm = -dL/d(knee_angle_r), positive =
    extension), at the task's hip flexion and at 0 (where the biarticular muscles are longer):
    the same geometry, so lengths and moment arms within 1 nm (measured: 6e-11 m for the
    quadriceps, whose insertions move along splines, 2e-16 m for the others)."""
    rows = [r for r in csv.DictReader((DATA / "opensim_gait2392_knee_paths.csv").open())
            if float(r["hip_flexion_deg"]) == hip_flexion_deg]
    assert len(rows) == 25
    q = np.array([float(r["knee_angle_r_rad"]) for r in rows])
    model = vo2sim.KneeModel.default()
    kin = model.kinematics(hip_flexion_rad=math.radians(hip_flexion_deg))
    assert len(model.muscle_codes) == 13
    for code in model.muscle_codes:
        L_ref = np.array([float(row[f"{code}_length_m"]) for row in rows])
        r_ref = np.array([float(row[f"{code}_ma_knee_m"]) for row in rows])
        np.testing.assert_allclose(kin.calc_path_lengths(code, q), L_ref, rtol=0, atol=1e-9, err_msg=code)
        np.testing.assert_allclose(kin.calc_moment_arms(code, q), r_ref, rtol=0, atol=1e-9, err_msg=code)


def test_composite_shank_foot_matches_opensim():
    """The shank and foot as one body at the neutral ankle, composed from OpenSim's bodies and
    transforms (tests/data/opensim_gait2392_right_leg.json; it agrees with an independent XML
    parse of gait2392 to its 6 decimals)."""
    ref = data_json("opensim_gait2392_right_leg.json")["composite_shank_foot_neutral"]
    mp = vo2sim.KneeModel.default().kinematics().shank_mass_properties
    assert ref["mass_kg"] == pytest.approx(5.2741, abs=1e-12)  # tibia, talus, calcaneus, toes
    assert mp["mass_kg"] == pytest.approx(ref["mass_kg"], rel=1e-14)
    np.testing.assert_allclose(mp["mass_center_m"], ref["com_in_tibia_frame_m"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(mp["inertia_about_com_kgm2"], ref["inertia_about_composite_com_in_tibia_frame_kgm2"],
                               rtol=0, atol=1e-12)


def test_moment_arm_is_the_exact_derivative_of_length():
    """Independent check of -dL/dq: central differences of the length, away from the
    conditional points' switches."""
    kin = vo2sim.KneeModel.default().kinematics()
    q = np.radians(np.array([-100.0, -75.0, -52.0, -33.0, -13.0]))
    h = 1e-6
    for code in vo2sim.KneeModel.default().muscle_codes:
        fd = -(kin.calc_path_lengths(code, q + h) - kin.calc_path_lengths(code, q - h)) / (2 * h)
        np.testing.assert_allclose(kin.calc_moment_arms(code, q), fd, atol=1e-8, err_msg=code)


def test_simm_spline_end_conditions():
    """SIMM's spline reproduces any cubic exactly (end third derivatives from the end knots);
    a natural spline would not (its ends have zero curvature)."""
    x = np.array([-2.0, -1.3, -0.2, 0.4, 1.1, 2.0])
    f = lambda t: 0.3 - 0.7 * t + 0.25 * t ** 2 + 0.1 * t ** 3  # noqa: E731
    s = vo2sim.SimmSpline(x, f(x))
    t = np.linspace(-2, 2, 97)
    np.testing.assert_allclose(s.value(t), f(t), atol=1e-13)
    np.testing.assert_allclose(s.derivative(t), -0.7 + 0.5 * t + 0.3 * t ** 2, atol=1e-12)
    assert s.second_derivative(np.array([-2.0]))[0] == pytest.approx(0.5 + 0.6 * -2.0)
    # Three knots give the parabola; beyond the ends the spline continues along its tangent.
    p = vo2sim.SimmSpline(np.array([0.0, 1.0, 3.0]), np.array([1.0, 2.0, 10.0]))
    np.testing.assert_allclose(p.value(np.array([2.0])), [5.0], atol=1e-12)  # y = x^2 + 1
    np.testing.assert_allclose(p.value(np.array([4.0])), [10.0 + 6.0], atol=1e-12)
    with pytest.raises(vo2sim.InvalidParameterError, match="strictly increasing"):
        vo2sim.SimmSpline(np.array([0.0, 1.0, 1.0]), np.array([0.0, 1.0, 2.0]))


def test_default_model_is_what_the_build_script_makes(tmp_path):
    """scripts/models/build_knee_model.py, run on gait2392's right leg as OpenSim reads it (written
    as a .osim by tests/python/knee_osim.py; OpenSim reads that file back as the same leg,
    test_osim_importer.py), makes models/knee/tsianos2016_knee.json: every number but the
    input file's name and hash, which name gait2392 itself (its hash is the one OpenSim read)."""
    leg = data_json("opensim_gait2392_right_leg.json")
    osim = knee_osim.write(knee_osim.leg_from_opensim_reading(leg), tmp_path / "gait2392_right_leg.osim")
    out = tmp_path / "knee.json"
    subprocess.run([sys.executable, str(ROOT / "scripts/models/build_knee_model.py"), "--osim", str(osim),
                    "--out", str(out)], check=True, capture_output=True)
    built = json.loads(out.read_text())
    committed = json.loads((ROOT / "models/knee/tsianos2016_knee.json").read_text())
    assert committed["input_file"]["sha256"] == leg["input_file"]["sha256"]
    assert built.pop("input_file")["format_version"] == committed.pop("input_file")["format_version"] == 40000
    assert built == committed


def test_geometry_api_and_fascicle_operating_range():
    g = vo2sim.Leg().geometry(knee_angle_deg=[90, 130, 170])
    vl = g.muscles["VL"]
    assert np.all(np.diff(vl.length_m) < 0), "the vasti shorten as the knee extends"
    assert np.all(vl.moment_arm_m > 0.02)
    assert np.all(g.muscles["BFsh"].moment_arm_m < 0)
    # The vasti's passive fascicle length spans about 0.8-1.3 L0 over the task.
    assert 1.1 < vl.fascicle_length_norm[0] < 1.4 and 0.6 < vl.fascicle_length_norm[-1] < 1.0
    with pytest.raises(vo2sim.InvalidParameterError, match="knee_angle_deg = 200"):
        vo2sim.Leg().geometry([200])


def test_lengthening_speed_along_the_task():
    """dL/dt from the path derivative equals the time derivative of the length along the
    target trajectory (central differences in time)."""
    leg = vo2sim.Leg()
    t = np.linspace(0.1, 0.9, 81)
    h = 1e-6
    for code in ("VL", "RF", "ST"):
        q, qd, _ = vo2sim.target_trajectory(t)
        pk = leg.path_kinematics(code, 180 + np.degrees(q), np.degrees(qd))
        Lp = leg.path_kinematics(code, 180 + np.degrees(vo2sim.target_trajectory(t + h)[0]), 0.0)["length_m"]
        Lm = leg.path_kinematics(code, 180 + np.degrees(vo2sim.target_trajectory(t - h)[0]), 0.0)["length_m"]
        np.testing.assert_allclose(pk["lengthening_speed_m_s"], (Lp - Lm) / (2 * h), atol=2e-6, err_msg=code)
    assert np.all(leg.path_kinematics("VL", 130, 60.0)["lengthening_speed_m_s"] < 0), "extension shortens VL"


def test_a_copied_kinematics_outlives_its_system():
    """Regression (review L1): a LegKinematics copied out of a system kept pointers into the
    system's model; after the system was freed it returned wrong lengths silently."""
    import gc
    m = vo2sim.KneeModel.default()
    expected = vo2sim.LegKinematics(m).calc_path_lengths("VL", [-1.0])[0]
    k = vo2sim.KneeExtensionSystem(m).kinematics
    gc.collect()
    others = [vo2sim.KneeExtensionSystem(m) for _ in range(5)]  # reuse the freed memory
    assert k.calc_path_lengths("VL", [-1.0])[0] == expected
    del others
