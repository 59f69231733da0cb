"""The study's task: the leg driven by its 13 energetic muscles on the knee-extension ergometer.

Each muscle's excitation is the study's periodic rectangular pulse (amplitude 0..1, onset
phase in (-T/2, T/2] s, duration in [0, T] s, period T = 1 s): a parameter set is 3 values
per muscle in the model's muscle order (39), or 12 with only the quadriceps VL, VI, VM, RF
free. A simulation starts from rest at 90 deg and runs ``num_cycles`` periods; energy is
averaged over the last (``averaging_cycle``) one.

Example::

    import vo2sim
    task = vo2sim.KneeTask()
    p = task.parameters_from_pulses({"VL": (0.6, -0.1, 0.45), "VI": (0.6, -0.1, 0.45)})
    r = task.simulate(p, load_W=23.5)
    r.metabolic_rate_W, r.movement_error_deg2s_per_cycle, r.per_muscle["VL"].cross_bridge_W
    b = task.simulate_batch(np.tile(p, (100, 1)), load_W=23.5)   # all cores, GIL released
    b.metabolic_rate_W
"""
from __future__ import annotations

import dataclasses
import os
from typing import Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from .checks import is_integer
from .study import ERROR_LIMIT_DEG2S

__all__ = ["KneeTask", "TaskResult", "MuscleTaskResult", "BatchResult", "QUADRICEPS", "DEFAULT_SETTINGS"]

#: The four quadriceps, free in the study's 12-parameter check on the global optimum.
QUADRICEPS = ("VL", "VI", "VM", "RF")

PulseSpec = Union[Tuple[float, float, float], Mapping[str, float]]
ExcitationSpec = Union["_core.Excitation", Callable[[float], float]]


@dataclasses.dataclass(frozen=True)
class MuscleTaskResult:
    """One muscle: means over the averaging cycle and time series."""
    metabolic_rate_W: float
    activation_W: float
    cross_bridge_W: float
    recovery_W: float
    basal_W: float
    musculotendon_work_J: float         #: work done on the leg over the averaging cycle
    active_work_J: float                #: work of the active contractile element
    established_metabolic_rate_W: float  #: the task's established energetics model (NaN if none)
    excitation: np.ndarray              #: time series, 0..1
    tendon_force_N: np.ndarray
    fascicle_length_norm: np.ndarray    #: L / L0
    activation: np.ndarray              #: active state sum_i Fpcsa_i R_i Af_i, 0..1
    fascicle_velocity_L0_per_s: np.ndarray  #: negative shortening
    fiber_force_N: np.ndarray           #: F_CE
    active_force_N: np.ndarray          #: the active element's part of F_CE
    force_length_multiplier: np.ndarray #: PCSA-weighted FL(L)


@dataclasses.dataclass(frozen=True)
class TaskResult:
    """One simulation of the task. Angles follow the study (deg, 180 = straight)."""
    time_s: np.ndarray
    knee_angle_deg: np.ndarray
    knee_speed_deg_s: np.ndarray
    target_angle_deg: np.ndarray
    movement_error_deg2s_per_cycle: np.ndarray   #: integral of (theta - theta_d)^2 per cycle
    total_movement_error_deg2s: float            #: over the whole bout (the study's cost term)
    averaging_cycle: int
    metabolic_rate_W: float                      #: mean over the averaging cycle, all muscles
    established_metabolic_rate_W: float          #: the same, the task's established model (NaN if none)
    activation_W: float
    cross_bridge_W: float
    recovery_W: float
    basal_W: float
    cycle_metabolic_rate_W: np.ndarray           #: mean metabolic rate of every cycle
    musculotendon_work_J: float                  #: all muscles, averaging cycle
    ergometer_load_W: float                      #: P of the ergometer law
    ergometer_mean_power_W: float                #: absorbed on the simulated motion, averaging cycle
    cycle_musculotendon_work_J: np.ndarray
    cycle_mechanical_energy_change_J: np.ndarray
    cycle_ergometer_work_J: np.ndarray
    per_muscle: Dict[str, MuscleTaskResult]
    integrator_statistics: Dict[str, int]

    @property
    def acceptable(self) -> bool:
        """The study's criterion on the averaging cycle: movement error <= 5 deg^2 s."""
        return bool(self.movement_error_deg2s_per_cycle[self.averaging_cycle] <= ERROR_LIMIT_DEG2S)

    def summary(self, include_series: bool = True) -> dict:
        """JSON-ready summary (the keys of ``vo2sim simulate --json``, docs/cli.md)."""
        d = {
            "movement_error_deg2s_per_cycle": self.movement_error_deg2s_per_cycle,
            "total_movement_error_deg2s": self.total_movement_error_deg2s,
            "averaging_cycle": self.averaging_cycle,
            "acceptable_kinematics": self.acceptable,
            "metabolic_rate_W": self.metabolic_rate_W,
            "activation_W": self.activation_W,
            "cross_bridge_W": self.cross_bridge_W,
            "recovery_W": self.recovery_W,
            "basal_W": self.basal_W,
            "cycle_metabolic_rate_W": self.cycle_metabolic_rate_W,
            "musculotendon_work_J": self.musculotendon_work_J,
            "ergometer_load_W": self.ergometer_load_W,
            "ergometer_mean_power_W": self.ergometer_mean_power_W,
            "energy_balance_J": {
                "musculotendon_work": self.cycle_musculotendon_work_J,
                "mechanical_energy_change": self.cycle_mechanical_energy_change_J,
                "ergometer_work": self.cycle_ergometer_work_J,
            },
            "integrator_statistics": self.integrator_statistics,
        }
        per = {}
        for code, m in self.per_muscle.items():
            e = {"metabolic_rate_W": m.metabolic_rate_W, "activation_W": m.activation_W,
                 "cross_bridge_W": m.cross_bridge_W, "recovery_W": m.recovery_W,
                 "musculotendon_work_J": m.musculotendon_work_J, "active_work_J": m.active_work_J}
            if include_series:
                e.update(excitation=m.excitation, tendon_force_N=m.tendon_force_N,
                         fascicle_length_norm=m.fascicle_length_norm)
            per[code] = e
        d["per_muscle"] = per
        if include_series:
            d.update(time_s=self.time_s, knee_angle_deg=self.knee_angle_deg,
                     knee_speed_deg_s=self.knee_speed_deg_s, target_angle_deg=self.target_angle_deg)
        return d


@dataclasses.dataclass(frozen=True)
class BatchResult:
    """Summaries of many simulations; row i belongs to parameter set i. Failed sets have
    ``status`` 1, NaN values and their error message in ``errors``."""
    movement_error_deg2s_per_cycle: np.ndarray   #: sets x cycles
    total_movement_error_deg2s: np.ndarray
    metabolic_rate_W: np.ndarray
    ergometer_mean_power_W: np.ndarray
    activation_W: np.ndarray
    cross_bridge_W: np.ndarray
    recovery_W: np.ndarray
    basal_W: np.ndarray                          #: 0 unless the task includes basal metabolism
    musculotendon_work_J: np.ndarray             #: all muscles' work on the leg, averaging cycle
    muscle_metabolic_rate_W: np.ndarray          #: sets x muscles
    muscle_activation_W: np.ndarray              #: sets x muscles, per term as MuscleTaskResult
    muscle_cross_bridge_W: np.ndarray            #: sets x muscles
    muscle_recovery_W: np.ndarray                #: sets x muscles
    established_metabolic_rate_W: np.ndarray     #: the task's established model (NaN if none)
    muscle_established_metabolic_rate_W: np.ndarray  #: sets x muscles
    status: np.ndarray
    errors: List[str]
    muscle_codes: Tuple[str, ...]

    @property
    def ok(self) -> np.ndarray:
        return self.status == 0


#: The settings and their defaults (from the C++ core): load_W, num_cycles, averaging_cycle (-1 =
#: the last), integrator (cvode | cpodes | rkmerson), relative_tolerance and absolute_tolerance
#: (CVODE), accuracy (Simbody's integrators), max_step_s, max_steps_per_segment,
#: fascicle_velocity_tolerance_factor (CVODE's relative tolerance on fascicle velocities),
#: restart_step_s (CVODE's first step after a stop), right_hand_side (compiled | simbody),
#: effective_excitation (exact | integrated) and locate_rise_fall_switches (docs/knee_task.md).
DEFAULT_SETTINGS = dict(_core.knee_task_default_settings())


def _settings(load_W, num_cycles, averaging_cycle, integrator, relative_tolerance, absolute_tolerance,
              accuracy, max_step_s, max_steps_per_segment, fascicle_velocity_tolerance_factor, restart_step_s,
              right_hand_side, effective_excitation, locate_rise_fall_switches) -> dict:
    for name, v in (("num_cycles", num_cycles), ("averaging_cycle", averaging_cycle),
                    ("max_steps_per_segment", max_steps_per_segment)):
        if not is_integer(v):  # True would pass for 1 and 2.7 be truncated
            raise _core.InvalidParameterError(f"knee task settings: invalid {name} = {v!r}: must be an integer")
    return dict(load_W=float(load_W), num_cycles=int(num_cycles), averaging_cycle=int(averaging_cycle),
                integrator=str(integrator), relative_tolerance=float(relative_tolerance),
                absolute_tolerance=float(absolute_tolerance), accuracy=float(accuracy),
                max_step_s=float(max_step_s), max_steps_per_segment=int(max_steps_per_segment),
                fascicle_velocity_tolerance_factor=float(fascicle_velocity_tolerance_factor),
                restart_step_s=float(restart_step_s), right_hand_side=str(right_hand_side),
                effective_excitation=str(effective_excitation),
                locate_rise_fall_switches=bool(locate_rise_fall_switches))


_DEFAULTS = DEFAULT_SETTINGS


def _real_array(parameters, where: str) -> np.ndarray:
    """Parameters as a float array, refusing what the conversion would silently change: the
    imaginary part of a complex array, the masked entries of a masked array."""
    if np.iscomplexobj(parameters):
        raise _core.InvalidParameterError(
            f"{where}: invalid parameters = complex array: must be real (the imaginary part would be dropped)")
    if np.ma.isMaskedArray(parameters) and np.ma.is_masked(parameters):
        raise _core.InvalidParameterError(f"{where}: invalid parameters = masked array: fill or drop the masked entries")
    return np.asarray(parameters, dtype=float)


class KneeTask:
    """The knee-extension task on a knee model (default: the built-in Tsianos 2016 model).

    Muscle options are those of :class:`vo2sim.Muscle` (recruitment, energetics set, ...).
    ``established_energetics`` ("umberger2010", "bhargava2004", "uchida2016") also integrates
    that model from the same muscle states (``established_metabolic_rate_W`` in the results;
    docs/energetics_models.md); the muscles' dynamics and Tsianos energetics are unchanged.
    Thread-safe: one KneeTask serves any number of threads."""

    def __init__(self, model: Union[None, str, os.PathLike, "_core.KneeModel"] = None, *,
                 energetics: Union[None, str, "_core.Tsianos2012Energetics"] = None,
                 recruitment: str = "lumped", units_per_fiber_type: int = 100,
                 activation_scaling: str = "af_at_optimal_length", lengthening: str = "from_coefficients",
                 recovery: str = "instantaneous", velocity_normalization: str = "from_coefficients",
                 include_basal: bool = False, established_energetics: Optional[str] = None):
        from .leg import _load_model
        from .muscle import _load_energetics
        self.model = _load_model(model)
        self._core = _core.KneeExtensionTask(
            self.model, _load_energetics(energetics), recruitment, units_per_fiber_type, activation_scaling,
            lengthening, recovery, velocity_normalization, include_basal, established_energetics or "")
        self.established_energetics: Optional[str] = established_energetics or None
        self.muscle_codes: Tuple[str, ...] = tuple(self._core.muscle_codes)
        self.period_s: float = self._core.period_s

    @property
    def num_parameters(self) -> int:
        return 3 * len(self.muscle_codes)

    def parameters_from_pulses(self, pulses: Mapping[str, PulseSpec], quadriceps_only: bool = False) -> np.ndarray:
        """A parameter vector from {code: (amplitude, phase_s, duration_s)} (or dicts with those
        keys); unnamed muscles are unexcited. With ``quadriceps_only`` the 12-value form."""
        codes = QUADRICEPS if quadriceps_only else self.muscle_codes
        p = np.zeros(3 * len(codes))
        for code, spec in pulses.items():
            if code not in codes:
                raise _core.InvalidParameterError(
                    f"knee task: invalid muscle = {code!r}: expected one of {' '.join(codes)}")
            if isinstance(spec, Mapping):
                missing = {"amplitude", "phase_s", "duration_s"} - set(spec)
                if missing:
                    raise _core.InvalidParameterError(
                        f"knee task: invalid pulse of {code} = {dict(spec)}: missing {', '.join(sorted(missing))}")
                spec = (spec["amplitude"], spec["phase_s"], spec["duration_s"])
            if len(spec) != 3:
                raise _core.InvalidParameterError(
                    f"knee task: invalid pulse of {code} = {spec!r}: expected (amplitude, phase_s, duration_s)")
            i = codes.index(code)
            p[3 * i:3 * i + 3] = [float(x) for x in spec]
        return p

    def load_parameters(self, path: Union[str, os.PathLike]) -> np.ndarray:
        """A parameter set from a JSON file ({"parameters": [...]} or {"pulses": {...}},
        docs/cli.md); errors name the file, key and line."""
        return self._core.load_parameter_set(os.fspath(path))

    def typical_parameters(self) -> np.ndarray:
        """The built-in typical set of the benchmark (models/excitations/typical_knee_extension.json)."""
        return self._core.typical_parameter_set()

    def simulate(self, parameters: Union[None, Sequence[float], np.ndarray] = None, *,
                 excitations: Optional[Mapping[str, ExcitationSpec]] = None,
                 output_interval_s: float = 0.01, **settings) -> TaskResult:
        """Simulate one parameter set (39 or 12 values), or general excitations given as
        {code: Excitation or callable u(t)} (unnamed muscles unexcited; callables are the slow
        path). Settings: see DEFAULT_SETTINGS."""
        s = _settings(**{**_DEFAULTS, **self._check(settings)})
        if (parameters is None) == (excitations is None):
            raise _core.InvalidParameterError(
                "knee task: invalid input = parameters and excitations: give exactly one of them")
        if excitations is not None:
            ex = []
            for code in excitations:
                if code not in self.muscle_codes:
                    raise _core.InvalidParameterError(
                        f"knee task: invalid muscle = {code!r}: expected one of {' '.join(self.muscle_codes)}")
            for code in self.muscle_codes:
                e = excitations.get(code, _core.Excitation.constant(0.0))
                if not isinstance(e, _core.Excitation):
                    if not callable(e):
                        raise _core.InvalidParameterError(
                            f"knee task: invalid excitation of {code} = {e!r}: expected an Excitation or a callable")
                    e = _core.Excitation.function(e)
                ex.append(e)
            d = self._core.simulate(ex, output_interval_s=output_interval_s, **s)
        else:
            d = self._core.simulate(_real_array(parameters, "knee task"), output_interval_s=output_interval_s, **s)
        per = {code: MuscleTaskResult(**m) for code, m in d.pop("per_muscle").items()}
        return TaskResult(per_muscle=per, **d)

    def simulate_batch(self, parameters: np.ndarray, *, threads: Optional[int] = None, **settings) -> BatchResult:
        """Summaries of an (N x 39) or (N x 12) array of parameter sets on ``threads`` threads
        (default: all cores). Bitwise the same results whatever the thread count."""
        s = _settings(**{**_DEFAULTS, **self._check(settings)})
        P = _real_array(parameters, "knee task batch")
        if P.ndim != 2:
            raise _core.InvalidParameterError(
                f"knee task batch: invalid parameters shape = {P.shape}: expected (sets, 39) or (sets, 12)")
        if threads is not None and not (is_integer(threads) and threads >= 1):
            raise _core.InvalidParameterError(f"knee task batch: invalid threads = {threads!r}: must be an integer >= 1")
        d = self._core.simulate_batch(P, threads=0 if threads is None else int(threads), **s)
        return BatchResult(muscle_codes=self.muscle_codes, **d)

    @staticmethod
    def _check(settings: dict) -> dict:
        unknown = set(settings) - set(_DEFAULTS)
        if unknown:
            raise TypeError(f"unknown setting(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(_DEFAULTS))}")
        return settings
