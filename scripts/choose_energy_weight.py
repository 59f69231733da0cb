#!/usr/bin/env python3
"""How Ew, the energy weight of the study's weighted cost, was chosen.

The study chose Ew "by trial and error so the optimizer converged reliably to acceptable
kinematics at minimal energy" and does not print it. This script repeats that trial and error:
for each Ew it runs CMA-ES on cost = movement error (deg^2 s, averaging cycle) + Ew x metabolic
rate (W) at one load from the built-in typical set, several seeds, a fixed budget, and reports
the final movement error and energy. The default Ew is the largest one for which every seed ends
with acceptable kinematics (<= 5 deg^2 s): more weight would trade kinematics for energy. When
no weight passes on every seed (as measured: docs/predict.md, "How Ew was chosen"), the choice
there is the lowest-energy acceptable result among the weights below the first that loses
acceptable kinematics.

    .venv/bin/python scripts/choose_energy_weight.py --weights 0.005,0.01,0.02,0.05,0.1 --seeds 2 \
        --generations 15 --out docs/data_choose_energy_weight.json
"""
from __future__ import annotations

import argparse
import json
import sys

from vo2sim.evaluate import LocalEvaluator
from vo2sim.predict import PredictSettings, run_trial
from vo2sim.study import ERROR_LIMIT_DEG2S
from vo2sim.task import KneeTask


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", default="0.005,0.01,0.02,0.05,0.1")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--load-W", type=float, default=23.5)
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    task, ev = KneeTask(), LocalEvaluator()
    rows = []
    for w in (float(x) for x in a.weights.split(",")):
        s = PredictSettings(loads_W=(a.load_W,), trials=1, optimizer="cmaes", cost="weighted", energy_weight=w,
                            start="typical", sigma0=0.1, max_generations=a.generations)
        for seed in range(a.seeds):
            res = run_trial(task, ev, s, a.load_W, seed, None, False, lambda rec: None)
            row = {"energy_weight": w, "seed": seed, "movement_error_deg2s": res.extras_best["movement_error_deg2s"],
                   "metabolic_rate_W": res.extras_best["metabolic_rate_W"], "evaluations": res.evaluations}
            rows.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    ok = [w for w in sorted({r["energy_weight"] for r in rows})
          if all(r["movement_error_deg2s"] <= ERROR_LIMIT_DEG2S for r in rows if r["energy_weight"] == w)]
    choice = max(ok) if ok else None
    print(f"largest Ew with acceptable kinematics on every seed: {choice}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"command": "scripts/choose_energy_weight.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                       "optimizer": "cmaes", "sigma0": 0.1, "start": "typical", "load_W": a.load_W,
                       "generations": a.generations, "runs": rows, "choice": choice}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
