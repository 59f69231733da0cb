"""vo2sim predict's settings (PredictSettings), checked before anything is written, and its
presets (docs/predict.md)."""
from __future__ import annotations

import dataclasses
import math
from typing import Dict, Optional, Tuple

from .. import _core
from ..checks import is_number, require_integer, require_number
from ..optimize import GAOptions, OptimizerError
from ..optimize.cmaes import default_population as cmaes_default_population
from ..optimize.common import MAX_RUN_EVALUATIONS, check_max_generations, check_population_size
from ..optimize.ga import default_population as ga_default_population
from ..study import ERROR_LIMIT_DEG2S, RESTING_OFFSETS, STUDY_LOADS_W
from ..task import DEFAULT_SETTINGS, make_settings, study_parameter_count

__all__ = ["PredictSettings", "PRESETS", "STARTS", "STRATEGIES", "trial_seed", "restart_population"]

STARTS = ("random", "typical", "continuation")
STRATEGIES = ("trials", "converged")
#: A run's size: trials per load and loads (trial_seed keeps every trial's seed distinct within them).
MAX_TRIALS = 1000
MAX_LOADS = 100
#: The largest run seed whose trial seeds (trial_seed) stay below 2**32 - 1, the limit of pycma's
#: seeding (numpy's legacy generator): 42948.
MAX_SEED = (2 ** 32 - 2 - (MAX_LOADS * MAX_TRIALS - 1)) // (MAX_LOADS * MAX_TRIALS)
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
    #: The converged strategy's refinement in all 39 parameters after the restarts (False: none).
    refine: bool = True
    #: The converged strategy's first restart at a load starts from the final step size (times
    #: warm_sigma_factor) and covariance of the best restart at the nearest finished load,
    #: instead of sigma0 and the identity (False: every restart starts cold).
    warm_start: bool = False
    warm_sigma_factor: float = 2.0
    #: CVODE's relative and absolute tolerance of the search's simulations; None: the engine's
    #: default (DEFAULT_SETTINGS, 3e-5), chosen to rank a population as a 1e-9 reference ranks it.
    #: The lowest rate among tens of thousands of candidates is also the one whose integration
    #: error lowered it most: measured on the 67 restart winners of the converged runs of
    #: docs/predict.md, their rates at 3e-5 were 0.26 % below their 1e-8 rates on average and up
    #: to 1.42 %, their movement errors off by up to 10 %; at 3e-6, within 0.08 % and 1.0 %, for
    #: 1.46 times the time per simulation (docs/predict.md, "Search tolerance").
    search_tolerance: Optional[float] = None
    #: The search counts a set acceptable when its movement error is at most (1 - margin) times
    #: the study's 5 deg^2 s (search_error_limit_deg2s); the prediction, re-simulated at 1e-8, is
    #: judged by the study's limit itself. The constrained optimum lies on the limit, and the
    #: winner's error at the search's tolerance is the lowest among its neighbours' errors:
    #: measured, the converged preset's winner at 0 W searched at 3e-6 without a margin had
    #: 5.12 deg^2 s at 1e-8 (+2.4 %), two others 5.00 and 5.01 (docs/predict.md, "Search tolerance").
    acceptance_margin: float = 0.0
    #: The knee-extensor resting offset of the VO2 conversion (vo2sim.study.RESTING_OFFSETS):
    #: ``study`` (default), the study's 0.07 L/min; ``thigh``, the thigh's measured baseline,
    #: which the thigh VO2 data it is compared with contain; ``quadriceps``, resting muscle x mass.
    resting_offset: str = "study"

    @property
    def search_error_limit_deg2s(self) -> float:
        """The movement error (deg^2 s per cycle) the search accepts: ERROR_LIMIT_DEG2S x (1 - acceptance_margin)."""
        return ERROR_LIMIT_DEG2S * (1.0 - self.acceptance_margin)

    def search_settings(self, load_W: float) -> "_core.KneeTaskSettings":
        """The engine's settings of the search's simulations at one load: the task's defaults
        with this run's cycles and, when set, search_tolerance as CVODE's tolerances; checked."""
        values = {"load_W": load_W, "num_cycles": self.num_cycles}
        if self.search_tolerance is not None:
            values.update(relative_tolerance=self.search_tolerance, absolute_tolerance=self.search_tolerance)
        return make_settings(**values)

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
        for name in ("refine", "warm_start"):
            if not isinstance(getattr(self, name), bool):
                bad(name, getattr(self, name), "must be True or False")
        require_number("predict", "warm_sigma_factor", self.warm_sigma_factor, 0, 100, lo_open=True,
                       why="the factor on the nearest finished load's final step size")
        require_number("predict", "acceptance_margin", self.acceptance_margin, 0, 0.5,
                       why="the fraction of the 5 deg^2 s limit the search keeps inside it")
        if self.search_tolerance is not None:
            # The knee task's own check of its tolerances (KneeExtensionTask::validateSettings),
            # made now: the task would make it only once the run has begun writing.
            try:
                make_settings(relative_tolerance=self.search_tolerance, absolute_tolerance=self.search_tolerance)
            except _core.InvalidParameterError as e:
                bad("search_tolerance", self.search_tolerance,
                    f"CVODE's relative and absolute tolerance of the search (None: the engine's default): {e}")
        population = self.population_size
        if population is None:  # the optimizer's default for the study's 39 (or 12) parameters
            default = ga_default_population if self.optimizer == "ga" else cmaes_default_population
            population = default(study_parameter_count(self.quadriceps_only))
        check_population_size("predict", population, self.max_generations)
        per_load = self.trials * population
        if self.strategy == "converged" and self.optimizer == "cmaes":
            # The restarts' growing populations, and the refinement's (CMA-ES's default in 39).
            per_load = sum(restart_population(self, r) for r in range(self.trials))
            per_load += cmaes_default_population(study_parameter_count())
            check_population_size("predict", restart_population(self, self.trials - 1), self.max_generations)
        total = len(self.loads_W) * per_load * self.max_generations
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
        if self.resting_offset not in RESTING_OFFSETS:
            bad("resting_offset", self.resting_offset, f"must be one of {', '.join(RESTING_OFFSETS)}")
        # The knee task checks this too, but only once the run has begun writing its checkpoints.
        require_integer("predict", "num_cycles", self.num_cycles, 1, 1000)


def restart_population(s: PredictSettings, restart: int) -> int:
    """The population of restart `restart` (from 0) of the converged strategy: population_size
    (None: CMA-ES's default in the quadriceps' 12 parameters, 11) times
    restart_population_growth per restart before it."""
    pop0 = s.population_size or cmaes_default_population(12)
    if restart * math.log(s.restart_population_growth) > 40:  # far beyond any population allowed
        return 2 ** 62
    return int(round(pop0 * s.restart_population_growth ** restart))


def trial_seed(seed: int, load_index: int, trial: int) -> int:
    """The seed of trial `trial` at the load_index-th load: distinct for every trial and load of
    a run (MAX_TRIALS per load, MAX_LOADS loads), and of runs whose seeds differ."""
    return seed * (MAX_LOADS * MAX_TRIALS) + load_index * MAX_TRIALS + trial


#: ``quick``: the named smoke run, about 2 minutes on 2 cores; one CMA-ES trial per load (a
#: local search suits a good start) from the continuation start, for 45 generations of 14
#: (CMA-ES's default population in 39 dimensions): measured, 4 of the 5 loads reach acceptable
#: kinematics (docs/predict.md). ``paper``: the study's protocol, 10 random-start trials per load
#: with the MATLAB-style GA at its defaults (population 200), 100 generations (about 10 h on 2 cores).
PRESETS: Dict[str, PredictSettings] = {
    "quick": PredictSettings(trials=1, optimizer="cmaes", population_size=14, max_generations=45,
                             start="continuation", sigma0=0.05),
    "converged": PredictSettings(trials=4, optimizer="cmaes", strategy="converged", start="continuation",
                                 sigma0=0.1, max_generations=600, stall_generations=50, stall_tolerance=0.005,
                                 restart_agreement=0.005, refine_sigma0=0.02, search_tolerance=3e-6,
                                 acceptance_margin=0.03),
    # The reference for "converged" (docs/predict.md), run once with its own seeds: five restarts
    # with a wider first step, populations growing 1.5x (11 to 56), each to a tight stall, none
    # stopped early by agreement, then the refinement in all muscles to the same tight stall. Its
    # best rates are the best known.
    "reference": PredictSettings(trials=5, optimizer="cmaes", strategy="converged", start="continuation",
                                 sigma0=0.2, max_generations=3000, stall_generations=100, stall_tolerance=0.001,
                                 restart_agreement=0.0, restart_population_growth=1.5, refine_sigma0=0.02),
    "paper": PredictSettings(trials=10, optimizer="ga", max_generations=100),
}
#: What ``vo2sim predict`` runs without --preset: the answer to trust (every load acceptable at
#: 1e-8, docs/predict.md), not the smoke run.
DEFAULT_PRESET = "converged"


