"""The default (human) energetics set against the human muscle literature table,
models/energetics/human_energetics_literature.csv: the rows it was derived from (tight), the rows
held out (stated tolerances), and the transcribed set's mouse origin. Every model number here is
computed through the C++ muscle; every reference number comes from the table. The tests on
derivation rows are consistency checks (the script and the C++ muscle agree); the held-out rows
are the tests of the physiology."""
import csv

import numpy as np
import pytest

import vo2sim
from conftest import ROOT

T = {r["id"]: r for r in csv.DictReader((ROOT / "models/energetics/human_energetics_literature.csv").open())}
val = lambda key: float(T[key]["value"])  # noqa: E731
DH = val("pcr_enthalpy")  # kJ/mol: W/kg = mmol/kg/s x DH
Q37 = val("stienen_q10") ** 1.7  # 20 -> 37 C


def pure(fiber, energetics=None):
    """A muscle of one fibre type: one natural-discrete unit holds the whole cross-section."""
    return vo2sim.Muscle.from_table("VL", slow_fraction=1.0 if fiber == "slow" else 0.0,
                                    recruitment="natural_discrete", units_per_fiber_type=1,
                                    energetics=energetics).core


def tetanic(core, V=0.0, firing=40.0):
    """Outputs per kg at L0, velocity V, with the unit firing fast enough that Af = 1."""
    y = core.calc_steady_isometric_state(1.0, 1.0)
    for k, n in enumerate(core.state_names):
        if n.startswith("f_int") or n.startswith("f_eff"):
            y[k] = firing
    y[1] = V * core.L0_m
    o = core.calc_outputs(1.0, core.L0_m + core.tendon_length_at_F0_m, y)
    return {k: getattr(o, k) / core.mass_kg for k in ("activation_rate_W", "cross_bridge_rate_W", "recovery_rate_W",
                                             "metabolic_rate_W", "mechanical_power_W")}


def initial(o):
    return o["activation_rate_W"] + o["cross_bridge_rate_W"]


def test_default_set_is_the_human_one():
    assert vo2sim.Muscle.from_table("VL").info()["energetics"] == "tsianos2012_human"
    assert vo2sim.Tsianos2012Energetics.default().name == "tsianos2012_human"


# -- the rows the set was derived from -----------------------------------------------------------

def test_mixed_isometric_rate_is_the_in_vivo_quadriceps_turnover():
    """Hultman & Sjoholm 1983: 5.6 mmol/kg dry/s at 50 Hz; per kg wet (/4.3) x 34 kJ/mol."""
    target = val("hultman_iso") / val("dry_wet") * DH
    phi = val("vm_human_composition")
    mixed = phi * initial(tetanic(pure("slow"))) + (1 - phi) * initial(tetanic(pure("fast")))
    assert mixed == pytest.approx(target, rel=0.01)


def test_fibre_type_ratio_and_activation_shares_are_the_human_fibre_values():
    """Szentesi 2001 (human vastus lateralis fibres): contraction ATPase IIA/I and SR shares."""
    s, f = tetanic(pure("slow")), tetanic(pure("fast"))
    ratio = (val("szentesi_am_IIA") + val("szentesi_sr_IIA")) / (val("szentesi_am_I") + val("szentesi_sr_I"))
    assert initial(f) / initial(s) == pytest.approx(ratio, rel=0.01)
    assert s["activation_rate_W"] / initial(s) == pytest.approx(
        val("szentesi_sr_I") / (val("szentesi_am_I") + val("szentesi_sr_I")), abs=0.005)
    assert f["activation_rate_W"] / initial(f) == pytest.approx(
        val("szentesi_sr_IIA") / (val("szentesi_am_IIA") + val("szentesi_sr_IIA")), abs=0.005)


R = val("o2_energy") * 22.39 / val("atp_per_o2") / DH - 1  # the recovery ratio of step F


def peak_initial_efficiency(fiber, energetics=None):
    """The largest work / initial energy of a fully active fibre type over shortening speeds."""
    c = pure(fiber, energetics)
    Vmax = getattr(c.fiber_types, fiber).Vmax_L0_per_s
    eff = [tetanic(c, V)["mechanical_power_W"] / initial(tetanic(c, V)) for V in np.linspace(0.001, 0.3, 300) * Vmax]
    return max(eff)


def test_peak_initial_efficiency_is_what_human_cycling_implies_for_both_types():
    """Moseley & Jeukendrup 2001: cycling delta efficiency 0.258 (overall), so initial = 0.258 x
    (1 + r), for both types (He 2000: similar for all human fibre types)."""
    for fiber in ("slow", "fast"):
        assert peak_initial_efficiency(fiber) == pytest.approx(val("moseley01_delta_eff") * (1 + R), abs=0.003), fiber


def test_the_barclay96_set_has_the_mouse_soleus_peak_efficiency():
    """The alternative built-in set: Barclay 1996, 0.425, mouse soleus in vitro at 25 C."""
    for fiber in ("slow", "fast"):
        assert peak_initial_efficiency(fiber, "tsianos2012_human_barclay96") == pytest.approx(
            val("barclay96_eff_slow"), abs=0.003), fiber


def test_recovery_is_oxidative_resynthesis_consistent_with_the_studys_oxygen_equivalent():
    """r = (20.1 kJ/L x 22.39 L/mol / 5.33 ATP per O2) / 34 kJ/mol - 1, both fibre types."""
    for fiber in ("slow", "fast"):
        o = tetanic(pure(fiber))
        assert o["recovery_rate_W"] / initial(o) == pytest.approx(R, rel=1e-3)


# -- held-out rows ---------------------------------------------------------------------------------

def test_activation_share_of_the_mixed_muscle_matches_in_vivo_human_data():
    """Bergstrom & Hultman 1988: 37 % (held out) within 5 points; Barclay 2015 review: 30-40 %.
    The model's share comes from skinned fibres (Szentesi 2001); this checks it in vivo."""
    vl = vo2sim.Muscle.from_table("VL").isometric(excitation=1.0, duration_s=3.0).summary()
    share = vl["activation_W"] / (vl["activation_W"] + vl["cross_bridge_W"])
    assert share == pytest.approx(val("bergstrom_activation"), abs=0.05)
    lo, hi = (float(x) for x in T["barclay15_activation"]["value"].split("-"))
    assert lo <= share <= hi


def test_maximal_voluntary_isometric_turnover_is_in_the_human_in_vivo_range():
    """Barclay 2017: 70-140 mM/min isometric in vivo; Slade 2006 MVC 0.99-2.49 mM/s (held out)."""
    vl = vo2sim.Muscle.from_table("VL").isometric(excitation=1.0, duration_s=3.0).summary()
    atp = (vl["activation_W"] + vl["cross_bridge_W"]) / vl["muscle"]["mass_kg"] / DH  # mmol/kg/s
    lo, hi = (float(x) / 60 for x in T["barclay17_iso"]["value"].split("-"))
    assert lo <= atp <= hi, atp
    assert 0.99 <= atp <= 2.49


def test_slow_fibre_cross_bridge_turnover_against_skinned_fibres():
    """Stienen 1996: type I myofibrillar ATPase 0.10 mM/s at 20 C, Q10 2.6 to 37 C (held out);
    skinned fibres and intact muscle differ, so the stated tolerance is a factor of 1.5."""
    o = tetanic(pure("slow"))
    model = o["cross_bridge_rate_W"] / DH
    fibre = val("stienen_I") * Q37
    assert 1 / 1.5 <= model / fibre <= 1.5, (model, fibre)


def test_fast_over_slow_ratio_is_within_the_human_fibre_range():
    """Human fibres at 20 C: up to IIB/I 4.1 (Stienen 1996, held out); the model's IIA/I is
    Szentesi's 2.1 (derived), so this only bounds it from above."""
    ratio = initial(tetanic(pure("fast"))) / initial(tetanic(pure("slow")))
    assert 1 < ratio <= val("stienen_IIB") / val("stienen_I")


@pytest.mark.xfail(strict=True, reason="He 2000 finds 3-4x between type I and 2A/2A-2B fibres at 12 C; "
                   "the model uses Szentesi 2001's IIA/I of 2.1 at 20 C (human vastus lateralis). The "
                   "sources disagree; docs/human_energetics.md 'What is uncertain'")
def test_fast_over_slow_ratio_matches_he_2000():
    ratio = initial(tetanic(pure("fast"))) / initial(tetanic(pure("slow")))
    assert 3.0 <= ratio <= 4.0


def test_peak_efficiency_at_body_temperature_is_at_least_that_of_human_fibres_at_20C():
    """He 2000: human fibres' peak efficiency rises with temperature, 0.21-0.27 at 12 C to about
    0.4 at 20 C, so at 37 C it is at least 0.4. A consistency check: the cycling-derived target
    (0.641) satisfies it by a wide margin, so it guards the derivation, not the physiology."""
    for fiber in ("slow", "fast"):
        assert peak_initial_efficiency(fiber) >= val("he_efficiency"), fiber


def test_peak_overall_efficiency_allows_the_most_efficient_cyclists():
    """Coyle 1992: cycling delta efficiency up to 0.256 in legs of 76 % type I fibres. A muscle's
    delta efficiency cannot exceed its fibres' peak overall efficiency, initial / (1 + r); the
    slow fibres' must reach it. A consistency check: the target comes from another cycling
    study's 0.258, so it passes by construction unless the derivation changes."""
    highest = float(T["coyle92_delta_eff"]["value"].split("-")[1])
    assert peak_initial_efficiency("slow") / (1 + R) >= highest


# -- the transcribed set is mouse muscle -----------------------------------------------------------

def test_transcribed_set_matches_mouse_muscle_not_human():
    """The cause of the gap: the transcribed isometric rates are mouse soleus / EDL at 37 C
    (Barclay 1993 at 21 C, Q10 2.6) within a factor of 2, and 6-18 times the human values."""
    q = val("stienen_q10") ** 1.6
    for fiber, mouse in (("slow", val("barclay93_iso_slow") * q), ("fast", val("barclay93_iso_fast") * q)):
        t = initial(tetanic(pure(fiber, "tsianos2012_transcribed")))
        h = initial(tetanic(pure(fiber)))
        assert 0.5 <= t / mouse <= 2.0, (fiber, t, mouse)
        assert t / h > 5


def test_both_built_in_human_sets_are_what_the_derivation_script_makes(tmp_path):
    import json
    import subprocess
    import sys
    for name in ("tsianos2012_human", "tsianos2012_human_barclay96"):
        out = tmp_path / f"{name}.json"
        subprocess.run([sys.executable, str(ROOT / "scripts/models/derive_human_energetics.py"), "--set", name,
                        "--out", str(out)], check=True, capture_output=True)
        assert json.loads(out.read_text()) == json.loads((ROOT / f"models/energetics/{name}.json").read_text())


def test_the_human_sets_refuse_another_velocity_unit():
    """Their shortening heat and work are per L0/s: V05 or Vmax would silently change the work term."""
    with pytest.raises(vo2sim.InvalidParameterError, match="velocity_normalization.*tsianos2012_human"):
        vo2sim.Muscle.from_table("VL", velocity_normalization="V05")
    vo2sim.Muscle.from_table("VL", energetics="tsianos2012_transcribed", velocity_normalization="V05")
