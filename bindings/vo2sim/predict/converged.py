"""The converged strategy (PredictSettings.strategy = "converged", docs/predict.md): at each load,
restarts of CMA-ES in the quadriceps' 12 parameters with growing populations (IPOP) until the
best two acceptable ones agree, the first of them warm-started from the nearest finished load
(warm_start), then, optionally (refine), one run in all 39 parameters from the best of them."""
from __future__ import annotations

import dataclasses
from typing import Iterable, List, Optional

import numpy as np

from .documents import best_trial
from .objective import trial_bounds
from .settings import PredictSettings, restart_population


def warm_start(s: PredictSettings, load: float, finished: Iterable[dict]) -> Optional[dict]:
    """The warm start of a load's first restart (PredictSettings.warm_start): the final step size
    (times warm_sigma_factor, at most the cold restarts' sigma0) and covariance of the best
    quadriceps restart at the nearest finished load (the lower on a tie), or None (none finished,
    or the setting off)."""
    if not s.warm_start:
        return None
    done = [d for d in finished if any(t.get("final_state") for t in d["trials"])]
    if not done:
        return None
    near = min(done, key=lambda d: (abs(d["load_W"] - load), d["load_W"]))
    restarts = [t for t in near["trials"] if t.get("stage") == "quadriceps" and t.get("final_state")]
    best = best_trial(restarts)
    state = best["final_state"]
    return {"from": f"trial {best['trial']} at {near['load_W']:g} W",
            "sigma": min(s.sigma0, s.warm_sigma_factor * state["sigma"]), "covariance": state["covariance"]}


def converged_load(task, s: PredictSettings, run_one, load: float, finished: Iterable[dict] = ()) -> List[dict]:
    """The ``converged`` strategy at one load (PredictSettings.strategy): IPOP restarts of CMA-ES
    in the quadriceps' 12 parameters, until the best two acceptable ones agree, the first
    warm-started from the loads already `finished` (their load documents); then, with s.refine,
    one run in all 39 from the best of them. `run_one(index, settings, stage, x_start, note, warm)`
    runs (or reads back) one trial. Returns the trials, restarts first."""
    trials: List[dict] = []
    warm = warm_start(s, load, finished)
    for r in range(s.trials):
        s_r = dataclasses.replace(s, quadriceps_only=True, population_size=restart_population(s, r))
        trials.append(run_one(r, s_r, "quadriceps", warm=warm if r == 0 else None))
        rates = sorted(t["metabolic_rate_W"] for t in trials if t["acceptable"])
        if len(rates) >= 2 and rates[1] - rates[0] <= s.restart_agreement * rates[0]:
            break
    if not s.refine:
        return trials
    best = best_trial(trials)
    x = np.asarray(best["parameters"], dtype=float)
    # pycma's default population for 39 parameters (14): population_size sizes the first restart.
    s_full = dataclasses.replace(s, quadriceps_only=False, sigma0=s.refine_sigma0, population_size=None)
    x = trial_bounds(task, s_full).clip(x[None, :])[0]
    trials.append(run_one(s.trials, s_full, "all muscles", x,
                          {"chosen": f"the best quadriceps run (trial {best['trial']})", "candidates": []}))
    return trials
