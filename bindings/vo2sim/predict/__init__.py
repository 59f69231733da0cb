"""Predict VO2 as the study did (Tsianos & MacFadden 2016; docs/predict.md): per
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

The package, by job: ``settings`` (PredictSettings, the presets), ``objective`` (one trial's cost,
free parameters and optimizer run), ``continuation`` (the order of the loads and their starts),
``converged`` (the converged strategy's restarts), ``documents`` (what is written), ``pipeline``
(the run), ``baseline`` (the regression guard). The study's own definitions (loads, the
acceptance limit, the VO2 conversion, the measured data) are in vo2sim.study.
"""
from .baseline import COMPARE_TOLERANCES, check_baseline, compare_results
from .continuation import CONTINUATION_RULE, choose_start, continuation_order, continuation_rule_fields, \
    interpolate_parameters
from .documents import RESULTS_FORMAT
from .objective import run_trial
from .pipeline import Eta, predict
from .settings import DEFAULT_PRESET, MAX_SEED, MAX_TRIALS, PRESETS, STARTS, STRATEGIES, PredictSettings, trial_seed

__all__ = ["PredictSettings", "PRESETS", "DEFAULT_PRESET", "STARTS", "STRATEGIES", "MAX_SEED", "MAX_TRIALS",
           "trial_seed", "predict",
           "run_trial", "choose_start", "continuation_order", "interpolate_parameters", "continuation_rule_fields",
           "CONTINUATION_RULE", "compare_results", "check_baseline", "COMPARE_TOLERANCES", "Eta",
           "RESULTS_FORMAT"]
