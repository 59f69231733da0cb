"""Established muscle energetics models, from a time series of muscle states.

Three models, implemented in C++ (``vo2sim._core``) from their papers, as alternatives to the
Tsianos (2012) energetics of :class:`vo2sim.Muscle`:

* ``umberger2010``: Umberger, Gerritsen & Martin (2003) with Umberger (2010)'s revisions;
* ``bhargava2004``: Bhargava, Pandy & Anderson (2004);
* ``uchida2016``: the Umberger model as modified by Uchida, Hicks, Dembia & Delp (2016).

Options carry the names of OpenSim 4.6's metabolics probe properties and behave as OpenSim's
do (docs/energetics_models.md). Inputs are NumPy arrays of equal length; velocities in m/s,
negative while shortening; forces along the fibre in N. Results are in W.

Example::

    from vo2sim.energetics_models import MuscleStates, compute_all
    states = MuscleStates(excitation=u, activation=a, normalized_fiber_length=l,
                          fiber_velocity_m_per_s=v, active_fiber_force_N=fa,
                          fiber_force_N=f, active_force_length_multiplier=fl)
    rates = compute_all(states, max_isometric_force_N=1000, optimal_fiber_length_m=0.1,
                        slow_twitch_ratio=0.5)
    rates["uchida2016"].total_W
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, Optional

import numpy as np

from . import _core

__all__ = ["MODELS", "EnergeticsRates", "MuscleStates", "TaskEnergetics", "compute", "compute_all", "evaluate_task_result",
           "muscle_properties"]

MODELS = ("umberger2010", "bhargava2004", "uchida2016")


@dataclasses.dataclass(frozen=True)
class MuscleStates:
    """One muscle's fibre states over time (the inputs of every model), 1-D arrays of equal length."""

    excitation: np.ndarray
    activation: np.ndarray
    normalized_fiber_length: np.ndarray
    fiber_velocity_m_per_s: np.ndarray
    active_fiber_force_N: np.ndarray
    fiber_force_N: np.ndarray
    active_force_length_multiplier: np.ndarray

    def as_arrays(self) -> Dict[str, np.ndarray]:
        return {f.name: np.ascontiguousarray(getattr(self, f.name), dtype=float)
                for f in dataclasses.fields(self)}


@dataclasses.dataclass(frozen=True)
class EnergeticsRates:
    """Rates of one model in W at every sample. ``total_W`` is the sum of the other arrays.

    The Umberger-type models have one activation-maintenance term (``activation_maintenance_W``);
    Bhargava has separate ``activation_W`` and ``maintenance_W``. Terms a model does not have are
    None. ``minimum_heat_rate_top_up_W`` is what the 1 W/kg minimum heat rate adds.
    """

    model: str
    muscle_mass_kg: float
    total_W: np.ndarray
    shortening_W: np.ndarray
    mechanical_work_W: np.ndarray
    basal_W: np.ndarray
    minimum_heat_rate_top_up_W: np.ndarray
    activation_maintenance_W: Optional[np.ndarray] = None
    activation_W: Optional[np.ndarray] = None
    maintenance_W: Optional[np.ndarray] = None

    def heat_W(self) -> np.ndarray:
        """Total heat rate: total minus mechanical work and basal rate."""
        return self.total_W - self.mechanical_work_W - self.basal_W


def muscle_properties(max_isometric_force_N: float, optimal_fiber_length_m: float, *,
                      max_contraction_velocity_L0_per_s: float = 10.0, slow_twitch_ratio: float = 0.5,
                      mass_kg: Optional[float] = None, specific_tension_Pa: Optional[float] = None,
                      density_kg_per_m3: Optional[float] = None) -> "_core.MuscleEnergeticsProperties":
    """The constant muscle properties; the mass is F0 / sigma * rho * L0 unless given."""
    return _core.MuscleEnergeticsProperties(
        max_isometric_force_N, optimal_fiber_length_m, max_contraction_velocity_L0_per_s,
        slow_twitch_ratio, mass_kg, specific_tension_Pa, density_kg_per_m3)


def _options(model: str, overrides: Dict[str, Any]):
    if model == "bhargava2004":
        opts = _core.BhargavaOptions()
    elif model == "uchida2016":
        opts = _core.Uchida2016MuscleEnergetics.default_options()
    elif model == "umberger2010":
        opts = _core.UmbergerOptions()
    else:
        raise ValueError(f"unknown energetics model {model!r} (expected one of {', '.join(MODELS)})")
    for name, value in overrides.items():
        if not hasattr(opts, name):
            raise ValueError(f"{model}: unknown option {name!r}")
        if name == "activation_term" and isinstance(value, str):
            value = getattr(_core.UmbergerActivationTerm, value)
        setattr(opts, name, value)
    return opts


def compute(model: str, states: MuscleStates, muscle: "_core.MuscleEnergeticsProperties",
            **options: Any) -> EnergeticsRates:
    """Rates of one model (``umberger2010``, ``bhargava2004`` or ``uchida2016``) for ``states``.

    ``options`` set fields of the model's options (e.g. ``forbid_negative_total_power=True``,
    ``aerobic_factor=1.0``, ``body_mass_kg=70, basal_rate_on=True``); unset ones keep the model's
    defaults (docs/energetics_models.md).
    """
    opts = _options(model, options)
    cls = {"umberger2010": _core.Umberger2010MuscleEnergetics,
           "bhargava2004": _core.Bhargava2004MuscleEnergetics,
           "uchida2016": _core.Uchida2016MuscleEnergetics}[model]
    m = cls(muscle, opts)
    d = m.rates(**states.as_arrays())
    return EnergeticsRates(model=model, muscle_mass_kg=m.muscle_mass_kg, **d)


def compute_all(states: MuscleStates, max_isometric_force_N: float, optimal_fiber_length_m: float,
                **properties: Any) -> Dict[str, EnergeticsRates]:
    """All three models with their default options; ``properties`` as :func:`muscle_properties`."""
    muscle = muscle_properties(max_isometric_force_N, optimal_fiber_length_m, **properties)
    return {name: compute(name, states, muscle) for name in MODELS}


# -- a knee-task solution, evaluated after the fact ------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TaskEnergetics:
    """Mean rates (W) over a knee-task result's averaging cycle, per energetics model.

    ``total_W[model]`` sums the muscles; ``per_muscle_W[model][code]`` is one muscle's mean total;
    ``terms_W[model][term]`` sums the muscles per term. The simulation's own (Tsianos 2012)
    energetics of the same cycle is the result's ``metabolic_rate_W``.
    """

    window_s: tuple
    total_W: Dict[str, float]
    per_muscle_W: Dict[str, Dict[str, float]]
    terms_W: Dict[str, Dict[str, float]]


def cycle_mean(t: np.ndarray, y: np.ndarray, window) -> float:
    from .leg import cycle_mean as mean_over_samples
    m = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    return mean_over_samples(t[m], np.asarray(y)[m])


def evaluate_task_result(task, result, models=MODELS, excitation: str = "active_state",
                         **options: Any) -> TaskEnergetics:
    """The established models on a :class:`vo2sim.TaskResult`'s fibre states (its time series,
    so the result needs ``output_interval_s`` > 0; 1 ms keeps the sampling error of the means
    near 1 %). Each muscle keeps its own F0, L0, slow fraction and the Tsianos muscle's mass
    (the same tissue: sigma 31.8 N/cm^2, rho 1.06 g/cm^3), so that the models differ only in
    their energetics; the fast fibres' Vmax is the fibre-type database's (L0/s). The active
    state sum_i Fpcsa_i R_i Af_i plays the models' activation. ``options`` go to every model.

    ``excitation``: what the models read as u: "active_state" (default) or "neural" (Virtual
    Muscle's drive U; see plugin/include/vo2sim/EstablishedMuscleEnergetics.h for why the
    default is the active state: the models' u-terms assume a first-order activation, a -> u).
    """
    if excitation not in ("active_state", "neural"):
        raise _core.InvalidParameterError(f"evaluate_task_result: invalid excitation = {excitation!r}: "
                                          f"expected active_state or neural")
    t = np.asarray(result.time_s)
    if t.size < 3:
        raise _core.InvalidParameterError(
            "evaluate_task_result: invalid output_interval_s = 0: the result has no time series; "
            "simulate with output_interval_s > 0 (1e-3 recommended)")
    T = task.period_s
    k = result.averaging_cycle
    window = (k * T, (k + 1) * T)
    vmax_fast = abs(_core.FiberTypeDatabase.human_vm401().fast.Vmax_L0_per_s)
    total = {m: 0.0 for m in models}
    per = {m: {} for m in models}
    terms: Dict[str, Dict[str, float]] = {m: {} for m in models}
    for code, r in result.per_muscle.items():
        p = task.model.muscle_parameters(code)
        mass = _core.Tsianos2012Muscle(p).mass_kg
        states = MuscleStates(
            excitation=r.activation if excitation == "active_state" else r.excitation, activation=r.activation,
            normalized_fiber_length=r.fascicle_length_norm,
            fiber_velocity_m_per_s=np.asarray(r.fascicle_velocity_L0_per_s) * p.L0_m,
            active_fiber_force_N=np.maximum(np.asarray(r.active_force_N), 0.0), fiber_force_N=r.fiber_force_N,
            active_force_length_multiplier=r.force_length_multiplier)
        props = muscle_properties(p.F0_N, p.L0_m, max_contraction_velocity_L0_per_s=vmax_fast,
                                  slow_twitch_ratio=p.slow_fraction, mass_kg=mass)
        for m in models:
            rates = compute(m, states, props, **options)
            mean = cycle_mean(t, rates.total_W, window)
            per[m][code] = mean
            total[m] += mean
            for f in dataclasses.fields(rates):
                v = getattr(rates, f.name)
                if f.name.endswith("_W") and v is not None:
                    terms[m][f.name] = terms[m].get(f.name, 0.0) + cycle_mean(t, v, window)
    return TaskEnergetics(window_s=window, total_W=total, per_muscle_W=per, terms_W=terms)
