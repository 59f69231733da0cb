"""Predict VO2 as the study did (Tsianos & MacFadden 2016, study_protocol.md sections 4-5): per
ergometer load, several optimization trials find the muscle excitations that make the knee follow
the target with the least metabolic energy; the lowest-energy trial with acceptable kinematics is
the prediction, and its energy rate becomes oxygen uptake.

Costs (``cost``):

- ``constrained`` (default): feasible-first ranking, no weight to choose. A set is acceptable when
  its movement error is at most 5 deg^2 s per cycle (the study's criterion); acceptable sets rank
  by metabolic rate, all others behind them by movement error (cost = 1e6 + error).
- ``weighted``: the study's form, movement error + Ew x metabolic rate. The study's bout integral
  is dominated by the unavoidable start-up cycle (about 90 deg^2 s from rest), so the error term
  here is the averaging cycle's; Ew (deg^2 s per W) is ``energy_weight``, chosen as documented in
  docs/predict.md.

VO2 (models/experimental/vo2_conversion.json): pulmonary rise = leg metabolic rate / 335 +
0.115 L/min; knee-extensor VO2 = quadriceps (VL VI VM RF) metabolic rate / 335 + 0.07 L/min.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from .evaluate import DEFAULT_WORKER_TIMEOUT_S, ClusterLostError, TaskSpec, make_evaluator
from .optimize import CMAES, Bounds, CMAOptions, GAOptions, GeneticAlgorithm, GenerationRecord, OptimizerError
from . import jsonfile
from .checks import is_number, require_integer, require_number
from .optimize.cmaes import default_population as cmaes_default_population
from .optimize.common import MAX_RUN_EVALUATIONS, check_max_generations, check_population_size, write_json_atomically
from .optimize.ga import default_population as ga_default_population
from .task import DEFAULT_SETTINGS, QUADRICEPS

__all__ = ["PredictSettings", "PRESETS", "predict", "run_trial", "choose_start", "continuation_order",
           "interpolate_parameters", "vo2_from_rates", "load_vo2_conversion", "load_thigh_vo2_data",
           "compare_results", "RESULTS_FORMAT"]

RESULTS_FORMAT = "vo2sim.predict_results"
STUDY_LOADS_W = (0.0, 11.0, 23.5, 35.5, 47.0)
ERROR_LIMIT_DEG2S = 5.0
STARTS = ("random", "typical", "continuation")
STRATEGIES = ("trials", "converged")
INFEASIBLE_OFFSET = 1e6
#: A run's size: trials per load and loads (trial_seed keeps every trial's seed distinct within them).
MAX_TRIALS = 1000
MAX_LOADS = 100
#: The largest run seed whose trial seeds (trial_seed) stay below 2**32 - 1, the limit of pycma's
#: seeding (numpy's legacy generator): 42948.
MAX_SEED = (2 ** 32 - 2 - (MAX_LOADS * MAX_TRIALS - 1)) // (MAX_LOADS * MAX_TRIALS)
#: Names the rule continuation_order and choose_start follow; recorded in the settings of a
#: continuation run, so that a resume refuses checkpoints made under another rule.
CONTINUATION_RULE = "typical-best load, extremes, gap middles; winners and neighbours' interpolation (2)"


#: The GA options ``ga_options`` may set (population and generations have settings of their own).
GA_OPTION_NAMES = tuple(f.name for f in dataclasses.fields(GAOptions)
                        if f.name not in ("population_size", "max_generations"))


@dataclasses.dataclass(frozen=True)
class PredictSettings:
    loads_W: Tuple[float, ...] = STUDY_LOADS_W
    trials: int = 10
    optimizer: str = "ga"               #: ga (default: better from random starts) | cmaes
    cost: str = "constrained"           #: constrained | weighted
    energy_weight: float = 0.05         #: Ew (deg^2 s per W) of the weighted cost (docs/predict.md)
    quadriceps_only: bool = False       #: 12 free parameters, the other muscles unexcited
    population_size: Optional[int] = None   #: None: the optimizer's default (GA 200, CMA-ES 15)
    max_generations: int = 100
    seed: int = 0
    num_cycles: int = DEFAULT_SETTINGS["num_cycles"]
    #: random (each trial its own) | typical (the built-in set) | continuation (the best, at this
    #: load, of the typical set, the winners of the loads this run finished before it and the
    #: interpolation between the finished neighbours' winners; loads in continuation_order)
    start: str = "random"
    sigma0: float = 0.25                #: CMA-ES initial step (fraction of the range)
    #: further MATLAB ``ga`` options as (name, value) pairs, GAOptions names (crossover_fraction,
    #: crossover, mutation, elite_count, stall_generations, ...); () = MATLAB's defaults
    ga_options: Tuple[Tuple[str, object], ...] = ()
    #: How a load's trials are run. ``trials``: `trials` independent trials, each for
    #: max_generations. ``converged`` (CMA-ES; docs/predict.md): restarts in the quadriceps'
    #: 12 parameters (at most `trials`, each from the load's start with its own seed, the first
    #: with population_size (None: CMA-ES's default for 12 parameters, 11), each next one with
    #: restart_population_growth times more, IPOP), until the best two acceptable ones agree
    #: within `restart_agreement`; then one run in all 39 parameters from the best of them with
    #: step `refine_sigma0` and CMA-ES's default population (14); every run stops when its best
    #: cost has improved by less than `stall_tolerance` in `stall_generations` generations, or
    #: at max_generations.
    strategy: str = "trials"
    stall_generations: int = 0          #: 0: no stagnation rule (CMA-ES)
    stall_tolerance: float = 0.005
    restart_agreement: float = 0.005
    restart_population_growth: float = 2.0  #: population factor per restart (2: IPOP; 1: same-size restarts)
    refine_sigma0: float = 0.02

    def validate(self) -> None:
        """Raise InvalidParameterError (or OptimizerError, a ValueError too) naming the first
        invalid setting and its range; called before anything is written."""
        def bad(name, v, req):
            raise _core.InvalidParameterError(f"predict: invalid {name} = {v!r}: {req}")
        if not isinstance(self.loads_W, (tuple, list)) or not self.loads_W:
            bad("loads_W", self.loads_W, "give at least one load")
        if len(self.loads_W) > MAX_LOADS:
            bad("loads_W", len(self.loads_W),
                f"at most {MAX_LOADS} loads (the loads' seeds are distinct up to {MAX_LOADS})")
        for P in self.loads_W:
            if not is_number(P):
                bad("load_W", P, "must be a number (W)")
            _core.check_ergometer_load(float(P), "predict")  # the ergometer's range, written once in C++
        require_integer("predict", "trials", self.trials, 1, MAX_TRIALS,
                        f"the trials' seeds are distinct up to {MAX_TRIALS}")
        if self.optimizer not in ("cmaes", "ga"):
            bad("optimizer", self.optimizer, "must be cmaes or ga")
        if self.cost not in ("constrained", "weighted"):
            bad("cost", self.cost, "must be constrained or weighted")
        require_number("predict", "energy_weight", self.energy_weight, 0)
        if not isinstance(self.quadriceps_only, bool):
            bad("quadriceps_only", self.quadriceps_only, "must be True or False")
        check_max_generations("predict", self.max_generations)
        population = self.population_size
        if population is None:  # the optimizer's default for the study's 39 (or 12) parameters
            default = ga_default_population if self.optimizer == "ga" else cmaes_default_population
            population = default(12 if self.quadriceps_only else 39)
        check_population_size("predict", population, self.max_generations)
        total = len(self.loads_W) * self.trials * population * self.max_generations
        if total > MAX_RUN_EVALUATIONS:
            bad("loads x trials x population x max_generations", total,
                f"at most {MAX_RUN_EVALUATIONS:,} evaluations in a run (100 times the paper preset's)")
        if self.start not in STARTS:
            bad("start", self.start, f"must be one of {', '.join(STARTS)}")
        require_integer("predict", "seed", self.seed, 0, MAX_SEED,
                        "a trial's seed, seed x 100000 + load x 1000 + trial, must stay below 2**32 - 1, "
                        "the optimizers' limit")
        require_number("predict", "sigma0", self.sigma0, 0, 1, lo_open=True, why="a fraction of each parameter's range")
        if self.ga_options:
            names = dict(self.ga_options)
            if self.optimizer != "ga":
                bad("ga_options", names, "apply only to optimizer ga")
            for k in names:
                if k not in GA_OPTION_NAMES:
                    bad("ga_options", k, f"not a GA option; one of {', '.join(GA_OPTION_NAMES)}")
            try:
                GAOptions(population_size=self.population_size, max_generations=self.max_generations,
                          **names).resolved(39)
            except OptimizerError as e:
                bad("ga_options", names, str(e))
        # The knee task checks this too, but only once the run has begun writing its checkpoints.
        require_integer("predict", "num_cycles", self.num_cycles, 1, 1000)
        if self.strategy not in STRATEGIES:
            bad("strategy", self.strategy, f"must be one of {', '.join(STRATEGIES)}")
        if self.strategy == "converged":
            if self.optimizer != "cmaes":
                bad("optimizer", self.optimizer, "the converged strategy restarts CMA-ES; use cmaes")
            if self.quadriceps_only:
                bad("quadriceps_only", True, "the converged strategy searches the quadriceps first and then all "
                                             "muscles; it has no quadriceps-only form")
            if self.start == "random":
                bad("start", self.start, "the converged strategy restarts from the load's start: typical or continuation")
            if self.trials > MAX_TRIALS - 1:
                bad("trials", self.trials, f"at most {MAX_TRIALS - 1} restarts (the refinement is one trial more)")
        require_integer("predict", "stall_generations", self.stall_generations, 0, self.max_generations,
                        "generations without a stall_tolerance improvement before a run stops; 0: never")
        require_number("predict", "stall_tolerance", self.stall_tolerance, 0, 1, why="a fraction of the best rate")
        require_number("predict", "restart_agreement", self.restart_agreement, 0, 1, why="a fraction of the best rate")
        require_number("predict", "restart_population_growth", self.restart_population_growth, 1, 4,
                       why="the factor by which each restart's population grows")
        require_number("predict", "refine_sigma0", self.refine_sigma0, 0, 1, lo_open=True,
                       why="a fraction of each parameter's range")


def trial_seed(seed: int, load_index: int, trial: int) -> int:
    """The seed of trial `trial` at the load_index-th load: distinct for every trial and load of
    a run (MAX_TRIALS per load, MAX_LOADS loads), and of runs whose seeds differ."""
    return seed * (MAX_LOADS * MAX_TRIALS) + load_index * MAX_TRIALS + trial


#: ``quick``: the README's main command, about 2 minutes on 2 cores; one CMA-ES trial per load (a
#: local search suits a good start) from the continuation start, for 45 generations of 14
#: (CMA-ES's default population in 39 dimensions): measured, 4 of the 5 loads reach acceptable
#: kinematics (docs/predict.md). ``paper``: the study's protocol, 10 random-start trials per load
#: with the MATLAB-style GA at its defaults (population 200), 100 generations (about 10 h on 2 cores).
PRESETS: Dict[str, PredictSettings] = {
    "quick": PredictSettings(trials=1, optimizer="cmaes", population_size=14, max_generations=45,
                             start="continuation", sigma0=0.05),
    "converged": PredictSettings(trials=4, optimizer="cmaes", strategy="converged", start="continuation",
                                 sigma0=0.1, max_generations=600, stall_generations=50, stall_tolerance=0.005,
                                 restart_agreement=0.005, refine_sigma0=0.02),
    # The reference for "converged" (docs/predict.md), run once with its own seeds: five restarts
    # with a wider first step, populations growing 1.5x (11 to 56), each to a tight stall, none
    # stopped early by agreement, then the refinement in all muscles to the same tight stall. Its
    # best rates are the best known.
    "reference": PredictSettings(trials=5, optimizer="cmaes", strategy="converged", start="continuation",
                                 sigma0=0.2, max_generations=3000, stall_generations=100, stall_tolerance=0.001,
                                 restart_agreement=0.0, restart_population_growth=1.5, refine_sigma0=0.02),
    "paper": PredictSettings(trials=10, optimizer="ga", max_generations=100),
}


# -- data ------------------------------------------------------------------------------------------

def load_vo2_conversion() -> dict:
    doc = json.loads(_core.builtin_data_file("experimental/vo2_conversion.json"))
    return {k: doc[k]["value"] for k in ("aerobic_W_per_L_min", "pulmonary_offset_L_min", "knee_extensor_resting_L_min")}


def load_thigh_vo2_data() -> List[dict]:
    import csv
    import io
    rows = list(csv.DictReader(io.StringIO(_core.builtin_data_file("experimental/thigh_vo2_knee_extension.csv"))))
    return [{"source": r["source"], "load_W": float(r["ergometer_power_W"]), "vo2_L_min": float(r["value_mL_min"]) / 1000,
             "sd_L_min": float(r["spread_mL_min"]) / 1000, "n": int(r["n"]), "note": r["what_the_value_is"]} for r in rows]


def vo2_from_rates(leg_W: float, quadriceps_W: float, conversion: Optional[dict] = None) -> Tuple[float, float]:
    """(pulmonary VO2 rise, knee-extensor VO2), L/min, from metabolic rates (W)."""
    c = conversion or load_vo2_conversion()
    k = c["aerobic_W_per_L_min"]
    return leg_W / k + c["pulmonary_offset_L_min"], quadriceps_W / k + c["knee_extensor_resting_L_min"]


# -- one trial -------------------------------------------------------------------------------------

class _Objective:
    """Population -> costs, with the study's measures kept for the report."""

    def __init__(self, evaluate, settings: PredictSettings, load: float, quad_columns: List[int]):
        self.evaluate, self.s, self.load, self.quad = evaluate, settings, load, quad_columns
        self.first_error: Optional[str] = None  # of a failed simulation, for the message if all fail

    def __call__(self, X: np.ndarray):
        r = self.evaluate(X, {"load_W": self.load, "num_cycles": self.s.num_cycles})
        err = r["movement_error"][:, -1]
        E = r["metabolic_rate_W"]
        Eq = r["muscle_metabolic_rate_W"][:, self.quad].sum(axis=1)
        ok = r["status"] == 0
        if self.first_error is None and not ok.all():
            self.first_error = r["errors"][int(np.argmin(ok))]
        if self.s.cost == "weighted":
            cost = err + self.s.energy_weight * E
        else:
            cost = np.where(err <= ERROR_LIMIT_DEG2S, E, INFEASIBLE_OFFSET + err)
        cost = np.where(ok, cost, np.inf)
        return cost, {"movement_error_deg2s": np.where(ok, err, np.nan), "metabolic_rate_W": np.where(ok, E, np.nan),
                      "quadriceps_metabolic_rate_W": np.where(ok, Eq, np.nan),
                      "ergometer_mean_power_W": np.where(ok, r["ergometer_mean_power_W"], np.nan)}


class _RememberingEvaluator:
    """An evaluator that simulates each (set, settings) once and answers repeats from memory;
    the simulations are deterministic, so a remembered answer is the one a repeat would give.
    Used for choosing continuation starts, which score the typical set at every load for the
    order and again as a candidate."""

    def __init__(self, evaluate):
        self.evaluate, self.known = evaluate, {}

    def __call__(self, X: np.ndarray, settings: dict) -> dict:
        X = np.asarray(X, dtype=float)
        if not len(X):
            return self.evaluate(X, settings)
        key = lambda x: (tuple(sorted(settings.items())), x.tobytes())  # noqa: E731
        new = [i for i, x in enumerate(X) if key(x) not in self.known]
        if new:
            r = self.evaluate(X[new], settings)
            for j, i in enumerate(new):
                self.known[key(X[i])] = {k: v[j] for k, v in r.items()}
        rows = [self.known[key(x)] for x in X]
        return {k: [row[k] for row in rows] if k == "errors" else np.array([row[k] for row in rows]) for k in rows[0]}


def _describe_cost(cost: float, s: PredictSettings) -> str:
    """The best cost in the user's terms: energy when acceptable, else how far from acceptable."""
    if not math.isfinite(cost):
        return "none (every simulation failed)"
    if s.cost == "weighted":
        return f"cost {cost:.4g}"
    if cost >= INFEASIBLE_OFFSET:
        return f"movement error {cost - INFEASIBLE_OFFSET:.2f} deg^2 s (acceptable <= {ERROR_LIMIT_DEG2S:g})"
    return f"{cost:.1f} W (acceptable)"


def _bounds(n_muscles: int, T: float) -> Bounds:
    eps = 1e-9 * T  # the phase's lower end -T/2 is excluded
    return Bounds.of(np.tile([0.0, -0.5 * T + eps, 0.0], n_muscles), np.tile([1.0, 0.5 * T, T], n_muscles))


def _trial_bounds(task, s: PredictSettings) -> Bounds:
    """The bounds of a trial's free parameters (the four quadriceps', or all muscles')."""
    return _bounds(len(QUADRICEPS) if s.quadriceps_only else len(task.muscle_codes), task.period_s)


def choose_start(task, evaluate, s: PredictSettings, load: float,
                 winners: Sequence[Tuple[float, Sequence[float]]] = ()) -> Tuple[np.ndarray, dict]:
    """The start of a ``continuation`` trial: the typical set, each earlier load's winner
    ((load_W, 39 parameters)) and, where finished loads lie on both sides of `load`, the
    interpolation between the nearest two (interpolate_parameters), all evaluated at `load` with
    the trial's own cost; the cheapest (the first listed on a tie). Returns its free parameters
    and a record of the choice."""
    quad = _quadriceps_indices(task)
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
    X = _trial_bounds(task, s).clip(np.array([_free_parameters(x, quad, s.quadriceps_only) for x in full]))
    cost, extras = _Objective(evaluate, s, load, quad)(X)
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
    quad = _quadriceps_indices(task)
    x = _free_parameters(task.typical_parameters(), quad, s.quadriceps_only)
    cost = [float(_Objective(evaluate, s, L, quad)(x[None, :])[0][0]) for L in loads]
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


def _quadriceps_indices(task) -> List[int]:
    """The four quadriceps' positions in the task's muscles; InvalidParameterError naming the
    missing ones (the knee-extensor VO2 is their metabolic rate, so every prediction needs them)."""
    missing = [c for c in QUADRICEPS if c not in task.muscle_codes]
    if missing:
        raise _core.InvalidParameterError(
            f"predict: invalid knee model = {task.model.name!r}: it lacks the quadriceps {' '.join(missing)} "
            f"(muscles: {' '.join(task.muscle_codes)}); the knee-extensor VO2 is the quadriceps' metabolic rate")
    return [task.muscle_codes.index(c) for c in QUADRICEPS]


def _free_parameters(x: np.ndarray, quad: List[int], quadriceps_only: bool) -> np.ndarray:
    return np.concatenate([x[3 * j:3 * j + 3] for j in quad]) if quadriceps_only else x


def run_trial(task, evaluate, s: PredictSettings, load: float, seed: int, checkpoint: Optional[str] = None,
              resume: bool = False, progress: Optional[Callable[[GenerationRecord], None]] = None,
              start: Optional[np.ndarray] = None):
    """One optimization trial at one load: the optimizer's result (OptimizationResult). `start`
    (free parameters) replaces the typical set as the start of a typical or continuation trial."""
    b = _trial_bounds(task, s)
    quad = _quadriceps_indices(task)
    objective = _Objective(evaluate, s, load, quad)
    x_start = _free_parameters(task.typical_parameters(), quad, s.quadriceps_only) if start is None else start
    given = s.start in ("typical", "continuation")
    if s.optimizer == "cmaes":
        opt = CMAES(b, CMAOptions(population_size=s.population_size, sigma0=s.sigma0, max_generations=s.max_generations,
                                  stall_generations=s.stall_generations, stall_tolerance=s.stall_tolerance,
                                  infeasible_offset=INFEASIBLE_OFFSET if s.cost == "constrained" else math.inf),
                    seed=seed)
        x0 = x_start if given else b.lower + np.random.default_rng(seed).uniform(size=b.dim) * b.width
        run = lambda: opt.run(objective, x0=x0, checkpoint=checkpoint, resume=resume, progress=progress)  # noqa: E731
    else:
        opt = GeneticAlgorithm(b, GAOptions(population_size=s.population_size, max_generations=s.max_generations,
                                            **dict(s.ga_options)), seed=seed)
        init = x_start[None, :] if given else None
        run = lambda: opt.run(objective, initial_population=init, checkpoint=checkpoint, resume=resume,  # noqa: E731
                              progress=progress)
    res = run()
    if not math.isfinite(res.cost_best):
        raise _core.IntegrationError(f"predict: at {load:g} W every simulation of the trial failed "
                                     f"(first: {objective.first_error})")
    return res


def _full_parameters(task, x: np.ndarray, quadriceps_only: bool) -> np.ndarray:
    if not quadriceps_only:
        return np.asarray(x, dtype=float)
    p = np.zeros(3 * len(task.muscle_codes))
    for f, j in enumerate(_quadriceps_indices(task)):
        p[3 * j:3 * j + 3] = x[3 * f:3 * f + 3]
    return p


# -- the pipeline ----------------------------------------------------------------------------------

def predict(settings: PredictSettings, out_dir: str, *, resume: bool = False, scheduler: Optional[str] = None,
            spec: TaskSpec = TaskSpec(), report: bool = True, log=sys.stderr,
            worker_timeout_s: float = DEFAULT_WORKER_TIMEOUT_S) -> dict:
    """Run every trial at every load (checkpointing after each generation in out_dir/checkpoints),
    choose the predictions, write results.json and report.html (atomically) and return the
    results document. With a Dask `scheduler`, a cluster that goes away (the scheduler, or every
    worker for `worker_timeout_s`) ends the run with ClusterLostError; its checkpoints are kept
    for a resume."""
    settings.validate()
    task = spec.build_task()
    _quadriceps_indices(task)  # a model without the quadriceps is refused before anything is written
    # Before anything is written: a bad scheduler leaves no files.
    evaluate = make_evaluator(scheduler, spec, worker_timeout_s=worker_timeout_s)
    try:
        return _predict(settings, out_dir, resume, scheduler, spec, report, log, task, evaluate)
    except ClusterLostError as e:
        raise ClusterLostError(f"predict: {e}. The finished generations are checkpointed in "
                               f"{os.path.join(out_dir, 'checkpoints')}: once the cluster is back, run the same "
                               f"command with --resume to continue") from None
    finally:
        evaluate.close()


def read_document(path: str, schema: str, what: str):
    """A document vo2sim wrote, read within jsonfile's limits and checked against `schema`
    (DataFileError naming the file and the key; a --resume stops there, before writing)."""
    doc = jsonfile.read(path, what)
    jsonfile.validate(doc, schema, path)
    return doc


def record_settings(path: str, doc: dict, resume: bool, what: str) -> None:
    """Write the settings a run's outputs are made with to `path`; on a resume, first refuse if
    it records other ones, naming the differing keys (a resume must not mix settings)."""
    if resume and os.path.exists(path):
        old = read_document(path, "run_settings", "settings")
        new = json.loads(json.dumps(doc))  # as it would read back (tuples become lists)
        if old != new:
            keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise _core.InvalidParameterError(f"{what} were written with other settings ({path}; differing: "
                                              f"{', '.join(keys)}); use them or another --out")
    write_json_atomically(path, doc)


def _predict(settings, out_dir, resume, scheduler, spec, report, log, task, evaluate) -> dict:
    ck_dir = os.path.join(out_dir, "checkpoints")
    if os.path.isdir(ck_dir) and os.listdir(ck_dir) and not resume:
        raise _core.InvalidParameterError(f"predict: invalid --out = {out_dir!r}: it holds checkpoints of an earlier "
                                          f"run; add --resume to continue it, or choose another directory")
    os.makedirs(ck_dir, exist_ok=True)
    settings_doc = _settings_doc(settings, spec)
    record_settings(os.path.join(ck_dir, "settings.json"), settings_doc, resume,
                    f"predict: --resume in {out_dir!r}: the checkpoints")
    conversion = load_vo2_conversion()
    n_trials_total = len(settings.loads_W) * (settings.trials + (settings.strategy == "converged"))
    t_start = time.perf_counter()
    done_trials = 0
    resumed_trials = 0  # finished before this process started: no time spent on them here
    order, continuation = list(range(len(settings.loads_W))), None
    starts_evaluate = _RememberingEvaluator(evaluate)  # the typical set is scored once per load
    if settings.start == "continuation":
        order, continuation = continuation_order(task, starts_evaluate, settings)
        print("continuation: loads visited in the order " + ", ".join(f"{w:g}" for w in continuation["order_W"]) +
              " W (the typical set scores best at the first)", file=log, flush=True)
    by_index: Dict[int, dict] = {}
    for pos, li in enumerate(order):
        load = settings.loads_W[li]
        trials: List[dict] = []
        chosen = {}  # a continuation start: chosen once per load, when first needed

        def run_one(ti: int, s_t: PredictSettings, stage: Optional[str] = None, x_start=None, note: Optional[dict] = None,
                    pos=pos, li=li, load=load, chosen=chosen) -> dict:
            """Trial `ti` at this load with settings `s_t`: read back if finished before a resume,
            else run (from `x_start`, or the load's continuation start) and recorded."""
            nonlocal done_trials, resumed_trials
            seed = trial_seed(settings.seed, li, ti)
            base = os.path.join(ck_dir, f"load{li}_trial{ti}")
            done_path = base + ".done.json"
            if resume and os.path.exists(done_path):
                done_trials += 1
                resumed_trials += 1
                return read_document(done_path, "predict_trial", "finished trial")
            first_generation: List[int] = []  # of this trial in this process (> 1 after a resume)

            def progress(rec: GenerationRecord):
                err = rec.extras.get("movement_error_deg2s", np.array([np.nan]))
                feasible = float(np.mean(err <= ERROR_LIMIT_DEG2S)) if err.size else 0.0
                elapsed = time.perf_counter() - t_start
                if not first_generation:
                    first_generation.append(rec.generation)
                eta = estimate_remaining_s(elapsed, n_trials_total, done_trials, resumed_trials, rec.generation,
                                           first_generation[0], s_t.max_generations)
                what = f"trial {ti + 1}/{settings.trials}" if stage is None else f"{stage} run {ti + 1}"
                print(f"load {load:g} W ({pos + 1}/{len(settings.loads_W)}), {what}, "
                      f"generation {rec.generation}: best {_describe_cost(rec.best_cost, settings)}, "
                      f"feasible {100 * feasible:.0f} %, ETA {eta / 60:.1f} min (at most)", file=log, flush=True)

            t0 = time.perf_counter()
            if x_start is None and settings.start == "continuation":
                if s_t.quadriceps_only not in chosen:
                    chosen[s_t.quadriceps_only] = choose_start(
                        task, starts_evaluate, s_t, load, [(d["load_W"], d["parameters"]) for d in by_index.values()])
                x_start, note = chosen[s_t.quadriceps_only]
            choosing_s = time.perf_counter() - t0
            res = run_trial(task, evaluate, s_t, load, seed, base + ".json", resume, progress, x_start)
            # res.wall_time_s is the optimizer's time summed over every process that resumed it.
            trial = _trial_doc(task, s_t, ti, seed, res, choosing_s + res.wall_time_s)
            if note is not None:
                trial["start"] = note
            if stage is not None:
                trial["stage"] = stage
            write_json_atomically(done_path, trial)
            done_trials += 1
            return trial

        if settings.strategy == "trials":
            for ti in range(settings.trials):
                trials.append(run_one(ti, settings))
        else:
            trials = _converged_load(task, settings, run_one)
        by_index[li] = _load_doc(task, settings, load, trials, conversion)
    doc = {"format": RESULTS_FORMAT, "format_version": 1, "vo2sim_version": _core.__version__,
           "settings": settings_doc, "vo2_conversion": conversion, "evaluator": "dask" if scheduler else "local",
           "wall_time_s": time.perf_counter() - t_start, "loads": [by_index[i] for i in range(len(settings.loads_W))]}
    if continuation is not None:
        doc["continuation"] = continuation
    write_json_atomically(os.path.join(out_dir, "results.json"), doc)
    if report:
        from .report import write_report
        write_report(doc, out_dir, task)
    return doc


def _converged_load(task, s: PredictSettings, run_one) -> List[dict]:
    """The ``converged`` strategy at one load (PredictSettings.strategy): IPOP restarts of CMA-ES
    in the quadriceps' 12 parameters, until the best two acceptable ones agree, then one run in
    all 39 from the best of them. `run_one(index, settings, stage, x_start, note)` runs (or reads
    back) one trial. Returns the trials, restarts first."""
    pop0 = s.population_size or cmaes_default_population(3 * len(QUADRICEPS))
    trials: List[dict] = []
    for r in range(s.trials):
        s_r = dataclasses.replace(s, quadriceps_only=True,
                                  population_size=int(round(pop0 * s.restart_population_growth ** r)))
        trials.append(run_one(r, s_r, "quadriceps"))
        rates = sorted(t["metabolic_rate_W"] for t in trials if t["acceptable"])
        if len(rates) >= 2 and rates[1] - rates[0] <= s.restart_agreement * rates[0]:
            break
    best = _best_trial(trials)
    x = np.asarray(best["parameters"], dtype=float)
    # pycma's default population for 39 parameters (14): population_size sizes the first restart.
    s_full = dataclasses.replace(s, quadriceps_only=False, sigma0=s.refine_sigma0, population_size=None)
    x = _trial_bounds(task, s_full).clip(x[None, :])[0]
    trials.append(run_one(s.trials, s_full, "all muscles", x,
                          {"chosen": f"the best quadriceps run (trial {best['trial']})", "candidates": []}))
    return trials


def _best_trial(trials: List[dict]) -> dict:
    """The lowest-energy acceptable trial, or, if none is acceptable, the closest to it."""
    ok = [t for t in trials if t["acceptable"]]
    if ok:
        return min(ok, key=lambda t: t["metabolic_rate_W"])
    return min(trials, key=lambda t: math.inf if t["movement_error_deg2s"] is None else t["movement_error_deg2s"])


def estimate_remaining_s(elapsed_s: float, trials_total: int, trials_done: int, trials_resumed: int,
                         generation: int, first_generation: int, max_generations: int) -> float:
    """Seconds left, at the rate of the work done in this process: `trials_done` trials are
    finished (`trials_resumed` of them before this process started) and the current one is at
    `generation` of at most `max_generations`, having started here at `first_generation` (> 1
    after a resume). NaN before any work is done."""
    G = max(1, max_generations)
    part = min(1.0, generation / G)
    work = trials_done - trials_resumed + part - min(1.0, (first_generation - 1) / G)
    remaining = trials_total - trials_done - part
    return elapsed_s / work * remaining if work > 0 else float("nan")


def _settings_doc(s: PredictSettings, spec: TaskSpec) -> dict:
    d = dataclasses.asdict(s)
    d["loads_W"] = list(s.loads_W)
    d["model"] = spec.model
    d["energetics"] = spec.energetics
    d["established_energetics"] = spec.established
    # A model variant (e.g. a sensitivity case) is recorded whole, so that the run can be
    # re-simulated (compare-energetics) and a resume refuses another model.
    d["model_json"] = spec.model_json
    # The engine's numerical settings: a resume with other ones would mix numerics.
    d["task_engine"] = {"vo2sim_version": _core.__version__, **DEFAULT_SETTINGS}
    d.update(continuation_rule_fields(s))
    return d


def continuation_rule_fields(s: PredictSettings) -> dict:
    """What a continuation run adds to the settings it records (predict's checkpoints,
    sensitivity's finished cases): the rule's name, so that a resume refuses outputs made under
    an earlier rule (ascending order, no interpolation), which would mix the two."""
    return {"continuation_rule": CONTINUATION_RULE} if s.start == "continuation" else {}


def _trial_doc(task, s: PredictSettings, index: int, seed: int, res, wall: float) -> dict:
    x = _full_parameters(task, res.x_best, s.quadriceps_only)
    hist = res.history
    picks = sorted({0, len(hist) // 2, len(hist) - 1})
    return {"trial": index, "seed": seed, "cost": res.cost_best if math.isfinite(res.cost_best) else None,
            "movement_error_deg2s": res.extras_best.get("movement_error_deg2s"),
            "metabolic_rate_W": res.extras_best.get("metabolic_rate_W"),
            "quadriceps_metabolic_rate_W": res.extras_best.get("quadriceps_metabolic_rate_W"),
            "acceptable": bool(res.extras_best.get("movement_error_deg2s", math.inf) <= ERROR_LIMIT_DEG2S),
            "parameters": x.tolist(), "evaluations": res.evaluations, "generations": res.generations,
            "wall_time_s": wall, "stop_reason": res.stop_reason,
            "best_cost_per_generation": [h.best_cost if math.isfinite(h.best_cost) else None for h in hist],
            "cumulative_evaluations": [h.evaluations for h in hist],
            "populations": [{"generation": hist[i].generation,
                             "movement_error_deg2s": _nan_list(hist[i].extras.get("movement_error_deg2s")),
                             "metabolic_rate_W": _nan_list(hist[i].extras.get("metabolic_rate_W"))} for i in picks]}


def _nan_list(a) -> list:
    return [] if a is None else [float(v) if np.isfinite(v) else None for v in a]


def _load_doc(task, s: PredictSettings, load: float, trials: List[dict], conversion: dict) -> dict:
    win = _best_trial(trials)  # none acceptable: the closest to acceptable, flagged
    # The winner once more with its time series and per-muscle energies (for the report).
    r = task.simulate(np.asarray(win["parameters"]), load_W=load, num_cycles=s.num_cycles, output_interval_s=0.01)
    model = task.established_energetics
    if model:
        # The established model's energy (integrated in the simulation) is the prediction; its
        # terms come from the fibre states sampled every 1 ms (docs/energetics_models.md).
        from .energetics_models import evaluate_task_result
        fine = task.simulate(np.asarray(win["parameters"]), load_W=load, num_cycles=s.num_cycles,
                             output_interval_s=1e-3)
        terms = {k: v for k, v in evaluate_task_result(task, fine, models=(model,)).terms_W[model].items()
                 if k != "total_W"}
        rate = {c: m.established_metabolic_rate_W for c, m in r.per_muscle.items()}
        total = r.established_metabolic_rate_W
    else:
        model = "tsianos2012"
        terms = {"activation_W": r.activation_W, "cross_bridge_W": r.cross_bridge_W, "recovery_W": r.recovery_W}
        rate = {c: m.metabolic_rate_W for c, m in r.per_muscle.items()}
        total = r.metabolic_rate_W
    quad = sum(rate[c] for c in QUADRICEPS)
    pul, ke = vo2_from_rates(total, quad, conversion)
    return {"load_W": load, "acceptable": win["acceptable"], "winning_trial": win["trial"],
            "energetics_model": model, "metabolic_rate_W": total, "quadriceps_metabolic_rate_W": quad,
            "tsianos2012_metabolic_rate_W": r.metabolic_rate_W, "terms_W": terms,
            "vo2_pulmonary_rise_L_min": pul, "vo2_knee_extensors_L_min": ke,
            "movement_error_deg2s_per_cycle": r.movement_error_deg2s_per_cycle.tolist(),
            "ergometer_mean_power_W": r.ergometer_mean_power_W,
            "activation_W": r.activation_W, "cross_bridge_W": r.cross_bridge_W, "recovery_W": r.recovery_W,
            "per_muscle": {c: {"metabolic_rate_W": rate[c], "activation_W": m.activation_W,
                               "cross_bridge_W": m.cross_bridge_W, "recovery_W": m.recovery_W}
                           for c, m in r.per_muscle.items()},
            "parameters": win["parameters"],
            "series": {"time_s": r.time_s.tolist(), "knee_angle_deg": r.knee_angle_deg.tolist(),
                       "target_angle_deg": r.target_angle_deg.tolist(),
                       "excitation": {c: m.excitation.tolist() for c, m in r.per_muscle.items()}},
            "trials": trials}


# -- regression guard ------------------------------------------------------------------------------

#: Default tolerances of ``--compare``: relative on rates, absolute on VO2 and movement error.
COMPARE_TOLERANCES = {"metabolic_rate_W": 0.02, "vo2_L_min": 0.01, "movement_error_deg2s": 1.0}


#: What ``compare_results`` reads of each load of a baseline.
_COMPARED_LOAD_KEYS = ("load_W", "metabolic_rate_W", "vo2_pulmonary_rise_L_min", "vo2_knee_extensors_L_min",
                       "movement_error_deg2s_per_cycle")
#: Settings that, when they differ from the baseline's, make a difference expected; reported, not failed.
_COMPARED_SETTINGS = ("loads_W", "trials", "optimizer", "cost", "energy_weight", "quadriceps_only", "population_size",
                      "max_generations", "seed", "num_cycles", "start", "sigma0", "ga_options",
                      "established_energetics")


def check_baseline(baseline, source: str = "baseline") -> None:
    """Raise DataFileError naming the file and the key unless ``baseline`` is a predict results
    document (its schema, vo2sim/schemas/predict_results.schema.json; the time series may be
    left out), so that a bad baseline is refused before a run, not after it."""
    jsonfile.validate(baseline, "predict_results", f"--compare {source}")


def compare_results(current: dict, baseline: dict, tolerances: Optional[dict] = None) -> Tuple[bool, List[str]]:
    """Per-load differences against a baseline results.json; (all within tolerance, lines).

    Fails when a load of either is missing from the other, when the energetics models differ, or
    when a compared number is beyond its tolerance; settings that differ are listed (a note, since
    a user may compare on purpose across settings)."""
    check_baseline(baseline)
    tol = {**COMPARE_TOLERANCES, **(tolerances or {})}
    base = {round(l["load_W"], 6): l for l in baseline["loads"]}
    lines, ok = [], True
    # As they read back from JSON (an in-memory run's settings hold tuples where files hold lists).
    cur_s, base_s = (json.loads(json.dumps(d.get("settings", {}))) for d in (current, baseline))
    differ = [k for k in _COMPARED_SETTINGS if k in base_s and cur_s.get(k) != base_s[k]]
    if differ:
        lines.append("note: settings differ from the baseline's: " +
                     ", ".join(f"{k} {cur_s.get(k)!r} vs {base_s[k]!r}" for k in differ))
    missing = sorted(set(base) - {round(l["load_W"], 6) for l in current["loads"]})
    for P in missing:
        lines.append(f"{P:g} W: in the baseline, not in this run: NOT COMPARED")
        ok = False
    for l in current["loads"]:
        b = base.get(round(l["load_W"], 6))
        if b is None:
            lines.append(f"{l['load_W']:g} W: not in the baseline")
            ok = False
            continue
        m, mb = l.get("energetics_model", "tsianos2012"), b.get("energetics_model", "tsianos2012")
        if m != mb:  # the numbers would not be comparable
            lines.append(f"{l['load_W']:g} W energetics_model: {m} vs baseline {mb}: DIFFERENT MODEL")
            ok = False
            continue
        checks = [
            ("metabolic_rate_W", l["metabolic_rate_W"], b["metabolic_rate_W"],
             tol["metabolic_rate_W"] * abs(b["metabolic_rate_W"])),
            ("vo2_pulmonary_rise_L_min", l["vo2_pulmonary_rise_L_min"], b["vo2_pulmonary_rise_L_min"], tol["vo2_L_min"]),
            ("vo2_knee_extensors_L_min", l["vo2_knee_extensors_L_min"], b["vo2_knee_extensors_L_min"], tol["vo2_L_min"]),
            ("movement_error_deg2s (last cycle)", l["movement_error_deg2s_per_cycle"][-1],
             b["movement_error_deg2s_per_cycle"][-1], tol["movement_error_deg2s"]),
        ]
        for name, v, ref, t in checks:
            within = abs(v - ref) <= t
            ok &= within
            lines.append(f"{l['load_W']:g} W {name}: {v:.6g} vs baseline {ref:.6g} (difference {v - ref:+.3g}, "
                         f"tolerance {t:.3g}) {'ok' if within else 'BEYOND TOLERANCE'}")
    return ok, lines
