"""Thousands of simulations in one process (docs/running.md, "A long soak"): the resident memory
after each batch, and the last batch's results to compare with a fresh process's.

    python scripts/benchmarks/soak.py [--batches 25] [--batch-size 60] [--threads 2] [--only-last]
                                      [--dask [--no-simulation]]

Prints one JSON document: "rss_MiB" after each batch (with --dask, the worker's: a local cluster
of one worker process with --threads threads, fed through vo2sim's DaskEvaluator as a search feeds
it; --no-simulation: tasks of the same shape that return zeros, to tell the worker's own growth
from the simulations'), "simulations", and "last" (the last batch's
metabolic rates and movement errors and the muscles' rates as float.hex strings, bit for bit). The parameter sets are
drawn from a fixed seed within the search's bounds, so each batch differs; --only-last runs the
last batch alone (the fresh process of the comparison)."""
import argparse
import json
import os

import numpy as np

from vo2sim.task import KneeTask


def rss_MiB() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", type=int, default=25)
    ap.add_argument("--batch-size", type=int, default=60)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only-last", action="store_true")
    ap.add_argument("--dask", action="store_true")
    ap.add_argument("--no-simulation", action="store_true")
    a = ap.parse_args()
    task = KneeTask()
    run, worker_rss, close = _evaluator(task, a)
    layout = task.pulse_layout()
    lower, upper = np.asarray(layout.search_lower_bounds), np.asarray(layout.upper_bounds)
    rng = np.random.default_rng(2026)
    # Near the typical set, so that most simulations are the search's kind (and a few fail).
    sets = [np.clip(np.asarray(task.typical_parameters()) + 0.1 * (upper - lower) *
                    rng.standard_normal((a.batch_size, len(lower))), lower, upper) for _ in range(a.batches)]
    rss, last = [], None
    for k, P in enumerate(sets):
        if a.only_last and k < a.batches - 1:
            continue
        b = run(P)
        rss.append(worker_rss())
        last = {"metabolic_rate_W": [float(x).hex() for x in b["metabolic_rate_W"]],
                "movement_error_deg2s": [float(x).hex() for x in np.ravel(b["movement_error"])],
                "muscle_metabolic_rate_W": [float(x).hex() for x in np.ravel(b["muscle_metabolic_rate_W"])],
                "status": [int(x) for x in b["status"]]}
    close()
    print(json.dumps({"simulations": len(rss) * a.batch_size, "rss_MiB": rss, "last": last}))


def _zeros(P):
    """What a chunk of simulations returns, in shape, without simulating."""
    n = len(P)
    return {"movement_error": np.zeros((n, 1)), "metabolic_rate_W": np.zeros(n),
            "muscle_metabolic_rate_W": np.zeros((n, 13)), "status": np.zeros(n, dtype=int)}


def _evaluator(task, a):
    """(run a batch, the simulating process's resident memory, close): this process's batch
    evaluator, or one Dask worker's."""
    from vo2sim.evaluate import LocalEvaluator, make_evaluator
    from vo2sim.task import make_settings
    settings = make_settings(load_W=23.5, num_cycles=1)
    if not a.dask:
        ev = LocalEvaluator(threads=a.threads)
        return (lambda P: ev(P, settings)), rss_MiB, ev.close
    from distributed import LocalCluster
    cluster = LocalCluster(n_workers=1, threads_per_worker=a.threads, processes=True, dashboard_address=None)
    ev = make_evaluator(cluster.scheduler_address)
    if a.no_simulation:
        from distributed import wait

        def zeros(P):
            futures = ev.client.map(_zeros, np.array_split(P, ev.slots), pure=False)
            wait(futures)
            parts = ev.client.gather(futures)
            return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        return zeros, (lambda: next(iter(ev.client.run(rss_MiB).values()))), lambda: (ev.close(), cluster.close())

    def close():
        ev.close()
        cluster.close()
    return (lambda P: ev(P, settings)), (lambda: next(iter(ev.client.run(rss_MiB).values()))), close


if __name__ == "__main__":
    main()
