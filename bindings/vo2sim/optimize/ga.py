"""A genetic algorithm with the semantics of MATLAB's ``ga`` (Global Optimization Toolbox,
R2012b, the study's optimizer), implemented from its documentation.

One generation, for a population of N:

1. **Fitness scaling** (``fitscalingrank``): the individual of rank r (1 = best) gets the raw
   score 1/sqrt(r); scores are scaled so that they sum to the number of parents needed.
2. **Elite** (``EliteCount``, default ceil(0.05 N)): the best individuals pass unchanged.
3. **Selection** (``selectionstochunif``): a line with one segment per individual, of length its
   scaled score; parents are picked at equal steps along it from a random start.
4. **Crossover** (``CrossoverFraction`` 0.8 of the non-elite children): ``scattered`` (each gene
   from either parent by a random binary mask; MATLAB's default) or ``intermediate``
   (child = p1 + U(0,1) x ratio x (p2 - p1) per gene, ratio 1).
5. **Mutation** (the rest): ``adaptfeasible`` (MATLAB's default for bounded problems: a step
   along a random direction, scaled by the bounds' width and an adaptive step size that doubles
   after a generation that improved the best cost and halves after one that did not, shortened
   until the child is within bounds) or ``gaussian`` (N(0, sigma_k) per gene with
   sigma_k = scale (1 - shrink k / max_generations) x width, clipped to the bounds: linear in k,
   as MATLAB's documentation of ``mutationgaussian`` states, "decreases linearly so that its final
   value equals 1 - Shrink times its initial value"; the width is that of the bounds, which for a
   bounded problem is MATLAB's initial population range).

Stopping: ``max_generations`` (MATLAB: 100 x number of variables), ``stall_generations``
(50): the relative change of the best cost over the last stall_generations generations below
``function_tolerance`` (1e-6), ``fitness_limit``, ``time_limit_s``.

Every random number comes from one seeded numpy Generator, and the whole state (population,
costs, step size, stall history, the generator's state) is checkpointed after every
generation, so a resumed run continues exactly as an uninterrupted one would.
"""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Callable, Dict, List, Optional

import numpy as np

from ..checks import is_integer, require_number
from .common import (MAX_GENERATIONS, Bounds, Clock, GenerationRecord, Objective, OptimizationResult, OptimizerError,
                     append_record, check_max_generations, check_population_size, evaluate, read_checkpoint)
from ..files import write_json_atomically

CROSSOVERS = ("scattered", "intermediate")
MUTATIONS = ("adaptfeasible", "gaussian")


@dataclasses.dataclass(frozen=True)
class GAOptions:
    """MATLAB ``ga`` options (names in snake_case) and their MATLAB defaults. None means "the
    MATLAB rule": population 200 for more than 5 variables (else 50), elite ceil(0.05 N),
    generations 100 x variables."""
    population_size: Optional[int] = None
    elite_count: Optional[int] = None
    crossover_fraction: float = 0.8
    crossover: str = "scattered"
    intermediate_ratio: float = 1.0
    mutation: str = "adaptfeasible"
    gaussian_scale: float = 1.0
    gaussian_shrink: float = 1.0
    max_generations: Optional[int] = None
    stall_generations: int = 50
    function_tolerance: float = 1e-6
    fitness_limit: float = -math.inf
    time_limit_s: float = math.inf

    def resolved(self, dim: int) -> "GAOptions":
        n = self.population_size if self.population_size is not None else default_population(dim)
        e = self.elite_count if self.elite_count is not None else int(math.ceil(0.05 * n))
        g = self.max_generations if self.max_generations is not None else 100 * dim
        o = dataclasses.replace(self, population_size=n, elite_count=e, max_generations=g)
        o.validate()
        return o

    def validate(self) -> None:
        def bad(name, value, req):
            raise OptimizerError(f"genetic algorithm: invalid {name} = {value!r}: {req}")

        def number(name, lo, hi, lo_open=False, hi_open=False, why="", finite=True):
            require_number("genetic algorithm", name, getattr(self, name), lo, hi, lo_open=lo_open, hi_open=hi_open,
                           why=why, finite=finite, error=OptimizerError)
        check_max_generations("genetic algorithm", self.max_generations)
        check_population_size("genetic algorithm", self.population_size, self.max_generations)
        if not (is_integer(self.elite_count) and 0 <= self.elite_count < self.population_size):
            bad("elite_count", self.elite_count, "must be an integer in [0, population_size)")
        number("crossover_fraction", 0, 1)
        if self.crossover not in CROSSOVERS:
            bad("crossover", self.crossover, f"must be one of {', '.join(CROSSOVERS)}")
        if self.mutation not in MUTATIONS:
            bad("mutation", self.mutation, f"must be one of {', '.join(MUTATIONS)}")
        if not (is_integer(self.stall_generations) and 1 <= self.stall_generations <= MAX_GENERATIONS):
            bad("stall_generations", self.stall_generations, f"must be an integer in [1, {MAX_GENERATIONS}]")
        number("function_tolerance", 0, math.inf)
        number("intermediate_ratio", 0, 1, lo_open=True, why="children stay within bounds")
        number("gaussian_scale", 0, math.inf, lo_open=True, why="a fraction of each range")
        number("gaussian_shrink", 0, 1, why="the step shrinks to 1 - shrink of its start, never below 0")
        number("fitness_limit", -math.inf, math.inf, finite=False)
        number("time_limit_s", 0, math.inf, lo_open=True, finite=False)


def default_population(dim: int) -> int:
    """MATLAB ga's population for `dim` variables: 200 above 5, else 50."""
    return 200 if dim > 5 else 50


def rank_scaling(costs: np.ndarray, total: float) -> np.ndarray:
    """MATLAB fitscalingrank: 1/sqrt(rank), scaled to sum to `total`; ties broken by index."""
    order = np.argsort(costs, kind="stable")
    raw = np.empty(costs.size)
    raw[order] = 1.0 / np.sqrt(np.arange(1, costs.size + 1))
    return raw * (total / raw.sum())


def stochastic_uniform(expectation: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """MATLAB selectionstochunif: n equal steps along the line of expectations."""
    wheel = np.cumsum(expectation)
    step = wheel[-1] / n
    marks = rng.uniform(0, step) + step * np.arange(n)
    return np.minimum(np.searchsorted(wheel, marks, side="right"), expectation.size - 1)


class GeneticAlgorithm:
    """MATLAB-style GA on a batch objective (one call per generation)."""

    def __init__(self, bounds: Bounds, options: GAOptions = GAOptions(), seed: int = 0):
        self.bounds = bounds
        self.options = options.resolved(bounds.dim)
        if not (is_integer(seed) and seed >= 0):
            raise OptimizerError(f"genetic algorithm: invalid seed = {seed!r}: must be an integer >= 0")
        self.seed = int(seed)

    def run(self, objective: Objective, initial_population: Optional[np.ndarray] = None,
            checkpoint: Optional[str] = None, resume: bool = False,
            progress: Optional[Callable[[GenerationRecord], None]] = None) -> OptimizationResult:
        o, b = self.options, self.bounds
        N, d = o.population_size, b.dim
        if resume and checkpoint and _exists(checkpoint):
            st = self._load(checkpoint)
        else:
            rng = np.random.default_rng(self.seed)
            X = b.lower + rng.uniform(size=(N, d)) * b.width
            if initial_population is not None:
                P = np.asarray(initial_population, dtype=float).reshape(-1, d)
                X[:min(N, len(P))] = b.clip(P[:N])
            clock = Clock()
            costs, extras = evaluate(objective, X)
            st = _State(rng=rng, X=X, costs=costs, extras=extras, generation=0, evaluations=N, step=1.0,
                        best=[float(costs.min())], history=[], clock=clock, stop="")
            append_record(st.history, self._record(st))
            self._checkpoint(st, checkpoint)
            if progress:
                progress(st.history[-1])
        while not st.stop:
            st.stop = self._stop_reason(st)
            if st.stop:
                break
            self._generation(st, objective)
            append_record(st.history, self._record(st))
            self._checkpoint(st, checkpoint)
            if progress:
                progress(st.history[-1])
        i = int(np.argmin(st.costs))
        return OptimizationResult(st.X[i].copy(), float(st.costs[i]), {k: float(v[i]) for k, v in st.extras.items()},
                                  st.generation, st.evaluations, st.clock.elapsed(), st.stop, st.history)

    # -- one generation ---------------------------------------------------------------------------
    def _generation(self, st: "_State", objective: Objective) -> None:
        o, b, rng = self.options, self.bounds, st.rng
        N, d = o.population_size, b.dim
        n_elite = o.elite_count
        n_cross = int(round(o.crossover_fraction * (N - n_elite)))
        n_mut = N - n_elite - n_cross
        order = np.argsort(st.costs, kind="stable")
        elite = st.X[order[:n_elite]]
        n_parents = 2 * n_cross + n_mut
        expectation = rank_scaling(st.costs, n_parents)
        parents = rng.permutation(stochastic_uniform(expectation, n_parents, rng))
        kids = []
        for k in range(n_cross):
            p1, p2 = st.X[parents[2 * k]], st.X[parents[2 * k + 1]]
            if o.crossover == "scattered":
                mask = rng.uniform(size=d) < 0.5
                kids.append(np.where(mask, p1, p2))
            else:
                kids.append(p1 + rng.uniform(size=d) * o.intermediate_ratio * (p2 - p1))
        for k in range(n_mut):
            kids.append(self._mutate(st.X[parents[2 * n_cross + k]], st, rng))
        X = np.vstack([elite] + ([np.array(kids)] if kids else []))
        X = b.clip(X)
        costs, extras = evaluate(objective, X[n_elite:]) if N > n_elite else (np.empty(0), {})
        # The elite keep their costs: they are not re-evaluated (deterministic objective).
        costs = np.concatenate([st.costs[order[:n_elite]], costs])
        extras = {k: np.concatenate([v[order[:n_elite]], extras[k]]) for k, v in st.extras.items()}
        improved = costs.min() < st.costs.min()
        st.step = min(1.0, 2.0 * st.step) if improved else max(1e-6, 0.5 * st.step)
        st.X, st.costs, st.extras = X, costs, extras
        st.generation += 1
        st.evaluations += N - n_elite
        st.best.append(float(costs.min()))

    def _mutate(self, parent: np.ndarray, st: "_State", rng: np.random.Generator) -> np.ndarray:
        o, b = self.options, self.bounds
        if o.mutation == "gaussian":
            sigma = o.gaussian_scale * (1.0 - o.gaussian_shrink * st.generation / o.max_generations) * b.width
            return b.clip(parent + sigma * rng.standard_normal(parent.size))
        direction = rng.standard_normal(parent.size)
        direction /= max(np.linalg.norm(direction), 1e-300)
        length = st.step * rng.uniform()
        for _ in range(20):  # shorten until feasible
            child = parent + length * direction * b.width
            if np.all(child >= b.lower) and np.all(child <= b.upper):
                return child
            length *= 0.5
        return b.clip(parent + length * direction * b.width)

    def _stop_reason(self, st: "_State") -> str:
        o = self.options
        if st.generation >= o.max_generations:
            return f"max_generations ({o.max_generations})"
        if st.best[-1] <= o.fitness_limit:
            return f"fitness_limit ({o.fitness_limit})"
        if st.clock.elapsed() >= o.time_limit_s:
            return f"time_limit_s ({o.time_limit_s})"
        L = o.stall_generations
        if len(st.best) > L:
            old, new = st.best[-1 - L], st.best[-1]
            if np.isfinite(old) and np.isfinite(new) and abs(old - new) <= o.function_tolerance * max(1.0, abs(new)):
                return f"stall_generations ({L}): relative change of the best cost below {o.function_tolerance}"
        return ""

    # -- records and checkpoints --------------------------------------------------------------------
    def _record(self, st: "_State") -> GenerationRecord:
        return GenerationRecord(st.generation, st.X.copy(), st.costs.copy(), {k: v.copy() for k, v in st.extras.items()},
                                float(np.min(st.costs)), st.evaluations, st.clock.elapsed())

    def _checkpoint(self, st: "_State", path: Optional[str]) -> None:
        if not path:
            return
        write_json_atomically(path, {
            "kind": "vo2sim.ga", "seed": self.seed, "options": _options_json(self.options),
            "bounds": [self.bounds.lower.tolist(), self.bounds.upper.tolist()],
            "rng": st.rng.bit_generator.state, "step": st.step, "best": [_f(v) for v in st.best],
            "generation": st.generation, "evaluations": st.evaluations, "wall_time_s": st.clock.elapsed(),
            "history": [h.to_json() for h in st.history]})

    def _load(self, path: str) -> "_State":
        doc = read_checkpoint(path, "vo2sim.ga")
        if doc["seed"] != self.seed or doc["options"] != _options_json(self.options):
            raise OptimizerError(f"checkpoint {path}: written with other settings or seed; delete it or use them")
        rng = np.random.default_rng()
        rng.bit_generator.state = doc["rng"]
        history = [GenerationRecord.from_json(h) for h in doc["history"]]
        last = history[-1]
        shape = (self.options.population_size, self.bounds.dim)
        if (last.population.shape != shape or last.costs.shape != shape[:1]
                or len(doc["best"]) != doc["generation"] + 1 or any(v.shape != shape[:1] for v in last.extras.values())):
            raise OptimizerError(f"checkpoint {path}: inconsistent: its last generation holds a population of "
                                 f"{last.population.shape} with {last.costs.size} costs, {len(doc['best'])} best costs "
                                 f"for {doc['generation']} generations; a {shape} population was expected")
        return _State(rng=rng, X=last.population, costs=last.costs, extras=last.extras, generation=doc["generation"],
                      evaluations=doc["evaluations"], step=doc["step"],
                      best=[np.inf if v is None else v for v in doc["best"]], history=history,
                      clock=Clock(doc["wall_time_s"]), stop="")


@dataclasses.dataclass
class _State:
    rng: np.random.Generator
    X: np.ndarray
    costs: np.ndarray
    extras: Dict[str, np.ndarray]
    generation: int
    evaluations: int
    step: float
    best: List[float]
    history: List[GenerationRecord]
    clock: Clock
    stop: str


def _f(v: float):
    return float(v) if np.isfinite(v) else None


def _options_json(o) -> dict:
    """Options as strict JSON (infinite limits as strings)."""
    return {k: (repr(v) if isinstance(v, float) and not math.isfinite(v) else v) for k, v in dataclasses.asdict(o).items()}


def _exists(path: str) -> bool:
    return os.path.exists(path)
