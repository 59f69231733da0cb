"""The regression guard (vo2sim predict --compare BASELINE.json): a run's predictions against a
baseline results.json, load by load, within stated tolerances."""
from __future__ import annotations

import dataclasses
import json
from typing import List, Optional, Tuple

from .. import jsonfile
from .settings import PredictSettings

#: Default tolerances of ``--compare``: relative on rates, absolute on VO2 and movement error.
COMPARE_TOLERANCES = {"metabolic_rate_W": 0.02, "vo2_L_min": 0.01, "movement_error_deg2s": 1.0}
#: The defaults when the run and the baseline computed with different numerics
#: (vo2sim.reproducibility: a run not pinned, or pinned on one side only, or a baseline that records
#: none): their searches part after a few generations, as two seeds' do, and may end in other
#: basins. Measured: the converged preset on a fresh clone on another 2-core machine (unpinned)
#: ended 2.4 % below the documented run's rate at 11 W and 1.05 % above at 23.5 W (docs/predict.md,
#: "Reproducible across machines"), so 3 % on rates and 0.015 L/min on VO2.
CROSS_NUMERICS_TOLERANCES = {"metabolic_rate_W": 0.03, "vo2_L_min": 0.015, "movement_error_deg2s": 1.0}


#: What ``compare_results`` reads of each load of a baseline.
_COMPARED_LOAD_KEYS = ("load_W", "metabolic_rate_W", "vo2_pulmonary_rise_L_min", "vo2_knee_extensors_L_min",
                       "movement_error_deg2s_per_cycle")
#: Settings that, when they differ from the baseline's, make a difference expected; reported, not
#: failed: every PredictSettings field and what the results record of the task (the model's file
#: or variant text is compared through the leg's ergometer constant and the energetics named).
_COMPARED_SETTINGS = tuple(f.name for f in dataclasses.fields(PredictSettings)) + (
    "model", "energetics", "established_energetics", "ergometer_constant")


def check_baseline(baseline, source: str = "baseline") -> None:
    """Raise DataFileError naming the file and the key unless ``baseline`` is a predict results
    document (its schema, vo2sim/schemas/predict_results.schema.json; the time series may be
    left out), so that a bad baseline is refused before a run, not after it."""
    jsonfile.validate(baseline, "predict_results", f"--compare {source}")


def compare_results(current: dict, baseline: dict, tolerances: Optional[dict] = None) -> Tuple[bool, List[str]]:
    """Per-load differences against a baseline results.json; (all within tolerance, lines).

    Fails when a load of either is missing from the other, when the energetics models differ, or
    when a compared number is beyond its tolerance; settings that differ are listed (a note, since
    a user may compare on purpose across settings)."""
    check_baseline(baseline)
    lines, ok = [], True
    same = _same_numerics(current.get("numerics"), baseline.get("numerics"))
    if not same:
        lines.append("note: this run and the baseline computed with different numerics (or one records none; "
                     "vo2sim numerics): the searches part, so the cross-numerics tolerances apply")
    tol = {**(COMPARE_TOLERANCES if same else CROSS_NUMERICS_TOLERANCES), **(tolerances or {})}
    base = {round(l["load_W"], 6): l for l in baseline["loads"]}
    # As they read back from JSON (an in-memory run's settings hold tuples where files hold lists).
    cur_s, base_s = (json.loads(json.dumps(d.get("settings", {}))) for d in (current, baseline))
    differ = [k for k in _COMPARED_SETTINGS if k in base_s and cur_s.get(k) != base_s[k]]
    if differ:
        lines.append("note: settings differ from the baseline's: " +
                     ", ".join(f"{k} {cur_s.get(k)!r} vs {base_s[k]!r}" for k in differ))
    missing = sorted(set(base) - {round(l["load_W"], 6) for l in current["loads"]})
    for P in missing:
        lines.append(f"{P:g} W: in the baseline, not in this run: NOT COMPARED")
        ok = False
    for l in current["loads"]:
        b = base.get(round(l["load_W"], 6))
        if b is None:
            lines.append(f"{l['load_W']:g} W: not in the baseline")
            ok = False
            continue
        m, mb = l.get("energetics_model", "tsianos2012"), b.get("energetics_model", "tsianos2012")
        if m != mb:  # the numbers would not be comparable
            lines.append(f"{l['load_W']:g} W energetics_model: {m} vs baseline {mb}: DIFFERENT MODEL")
            ok = False
            continue
        checks = [
            ("metabolic_rate_W", l["metabolic_rate_W"], b["metabolic_rate_W"],
             tol["metabolic_rate_W"] * abs(b["metabolic_rate_W"])),
            ("vo2_pulmonary_rise_L_min", l["vo2_pulmonary_rise_L_min"], b["vo2_pulmonary_rise_L_min"], tol["vo2_L_min"]),
            ("vo2_knee_extensors_L_min", l["vo2_knee_extensors_L_min"], b["vo2_knee_extensors_L_min"], tol["vo2_L_min"]),
            ("movement_error_deg2s (last cycle)", l["movement_error_deg2s_per_cycle"][-1],
             b["movement_error_deg2s_per_cycle"][-1], tol["movement_error_deg2s"]),
        ]
        for name, v, ref, t in checks:
            within = abs(v - ref) <= t
            ok &= within
            lines.append(f"{l['load_W']:g} W {name}: {v:.6g} vs baseline {ref:.6g} (difference {v - ref:+.3g}, "
                         f"tolerance {t:.3g}) {'ok' if within else 'BEYOND TOLERANCE'}")
    return ok, lines


def _same_numerics(a: Optional[dict], b: Optional[dict]) -> bool:
    """Whether two runs' recorded numerics (results' "numerics": the optimizer's and the
    simulations' fingerprints) compute alike."""
    from ..reproducibility import same_numerics
    if not a or not b or len(a.get("simulations", [])) != len(b.get("simulations", [])):
        return False
    return same_numerics(a.get("optimizer"), b.get("optimizer")) and all(
        same_numerics(x, y) for x, y in zip(a["simulations"], b["simulations"]))
