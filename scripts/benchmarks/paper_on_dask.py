#!/usr/bin/env python3
"""The paper preset's cost (issue 27): simulations and core-hours, and its wall time on a Dask
cluster of 64 cores projected from a measured run on a local cluster of two single-thread workers.

    .venv/bin/python scripts/benchmarks/paper_on_dask.py [--batches 3] [--json OUT.json]

1. Simulations: the preset's 5 loads x 10 trials x 100 generations, each generation's new members
   as the committed one-trial run counts them (docs/data_paper_trial_23p5W.json: evaluations per
   generation).
2. One core: `--batches` populations of the GA's size drawn as its first generation draws them
   (uniform in the search box) and as many near the committed trial's winner (5 % of each range:
   late generations), every member simulated alone on one thread at 23.5 W, timed one by one.
3. Two workers: the same populations through vo2sim's DaskEvaluator on a distributed.LocalCluster
   of 2 processes x 1 thread (each population split in one chunk per worker, as a run does); its
   parallel efficiency (one-core time / (2 x cluster time): dispatch and what two busy cores of
   this machine lose to each other), and the dispatch overhead alone, from 10 populations of one
   member per worker (cluster time - the slower member's one-core time).
4. 64 cores: per generation, the new members in 64 chunks (np.array_split, as the evaluator
   splits), each chunk's time the sum of its members' one-core times (resampled from step 2 with
   the late-generation times, the bulk of a 100-generation trial) plus the measured overhead;
   times generations, trials and loads, each core as fast as this one alone (an assumption).
   Wall times depend on the machine (docs/benchmarks.md); the
   counts and the efficiency are the measurement's result.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from vo2sim import KneeTask
from vo2sim.evaluate import DaskEvaluator, LocalEvaluator
from vo2sim.files import write_json_atomically
from vo2sim.predict import PRESETS
from vo2sim.predict.objective import trial_bounds

DOCS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs")
LOAD_W = 23.5
CORES = 64


def populations(task, size: int, batches: int, winner: np.ndarray, seed: int = 0):
    """(kind, population) pairs: uniform in the box (the GA's first generation) and near the winner."""
    b = trial_bounds(task, PRESETS["paper"])
    lo, hi = np.asarray(b.lower), np.asarray(b.upper)
    rng = np.random.default_rng(seed)
    out = [("first generation", lo + (hi - lo) * rng.random((size, len(lo)))) for _ in range(batches)]
    out += [("late generation", np.clip(winner + 0.05 * (hi - lo) * rng.standard_normal((size, len(lo))), lo, hi))
            for _ in range(batches)]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batches", type=int, default=3, help="populations of each kind (default 3)")
    ap.add_argument("--json", default=None, help="write the measurement here")
    a = ap.parse_args(argv)
    with open(os.path.join(DOCS, "data_paper_trial_23p5W.json")) as f:
        trial_doc = json.load(f)
    trial = trial_doc["loads"][0]["trials"][0]
    per_generation = trial["evaluations"] / trial["generations"]
    s = PRESETS["paper"]
    total = len(s.loads_W) * s.trials * s.max_generations * per_generation
    size = int(round(per_generation))
    task = KneeTask()
    settings = s.search_settings(LOAD_W)
    pops = populations(task, size, a.batches, np.asarray(trial["parameters"]))

    one = LocalEvaluator(threads=1)
    times = {}
    for i, (kind, P) in enumerate(pops):
        t = []
        for x in P:
            t0 = time.perf_counter()
            one(x[None, :], settings)
            t.append(time.perf_counter() - t0)
        times.setdefault(kind, []).append(np.array(t))
        print(f"\rone core: population {i + 1}/{len(pops)} ({kind}): {sum(t):.1f} s", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)

    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = DaskEvaluator(cluster.scheduler_address)
        try:
            dask(pops[0][1][:2], settings)  # the workers build their task once, as in a run
            cluster_s = {}
            for i, (kind, P) in enumerate(pops):
                t0 = time.perf_counter()
                dask(P, settings)
                cluster_s.setdefault(kind, []).append(time.perf_counter() - t0)
                print(f"\rtwo workers: population {i + 1}/{len(pops)}", end="", file=sys.stderr, flush=True)
            print(file=sys.stderr)
            # The dispatch overhead alone: populations of one member per worker (the late
            # generations' first members), against the slower member's one-core time.
            pairs = []
            for i in range(10):
                P = pops[-1][1][2 * i:2 * i + 2]
                t0 = time.perf_counter()
                dask(P, settings)
                pairs.append((time.perf_counter() - t0, max(times["late generation"][-1][2 * i:2 * i + 2])))
        finally:
            dask.close()

    out = {"simulations_per_generation": per_generation, "preset_simulations": total, "kinds": {}}
    late = np.concatenate(times["late generation"])
    for kind in times:
        one_s = np.array([t.sum() for t in times[kind]])
        two_s = np.array(cluster_s[kind])
        out["kinds"][kind] = {"seconds_per_simulation_one_core": float(np.mean(np.concatenate(times[kind]))),
                              "population_one_core_s": one_s.tolist(), "population_two_workers_s": two_s.tolist(),
                              "parallel_efficiency": float(np.sum(one_s) / (2 * np.sum(two_s)))}
    overhead = float(np.median([a - b for a, b in pairs]))
    core_hours = total * float(np.mean(late)) / 3600
    rng = np.random.default_rng(1)
    gen_s = [max(c.sum() for c in np.array_split(rng.choice(late, size), CORES)) + overhead for _ in range(2000)]
    wall_64_h = float(np.mean(gen_s)) * s.max_generations * s.trials * len(s.loads_W) / 3600
    out.update({"dispatch_overhead_per_population_s": overhead, "core_hours_late_generation_rate": core_hours,
                "projected_wall_h_on_64_cores": wall_64_h,
                "projected_efficiency_on_64_cores": core_hours / (CORES * wall_64_h),
                "projected_wall_h_on_2_cores": core_hours / 2 / out["kinds"]["late generation"]["parallel_efficiency"]})
    print(f"paper preset: {total:,.0f} simulations ({per_generation:g} per generation x {s.max_generations} x "
          f"{s.trials} trials x {len(s.loads_W)} loads)")
    for kind, k in out["kinds"].items():
        print(f"  {kind}: {1000 * k['seconds_per_simulation_one_core']:.1f} ms per simulation on one core, "
              f"two-worker parallel efficiency {k['parallel_efficiency']:.3f}")
    print(f"  dispatch overhead per population: {1000 * overhead:.1f} ms")
    print(f"  {core_hours:.1f} core-hours at the late-generation rate; projected {out['projected_wall_h_on_2_cores']:.1f} h "
          f"on 2 cores, {60 * wall_64_h:.0f} min on {CORES} cores (efficiency {out['projected_efficiency_on_64_cores']:.2f}: "
          f"{size} members in {CORES} chunks per generation)")
    if a.json:
        write_json_atomically(a.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
