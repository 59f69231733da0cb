"""Where the prediction leaves the measured thigh VO2, cause by cause (docs/validity.md).

Each candidate cause is a named variant of the default prediction with a source of its own,
independent of the knee-extension VO2 data (which stay the check). A variant is one of three
kinds:

- ``conversion``: the same metabolic rates, another knee-extensor resting offset in the VO2
  conversion (models/experimental/vo2_conversion.json);
- ``same motions``: the default run's winning excitations simulated again with another
  energetics set, or priced by an established model. The energy does not act on the dynamics, so
  the motion is the default's exactly; only its price changes;
- ``re-optimized``: a ``vo2sim predict`` run of the variant (a knee model variant or a search
  setting) with the default run's preset and seed, so that the difference is the variant's and
  not the optimizer's luck (common random numbers);
- ``combined``: a re-optimized run with a conversion variant (COMBINATIONS), exact since the
  conversion only adds a constant.

    .venv/bin/python scripts/causes.py run NAME --out DIR [--resume]    # a re-optimized variant
    .venv/bin/python scripts/causes.py table DEFAULT_RESULTS.json [NAME=DIR ...] --json OUT [--figure PNG]

In Python: ``causes_table(read_results(path), {name: results})`` (vo2sim.predict.documents'
read_results) gives every row as a plain dict (VO2 per load in L/min, its change from the
default, slopes, absorbed fractions, peak speeds).
"""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

from .. import _core
from ..evaluate import TaskSpec
from ..model_variant import base_model_json, model_variant
from ..predict.documents import read_results
from ..study import load_thigh_vo2_data
from ..task import QUADRICEPS

__all__ = ["CAUSES", "COMBINATIONS", "Cause", "KINDS", "calibrated_ergometer_constant", "cause", "causes_table",
           "markdown_table", "measured_at_L_min", "measured_slope_L_min_per_W", "peak_extension_speed_deg_s",
           "reoptimized_setup", "resting_offsets_L_min", "run_reoptimized",
           "same_motion_rates", "slope_L_min_per_W", "write_table"]

KINDS = ("conversion", "same motions", "re-optimized", "combined")


@dataclasses.dataclass(frozen=True)
class Cause:
    """One candidate cause as a variant of the default prediction."""
    name: str
    item: str                                #: what it tests: "ergometer", "movement error", ...
    kind: str                                #: one of KINDS
    change: str                              #: what differs from the default, in words
    source: str                              #: the variant's own source (never the knee VO2 data)
    resting_offset: Optional[str] = None     #: conversion: the vo2_conversion.json key of the offset
    energetics: Optional[str] = None         #: same motions or re-optimized: a Tsianos 2012 set (built-in name)
    established: Optional[str] = None        #: same motions: an established model
    ergometer_constant: Optional[str] = None  #: re-optimized: "calibrated" (calibrated_ergometer_constant)
    acceptance_margin: Optional[float] = None  #: re-optimized: the search's margin inside the limit
    tendon_ratio: Optional[float] = None     #: re-optimized: the quadriceps' L0T / tendon length of the file

    def __post_init__(self):
        if self.kind not in KINDS:
            raise _core.InvalidParameterError(f"causes: invalid kind = {self.kind!r} of {self.name}: expected one of "
                                              f"{', '.join(KINDS)}")


CAUSES: tuple = (
    Cause("ergometer_calibrated", "ergometer", "re-optimized",
          "law constant c = 2.62 -> the c at which the law absorbs the nominal load on the target motion",
          "a calibrated ergometer's nominal load is the power its brake absorbs (Andersen et al. 1985, J Appl "
          "Physiol 59:1647: the Copenhagen knee-extension ergometer, its load the flywheel's brake power); c "
          "from the study's own law and target (vo2sim.Leg inverse dynamics)", ergometer_constant="calibrated"),
    Cause("movement_limit_half", "movement error", "re-optimized",
          "the search accepts movement errors up to 2.5 deg^2 s per cycle (acceptance margin 0.5) instead of 4.85",
          "half the study's 5 deg^2 s (an RMS tracking error of 1.6 deg instead of 2.2 deg over the 1 s cycle), "
          "the tightest margin vo2sim predict takes; it asks how much of the allowance the optimizer spends on "
          "extending slowly", acceptance_margin=0.5),
    Cause("energetics_peak_efficiency_0425_reoptimized", "energetics", "re-optimized",
          "the human set with a peak initial efficiency of 0.425 (tsianos2012_human_barclay96), re-optimized",
          "Barclay 1996 (mouse soleus in vitro), docs/human_energetics.md", energetics="tsianos2012_human_barclay96"),
    Cause("tendon_quadriceps_L0T_is_file_length", "tendon", "re-optimized",
          "the quadriceps tendons' L0T (length at F0) = the model file's tendon length, instead of 1.05 times it",
          "the other reading of the study's Table 1 (Delp 1990's tendon slack lengths): Virtual Muscle normalizes "
          "the tendon by L0T and suggests 1.05 x slack only when L0T is unknown (VM 4 manual p.54). Read so for "
          "every muscle, SM's fascicle passes its maximal length as the knee extends (docs/validity.md)",
          tendon_ratio=1.0),
    Cause("energetics_peak_efficiency_0425", "energetics", "same motions",
          "the human set with a peak initial efficiency of 0.425 (tsianos2012_human_barclay96)",
          "Barclay 1996 (mouse soleus in vitro), docs/human_energetics.md", energetics="tsianos2012_human_barclay96"),
    Cause("energetics_transcribed", "energetics", "same motions",
          "the coefficients as transcribed from Tsianos et al. 2012 (tsianos2012_transcribed)",
          "Tsianos, Rustin & Loeb 2012, IEEE TNSRE 20:117 (docs/human_energetics.md)",
          energetics="tsianos2012_transcribed"),
    Cause("energetics_umberger2010", "energetics", "same motions", "Umberger 2010's model on the same fibre states",
          "Umberger, Gerritsen & Martin 2003; Umberger 2010, J R Soc Interface 7:1329 (docs/energetics_models.md)",
          established="umberger2010"),
    Cause("energetics_bhargava2004", "energetics", "same motions", "Bhargava 2004's model on the same fibre states",
          "Bhargava, Pandy & Anderson 2004, J Biomech 37:81 (docs/energetics_models.md)", established="bhargava2004"),
    Cause("energetics_uchida2016", "energetics", "same motions", "Uchida 2016's model on the same fibre states",
          "Uchida, Hicks, Dembia & Delp 2016, PLoS One 11:e0150378 (docs/energetics_models.md)",
          established="uchida2016"),
    Cause("offset_thigh_baseline", "VO2 conversion", "conversion",
          "knee-extensor resting offset 0.07 -> the measured thigh baseline before exercise",
          "models/experimental/vo2_conversion.json, thigh_baseline_L_min", resting_offset="thigh_baseline_L_min"),
    Cause("offset_resting_muscle", "VO2 conversion", "conversion",
          "knee-extensor resting offset 0.07 -> resting skeletal muscle's rate times the quadriceps' mass",
          "models/experimental/vo2_conversion.json, quadriceps_resting_L_min",
          resting_offset="quadriceps_resting_L_min"),
)


#: Pairs of a re-optimized cause and a conversion cause shown together as well: the conversion
#: adds a constant to VO2, so it combines with any run exactly (the causes the evidence supports,
#: docs/validity.md).
COMBINATIONS = (("ergometer_calibrated", "offset_thigh_baseline"),)


def cause(name: str) -> Cause:
    """The cause of that name; InvalidParameterError listing the names otherwise."""
    for c in CAUSES:
        if c.name == name:
            return c
    raise _core.InvalidParameterError(f"causes: invalid cause = {name!r}: expected one of "
                                      f"{', '.join(c.name for c in CAUSES)}")


def calibrated_ergometer_constant(model_json: Optional[str] = None) -> float:
    """The ergometer law's c at which it absorbs exactly the nominal load P on the target motion
    (the study's sinusoid): c x (absorbed / P) with the model's own c; the absorbed power is linear
    in P, so any load gives it (computed at 23.5 W)."""
    from ..leg import Leg
    model = _core.KneeModel.parse(model_json or base_model_json(), "<model>")
    load = 23.5
    absorbed = Leg(model).inverse_dynamics(load).ergometer_mean_power_W
    return model.ergometer["constant"] * absorbed / load


# -- re-optimized variants ---------------------------------------------------------------------------

def reoptimized_setup(c: Cause, base_settings=None):
    """(PredictSettings, TaskSpec) of a re-optimized cause: the base settings (default: the
    converged preset, seed 0, as the committed default run) with the cause's change."""
    from ..predict import PRESETS
    if c.kind != "re-optimized":
        raise _core.InvalidParameterError(f"causes: invalid cause = {c.name!r}: it is a {c.kind} variant, "
                                          f"not re-optimized")
    s = base_settings if base_settings is not None else PRESETS["converged"]
    spec = TaskSpec()
    if c.ergometer_constant == "calibrated":
        k = calibrated_ergometer_constant()
        spec = TaskSpec(model_json=model_variant(base_model_json(), ergometer_constant=round(k, 4),
                                                 why=f"cause {c.name} ({c.source})"))
    if c.tendon_ratio is not None:
        spec = TaskSpec(model_json=model_variant(base_model_json(), quadriceps={
            m: {"tendon_length_at_F0_over_slack": c.tendon_ratio} for m in QUADRICEPS},
            why=f"cause {c.name} ({c.source})"))
    if c.energetics is not None:
        spec = dataclasses.replace(spec, energetics=c.energetics)
    if c.acceptance_margin is not None:
        s = dataclasses.replace(s, acceptance_margin=c.acceptance_margin)
    return s, spec


def run_reoptimized(c: Cause, out_dir: str, *, resume: bool = False, base_settings=None, **predict_options) -> dict:
    """Run the cause's vo2sim predict (checkpointed, resumable) and return its results."""
    from ..predict import predict
    s, spec = reoptimized_setup(c, base_settings)
    return predict(s, out_dir, resume=resume, spec=spec, **predict_options)


# -- the default run and the variants computed on it --------------------------------------------------

def resting_offsets_L_min() -> Dict[str, float]:
    """The knee-extensor resting offsets of models/experimental/vo2_conversion.json (L/min): the
    study's (``knee_extensor_resting_L_min``) and the alternatives, each with its own source."""
    doc = json.loads(_core.builtin_data_file("experimental/vo2_conversion.json"))
    out = {"knee_extensor_resting_L_min": doc["knee_extensor_resting_L_min"]["value"]}
    out.update({k: v["value"] for k, v in doc["alternative_resting_offsets"].items() if isinstance(v, dict)})
    return out


def _quadriceps_W(per_muscle: Mapping[str, float]) -> float:
    return float(sum(per_muscle[c] for c in QUADRICEPS))


def same_motion_rates(doc: dict, names: Optional[Sequence[str]] = None) -> Dict[str, List[dict]]:
    """The default run's winners priced by each same-motion cause (and by the default itself,
    under "default"), per load in the run's order: {"quadriceps_W", "movement_error_deg2s",
    "ergometer_mean_power_W"}, and for the default also "peak_extension_speed_deg_s". Each winner
    is simulated again at the run's winner tolerance on a task with the cause's Tsianos set or
    established model (integrated in the simulation, as ``vo2sim predict --energetics`` prices
    it); the energy does not act on the dynamics, so the motion is the same (its movement error
    is recorded to show it)."""
    from ..predict.documents import task_for_results
    from ..predict.documents import simulate_winner
    from ..task import KneeTask
    chosen = [c for c in CAUSES if c.kind == "same motions" and (names is None or c.name in names)]
    task = task_for_results(doc)
    st = doc["settings"]
    tasks = {"default": task}
    tasks.update({c.name: KneeTask(task.model, energetics=c.energetics or st.get("energetics"),
                                   established_energetics=c.established) for c in chosen})
    out: Dict[str, List[dict]] = {name: [] for name in tasks}
    for load in doc["loads"]:
        for name, t in tasks.items():
            # The default's own simulation also gives the motion's peak speed (1 ms series).
            series = {"output_interval_s": 1e-3} if name == "default" else {}
            r = simulate_winner(t, load["parameters"], load["load_W"], st["num_cycles"], **series)
            est = t.established_energetics is not None
            rate = {c: (m.established_metabolic_rate_W if est else m.metabolic_rate_W) for c, m in r.per_muscle.items()}
            out[name].append({"quadriceps_W": _quadriceps_W(rate),
                              "movement_error_deg2s": float(r.movement_error_deg2s_per_cycle[r.averaging_cycle]),
                              "ergometer_mean_power_W": r.ergometer_mean_power_W})
            if series:
                out[name][-1]["peak_extension_speed_deg_s"] = _peak_extension_speed_deg_s(r, t.period_s)
    return out


def _peak_extension_speed_deg_s(r, period_s: float) -> float:
    """A TaskResult's (with a time series) peak knee extension speed in its averaging cycle."""
    t = np.asarray(r.time_s)
    k = r.averaging_cycle
    cycle = (t >= k * period_s) & (t <= (k + 1) * period_s)
    return float(np.max(np.asarray(r.knee_speed_deg_s)[cycle]))


def peak_extension_speed_deg_s(doc: dict) -> List[float]:
    """Each winner's peak knee extension speed (deg/s) in its averaging cycle: its run's task (a
    model variant travels in the settings) simulated at the winner tolerance with a 1 ms series.
    The target's is 40 deg x 2 pi / 1 s = 251 deg/s; how far below it a winner stays is what it
    saves on an ergometer whose resistance grows with the speed."""
    from ..predict.documents import task_for_results
    from ..predict.documents import simulate_winner
    task = task_for_results(doc)
    return [_peak_extension_speed_deg_s(simulate_winner(task, load["parameters"], load["load_W"],
                                                        doc["settings"]["num_cycles"], output_interval_s=1e-3),
                                        task.period_s) for load in doc["loads"]]


# -- slopes and the table ------------------------------------------------------------------------------

def slope_L_min_per_W(loads_W: Sequence[float], vo2_L_min: Sequence[float]) -> float:
    """The least-squares slope of VO2 against the nominal load (L/min per W)."""
    x, y = np.asarray(loads_W, dtype=float), np.asarray(vo2_L_min, dtype=float)
    if x.size < 2:
        return math.nan
    return float(np.polyfit(x, y, 1)[0])


def measured_slope_L_min_per_W() -> float:
    """The least-squares slope of the measured thigh VO2 against load
    (models/experimental/thigh_vo2_knee_extension.csv, every row)."""
    data = load_thigh_vo2_data()
    return slope_L_min_per_W([d["load_W"] for d in data], [d["vo2_L_min"] for d in data])


def measured_at_L_min(load_W: float) -> float:
    """The measured thigh VO2 interpolated linearly between the measured loads (NaN outside)."""
    data = sorted(load_thigh_vo2_data(), key=lambda d: d["load_W"])
    x = [d["load_W"] for d in data]
    if not x[0] <= load_W <= x[-1]:
        return math.nan
    return float(np.interp(load_W, x, [d["vo2_L_min"] for d in data]))


def _row(name: str, c: Optional[Cause], loads_W, vo2, acceptable, absorbed, peak_speed, default_vo2=None) -> dict:
    vo2 = [float(v) for v in vo2]
    ok = [bool(a) for a in acceptable]
    xs = [w for w, a in zip(loads_W, ok) if a]
    ys = [v for v, a in zip(vo2, ok) if a]
    row = {"name": name, "item": c.item if c else "default", "kind": c.kind if c else "default",
           "change": c.change if c else "the default prediction", "source": c.source if c else "",
           "loads_W": list(loads_W), "vo2_knee_extensors_L_min": vo2, "acceptable": ok,
           "ergometer_absorbed_fraction": [a / w if w > 0 else None for a, w in zip(absorbed, loads_W)],
           "peak_extension_speed_deg_s": list(peak_speed),
           "slope_L_min_per_W": slope_L_min_per_W(xs, ys),
           # Per watt the simulated ergometer absorbs: the slope a calibrated ergometer would show.
           "slope_per_absorbed_W_L_min_per_W": slope_L_min_per_W([p for p, a in zip(absorbed, ok) if a], ys),
           "excess_at_11W_L_min": (vo2[list(loads_W).index(11.0)] - measured_at_L_min(11.0)
                                   if 11.0 in loads_W else math.nan)}
    if default_vo2 is not None:
        row["change_L_min"] = [v - d for v, d in zip(vo2, default_vo2)]
    return row


def causes_table(doc: dict, reoptimized: Optional[Mapping[str, object]] = None,
                 same_motions: Optional[dict] = None) -> dict:
    """Every cause against the default run `doc`: per load the knee-extensor VO2 (L/min), its change
    from the default, acceptability and the ergometer's absorbed fraction of the nominal load, and
    per variant the least-squares slope over its acceptable loads and the excess over the measured
    thigh VO2 at 11 W. `reoptimized` maps a re-optimized cause's name to its results (a document,
    or its file or directory); `same_motions` is same_motion_rates(doc) if already computed."""
    conv = doc["vo2_conversion"]
    k = conv["aerobic_W_per_L_min"]
    offset = conv["knee_extensor_resting_L_min"]
    loads = [l["load_W"] for l in doc["loads"]]
    ok = [l["acceptable"] for l in doc["loads"]]
    absorbed = [l["ergometer_mean_power_W"] for l in doc["loads"]]
    quad = [l["quadriceps_metabolic_rate_W"] for l in doc["loads"]]
    default_vo2 = [q / k + offset for q in quad]
    sm = same_motions if same_motions is not None else same_motion_rates(doc)
    speed = [x["peak_extension_speed_deg_s"] for x in sm["default"]]
    rows = [_row("default", None, loads, default_vo2, ok, absorbed, speed)]
    offsets = resting_offsets_L_min()
    for c in CAUSES:
        if c.kind == "conversion":
            rows.append(_row(c.name, c, loads, [q / k + offsets[c.resting_offset] for q in quad], ok, absorbed,
                             speed, default_vo2))
        elif c.kind == "same motions" and c.name in sm:
            e = sm[c.name]
            rows.append(_row(c.name, c, loads, [x["quadriceps_W"] / k + offset for x in e], ok, absorbed, speed,
                             default_vo2))
        elif c.kind == "re-optimized" and reoptimized and c.name in reoptimized:
            r = reoptimized[c.name]
            r = read_results(r) if isinstance(r, str) else r
            by = {l["load_W"]: l for l in r["loads"]}
            ls = [by[w] for w in loads]
            run = dict(r, loads=ls)
            # Acceptable by the study's limit at 1e-8 and by the variant's own search limit (a
            # tighter one is the variant): a load whose search found nothing within it is marked.
            within = [l["acceptable"] and l.get("search", {}).get("acceptable", True) for l in ls]
            rows.append(_row(c.name, c, loads, [l["vo2_knee_extensors_L_min"] for l in ls],
                             within, [l["ergometer_mean_power_W"] for l in ls],
                             peak_extension_speed_deg_s(run), default_vo2))
    by_name = {r["name"]: r for r in rows}
    for a, b in COMBINATIONS:
        if a in by_name and b in by_name:
            ra, cb = by_name[a], cause(b)
            shift = offsets[cb.resting_offset] - offset
            both = Cause(f"{a} + {b}", "combined", "combined", f"{ra['change']}; and {cb.change}",
                         f"{ra['source']}; {cb.source}")
            rows.append(_row(both.name, both, loads, [v + shift for v in ra["vo2_knee_extensors_L_min"]],
                             ra["acceptable"], [f * w if f is not None else 0.0 for f, w in
                                                zip(ra["ergometer_absorbed_fraction"], loads)],
                             ra["peak_extension_speed_deg_s"], default_vo2))
    data = load_thigh_vo2_data()
    return {"format": "vo2sim.causes", "format_version": 1, "loads_W": loads, "rows": rows,
            "default_check": {"reported_quadriceps_W": quad, "resimulated_quadriceps_W":
                              [x["quadriceps_W"] for x in sm["default"]]},
            "measured": {"loads_W": [d["load_W"] for d in data], "vo2_L_min": [d["vo2_L_min"] for d in data],
                         "sd_L_min": [d["sd_L_min"] for d in data],
                         "slope_L_min_per_W": measured_slope_L_min_per_W(),
                         "at_11W_L_min": measured_at_L_min(11.0)}}


def markdown_table(table: dict) -> str:
    """The table of docs/validity.md: per cause the VO2 at every load (* not acceptable, or for a
    re-optimized variant not within its own search limit), the change from the default, the slopes,
    the absorbed fractions, the peak extension speeds and the excess at 11 W."""
    loads = table["loads_W"]
    head = ["cause", "kind"] + [f"{w:g} W" for w in loads] + [
        "slope (mL/min per W)", "per absorbed W", "absorbed / nominal", "peak extension speed (deg/s)",
        "excess at 11 W (L/min)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table["rows"]:
        cells = []
        for i, v in enumerate(r["vo2_knee_extensors_L_min"]):
            s = f"{v:.3f}" + ("" if r["acceptable"][i] else "\\*")
            if "change_L_min" in r:
                change = f"{r['change_L_min'][i]:+.3f}"
                s += f" ({'+0.000' if change == '-0.000' else change})"
            cells.append(s)
        fr = [f for f in r["ergometer_absorbed_fraction"] if f is not None]
        lines.append("| " + " | ".join([r["name"], r["kind"]] + cells + [
            f"{1000 * r['slope_L_min_per_W']:.2f}", f"{1000 * r['slope_per_absorbed_W_L_min_per_W']:.2f}",
            f"{min(fr):.2f}-{max(fr):.2f}",
            f"{min(r['peak_extension_speed_deg_s']):.0f}-{max(r['peak_extension_speed_deg_s']):.0f}",
            f"{r['excess_at_11W_L_min']:+.3f}"]) + " |")
    m = table["measured"]
    lines.append("| measured (thigh VO2) | | " + " | ".join("" for _ in loads) +
                 f" | {1000 * m['slope_L_min_per_W']:.2f} | | | | |")
    return "\n".join(lines)


def write_table(table: dict, path: str) -> None:
    from ..files import write_json_atomically
    write_json_atomically(path, table)
