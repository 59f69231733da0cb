"""How much the energetics model matters: predictions made with different energetics, side by side.

``vo2sim predict --energetics M`` optimizes and predicts with one model. This module takes several
such results (one per model) and

- lines up their predictions (metabolic rate, knee-extensor and pulmonary VO2 against load, with
  the measured data in the report);
- prices every run's winning motions with every model (Tsianos 2012 and the three established
  models, docs/energetics_models.md), which separates what an optimizer prefers (the motion) from
  how a model prices it;
- says where the models differ on the same motion: per muscle, and per term as heat (total -
  work) against the mechanical work each model counts (the one split all four share).

    vo2sim compare-energetics RUN_DIR_OR_RESULTS.json ... --out DIR

writes ``DIR/comparison.json`` (format ``vo2sim.energetics_comparison``) and a self-contained
``DIR/comparison.html`` (vo2sim.reports.energetics_report.write_comparison_report).
"""
from __future__ import annotations

from typing import Dict, Sequence

import numpy as np

from .. import _core
from ..energetics_models import MODELS, evaluate_task_result
from ..predict.documents import task_for_results
from ..study import vo2_from_rates
from ..task import QUADRICEPS

__all__ = ["ALL_MODELS", "COMPARISON_FORMAT", "read_results", "compare"]

#: Every model a motion is priced with: the simulation's own and the three established ones.
ALL_MODELS = ("tsianos2012",) + MODELS
COMPARISON_FORMAT = "vo2sim.energetics_comparison"


def read_results(path: str) -> dict:
    """A results.json (or the directory holding one) of ``vo2sim predict``, read and checked by
    vo2sim.predict.documents.read_results, with the file it came from in ``_path``."""
    from ..predict.documents import read_results as read, results_file
    doc = read(path)
    doc["_path"] = results_file(path)
    return doc


def _model_of(doc: dict) -> str:
    return doc["loads"][0].get("energetics_model") or "tsianos2012"


def _price(task, params, load: float, num_cycles: int, conversion: dict) -> Dict[str, dict]:
    """The winner's motion priced by every model: total, quadriceps, per muscle, per term, VO2."""
    r = task.simulate(np.asarray(params, dtype=float), load_W=load, num_cycles=num_cycles, output_interval_s=1e-3)
    est = evaluate_task_result(task, r)
    # The models' terms have no common names (Tsianos splits by biochemistry: activation, cross-
    # bridge, recovery; the others by heat source), but every one of them is heat + work, so the
    # common split is the work rate they count and the heat (total - work). Tsianos' work is the
    # active element's, which is what Bhargava and Uchida count; Umberger 2010 leaves out
    # negative work.
    out = {"tsianos2012": {"total_W": r.metabolic_rate_W,
                           "per_muscle_W": {c: m.metabolic_rate_W for c, m in r.per_muscle.items()},
                           "terms_W": {"activation_W": r.activation_W, "cross_bridge_W": r.cross_bridge_W,
                                       "recovery_W": r.recovery_W},
                           "work_W": sum(m.active_work_J for m in r.per_muscle.values()) / task.period_s}}
    for m in MODELS:
        out[m] = {"total_W": est.total_W[m], "per_muscle_W": dict(est.per_muscle_W[m]),
                  "terms_W": {k: v for k, v in est.terms_W[m].items() if k != "total_W"},
                  "work_W": est.terms_W[m]["mechanical_work_W"]}
    for m, d in out.items():
        d["heat_W"] = d["total_W"] - d["work_W"]
        d["quadriceps_W"] = sum(d["per_muscle_W"][c] for c in QUADRICEPS)
        d["vo2_pulmonary_rise_L_min"], d["vo2_knee_extensors_L_min"] = vo2_from_rates(
            d["total_W"], d["quadriceps_W"], conversion)
    return out


def compare(docs: Sequence[dict]) -> dict:
    """The comparison document (see the module docstring)."""
    if not docs:
        raise _core.InvalidParameterError("compare-energetics: give at least one results file")
    loads = [l["load_W"] for l in docs[0]["loads"]]
    for d in docs[1:]:
        if [l["load_W"] for l in d["loads"]] != loads:
            raise _core.InvalidParameterError(
                f"compare-energetics: {d['_path']}: loads {[l['load_W'] for l in d['loads']]} differ from "
                f"{docs[0]['_path']}'s {loads}")
    runs = []
    for d in docs:
        # The run's own leg (a model variant travels whole in its settings) and Tsianos set.
        task = task_for_results(d)
        run = {"source": d["_path"], "energetics_model": _model_of(d), "loads": []}
        for l in d["loads"]:
            run["loads"].append({
                "load_W": l["load_W"], "acceptable": l["acceptable"],
                "movement_error_deg2s": l["movement_error_deg2s_per_cycle"][-1],
                "metabolic_rate_W": l["metabolic_rate_W"],
                "vo2_knee_extensors_L_min": l["vo2_knee_extensors_L_min"],
                "vo2_pulmonary_rise_L_min": l["vo2_pulmonary_rise_L_min"],
                "priced_by": _price(task, l["parameters"], l["load_W"], d["settings"]["num_cycles"], d["vo2_conversion"])})
        runs.append(run)
    # Where the models differ on one motion: the first run's, per load.
    differences = []
    for k, P in enumerate(loads):
        priced = runs[0]["loads"][k]["priced_by"]
        codes = list(priced["tsianos2012"]["per_muscle_W"])
        spread = {c: max(priced[m]["per_muscle_W"][c] for m in ALL_MODELS) -
                  min(priced[m]["per_muscle_W"][c] for m in ALL_MODELS) for c in codes}
        parts = {part: {m: priced[m][part + "_W"] for m in ALL_MODELS} for part in ("heat", "work")}
        part_spread = {part: max(v.values()) - min(v.values()) for part, v in parts.items()}
        differences.append({"load_W": P, "motion_of": runs[0]["energetics_model"],
                            "total_W": {m: priced[m]["total_W"] for m in ALL_MODELS},
                            "heat_W": parts["heat"], "work_W": parts["work"],
                            "term_spread_W": part_spread,
                            "largest_spread_term": max(part_spread, key=part_spread.get),
                            "muscle_spread_W": dict(sorted(spread.items(), key=lambda kv: -kv[1])),
                            "largest_spread_muscle": max(spread, key=spread.get)})
    return {"format": COMPARISON_FORMAT, "format_version": 1, "vo2sim_version": _core.__version__,
            "loads_W": loads, "runs": runs, "differences": differences}


# -- the report --------------------------------------------------------------------------------------
