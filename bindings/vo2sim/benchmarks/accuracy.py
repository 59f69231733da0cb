"""The engine's accuracy bar, stated for what the optimizer must resolve.

A set of engine settings (tolerances, right-hand side, ...) meets the bar when, against a
reference run of the same excitations at tolerance 1e-9 on every state, with U_eff integrated as
a state (so that the reference does not share the closed form it checks) and every
discontinuity stopped at (excitation edges, geometry switches and the muscles' rise/fall
switches, located by root finding):

- the movement error of every cycle is within 1 % of the reference's, or within 0.02 deg^2 s;
- the mean metabolic rate over the averaging cycle is within 0.5 %;
- the knee angle's RMS difference on a 1 ms grid is at most 0.1 deg;

on the typical set and on parameter sets drawn from the optimizer's bounds (uniformly, and near
the acceptable kinematics: committed winners perturbed slightly), and a population like the
optimizer's first generation is ranked by the constrained cost (acceptable sets by metabolic
rate, the others behind them by movement error) as the reference ranks it (Kendall's tau 1).

Why this reference (docs/benchmarks.md): with the rise/fall switches left to the error control,
as Simbody's path does, runs at 1e-7 to 1e-9 scattered by 0.1 % in metabolic rate and up to
0.8 % in movement error, and one set of the population failed at 1e-9 (CVODE's error test at a
switch); with the switches located, the compiled path at 1e-9 agrees with Simbody's wherever
that one succeeds, within 5e-5 in movement error and 3e-5 in metabolic rate.

Used by ``vo2sim bench`` (its ``accuracy`` section) and scripts/benchmarks/tolerance_scan.py
(which chose the default tolerances: the loosest that meet the bar).
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import os
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..study import INFEASIBLE_OFFSET, STUDY_LOADS_W, constrained_cost

__all__ = ["BAR", "REFERENCE_SETTINGS", "AccuracySets", "accuracy_sets", "population", "measure",
           "kendall_tau"]

#: The bar (see the module's docstring).
BAR = {
    "movement_error_relative": 0.01,
    "movement_error_absolute_deg2s": 0.02,
    "metabolic_rate_relative": 0.005,
    "rms_knee_angle_deg": 0.1,
    "rank_kendall_tau": 1.0,
}

#: The reference's settings.
REFERENCE_SETTINGS = {
    "right_hand_side": "compiled",
    "relative_tolerance": 1e-9,
    "absolute_tolerance": 1e-9,
    "fascicle_velocity_tolerance_factor": 1.0,
    "effective_excitation": "integrated",
    "max_steps_per_segment": 1_000_000,
}


_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


@dataclasses.dataclass(frozen=True)
class AccuracySets:
    """Parameter sets (rows, 3 per muscle), the load each is simulated at, and what it is."""
    parameters: np.ndarray
    loads_W: np.ndarray
    labels: Tuple[str, ...]


def _bounds(task) -> Tuple[np.ndarray, np.ndarray]:
    """The optimizers' box of all muscles' parameters (PulseParameterLayout)."""
    layout = task.pulse_layout()
    return layout.search_lower_bounds, layout.upper_bounds


def _winners() -> List[Tuple[str, float, np.ndarray]]:
    """Winners committed with the repository (acceptable kinematics at their loads)."""
    out = []
    path = os.path.join(_ROOT, "tests", "data", "quick_preset_winners.json")
    if os.path.exists(path):
        with open(path) as f:
            for load, p in json.load(f)["winners"].items():
                out.append((f"quick-preset winner at {float(load):g} W", float(load), np.asarray(p, dtype=float)))
    for name in ("data_converged_trial_23p5W.json", "data_paper_trial_23p5W.json"):
        path = os.path.join(_ROOT, "docs", name)
        if os.path.exists(path):
            with open(path) as f:
                doc = json.load(f)
            for entry in doc["loads"]:
                if entry.get("acceptable"):
                    out.append((f"{name[5:-5]} winner at {entry['load_W']:g} W", float(entry["load_W"]),
                                np.asarray(entry["parameters"], dtype=float)))
    return out


def accuracy_sets(task, n_random: int = 10, n_near: int = 10, seed: int = 20261217) -> AccuracySets:
    """The typical set at 23.5 W; ``n_random`` sets drawn uniformly within the optimizer's
    bounds, at the study's loads in turn; ``n_near`` sets near the acceptable kinematics: the
    committed winners (and the typical set) with each parameter moved by a Gaussian step of 0.02
    of its range, at the winner's load."""
    rng = np.random.default_rng(seed)
    lo, hi = _bounds(task)
    P, loads, labels = [task.typical_parameters()], [23.5], ["typical set"]
    for k in range(n_random):
        P.append(lo + rng.random(lo.size) * (hi - lo))
        loads.append(STUDY_LOADS_W[k % len(STUDY_LOADS_W)])
        labels.append(f"uniform draw {k}")
    bases = _winners() + [("typical set", 23.5, task.typical_parameters())]
    for k in range(n_near):
        name, load, p = bases[k % len(bases)]
        q = np.clip(p + 0.02 * (hi - lo) * rng.standard_normal(lo.size), lo, hi)
        P.append(q)
        loads.append(load)
        labels.append(f"near {name} ({k})")
    return AccuracySets(np.asarray(P), np.asarray(loads, dtype=float), tuple(labels))


def population(task, size: int = 50, sigma: float = 0.05, seed: int = 20261218) -> np.ndarray:
    """A population like CMA-ES's first generation in the quick preset: the typical set and
    ``size - 1`` Gaussian draws around it with a step of ``sigma`` of each parameter's range,
    clipped to the bounds."""
    rng = np.random.default_rng(seed)
    lo, hi = _bounds(task)
    p0 = task.typical_parameters()
    draws = [np.clip(p0 + sigma * (hi - lo) * rng.standard_normal(lo.size), lo, hi) for _ in range(size - 1)]
    return np.asarray([p0] + draws)


def kendall_tau(a: Sequence[float], b: Sequence[float]) -> Tuple[float, int]:
    """Kendall's tau-a of two rankings and the number of discordant pairs (pairs tied in either
    count as discordant unless tied in both)."""
    a, b = np.asarray(a), np.asarray(b)
    n = len(a)
    concordant = discordant = 0
    order = lambda x, y: int(x > y) - int(x < y)  # by comparison: two failed sets (inf) tie
    for i in range(n):
        for j in range(i + 1, n):
            s = order(a[i], a[j]) * order(b[i], b[j])
            if s > 0 or (a[i] == a[j] and b[i] == b[j]):
                concordant += 1
            else:
                discordant += 1
    pairs = n * (n - 1) // 2
    return (concordant - discordant) / pairs if pairs else 1.0, discordant


def _simulate(task, p, load, settings):
    try:
        return task.simulate(p, load_W=float(load), output_interval_s=1e-3, **settings)
    except Exception as e:  # an integration failure is a result here, reported per set
        return e


def measure(task, sets: AccuracySets, settings: Optional[dict] = None, reference: Optional[list] = None,
            pop: Optional[np.ndarray] = None, pop_reference: Optional[dict] = None, threads: int = 0) -> Dict:
    """The accuracy of ``settings`` (keyword settings of KneeTask.simulate; default: the
    defaults) on ``sets`` and, if given, the ranking of population ``pop`` at 23.5 W. The
    reference runs can be passed back in (``reference``, ``pop_reference``, from an earlier
    call's ``"reference"`` and ``"population_reference"``) to score several settings against
    one reference. Returns per-set errors, the worst of each, and whether each part of the bar
    is met."""
    settings = dict(settings or {})
    workers = threads or (os.cpu_count() or 1)
    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as ex:
        if reference is None:
            ref_settings = {**settings, **REFERENCE_SETTINGS}
            reference = list(ex.map(lambda i: _simulate(task, sets.parameters[i], sets.loads_W[i], ref_settings),
                                    range(len(sets.labels))))
        runs = list(ex.map(lambda i: _simulate(task, sets.parameters[i], sets.loads_W[i], settings),
                           range(len(sets.labels))))
    rows = []
    for label, load, ref, run in zip(sets.labels, sets.loads_W, reference, runs):
        row = {"set": label, "load_W": float(load)}
        if isinstance(ref, Exception):
            row["status"] = "reference failed" + ("" if isinstance(run, Exception) else "; the run did not")
            row["error"] = str(ref).splitlines()[0][:300]
        elif isinstance(run, Exception):
            row["status"] = "failed"
            row["error"] = str(run).splitlines()[0][:300]
        else:
            e_ref, e = np.asarray(ref.movement_error_deg2s_per_cycle), np.asarray(run.movement_error_deg2s_per_cycle)
            diff = np.abs(e - e_ref)
            row.update(
                status="ok",
                movement_error_deg2s=float(e[run.averaging_cycle]),
                reference_movement_error_deg2s=float(e_ref[ref.averaging_cycle]),
                movement_error_relative_error=float(np.max(diff / np.maximum(np.abs(e_ref), 1e-300))),
                movement_error_absolute_error_deg2s=float(np.max(diff)),
                movement_error_within_bar=bool(np.all((diff <= BAR["movement_error_relative"] * np.abs(e_ref)) |
                                                      (diff <= BAR["movement_error_absolute_deg2s"]))),
                metabolic_rate_W=float(run.metabolic_rate_W),
                reference_metabolic_rate_W=float(ref.metabolic_rate_W),
                metabolic_rate_relative_error=float(run.metabolic_rate_W / ref.metabolic_rate_W - 1.0),
                rms_knee_angle_error_deg=float(np.sqrt(np.mean((run.knee_angle_deg - ref.knee_angle_deg) ** 2))),
                steps=int(run.integrator_statistics["steps"]),
                reference_steps=int(ref.integrator_statistics["steps"]),
            )
        rows.append(row)
    ok = [r for r in rows if r["status"] == "ok"]
    out = {
        "reference": reference,
        "bar": dict(BAR),
        "reference_settings": dict(REFERENCE_SETTINGS),
        "sets": rows,
        "num_sets": len(rows),
        "num_compared": len(ok),
        "num_failed": sum(r["status"] == "failed" for r in rows),
        "num_reference_failed": sum(r["status"].startswith("reference failed") for r in rows),
    }
    if ok:
        out["worst"] = {
            "movement_error_relative_error": max(r["movement_error_relative_error"] for r in ok),
            "movement_error_absolute_error_deg2s": max(r["movement_error_absolute_error_deg2s"] for r in ok),
            "movement_error_outside_bar": [r["set"] for r in ok if not r["movement_error_within_bar"]],
            "metabolic_rate_relative_error": max((r["metabolic_rate_relative_error"] for r in ok), key=abs),
            "rms_knee_angle_error_deg": max(r["rms_knee_angle_error_deg"] for r in ok),
        }
    meets = {
        "movement_error": bool(ok) and not out["worst"]["movement_error_outside_bar"],
        "metabolic_rate": bool(ok) and abs(out["worst"]["metabolic_rate_relative_error"]) <= BAR["metabolic_rate_relative"],
        "rms_knee_angle": bool(ok) and out["worst"]["rms_knee_angle_error_deg"] <= BAR["rms_knee_angle_deg"],
        "no_failures": out["num_failed"] == 0,
    }
    if pop is not None:
        load = 23.5
        if pop_reference is None:
            rb = task.simulate_batch(pop, load_W=load, **{**settings, **REFERENCE_SETTINGS})
            pop_reference = {"cost": constrained_cost(rb.movement_error_deg2s_per_cycle[:, -1], rb.metabolic_rate_W)}
        b = task.simulate_batch(pop, load_W=load, **settings)
        cost = constrained_cost(b.movement_error_deg2s_per_cycle[:, -1], b.metabolic_rate_W)
        tau, discordant = kendall_tau(cost, pop_reference["cost"])
        ref_order = np.argsort(pop_reference["cost"], kind="stable")
        out["population_reference"] = pop_reference
        out["population"] = {
            "size": int(len(pop)), "load_W": load,
            "acceptable_in_reference": int(np.sum(pop_reference["cost"] < INFEASIBLE_OFFSET)),
            "kendall_tau": float(tau), "discordant_pairs": int(discordant),
            "same_best": bool(np.argmin(cost) == ref_order[0]),
            "same_order": bool(np.array_equal(np.argsort(cost, kind="stable"), ref_order)),
        }
        meets["ranking"] = tau >= BAR["rank_kendall_tau"]
    out["meets"] = meets
    out["meets_bar"] = all(meets.values())
    return out


def summary(result: Dict) -> Dict:
    """``measure``'s result without the reference runs (JSON-ready)."""
    return {k: v for k, v in result.items() if k not in ("reference", "population_reference")}
