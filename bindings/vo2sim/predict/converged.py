"""The converged strategy (PredictSettings.strategy = "converged", docs/predict.md): at each load,
restarts of CMA-ES in the quadriceps' 12 parameters with growing populations (IPOP) until the
best two acceptable ones agree, then one run in all 39 parameters from the best of them."""
from __future__ import annotations

import dataclasses
from typing import List

import numpy as np

from .documents import best_trial
from .objective import _trial_bounds
from .settings import PredictSettings, restart_population


def converged_load(task, s: PredictSettings, run_one) -> List[dict]:
    """The ``converged`` strategy at one load (PredictSettings.strategy): IPOP restarts of CMA-ES
    in the quadriceps' 12 parameters, until the best two acceptable ones agree, then one run in
    all 39 from the best of them. `run_one(index, settings, stage, x_start, note)` runs (or reads
    back) one trial. Returns the trials, restarts first."""
    trials: List[dict] = []
    for r in range(s.trials):
        s_r = dataclasses.replace(s, quadriceps_only=True, population_size=restart_population(s, r))
        trials.append(run_one(r, s_r, "quadriceps"))
        rates = sorted(t["metabolic_rate_W"] for t in trials if t["acceptable"])
        if len(rates) >= 2 and rates[1] - rates[0] <= s.restart_agreement * rates[0]:
            break
    best = best_trial(trials)
    x = np.asarray(best["parameters"], dtype=float)
    # pycma's default population for 39 parameters (14): population_size sizes the first restart.
    s_full = dataclasses.replace(s, quadriceps_only=False, sigma0=s.refine_sigma0, population_size=None)
    x = _trial_bounds(task, s_full).clip(x[None, :])[0]
    trials.append(run_one(s.trials, s_full, "all muscles", x,
                          {"chosen": f"the best quadriceps run (trial {best['trial']})", "candidates": []}))
    return trials
