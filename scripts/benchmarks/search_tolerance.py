#!/usr/bin/env python3
"""The search's tolerance against its winners' error (docs/predict.md, "Search tolerance").

An optimizer's winner is the lowest rate among tens of thousands of candidates, and so also the
one whose integration error lowered it most. This script takes the restart winners of a converged
run (every quadriceps-stage trial of the results.json given, by default the committed reference
docs/data_converged_reference.json, searched at the engine's default 3e-5), simulates each at
every tolerance listed and at 1e-8, and prints per tolerance: mean steps and right-hand sides per
simulation, the rate's deviation from its 1e-8 value (mean, range, RMS, %) and the movement
error's (range, RMS, %). Then the time per simulation of each tolerance relative to the first, on
a batch of 4 perturbations of every winner, interleaved in one process (min of `--repeats`), since
the machine is shared.

    .venv/bin/python scripts/benchmarks/search_tolerance.py [--results FILE ...]
        [--tolerances 3e-5,1e-5,3e-6,1e-6] [--repeats 3] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from vo2sim import IntegrationError
from vo2sim.task import KneeTask

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REFERENCE = os.path.join(ROOT, "docs", "data_converged_reference.json")


def winners(paths):
    """(load_W, 39 parameters) of every quadriceps-stage trial of the results documents
    (a summary document with "runs", docs/data_converged_runs.json, gives all its runs')."""
    out = []
    for path in paths:
        with open(path) as f:
            doc = json.load(f)
        for run in doc.get("runs", [doc]):
            for load in run["loads"]:
                out += [(load["load_W"], np.asarray(t["parameters"], dtype=float))
                        for t in load["trials"] if t.get("stage") == "quadriceps"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", nargs="+", default=[REFERENCE], help="results.json files (default: the reference)")
    ap.add_argument("--tolerances", default="3e-5,1e-5,3e-6,1e-6")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="write the table here too")
    a = ap.parse_args(argv)
    tols = [float(t) for t in a.tolerances.split(",")]
    task = KneeTask()
    sets = winners(a.results)
    print(f"{len(sets)} restart winners from {', '.join(os.path.relpath(p, ROOT) for p in a.results)}")

    def run(load, p, tol):
        return task.simulate(p, load_W=load, relative_tolerance=tol, absolute_tolerance=tol, output_interval_s=0)

    def at_every_tolerance(load, p):
        """{tolerance: result} for tols and 1e-8, or None if one fails (as a winner the search saw
        fail, NaN, does here too: no comparison)."""
        try:
            return {tol: run(load, p, tol) for tol in tols + [1e-8]}
        except IntegrationError:
            return None
    kept = [(sp, r) for sp, r in ((sp, at_every_tolerance(*sp)) for sp in sets) if r is not None]
    if len(kept) < len(sets):
        print(f"{len(sets) - len(kept)} of them fail at some tolerance (left out)")
    sets, results = [sp for sp, _ in kept], [r for _, r in kept]
    tight = [r[1e-8] for r in results]
    rows = []
    print(" tolerance  steps   rhs   rate - rate(1e-8), %: mean    min    max    rms | error, %: min    max   rms")
    for tol in tols:
        res = [r[tol] for r in results]
        dr = np.array([100 * (r.metabolic_rate_W / t.metabolic_rate_W - 1) for r, t in zip(res, tight)])
        de = np.array([100 * (r.movement_error_deg2s_per_cycle[-1] / t.movement_error_deg2s_per_cycle[-1] - 1)
                       for r, t in zip(res, tight)])
        row = {"tolerance": tol, "steps": float(np.mean([r.integrator_statistics["steps"] for r in res])),
               "rhs_evaluations": float(np.mean([r.integrator_statistics["rhs_evaluations"] for r in res])),
               "rate_deviation_pct": {"mean": dr.mean(), "min": dr.min(), "max": dr.max(), "rms": float(np.sqrt((dr ** 2).mean()))},
               "error_deviation_pct": {"min": de.min(), "max": de.max(), "rms": float(np.sqrt((de ** 2).mean()))}}
        rows.append(row)
        r, e = row["rate_deviation_pct"], row["error_deviation_pct"]
        print(f" {tol:9.0e} {row['steps']:6.0f} {row['rhs_evaluations']:5.0f} {r['mean']:+29.3f} {r['min']:+6.3f} "
              f"{r['max']:+6.3f} {r['rms']:6.3f} | {e['min']:+14.2f} {e['max']:+6.2f} {e['rms']:5.2f}")
    # Time per simulation, interleaved: populations around the winners (4 each, 1 % steps).
    rng = np.random.default_rng(0)
    layout = task.pulse_layout()
    by_load = {}
    for load, p in sets:
        X = p + rng.normal(0, 0.01, (4, p.size)) * (layout.upper_bounds - layout.lower_bounds)
        by_load.setdefault(load, []).append(np.clip(X, layout.search_lower_bounds, layout.upper_bounds))
    times = {tol: [] for tol in tols}
    for _ in range(a.repeats):
        for tol in tols:
            t0 = time.perf_counter()
            for load, Xs in by_load.items():
                task.simulate_batch(np.vstack(Xs), load_W=load, relative_tolerance=tol, absolute_tolerance=tol)
            times[tol].append(time.perf_counter() - t0)
    base = min(times[tols[0]])
    for row in rows:
        row["time_ratio"] = min(times[row["tolerance"]]) / base
    print("time per simulation relative to " + f"{tols[0]:g}: " +
          ", ".join(f"{r['tolerance']:g} {r['time_ratio']:.2f}x" for r in rows))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"results": [os.path.relpath(p, ROOT) for p in a.results], "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
