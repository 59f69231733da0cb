"""The continuation start (PredictSettings.start = "continuation"): the order in which a run
visits its loads, and each load's start chosen among the typical set, the finished loads'
winners and the interpolation between the finished neighbours' winners (docs/predict.md)."""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

import numpy as np

from .objective import TrialObjective, free_parameters, quadriceps_indices, trial_bounds
from .settings import PredictSettings

#: Names the rule continuation_order and choose_start follow; recorded in the settings of a
#: continuation run, so that a resume refuses checkpoints made under another rule.
CONTINUATION_RULE = "typical-best load, extremes, gap middles; winners and neighbours' interpolation (2)"



def choose_start(task, evaluate, s: PredictSettings, load: float,
                 winners: Sequence[Tuple[float, Sequence[float]]] = ()) -> Tuple[np.ndarray, dict]:
    """The start of a ``continuation`` trial: the typical set, each earlier load's winner
    ((load_W, 39 parameters)) and, where finished loads lie on both sides of `load`, the
    interpolation between the nearest two (interpolate_parameters), all evaluated at `load` with
    the trial's own cost; the cheapest (the first listed on a tie). Returns its free parameters
    and a record of the choice."""
    quad = quadriceps_indices(task)
    names = ["typical"] + [f"winner at {w:g} W" for w, _ in winners]
    full = [task.typical_parameters()] + [np.asarray(p, dtype=float) for _, p in winners]
    below = [(w, p) for w, p in winners if w < load]
    above = [(w, p) for w, p in winners if w > load]
    if below and above:
        (a, pa), (b, pb) = max(below, key=lambda wp: wp[0]), min(above, key=lambda wp: wp[0])
        names.append(f"interpolated between the winners at {a:g} and {b:g} W")
        full.append(interpolate_parameters(pa, pb, (load - a) / (b - a), task.period_s))
    # Within the optimizer's bounds, so that the start scored here is the one it evaluates (an
    # interpolated phase can come out at -T/2, which the bounds exclude).
    X = trial_bounds(task, s).clip(np.array([free_parameters(task, x, s.quadriceps_only) for x in full]))
    cost, extras = TrialObjective(evaluate, s, load, quad)(X)
    i = int(np.argmin(cost))
    err = extras["movement_error_deg2s"]
    return X[i], {"chosen": names[i], "candidates": [
        {"start": n, "cost": float(c) if math.isfinite(c) else None,
         "movement_error_deg2s": float(e) if np.isfinite(e) else None} for n, c, e in zip(names, cost, err)]}


def interpolate_parameters(pa: Sequence[float], pb: Sequence[float], w: float, T: float) -> np.ndarray:
    """Pulse parameters (amplitude, phase, duration per muscle) a fraction w of the way from pa to
    pb: amplitudes and durations linearly (clipped to [0, 1] and [0, T]), phases along the
    shorter way round the cycle (a phase is an onset time modulo T, in (-T/2, T/2]). Measured on
    the quick preset's winners (docs/predict.md): 11/23.5 of the way from the 0 to the 23.5 W
    winner, the interpolation made the task at 11 W at once (2.4 deg^2 s) where each winner
    alone missed it (45.9 and 24.0)."""
    a = np.asarray(pa, dtype=float).reshape(-1, 3)
    b = np.asarray(pb, dtype=float).reshape(-1, 3)
    out = a + w * (b - a)
    d = np.remainder(b[:, 1] - a[:, 1] + 0.5 * T, T) - 0.5 * T  # in [-T/2, T/2)
    phase = a[:, 1] + w * d
    out[:, 1] = 0.5 * T - np.remainder(0.5 * T - phase, T)      # wrapped into (-T/2, T/2]
    out[:, 0] = np.clip(out[:, 0], 0.0, 1.0)
    out[:, 2] = np.clip(out[:, 2], 0.0, T)
    return out.ravel()


def continuation_order(task, evaluate, s: PredictSettings) -> Tuple[List[int], dict]:
    """The order in which a ``continuation`` run visits its loads (indices into s.loads_W), and
    a record of it. First the load where the typical set's cost is lowest (the typical set is the
    only start there), then the lowest and the highest load, then, repeatedly, the load whose
    distance from the middle of the gap between its finished neighbours is the smallest fraction
    of that gap, so that every later load can start from the interpolation between its
    neighbours' winners (choose_start). Ties go to the lower load (then the earlier listed)."""
    loads = list(s.loads_W)
    quad = quadriceps_indices(task)
    x = free_parameters(task, task.typical_parameters(), s.quadriceps_only)
    cost = [float(TrialObjective(evaluate, s, L, quad)(x[None, :])[0][0]) for L in loads]
    key = lambda i: (loads[i], i)  # noqa: E731
    first = min(range(len(loads)), key=lambda i: (cost[i], key(i)))
    order = [first]
    for i in (min(range(len(loads)), key=key), max(range(len(loads)), key=key)):
        if i not in order:
            order.append(i)
    while len(order) < len(loads):
        def centrality(i):
            lo = max((loads[j] for j in order if loads[j] <= loads[i]), default=None)
            hi = min((loads[j] for j in order if loads[j] >= loads[i]), default=None)
            if lo is None or hi is None or hi == lo:
                return (0.0, key(i))
            return (abs(loads[i] - 0.5 * (lo + hi)) / (hi - lo), key(i))
        order.append(min((i for i in range(len(loads)) if i not in order), key=centrality))
    return order, {"order": order, "order_W": [loads[i] for i in order],
                   "typical_set_cost": [float(c) if math.isfinite(c) else None for c in cost]}


def continuation_rule_fields(s: PredictSettings) -> dict:
    """What a continuation run adds to the settings it records (predict's checkpoints,
    sensitivity's finished cases): the rule's name, so that a resume refuses outputs made under
    an earlier rule (ascending order, no interpolation), which would mix the two."""
    return {"continuation_rule": CONTINUATION_RULE} if s.start == "continuation" else {}


