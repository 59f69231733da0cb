#!/usr/bin/env python3
"""Cost against accuracy: the knee task's CVODE tolerance scanned against the engine's accuracy bar.

For each tolerance (relative = absolute) the accuracy bar of vo2sim.benchmarks.accuracy is
measured against one set of 1e-9 references: the typical set, 20 sets from the optimizer's bounds
(10 uniform, 10 near acceptable kinematics) and the ranking of a first-generation population of
50. Prints one row per tolerance (worst movement-error, metabolic-rate and knee-angle errors,
Kendall's tau, mean steps and right-hand sides per simulation, whether the bar is met) and the
loosest tolerance that meets it, the engine's default (KneeExtensionTask::Settings;
docs/benchmarks.md).

    .venv/bin/python scripts/benchmarks/tolerance_scan.py [--tolerances 2e-5,3e-5,4e-5,5e-5,1e-4]
        [--setting NAME=VALUE ...] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from vo2sim.benchmarks import accuracy
from vo2sim.task import KneeTask


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tolerances", default="2e-5,3e-5,4e-5,5e-5,1e-4")
    ap.add_argument("--setting", action="append", default=[], metavar="NAME=VALUE",
                    help="another engine setting for every run (e.g. fascicle_velocity_tolerance_factor=10)")
    ap.add_argument("--json", default=None, help="also write every tolerance's full result to this file")
    a = ap.parse_args(argv)
    extra = dict((k, _value(v)) for k, v in (s.split("=", 1) for s in a.setting))
    task = KneeTask()
    sets = accuracy.accuracy_sets(task)
    pop = accuracy.population(task)
    base = accuracy.measure(task, sets, extra, pop=pop)  # the references, and the defaults' scores
    print("| tolerance | movement error (worst, bar 1 %) | metabolic rate (worst, bar 0.5 %) | RMS knee angle "
          "(worst, bar 0.1 deg) | Kendall tau (bar 1) | steps | right-hand sides | meets |")
    print("|---|---|---|---|---|---|---|---|")
    results, loosest = {}, None
    for tol in (float(t) for t in a.tolerances.split(",")):
        s = {**extra, "relative_tolerance": tol, "absolute_tolerance": tol}
        r = accuracy.measure(task, sets, s, reference=base["reference"], pop=pop,
                             pop_reference=base["population_reference"])
        runs = [task.simulate(sets.parameters[i], load_W=float(sets.loads_W[i]), output_interval_s=0.0, **s)
                for i in range(len(sets.labels))]
        steps = float(np.mean([x.integrator_statistics["steps"] for x in runs]))
        rhs = float(np.mean([x.integrator_statistics["rhs_evaluations"] for x in runs]))
        w = r["worst"]
        out = len(w["movement_error_outside_bar"])
        print(f"| {tol:g} | {100 * w['movement_error_relative_error']:.2f} %"
              f"{f' ({out} sets outside)' if out else ''} | {100 * w['metabolic_rate_relative_error']:+.3f} % | "
              f"{w['rms_knee_angle_error_deg']:.3f} deg | {r['population']['kendall_tau']:.4f} | {steps:.0f} | {rhs:.0f} | "
              f"{'yes' if r['meets_bar'] else 'no'} |")
        results[f"{tol:g}"] = {**accuracy.summary(r), "mean_steps": steps, "mean_rhs_evaluations": rhs}
        if r["meets_bar"]:
            loosest = tol if loosest is None else max(loosest, tol)
    print(f"\nloosest tolerance meeting the bar: {loosest:g}" if loosest is not None else "\nno tolerance meets the bar")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"settings": extra, "results": results, "loosest": loosest}, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
