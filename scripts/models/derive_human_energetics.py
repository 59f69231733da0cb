#!/usr/bin/env python3
"""Derive the human coefficient sets of the Tsianos 2012 energetics structure from the human
muscle literature table, and write them to models/energetics/.

    .venv/bin/python scripts/models/derive_human_energetics.py            # both built-in sets
    .venv/bin/python scripts/models/derive_human_energetics.py --set tsianos2012_human --out FILE
    .venv/bin/python scripts/models/derive_human_energetics.py --peak-efficiency 0.5 --name my_set --out FILE

Input: models/energetics/human_energetics_literature.csv. The derivation reads the rows it
needs by id and records them in the output; knee-extension rows are refused, so the sets never
see the exercise vo2sim predicts.

The built-in sets differ only in the target of step G:
  tsianos2012_human           (default) the peak initial efficiency that human cycling implies
  tsianos2012_human_barclay96 the mouse soleus measurement in vitro at 25 C, 0.425 (the
                              earlier default; kept for sensitivity studies)

Procedure (docs/human_energetics.md explains each choice):

A. Temperature: single-fibre ATPase measured at 20 C is brought to 37 C with the human fibre
   Q10 of 2.6 (Stienen 1996): factor 2.6^1.7. (It scales both fibre types alike, so only the
   fast/slow ratio of B is used and A cancels; it is kept for the record of fibre rates.)
B. Fast/slow ratio of the contraction ATPase (actomyosin + SR pump, basal excluded) in human
   vastus lateralis fibres (Szentesi 2001: type IIA vs type I).
C. Absolute level: the in vivo ATP turnover of a stimulated isometric contraction of the human
   quadriceps, 5.6 mmol/kg dry/s (Hultman & Sjoholm 1983), per kg wet (/4.3), split between the
   fibre types with the ratio of B and 50 % slow fibres.
D. Energy: the initial processes split PCr (ATP is rephosphorylated during contraction), so the
   isometric tetanic initial rate is e0 = ATP rate x 34 kJ/mol (Woledge & Reilly 1988).
E. Activation share a = SR pump / (actomyosin + SR pump) per fibre type (Szentesi 2001).
F. Recovery: oxidative resynthesis from glycogen, consistent with the study's own conversion of
   energy to oxygen (20.1 kJ/L): r = (20.1 kJ/L x 22.39 L/mol / 5.33 ATP per O2) / 34 kJ/mol - 1,
   the same for both fibre types in steady aerobic exercise. With it, overall efficiency =
   initial efficiency / (1 + r) exactly.
G. Velocity dependence: the shortening energy rate is maintenance + a shortening heat linear in
   speed (He 2000, human fibres; Barclay 1993) + the work done:
       e_init,tet(v) = e0 + alpha |v| + P_tet(v),   P_tet = (sigma/rho) FV(v, L0) |v|,
   with the model's own force-velocity relation, so the model's efficiency is what the data say.
   alpha is set so that the peak initial efficiency P/e_init at full activation equals a target,
   for both types (He 2000: peak efficiency similar for all human fibre types). The default
   target is the delta efficiency of human cycling (Moseley & Jeukendrup 2001, 0.258) times
   (1 + r): delta efficiency is the overall efficiency of working muscle without the fixed
   costs, averaged over fibres and pedal-cycle phases, so the fibres' peak is at least that.
   Equality is the conservative (costlier) reading.
H. This is exactly the Tsianos form (e1 v^2 + e2 v + e3)/(e4 - v): with c = cV0 + cV1 and
   S = sigma/rho, e4 = -Vmax/c, e1 = alpha - S/c, e2 = -(e0 + alpha e4) + S Vmax/c,
   e3 = e0 e4 (checked numerically below).
"""
import argparse
import csv
import json
import math
import pathlib
import sys

import numpy as np
from scipy.optimize import brentq

ROOT = pathlib.Path(__file__).resolve().parents[2]
TABLE = ROOT / "models/energetics/human_energetics_literature.csv"
OUT_DIR = ROOT / "models/energetics"
MOLAR_VOLUME_L = 22.39  # L/mol of an ideal gas at 0 C and 1 atm (STPD), the basis of 20.1 kJ/L


#: The built-in sets: name -> the source of step G's target.
SETS = {"tsianos2012_human": "cycling", "tsianos2012_human_barclay96": "barclay96"}


def table():
    rows = {r["id"]: r for r in csv.DictReader(TABLE.open())}
    used = set()

    def value(key):
        r = rows[key]
        if r["role"] == "knee_extension_check":
            raise SystemExit(f"refusing to use {key}: knee-extension data are never fitted")
        used.add(key)
        return float(r["value"])
    return rows, value, used


def derive(target="cycling", peak_efficiency=None):
    """target: "cycling" or "barclay96" (step G); peak_efficiency overrides both."""
    import vo2sim
    rows, v, used = table()
    db = vo2sim.FiberTypeDatabase.human_vm401()
    S = db.tissue.specific_tension_Pa / db.tissue.density_kg_per_m3  # W/kg per L0/s
    steps = {}
    fT = v("stienen_q10") ** ((37.0 - 20.0) / 10.0)                               # A
    fibre = {"slow": (v("szentesi_am_I") + v("szentesi_sr_I")) * fT / 1000.0,     # B (mmol/L/s)
             "fast": (v("szentesi_am_IIA") + v("szentesi_sr_IIA")) * fT / 1000.0}
    ratio = fibre["fast"] / fibre["slow"]
    mixed = v("hultman_iso") / v("dry_wet")                                      # C (mmol/kg/s)
    phi = v("vm_human_composition")
    atp = {"slow": mixed / (phi + (1 - phi) * ratio)}
    atp["fast"] = ratio * atp["slow"]
    dH = v("pcr_enthalpy")                                                        # D (kJ/mol)
    e0 = {t: atp[t] * dH for t in atp}                                           # W/kg
    a = {"slow": v("szentesi_sr_I") / (v("szentesi_am_I") + v("szentesi_sr_I")),  # E
         "fast": v("szentesi_sr_IIA") / (v("szentesi_am_IIA") + v("szentesi_sr_IIA"))}
    per_atp_ox = v("o2_energy") * MOLAR_VOLUME_L / v("atp_per_o2")                # F (kJ/mol ATP)
    r = per_atp_ox / dH - 1.0
    if peak_efficiency is not None:                                               # G
        eta, eta_source = float(peak_efficiency), "given (--peak-efficiency)"
    elif target == "cycling":
        eta, eta_source = v("moseley01_delta_eff") * (1.0 + r), "TABLE moseley01_delta_eff x (1 + r)"
    elif target == "barclay96":
        eta, eta_source = v("barclay96_eff_slow"), "TABLE barclay96_eff_slow"
    else:
        raise SystemExit(f"unknown efficiency target {target!r} (cycling, barclay96)")
    coefficients = {}
    for t in ("slow", "fast"):
        ft = getattr(db, t)
        Vmax = ft.Vmax_L0_per_s
        V = np.linspace(Vmax, 0.0, 20001)[1:-1]
        P = S * ft.calc_force_velocity(V, np.ones_like(V)) * np.abs(V)

        def peak(alpha):
            return float(np.max(P / (e0[t] + alpha * np.abs(V) + P)))
        if peak(0.0) <= eta:
            raise SystemExit(f"{t}: the peak efficiency {eta} is not reachable (max {peak(0.0):.3f} with no shortening heat)")
        alpha = brentq(lambda x: peak(x) - eta, 0.0, 1e6, xtol=1e-10)
        eff = P / (e0[t] + alpha * np.abs(V) + P)
        i = int(np.argmax(eff))
        c = ft.cV0 + ft.cV1                                                      # H
        e4 = -Vmax / c
        e1 = alpha - S / c
        e2 = -(e0[t] + alpha * e4) + S * Vmax / c
        e3 = e0[t] * e4
        rational = (e1 * V ** 2 + e2 * V + e3) / (e4 - V)
        err = float(np.max(np.abs(rational - (e0[t] + alpha * np.abs(V) + P))))
        assert err < 1e-8 * float(np.max(rational)), err
        slope0 = (e2 * e4 + e3) / e4 ** 2
        coefficients[t] = {"e1": e1, "e2": e2, "e3": e3, "e4": e4, "a": a[t], "r": r}
        steps[t] = {"contraction_atpase_fibre_37C_mmol_per_L_s": fibre[t],
                    "atp_turnover_in_vivo_mmol_per_kg_s": atp[t],
                    "isometric_tetanic_initial_rate_W_per_kg": e0[t],
                    "activation_fraction": a[t],
                    "shortening_heat_coefficient_W_per_kg_per_L0_s": alpha,
                    "peak_initial_efficiency": float(eff[i]),
                    "velocity_at_peak_efficiency_L0_per_s": float(V[i]),
                    "velocity_at_peak_efficiency_over_Vmax": float(V[i] / Vmax),
                    "energy_rate_at_0_95_Vmax_over_isometric": float(
                        (e0[t] + alpha * 0.95 * abs(Vmax) + S * ft.calc_force_velocity(np.array([0.95 * Vmax]), np.array([1.0]))[0] * 0.95 * abs(Vmax)) / e0[t]),
                    "lengthening_zero_crossing_L0_per_s": float(-(1 - a[t]) * e0[t] / slope0) if slope0 < 0 else None}
    shared = {"temperature_factor_20_to_37C": fT, "fast_over_slow_atpase": ratio,
              "mixed_in_vivo_atp_turnover_mmol_per_kg_s": mixed, "pcr_enthalpy_kJ_per_mol": dH,
              "oxidative_energy_per_atp_kJ_per_mol": per_atp_ox, "recovery_ratio": r,
              "target_peak_initial_efficiency": eta, "target_peak_initial_efficiency_source": eta_source,
              "work_scale_S_W_per_kg_per_L0_s": S}
    v("he_linear")  # the linear shortening-heat form of step G
    return coefficients, steps, shared, sorted(used)


DESCRIPTIONS = {
    "cycling": "a peak initial efficiency of {eta:.3f}, the delta efficiency of human cycling times (1 + r)",
    "barclay96": "a peak initial efficiency of {eta:.3f}, the mouse soleus measurement in vitro (Barclay 1996)",
    "given": "a peak initial efficiency of {eta:.3f} (given)",
}


def build(name, target="cycling", peak_efficiency=None):
    """The coefficient file's content, and the derivation's per-fibre-type steps."""
    coef, steps, shared, used = derive(target, peak_efficiency)
    kind = "given" if peak_efficiency is not None else target
    src = "DERIVED: scripts/models/derive_human_energetics.py from models/energetics/human_energetics_literature.csv"
    out = {
        "format": "vo2sim.energetics",
        "format_version": 1,
        "name": name,
        "model": "Tsianos2012",
        "description": "Human coefficients for the Tsianos, Rustin & Loeb (2012) energetics structure, derived "
                       "from human muscle data (docs/human_energetics.md): isometric tetanic initial rates from the "
                       "in vivo ATP turnover of the quadriceps split by the fibre-type ATPase ratio, activation shares "
                       "from human fibres, oxidative recovery from the stoichiometry behind the study's 20.1 kJ/L O2, "
                       "and a linear shortening heat set for "
                       + DESCRIPTIONS[kind].format(eta=shared["target_peak_initial_efficiency"])
                       + ", with the model's own force-velocity relation. Knee-extension data were not used. "
                         "Generated; do not edit by hand.",
        "generated_by": "scripts/models/derive_human_energetics.py",
        "sources": {
            "DERIVED": src,
            "TABLE": "models/energetics/human_energetics_literature.csv rows " + ", ".join(used),
            "SPEC-REC": "vo2sim's choice (docs/muscle_model.md, 'Energetics'): PCr resynthesis time constant about 30 s (used only with the lag option)",
            "SPEC-LEN": "vo2sim's choice (docs/muscle_model.md, 'Energetics'): lengthening floor of one third of the isometric cross-bridge rate (option)",
            "WANG2010": "Wang Z. et al. (2010) Am J Clin Nutr 92:1369: skeletal muscle 13 kcal/kg/day = 0.63 W/kg (option)",
        },
        "velocity_normalization": {"value": "L0_per_s", "fixed": True,
                                   "source": "DERIVED (the shortening heat and work are per L0/s; another unit would "
                                             "change the work term, so the muscle refuses to override it)"},
        "units": {"e1": "W s^2/(kg L0^2)", "e2": "W s/(kg L0)", "e3": "W L0/(kg s)", "e4": "L0/s"},
        "fiber_types": {t: {
            "e1": {"value": coef[t]["e1"], "source": "DERIVED (step H)"},
            "e2": {"value": coef[t]["e2"], "source": "DERIVED (step H)"},
            "e3": {"value": coef[t]["e3"], "source": "DERIVED (steps A-D, H)"},
            "e4": {"value": coef[t]["e4"], "source": "DERIVED (step H: -Vmax/(cV0 + cV1) of the fibre type)"},
            "activation_fraction_a": {"value": coef[t]["a"], "source": "DERIVED (step E; TABLE szentesi_*)"},
            "recovery_ratio_r": {"value": coef[t]["r"], "source": "DERIVED (step F; TABLE pcr_enthalpy, o2_energy, atp_per_o2)"},
            "recovery_time_constant_s": {"value": 30.0, "source": "SPEC-REC"},
        } for t in ("slow", "fast")},
        "lengthening_floor_fraction": {"value": 0.3333333333333333, "source": "SPEC-LEN"},
        "lengthening_model": {"value": "linear_with_floor",
                              "source": "DERIVED: with human coefficients the linear continuation reaches zero at "
                                        f"{steps['slow']['lengthening_zero_crossing_L0_per_s']:.3f} (slow) and "
                                        f"{steps['fast']['lengthening_zero_crossing_L0_per_s']:.3f} L0/s (fast), so any lengthening "
                                        "would cost no cross-bridge energy; human muscle splits ATP while lengthening at a lower "
                                        "rate than isometrically (TABLE barclay15_activation source: Barclay 2015), hence the floor "
                                        "of one third (SPEC-LEN)"},
        "basal_rate_W_per_kg": {"value": 0.63, "source": "WANG2010"},
        "derivation": {"shared": shared, "per_fiber_type": steps},
    }
    return out, steps, coef


def write(out, path):
    """Atomically, and only a file that loads."""
    import vo2sim
    path = pathlib.Path(path)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    try:
        vo2sim.Tsianos2012Energetics.load(str(tmp))
    except Exception:
        tmp.unlink()
        raise
    tmp.replace(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", choices=sorted(SETS), help="write one built-in set (default: all of them)")
    ap.add_argument("--peak-efficiency", type=float, default=None,
                    help="a custom target peak initial efficiency (sensitivity studies; needs --name and --out)")
    ap.add_argument("--name", help="the name of a custom set")
    ap.add_argument("--out", help="output file (default: models/energetics/NAME.json)")
    a = ap.parse_args()
    if a.peak_efficiency is not None:
        if not (a.name and a.out):
            ap.error("--peak-efficiency needs --name and --out")
        jobs = [(a.name, "cycling", a.peak_efficiency, a.out)]
    else:
        names = [a.set] if a.set else list(SETS)
        if a.out and len(names) != 1:
            ap.error("--out needs --set")
        jobs = [(n, SETS[n], None, a.out or OUT_DIR / f"{n}.json") for n in names]
    for name, target, eta, path in jobs:
        out, steps, coef = build(name, target, eta)
        write(out, path)
        print(f"wrote {path}")
        for t in ("slow", "fast"):
            s = steps[t]
            print(f"  {t}: e0 {s['isometric_tetanic_initial_rate_W_per_kg']:.1f} W/kg, a {s['activation_fraction']:.3f}, "
                  f"r {coef[t]['r']:.3f}, alpha {s['shortening_heat_coefficient_W_per_kg_per_L0_s']:.1f}, "
                  f"peak efficiency {s['peak_initial_efficiency']:.3f} at {s['velocity_at_peak_efficiency_over_Vmax']:.3f} Vmax")
    return 0


if __name__ == "__main__":
    sys.exit(main())
