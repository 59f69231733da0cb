#!/usr/bin/env python3
"""GA against CMA-ES on the knee task: evaluations to reach the same energy.

Both optimizers run the constrained cost (acceptable kinematics first, then least energy) at one
load from the same starts, with the same evaluation budget: random starts (seeds 0..trials-1,
the paper preset's way) or, with --start typical, the built-in typical set (CMA-ES centred on it
with step --sigma0, the GA with it in its first population; the seed then varies the rest), the
way a continuation run starts. Printed
per optimizer and seed: evaluations until the first acceptable set, the best acceptable metabolic
rate after the budget and the evaluations each needed to come within 1 % of the lower of the two
final energies; and, since from a random start the kinematics may not become acceptable within
the budget, the evaluations to come within 10 % of the lower final movement error. Writes a JSON
summary (--out).

    .venv/bin/python scripts/compare_optimizers.py --load-W 23.5 --evaluations 1500 --trials 2
    .venv/bin/python scripts/compare_optimizers.py --start typical --sigma0 0.05 --evaluations 900
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from vo2sim.evaluate import LocalEvaluator
from vo2sim.predict import PredictSettings, run_trial
from vo2sim.study import ERROR_LIMIT_DEG2S
from vo2sim.task import KneeTask


def trace(res):
    """(evaluations, best acceptable energy so far, best movement error so far) per generation."""
    best, best_err, out = np.inf, np.inf, []
    for h in res.history:
        err, E = h.extras["movement_error_deg2s"], h.extras["metabolic_rate_W"]
        ok = np.isfinite(err) & (err <= ERROR_LIMIT_DEG2S)
        if ok.any():
            best = min(best, float(E[ok].min()))
        if np.isfinite(err).any():
            best_err = min(best_err, float(np.nanmin(err)))
        out.append((h.evaluations, best, best_err))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--load-W", type=float, default=23.5)
    ap.add_argument("--evaluations", type=int, default=1500)
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--ga-population", type=int, default=50)
    ap.add_argument("--start", choices=("random", "typical"), default="random")
    ap.add_argument("--sigma0", type=float, default=PredictSettings.sigma0, help="CMA-ES initial step")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    task = KneeTask()
    ev = LocalEvaluator()
    runs = {}
    for name, pop in (("cmaes", None), ("ga", a.ga_population)):
        size = pop or 15
        s = PredictSettings(loads_W=(a.load_W,), trials=1, optimizer=name, population_size=pop,
                            max_generations=max(1, a.evaluations // size), start=a.start,
                            sigma0=a.sigma0)
        for seed in range(a.trials):
            t0 = time.perf_counter()
            res = run_trial(task, ev, s, a.load_W, seed, None, False, lambda rec: None)
            runs[(name, seed)] = {"trace": trace(res), "wall_time_s": time.perf_counter() - t0,
                                  "evaluations": res.evaluations}
            tr = runs[(name, seed)]["trace"]
            print(f"{name} seed {seed}: {res.evaluations} evaluations in {runs[(name, seed)]['wall_time_s']:.0f} s, "
                  f"best acceptable energy {tr[-1][1]:.1f} W, best movement error {tr[-1][2]:.2f} deg^2 s",
                  file=sys.stderr)
    summary = []
    for seed in range(a.trials):
        target = min(runs[(n, seed)]["trace"][-1][1] for n in ("cmaes", "ga"))
        target_err = min(runs[(n, seed)]["trace"][-1][2] for n in ("cmaes", "ga"))
        row = {"seed": seed, "target_W": target, "target_error_deg2s": target_err}
        for n in ("cmaes", "ga"):
            tr = runs[(n, seed)]["trace"]
            first = next((e for e, b, _ in tr if np.isfinite(b)), None)
            reach = next((e for e, b, _ in tr if b <= 1.01 * target), None) if np.isfinite(target) else None
            reach_err = next((e for e, _, m in tr if m <= 1.1 * target_err), None)
            row[n] = {"first_acceptable_evaluations": first, "evaluations_to_within_1pct_energy": reach,
                      "evaluations_to_within_10pct_error": reach_err, "final_W": tr[-1][1],
                      "final_error_deg2s": tr[-1][2], "wall_time_s": runs[(n, seed)]["wall_time_s"]}
        summary.append(row)
        print(json.dumps(row), file=sys.stderr)
    if a.out:
        clean = json.loads(json.dumps({"load_W": a.load_W, "evaluations": a.evaluations, "start": a.start,
                                       "sigma0": a.sigma0,
                                       "ga_population": a.ga_population, "runs": summary}).replace("Infinity", "null"))
        with open(a.out, "w") as f:
            json.dump(clean, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
