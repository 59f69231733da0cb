"""vo2sim bench: the engine's speed and accuracy (docs/benchmarks.md, docs/cli.md). One core's
real-time factor on an excitation set, the accuracy bar against 1e-9 references
(vo2sim.benchmarks.accuracy), batch throughput on all cores, and OpenSim 4.6 on the same geometry
and input as the baseline, run in a subprocess (it bundles its own Simbody), when installed and
given its model. run_bench returns the document `vo2sim bench --json` prints."""
from __future__ import annotations

import dataclasses
import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any, Dict, Optional

import numpy as np

from .. import _core
from ..inputs import check_readable
from . import accuracy

__all__ = ["BenchSettings", "run_bench", "find_osim", "opensim_baseline", "SPEED_BAR", "OSIM_ENVIRONMENT", "GAIT2392",
           "TYPICAL_SET"]

#: The benchmark's default excitation set (scripts/models/find_typical_excitation.py).
TYPICAL_SET = "models/excitations/typical_knee_extension.json"
#: Where the OpenSim baseline's model comes from when --osim is not given.
OSIM_ENVIRONMENT = "VO2SIM_GAIT2392_OSIM"
#: What that model is (vo2sim ships no .osim of it).
GAIT2392 = ("gait2392_thelen2003muscle.osim, the gait2392 lower-limb model (Delp et al. 1990) with Thelen 2003 "
            "muscles, distributed with OpenSim")


def find_osim(explicit: Optional[str]) -> Optional[str]:
    """--osim, else $VO2SIM_GAIT2392_OSIM, as a regular file (vo2sim.inputs), or None."""
    path = explicit or os.environ.get(OSIM_ENVIRONMENT, "")
    return os.path.abspath(check_readable(path, "OpenSim model")) if path else None


def opensim_baseline(osim: Optional[str], excitation: float, repeats: int) -> Dict[str, Any]:
    """OpenSim 4.6 in a subprocess (it bundles its own Simbody); never imported here."""
    probe = subprocess.run([sys.executable, "-c", "import opensim"], capture_output=True, text=True)
    if probe.returncode != 0:
        return {"status": "skipped: the opensim package is not installed (pip install opensim)"}
    if osim is None:
        return {"status": f"skipped: no OpenSim model given (--osim FILE or ${OSIM_ENVIRONMENT}: {GAIT2392})"}
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "opensim_knee_forward.py")
    run = subprocess.run([sys.executable, script, "--osim", osim, "--excitation", str(excitation),
                          "--repeats", str(repeats), "--json"], capture_output=True, text=True)
    if run.returncode != 0:
        return {"status": f"failed: {run.stderr.strip()[-400:]}"}
    d = json.loads(run.stdout)
    d["status"] = "ok"
    return d


def _timed(f, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


def _timed_wall_and_cpu(f, repeats: int):
    """Medians of the wall time and of this thread's CPU time of `repeats` calls of f (s): the
    CPU time leaves out the waits for a core on a shared machine."""
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        f()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.thread_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


#: The engine's speed bar (issue "Engine throughput", docs/benchmarks.md): real-time factor on one
#: core on the typical set, and the ratio to OpenSim 4.6 on the same geometry and input.
SPEED_BAR = {"real_time_factor": 60.0, "opensim_ratio": 100.0}




@dataclasses.dataclass(frozen=True)
class BenchSettings:
    """What `vo2sim bench` measures (its options, docs/cli.md)."""
    params: Optional[str] = None  #: excitation set file (None: the typical set)
    load_W: float = 23.5
    cycles: Optional[int] = None  #: None: the task's
    repeats: int = 3
    batch_sets: int = 16
    accuracy_sets: int = 20
    population: int = 50
    osim: Optional[str] = None  #: None: $VO2SIM_GAIT2392_OSIM, else no OpenSim baseline
    opensim_excitation: float = 0.2
    opensim_rounds: int = 5
    no_opensim: bool = False

    def validate(self) -> None:
        """InvalidParameterError naming the option and its value."""
        def bad(text):
            raise _core.InvalidParameterError("bench: " + text)
        if not 1 <= self.repeats <= 1000:
            bad(f"invalid --repeats = {self.repeats}: must be in [1, 1000]")
        if not 1 <= self.batch_sets <= 10000:
            bad(f"invalid --batch-sets = {self.batch_sets}: must be in [1, 10000]")
        if not 1 <= self.opensim_rounds <= 100:
            bad(f"invalid --opensim-rounds = {self.opensim_rounds}: must be in [1, 100]")
        if not 0 <= self.accuracy_sets <= 1000 or not 0 <= self.population <= 1000:
            bad(f"invalid --accuracy-sets = {self.accuracy_sets} or --population = {self.population}: "
                "must be in [0, 1000]")


def run_bench(s: BenchSettings = BenchSettings()) -> Dict[str, Any]:
    """Measure (see the module docstring) and return the results document."""
    from ..task import DEFAULT_SETTINGS, KneeTask
    s.validate()
    osim_path = find_osim(s.osim)  # before the work: a bad --osim is refused at once
    task = KneeTask()
    p = task.load_parameters(s.params) if s.params is not None else task.typical_parameters()
    cycles = s.cycles if s.cycles is not None else DEFAULT_SETTINGS["num_cycles"]
    sim_time = cycles * task.period_s
    settings = dict(load_W=s.load_W, num_cycles=cycles)
    repeats = s.repeats

    # 1. One core, the default settings, summaries only.
    task.simulate(p, output_interval_s=0.0, **settings)  # warm-up: builds the System
    wall, walls, r = _timed(lambda: task.simulate(p, output_interval_s=0.0, **settings), repeats)
    # 2. Accuracy (the restated bar): this set against its 1e-9 reference, and the typical set,
    #    sets drawn from the optimizer's bounds and a first-generation population.
    single = accuracy.AccuracySets(np.asarray([p]), np.asarray([s.load_W]), ("benchmark set",))
    own = accuracy.measure(task, single, {"num_cycles": cycles})["sets"][0]
    half = s.accuracy_sets // 2
    sets = accuracy.accuracy_sets(task, n_random=half, n_near=s.accuracy_sets - half)
    pop = accuracy.population(task, size=s.population) if s.population > 1 else None
    acc = accuracy.measure(task, sets, {}, pop=pop)
    # 3. Batch throughput on all cores against one core, in this run.
    n = s.batch_sets
    P = np.tile(p, (n, 1))
    P[:, 0::3] = np.clip(P[:, 0::3] * np.linspace(0.9, 1.1, n)[:, None], 0.0, 1.0)
    w1, _, _ = _timed(lambda: task.simulate_batch(P, threads=1, **settings), 1)
    wn, _, b = _timed(lambda: task.simulate_batch(P, **settings), 1)
    cores = os.cpu_count() or 1
    # 4. OpenSim: the same geometry at constant excitation, against vo2sim on the same input, in
    #    rounds that alternate the two (vo2sim, then OpenSim's subprocess), so that a change of the
    #    shared machine's load hits both alike; the ratio is the median of the rounds'.
    exc = {c: _core.Excitation.constant(s.opensim_excitation) for c in task.muscle_codes}
    task.simulate(excitations=exc, num_cycles=1, output_interval_s=0.0)
    rounds = []
    for _ in range(s.opensim_rounds if not s.no_opensim else 1):
        # One simulation runs in this thread, so its thread CPU time is its compute, whatever else
        # the machine runs.
        wall_const, cpu_const = _timed_wall_and_cpu(
            lambda: task.simulate(excitations=exc, num_cycles=1, output_interval_s=0.0), repeats)
        osim = opensim_baseline(osim_path, s.opensim_excitation, repeats) if not s.no_opensim else \
            {"status": "skipped: --no-opensim"}
        rounds.append((task.period_s / wall_const, task.period_s / cpu_const, osim))
        if osim.get("status") != "ok":
            break
    ok = [r for r in rounds if r[2].get("status") == "ok"]
    ratios = [v / o["real_time_factor"] for v, _, o in ok]
    cpu_ratios = [c / o["real_time_factor_cpu"] for _, c, o in ok]
    # The round of the median ratio stands for the OpenSim run (its details) and vo2sim's rate.
    k = int(np.argsort(ratios)[len(ratios) // 2]) if ratios else 0
    rtf_const, _, osim = (ok or rounds)[k]
    if ok:
        osim = {**osim, "rounds": len(ok), "ratio_per_round": ratios, "cpu_time_ratio_per_round": cpu_ratios,
                "vo2sim_real_time_factor_per_round": [v for v, _, _ in ok],
                "vo2sim_real_time_factor_cpu_per_round": [c for _, c, _ in ok],
                "real_time_factor_per_round": [o["real_time_factor"] for _, _, o in ok],
                "real_time_factor_cpu_per_round": [o["real_time_factor_cpu"] for _, _, o in ok]}
    worst = acc.get("worst", {})
    out = {
        "vo2sim_version": _core.__version__,
        "excitation_set": s.params if s.params is not None else "<built-in " + TYPICAL_SET + ">",
        "load_W": s.load_W,
        "simulated_s": sim_time,
        "settings": {**DEFAULT_SETTINGS, **settings},
        "wall_time_s_median": wall,
        "wall_times_s": walls,
        "real_time_factor": sim_time / wall,
        "integrator_statistics": r.integrator_statistics,
        "accuracy": {
            "reference": accuracy.REFERENCE_SETTINGS,
            "bar": accuracy.BAR,
            # The benchmark set itself.
            "rms_knee_angle_error_deg": own.get("rms_knee_angle_error_deg"),
            "metabolic_rate_relative_error": own.get("metabolic_rate_relative_error"),
            "movement_error_relative_error": own.get("movement_error_relative_error"),
            "metabolic_rate_W": own.get("metabolic_rate_W"),
            "reference_metabolic_rate_W": own.get("reference_metabolic_rate_W"),
            # The restated bar, over the sets and the population.
            "sets": acc["num_sets"], "sets_compared": acc["num_compared"], "sets_failed": acc["num_failed"],
            "worst": worst,
            "population": acc.get("population"),
            "meets": acc["meets"],
            "meets_bar": acc["meets_bar"],
            "per_set": acc["sets"],
        },
        "batch": {"sets": n, "cores": cores, "wall_time_one_thread_s": w1, "wall_time_all_cores_s": wn,
                  "throughput_simulated_s_per_wall_s": n * sim_time / wn, "speedup": w1 / wn,
                  "failed_sets": int(np.sum(~b.ok))},
        "bar": SPEED_BAR,
        "opensim": {**osim, "vo2sim_real_time_factor_same_input": rtf_const,
                    "excitation": s.opensim_excitation},
        "opensim_ratio": float(statistics.median(ratios)) if ratios else None,
        # The same from the two simulations' CPU times: what the wall-clock ratio measures on a
        # quiet machine, and a steadier number on a shared one.
        "opensim_cpu_time_ratio": float(statistics.median(cpu_ratios)) if cpu_ratios else None,
    }
    return out
