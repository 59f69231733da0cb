"""The energetic muscle from Python: build a muscle, run virtual experiments, read the results.

A :class:`Muscle` is a Tsianos, Rustin & Loeb (2012) / Virtual Muscle 4 musculotendon unit. Its
experiments (:meth:`Muscle.isometric`, :meth:`Muscle.isovelocity`, :meth:`Muscle.ramp`,
:meth:`Muscle.workloop`, or :meth:`Muscle.simulate` with any excitation and length) are
integrated in C++ with SUNDIALS CVODE and return a :class:`MuscleTrajectory`: NumPy arrays in SI
units (or in the unit the name says), plus :meth:`MuscleTrajectory.summary`, the documented JSON
summary that ``vo2sim muscle ... --json`` prints.

Example::

    import vo2sim
    vl = vo2sim.Muscle.from_table("VL")          # Tsianos & MacFadden 2016 Table 1
    run = vl.isometric(excitation=1.0)           # maximal excitation, fascicle at L0
    run.summary()["steady_force_N"], run.metabolic_rate_W[-1]
"""
from __future__ import annotations

import math
import os
from typing import Any, Dict, Optional, Union

import numpy as np

from . import _core
from .checks import require_integer, require_number

__all__ = ["Muscle", "MuscleTrajectory", "FIBER_TYPES", "muscle_options"]

FIBER_TYPES = ("slow", "fast")

EnergeticsSpec = Union[str, os.PathLike, "_core.Tsianos2012Energetics", None]
FiberTypesSpec = Union[str, os.PathLike, "_core.FiberTypeDatabase", None]


def load_energetics(spec: EnergeticsSpec) -> "_core.Tsianos2012Energetics":
    if spec is None:
        return _core.Tsianos2012Energetics.default()
    if isinstance(spec, _core.Tsianos2012Energetics):
        return spec
    text = os.fspath(spec)
    if text.endswith(".json") or os.sep in text:
        return _core.Tsianos2012Energetics.load(text)
    return _core.Tsianos2012Energetics.builtin(text)


def _load_fiber_types(spec: FiberTypesSpec) -> "_core.FiberTypeDatabase":
    if spec is None:
        return _core.FiberTypeDatabase.human_vm401()
    if isinstance(spec, _core.FiberTypeDatabase):
        return spec
    return _core.FiberTypeDatabase.load(os.fspath(spec))


class MuscleTrajectory:
    """Results of one virtual experiment, sampled at ``time_s``: the C++ result's fields (NumPy
    arrays, each named and documented once in the binding: ``help(vo2sim._core.MuscleTrajectory)``)
    with the experiment's ``protocol`` and the ``muscle``'s derived parameters.

    Forces in N, rates in W, energies in J (time integrals from t = 0, integrated with the
    state, so they do not depend on the sampling). Lengths in L0 (fascicle) or L0T (tendon)
    units where the name ends in ``_norm``; fascicle velocity in L0/s, negative = shortening.
    """

    __slots__ = ("_data", "protocol", "muscle")

    def __init__(self, data: "_core.MuscleTrajectory", protocol: Dict[str, Any], muscle: Dict[str, Any]):
        self._data, self.protocol, self.muscle = data, protocol, muscle

    def __getattr__(self, name: str):
        if name.startswith("_"):  # never the C++ result's (and no recursion before __init__ ran)
            raise AttributeError(name)
        return getattr(self._data, name)

    def __dir__(self):
        return sorted(set(object.__dir__(self)) | {n for n in dir(self._data) if not n.startswith("_")})

    def series(self) -> Dict[str, np.ndarray]:
        """Every time series, {name: array}, in the C++ result's order (final_state is no series)."""
        names = [k for k, v in vars(_core.MuscleTrajectory).items() if isinstance(v, property)]
        n = len(self._data.time_s)
        return {k: a for k in names for a in (getattr(self._data, k),)
                if isinstance(a, np.ndarray) and a.shape == (n,) and k != "final_state"}

    def __repr__(self) -> str:
        return f"MuscleTrajectory({self.protocol.get('experiment')}, {len(self._data.time_s)} samples)"

    @property
    def force_N(self) -> np.ndarray:
        """The force the muscle applies to its path (tendon force), N."""
        return self.tendon_force_N

    @property
    def initial_energy_J(self) -> np.ndarray:
        """Activation + cross-bridge energy (J), both fiber types."""
        return self.initial_energy_slow_J + self.initial_energy_fast_J

    def summary(self) -> Dict[str, Any]:
        """The experiment's documented summary (docs/cli.md), as plain Python values."""
        kind = self.protocol.get("experiment")
        if kind == "isometric":
            return _summarize_isometric(self)
        if kind == "isovelocity":
            return _summarize_isovelocity(self)
        if kind == "ramp":
            return _summarize_ramp(self)
        if kind == "workloop":
            return _summarize_workloop(self)
        return _summarize_window(self, 0.0, float(self.time_s[-1]))


def muscle_options(options: Optional["_core.MuscleOptions"] = None, **fields) -> "_core.MuscleOptions":
    """A copy of ``options`` (default: MuscleOptions(), the C++ defaults) with ``fields`` set, each
    checked by the core (an unknown field or a bad value is an InvalidParameterError naming it)."""
    if options is not None and not isinstance(options, _core.MuscleOptions):
        raise _core.InvalidParameterError(f"muscle: invalid options = {options!r}: expected a vo2sim.MuscleOptions")
    merged = {**(options.as_dict() if options is not None else {}), **fields}
    return _core.MuscleOptions(**merged)


class Muscle:
    """An energetic musculotendon unit (Tsianos 2012 energetics on Virtual Muscle 4 force).

    Parameters are SI. ``F0_N``, ``L0_m`` and ``tendon_slack_length_m`` are required; every
    other parameter defaults to the value in ``models/muscles/vm4_muscle_defaults.json``.
    The maximal fascicle length (which places the passive parallel element) is given as
    ``Lmax`` (L0 units) or derived from ``path_length_max_m`` by Virtual Muscle's rule.

    Model options (each a documented choice, see docs/muscle_model.md): ``options``, a
    :class:`vo2sim.MuscleOptions` (default: its defaults, the C++ struct's), with any of its fields
    given as keywords on top (``recruitment="natural_discrete"``, ``units_per_fiber_type``,
    ``activation_scaling``, ``lengthening``, ``recovery``, ``velocity_normalization``,
    ``include_basal``, ...; ``help(vo2sim.MuscleOptions)`` documents each, and
    ``MuscleOptions.choices`` their names); and

    - ``energetics``: a built-in coefficient set name (``"tsianos2012_human"``, the default;
      ``"tsianos2012_human_barclay96"``, ``"tsianos2012_transcribed"``), a JSON file, or a ``Tsianos2012Energetics``;
      ``fiber_types``: a JSON file or a ``FiberTypeDatabase``.
    """

    def __init__(self, F0_N: float, L0_m: float, tendon_slack_length_m: float, *,
                 name: str = "", slow_fraction: Optional[float] = None,
                 Ur: Optional[float] = None, Lmax: Optional[float] = None,
                 path_length_max_m: Optional[float] = None,
                 tendon_length_at_F0_over_slack: Optional[float] = None,
                 tendon_length_at_F0_m: Optional[float] = None,
                 mass_kg: Optional[float] = None,
                 options: Optional["_core.MuscleOptions"] = None,
                 energetics: EnergeticsSpec = None, fiber_types: FiberTypesSpec = None,
                 _parameters: Optional["_core.MuscleParameters"] = None, **option_fields):
        p = _parameters if _parameters is not None else _core.MuscleParameters()
        p.name = name or p.name
        p.F0_N = float(F0_N)
        p.L0_m = float(L0_m)
        p.tendon_slack_length_m = float(tendon_slack_length_m)
        for attr, value in (("slow_fraction", slow_fraction), ("Ur", Ur), ("Lmax", Lmax),
                            ("path_length_max_m", path_length_max_m),
                            ("tendon_length_at_F0_over_slack", tendon_length_at_F0_over_slack),
                            ("tendon_length_at_F0_m", tendon_length_at_F0_m),
                            ("mass_kg", mass_kg)):
            if value is not None:
                setattr(p, attr, float(value))
        if Lmax is not None:
            p.path_length_max_m = math.nan
        self.options = muscle_options(options, **option_fields)
        self._core = _core.Tsianos2012Muscle(
            p, self.options, fiber_types=_load_fiber_types(fiber_types), energetics=load_energetics(energetics))

    @classmethod
    def from_table(cls, code: str = "VL", **kwargs) -> "Muscle":
        """A knee muscle of Tsianos & MacFadden 2016 Table 1 by code (VL VI VM RF SM BFlh BFsh
        ST GRA TFL SAR LG MG); keyword arguments override parameters or set options."""
        p = _core.MuscleParameters.tsianos2016(code)
        base = dict(F0_N=p.F0_N, L0_m=p.L0_m, tendon_slack_length_m=p.tendon_slack_length_m,
                    name=code)
        base.update(kwargs)
        return cls(_parameters=p, **base)

    def __repr__(self) -> str:
        c = self._core
        return (f"Muscle({c.name or 'unnamed'!r}: F0 {c.F0_N:g} N, L0 {100 * c.L0_m:g} cm, "
                f"{100 * c.slow_fraction:g} % slow, {self.options.recruitment}, "
                f"energetics {c.energetics.name})")

    # -- derived parameters -------------------------------------------------------------------
    @property
    def core(self) -> "_core.Tsianos2012Muscle":
        """The C++ muscle (for calc_derivatives, state names, ...)."""
        return self._core

    @property
    def name(self) -> str:
        return self._core.name

    def info(self) -> Dict[str, Any]:
        """Parameters, derived quantities and options as plain values."""
        c = self._core
        lo, hi = c.valid_fascicle_length_range
        return {
            "name": c.name,
            "F0_N": c.F0_N,
            "L0_m": c.L0_m,
            "tendon_slack_length_m": c.parameters.tendon_slack_length_m,
            "tendon_length_at_F0_m": c.tendon_length_at_F0_m,
            "mass_kg": c.mass_kg,
            "slow_fraction": c.slow_fraction,
            "Ur": c.parameters.Ur,
            "Lmax": c.Lmax,
            "valid_fascicle_length_norm": [lo, hi],
            "num_states": c.num_states,
            "fiber_types": c.fiber_types.name,
            "energetics": c.energetics.name,
            "options": self.options.as_dict(),
        }

    # -- experiments --------------------------------------------------------------------------
    def simulate(self, excitation: "_core.Excitation", length: "_core.LengthTrajectory",
                 duration_s: float, output_interval_s: float = 1e-3, *,
                 initial_state: Optional[np.ndarray] = None,
                 relative_tolerance: float = 1e-6, absolute_tolerance: float = 1e-8,
                 linear_solver: str = "auto",
                 protocol: Optional[dict] = None) -> MuscleTrajectory:
        """Integrate the muscle under a prescribed excitation and musculotendon length with
        CVODE (BDF). Starts at rest at the initial length unless ``initial_state`` is given.
        ``absolute_tolerance`` is relative to each state's typical magnitude;
        ``linear_solver`` is ``"auto"`` (dense up to 40 states, else ``"structured_krylov"``:
        SPGMR preconditioned by the motor-unit block structure) or ``"dense"``.
        """
        exp = _core.MuscleExperiment(self._core, excitation, length)
        if initial_state is not None:
            exp.set_initial_state(np.asarray(initial_state, dtype=float))
        settings = _core.IntegratorSettings(relative_tolerance=relative_tolerance,
                                            absolute_tolerance=absolute_tolerance,
                                            linear_solver=linear_solver)
        return MuscleTrajectory(exp.simulate(float(duration_s), float(output_interval_s), settings),
                                dict(protocol or {"experiment": "custom"}), self.info())

    def isometric(self, excitation: float = 1.0, fascicle_length_norm: float = 1.0,
                  duration_s: float = 1.5, output_interval_s: float = 1e-3,
                  **kw) -> MuscleTrajectory:
        """Constant excitation from rest at a fixed musculotendon length, chosen so that the
        fascicle sits at ``fascicle_length_norm`` once the contraction is steady."""
        _check_unit("excitation", excitation)
        lmt = self._core.calc_isometric_musculotendon_length(excitation, fascicle_length_norm)
        protocol = dict(experiment="isometric", excitation=excitation,
                        fascicle_length_norm=fascicle_length_norm, duration_s=duration_s,
                        musculotendon_length_m=lmt, steady_window_s=0.1 * duration_s)
        return self.simulate(_core.Excitation.constant(excitation),
                             _core.LengthTrajectory.constant(lmt), duration_s, output_interval_s,
                             protocol=protocol, **kw)

    def isovelocity(self, velocity_L0_per_s: float, excitation: float = 1.0,
                    fascicle_length_norm: float = 1.0, excursion_L0: float = 0.3,
                    hold_s: float = 1.0, output_interval_s: float = 5e-4, **kw) -> MuscleTrajectory:
        """Isovelocity shortening (negative velocity) or lengthening: the musculotendon is held
        while the excitation builds force for ``hold_s``, then moved at constant speed
        ``velocity_L0_per_s`` x L0 over ``excursion_L0`` x L0, centred on the length at which
        the steady isometric fascicle would sit at ``fascicle_length_norm``; then held again.
        The summary is taken when the fascicle passes ``fascicle_length_norm``."""
        _check_unit("excitation", excitation)
        require_number("isovelocity", "velocity_L0_per_s", velocity_L0_per_s, -MAX_SPEED_L0_PER_S, MAX_SPEED_L0_PER_S,
                       why="L0/s; a fascicle's maximal shortening speed is about 10 L0/s")
        if velocity_L0_per_s == 0:
            raise _core.InvalidParameterError("isovelocity: invalid velocity_L0_per_s = 0: must be non-zero")
        require_number("isovelocity", "excursion_L0", excursion_L0, 0, MAX_EXCURSION_L0, lo_open=True,
                       why="L0; a fascicle works within about 0.5-1.6 L0")
        require_number("isovelocity", "hold_s", hold_s, 0, MAX_HOLD_S)
        L0 = self._core.L0_m
        centre = self._core.calc_isometric_musculotendon_length(excitation, fascicle_length_norm)
        sign = math.copysign(1.0, velocity_L0_per_s)
        start = centre - sign * 0.5 * excursion_L0 * L0
        end = centre + sign * 0.5 * excursion_L0 * L0
        ramp_s = excursion_L0 / abs(velocity_L0_per_s)
        duration = hold_s + ramp_s + 0.2
        protocol = dict(experiment="isovelocity", excitation=excitation,
                        velocity_L0_per_s=velocity_L0_per_s,
                        fascicle_length_norm=fascicle_length_norm, excursion_L0=excursion_L0,
                        hold_s=hold_s, ramp_s=ramp_s, start_length_m=start, end_length_m=end)
        return self.simulate(_core.Excitation.constant(excitation),
                             _core.LengthTrajectory.ramp(start, hold_s, end, hold_s + ramp_s),
                             duration, output_interval_s, protocol=protocol, **kw)

    def ramp(self, excitation_start: float = 0.0, excitation_end: float = 1.0,
             ramp_duration_s: float = 10.0, fascicle_length_norm: float = 1.0,
             hold_s: float = 0.5, output_interval_s: float = 1e-3, **kw) -> MuscleTrajectory:
        """A slow excitation ramp at fixed musculotendon length (the length that puts the
        fascicle at ``fascicle_length_norm`` at the end excitation): force against excitation."""
        _check_unit("excitation_start", excitation_start)
        _check_unit("excitation_end", excitation_end)
        require_number("ramp", "ramp_duration_s", ramp_duration_s, 0, MAX_HOLD_S, lo_open=True)
        require_number("ramp", "hold_s", hold_s, 0, MAX_HOLD_S)
        lmt = self._core.calc_isometric_musculotendon_length(excitation_end, fascicle_length_norm)
        protocol = dict(experiment="ramp", excitation_start=excitation_start,
                        excitation_end=excitation_end, ramp_duration_s=ramp_duration_s,
                        hold_s=hold_s, fascicle_length_norm=fascicle_length_norm,
                        musculotendon_length_m=lmt)
        return self.simulate(
            _core.Excitation.ramp(hold_s, excitation_start, hold_s + ramp_duration_s, excitation_end),
            _core.LengthTrajectory.constant(lmt), hold_s + ramp_duration_s + hold_s,
            output_interval_s, protocol=protocol, **kw)

    def workloop(self, frequency_Hz: float = 1.0, amplitude_L0: float = 0.25,
                 excitation: float = 0.5, onset_phase: float = -0.05, duty: float = 0.5,
                 cycles: int = 4, fascicle_length_norm: float = 1.0,
                 output_interval_s: float = 5e-4, **kw) -> MuscleTrajectory:
        """A work loop: sinusoidal musculotendon length
        L_MT(t) = L_mean + amplitude_L0 L0 cos(2 pi f t) (longest at the start of each cycle,
        so shortening fills the first half), with a rectangular excitation pulse per cycle of
        height ``excitation``, onset ``onset_phase`` (fraction of the cycle, in (-0.5, 0.5];
        negative = before the length maximum) and duration ``duty`` (fraction of the cycle).
        L_mean puts the passive fascicle at ``fascicle_length_norm``. The summary covers the
        last cycle."""
        _check_unit("excitation", excitation)
        require_number("workloop", "frequency_Hz", frequency_Hz, 0, MAX_FREQUENCY_HZ, lo_open=True,
                       why="muscles are cycled at up to about 100 Hz (insect flight muscle)")
        cycles = require_integer("workloop", "cycles", cycles, 1, 1000)
        # The pulse's onset and duration and the sinusoid's amplitude are checked by the core.
        T = 1.0 / frequency_Hz
        L0 = self._core.L0_m
        mean = self._core.calc_isometric_musculotendon_length(0.0, fascicle_length_norm)
        protocol = dict(experiment="workloop", frequency_Hz=frequency_Hz,
                        amplitude_L0=amplitude_L0, excitation=excitation,
                        onset_phase=onset_phase, duty=duty, cycles=cycles,
                        fascicle_length_norm=fascicle_length_norm, mean_length_m=mean)
        return self.simulate(
            _core.Excitation.pulse(excitation, onset_phase * T, duty * T, T),
            _core.LengthTrajectory.sinusoid(mean, amplitude_L0 * L0, frequency_Hz),
            cycles * T, output_interval_s, protocol=protocol, **kw)


# -- summaries --------------------------------------------------------------------------------

#: Ranges of the experiments' protocol quantities (the experiment's duration and samples are
#: bounded by the core, MuscleExperiment).
MAX_SPEED_L0_PER_S = 20.0   #: twice a fast fascicle's maximal shortening speed (about 10 L0/s)
MAX_EXCURSION_L0 = 1.0      #: a fascicle works within about 0.5-1.6 L0
MAX_HOLD_S = 600.0          #: a hold or ramp of ten minutes; the experiments take seconds
MAX_FREQUENCY_HZ = 100.0    #: the fastest cycling muscles (insect flight muscle) work near 100 Hz


def _check_unit(name: str, value: float) -> None:
    require_number("muscle experiment", name, value, 0.0, 1.0)


def _ratio(a: float, b: float) -> Optional[float]:
    return float(a / b) if b > 0 and math.isfinite(a) else None


def _per_type_rates(tr: MuscleTrajectory, i: int) -> Dict[str, float]:
    out = {}
    for t in FIBER_TYPES:
        out[t] = {
            "activation": float(getattr(tr, f"activation_{t}")[i]),
            "recruited_fraction": float(getattr(tr, f"recruited_fraction_{t}")[i]),
            "activation_W": float(getattr(tr, f"activation_rate_{t}_W")[i]),
            "cross_bridge_W": float(getattr(tr, f"cross_bridge_rate_{t}_W")[i]),
            "recovery_W": float(getattr(tr, f"recovery_rate_{t}_W")[i]),
        }
    return out


def _rates_at(tr: MuscleTrajectory, i: int) -> Dict[str, Any]:
    mass = tr.muscle["mass_kg"]
    E = float(tr.metabolic_rate_W[i])
    P = float(tr.mechanical_power_W[i])
    init = float(tr.activation_rate_W[i] + tr.cross_bridge_rate_W[i])
    return {
        "metabolic_rate_W": E,
        "activation_W": float(tr.activation_rate_W[i]),
        "cross_bridge_W": float(tr.cross_bridge_rate_W[i]),
        "recovery_W": float(tr.recovery_rate_W[i]),
        "basal_W": float(tr.basal_rate_W[i]),
        "heat_rate_W": float(tr.heat_rate_W[i]),
        "mechanical_power_W": P,
        "specific_metabolic_rate_W_per_kg": E / mass,
        "initial_efficiency": _ratio(P, init) if P > 0 else None,
        "overall_efficiency": _ratio(P, E) if P > 0 else None,
        "per_fiber_type": _per_type_rates(tr, i),
    }


def _summarize_window(tr: MuscleTrajectory, t0: float, t1: float) -> Dict[str, Any]:
    """Energies and work over [t0, t1] from the integrated energies, with efficiencies."""
    i0 = int(np.searchsorted(tr.time_s, t0 - 1e-12))
    i1 = int(np.searchsorted(tr.time_s, t1 + 1e-12)) - 1
    dt = float(tr.time_s[i1] - tr.time_s[i0])
    d = lambda a: float(a[i1] - a[i0])  # noqa: E731
    E, W = d(tr.metabolic_energy_J), d(tr.mechanical_work_J)
    init = d(tr.initial_energy_slow_J) + d(tr.initial_energy_fast_J)
    return {
        "window_s": [float(tr.time_s[i0]), float(tr.time_s[i1])],
        "metabolic_energy_J": E,
        "activation_energy_J": d(tr.activation_energy_J),
        "cross_bridge_energy_J": d(tr.cross_bridge_energy_J),
        "recovery_energy_J": d(tr.recovery_energy_J),
        "basal_energy_J": d(tr.basal_energy_J),
        "initial_energy_J": init,
        "mechanical_work_J": W,
        "positive_work_J": d(tr.positive_work_J),
        "heat_J": d(tr.heat_J),
        "mean_metabolic_rate_W": E / dt if dt > 0 else None,
        "mean_mechanical_power_W": W / dt if dt > 0 else None,
        "initial_efficiency": _ratio(W, init) if W > 0 else None,
        "overall_efficiency": _ratio(W, E) if W > 0 else None,
    }


def _common(tr: MuscleTrajectory) -> Dict[str, Any]:
    return {"experiment": tr.protocol.get("experiment"), "muscle": tr.muscle,
            "protocol": tr.protocol, "solver_stats": dict(tr.solver_stats)}


def _summarize_isometric(tr: MuscleTrajectory) -> Dict[str, Any]:
    t_end = float(tr.time_s[-1])
    w0 = t_end - tr.protocol["steady_window_s"]
    sel = tr.time_s >= w0 - 1e-12
    F = tr.tendon_force_N[sel]
    F0 = tr.muscle["F0_N"]
    s = _common(tr)
    s.update({
        "steady_force_N": float(F[-1]),
        "steady_force_F0": float(F[-1] / F0),
        "force_change_over_window_percent": float(100.0 * (F[-1] - F[0]) / F[-1]) if F[-1] > 0 else None,
        "fascicle_length_norm": float(tr.fascicle_length_norm[-1]),
        "tendon_length_norm": float(tr.tendon_length_norm[-1]),
    })
    s.update(_rates_at(tr, -1))
    s["window"] = _summarize_window(tr, w0, t_end)
    return s


def _summarize_isovelocity(tr: MuscleTrajectory) -> Dict[str, Any]:
    p = tr.protocol
    sel = np.nonzero((tr.time_s >= p["hold_s"]) & (tr.time_s <= p["hold_s"] + p["ramp_s"]))[0]
    L = tr.fascicle_length_norm[sel]
    target = p["fascicle_length_norm"]
    # first sample of the ramp at which the fascicle has reached the target length
    crossed = np.nonzero((L - target) * np.sign(p["velocity_L0_per_s"]) >= 0)[0]
    s = _common(tr)
    if len(crossed) == 0:
        s["reached_target_length"] = False
        i = int(sel[len(sel) // 2])
    else:
        s["reached_target_length"] = True
        i = int(sel[crossed[0]])
    F0 = tr.muscle["F0_N"]
    s.update({
        "time_s": float(tr.time_s[i]),
        "force_N": float(tr.tendon_force_N[i]),
        "force_F0": float(tr.tendon_force_N[i] / F0),
        "fiber_force_F0": float(tr.fiber_force_N[i] / F0),
        "fascicle_length_norm": float(tr.fascicle_length_norm[i]),
        "fascicle_velocity_L0_per_s": float(tr.fascicle_velocity_L0_per_s[i]),
        "musculotendon_speed_m_per_s": float(tr.musculotendon_speed_m_per_s[i]),
    })
    s.update(_rates_at(tr, i))
    return s


def _summarize_ramp(tr: MuscleTrajectory) -> Dict[str, Any]:
    p = tr.protocol
    sel = (tr.time_s >= p["hold_s"]) & (tr.time_s <= p["hold_s"] + p["ramp_duration_s"])
    u = tr.excitation[sel]
    F = tr.tendon_force_N[sel] / tr.muscle["F0_N"]
    grid = np.linspace(min(p["excitation_start"], p["excitation_end"]),
                       max(p["excitation_start"], p["excitation_end"]), 11)
    order = np.argsort(u)
    s = _common(tr)
    s.update({
        "excitation": grid.tolist(),
        "force_F0": np.interp(grid, u[order], F[order]).tolist(),
        "metabolic_rate_W": np.interp(grid, u[order], tr.metabolic_rate_W[sel][order]).tolist(),
        "final_force_N": float(tr.tendon_force_N[-1]),
    })
    s["window"] = _summarize_window(tr, p["hold_s"], p["hold_s"] + p["ramp_duration_s"])
    return s


def _summarize_workloop(tr: MuscleTrajectory) -> Dict[str, Any]:
    p = tr.protocol
    T = 1.0 / p["frequency_Hz"]
    t_end = float(tr.time_s[-1])
    s = _common(tr)
    s["last_cycle"] = _summarize_window(tr, t_end - T, t_end)
    s["cycles"] = [_summarize_window(tr, k * T, (k + 1) * T) for k in range(p["cycles"])]
    s["peak_force_N"] = float(np.max(tr.tendon_force_N))
    return s
