"""Where a knee-task simulation's energy goes: per muscle, fibre type and term, work, co-contraction,
passive structures, excitation, fascicle ranges and efficiency (issue 16's first item;
docs/validity.md).

Every number comes from quantities the simulation computes; nothing is fitted. The winner's
excitations are simulated once more (:meth:`vo2sim.KneeTask.simulate`, 1 ms time series) and

- the metabolic rate per muscle and term (activation, cross-bridge, recovery: Tsianos, Rustin &
  Loeb 2012) is the task's own, integrated with the state over the averaging cycle;
- the split by fibre type (slow, fast) comes from a *replay*: each muscle alone
  (:class:`vo2sim._core.MuscleExperiment`, the task's own muscle object) driven by its pulse and
  by its musculotendon length along the simulated knee angle (the leg's path geometry, sampled
  every 1 ms), which reproduces the task's per-muscle rates (``replay_metabolic_rate_W`` beside
  the task's; their sum within 2e-5 of the task's at the decomposition's tolerance on the
  converged winners, docs/validity.md). The task's result
  has no per-fibre-type rates (see "What the engine would need" in docs/validity.md);
- work and power come from the sampled tendon force, fascicle force and velocity, the path's
  moment arm and the knee speed; the net values are checked against the task's integrals.

Conventions (SI unless a name says otherwise): knee speed positive in extension; a muscle's knee
moment arm positive for extension (``-dL/dq``); work on the leg is positive when the muscle
drives the knee; fascicle velocity in L0/s, negative shortening; energies and works in J per
cycle, rates in W (cycle means).

Example::

    import vo2sim
    from vo2sim.analyses.decomposition import decompose
    task = vo2sim.KneeTask()
    d = decompose(task, task.typical_parameters(), load_W=23.5, num_cycles=2)
    d.metabolic_rate_W, d.muscles["VL"].slow.total_W, d.co_contraction_energy_J, d.ergometer_efficiency
"""
from __future__ import annotations

import dataclasses
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ..leg import to_knee_angle_rad
from ..predict.documents import WINNER_TOLERANCE, search_rate_W, task_for_results
from ..study import ERROR_LIMIT_DEG2S, load_thigh_vo2_data, vo2_from_rates
from ..task import QUADRICEPS

__all__ = ["TermRates", "MuscleDecomposition", "LoadDecomposition", "decompose", "decompose_result",
           "decompose_results", "has_decomposition_loads", "measured_thigh_vo2",
           "delta_efficiency", "summary_rows", "muscle_rows", "fascicle_rows", "increment_rows", "check_rows",
           "tolerance_rows", "searched_tolerance",
           "DECOMPOSITION_LOADS_W", "EXCITED_THRESHOLD", "ACTIVE_THRESHOLD", "DECOMPOSITION_TOLERANCE",
           "OUTPUT_INTERVAL_S", "FASCICLE_MUSCLES"]

#: The loads decomposed (issue 16): the study's lowest three, where the prediction leaves the
#: data at the low end (docs/predict.md).
DECOMPOSITION_LOADS_W = (0.0, 11.0, 23.5)
#: A muscle counts as excited while its excitation exceeds this (1 % of maximal). The study's
#: pulses are 0 or their amplitude, so any threshold below the amplitude gives the same share.
EXCITED_THRESHOLD = 0.01
#: ... and as active while its active state sum_i Fpcsa_i R_i Af_i exceeds this (1 % of the
#: cross-section recruited and activated), which includes the activation's rise and decay.
ACTIVE_THRESHOLD = 0.01
#: CVODE's relative and absolute tolerance for the re-simulation: the winner tolerance, at which
#: the rates are converged (1e-8 and 1e-10 agree within 1e-5; at the engine's default 3e-5 the
#: converged winners' rates are 0.0-1.03 % below it; docs/validity.md).
DECOMPOSITION_TOLERANCE = WINNER_TOLERANCE
#: Sampling interval of the time series (s): on the converged winners the sampled rates agree
#: with the task's own integrals within 3e-5 and the sampled work within 2e-4 J (docs/validity.md).
OUTPUT_INTERVAL_S = 1e-3
#: The muscles whose fascicle length and velocity ranges are reported.
FASCICLE_MUSCLES = QUADRICEPS
#: The fascicle's effective mass is half the muscle's (plugin/include/vo2sim/Tsianos2012Muscle.h).
_FASCICLE_MASS_FRACTION = 0.5


@dataclasses.dataclass(frozen=True)
class TermRates:
    """Metabolic rates per term, means over the averaging cycle (W)."""
    activation_W: float
    cross_bridge_W: float
    recovery_W: float

    @property
    def total_W(self) -> float:
        return self.activation_W + self.cross_bridge_W + self.recovery_W


@dataclasses.dataclass(frozen=True)
class MuscleDecomposition:
    """One muscle over the averaging cycle."""
    code: str
    group: str                                  #: the model's: extensor | flexor
    metabolic_rate_W: float                     #: the task's integral
    metabolic: TermRates                        #: the task's integrals per term
    slow: TermRates                             #: from the replay's samples
    fast: TermRates
    replay_metabolic_rate_W: float              #: the replay's own energy integral (checks it reproduces the task)
    active_work_J: float                        #: the task's integral: the active contractile element, net
    active_work_positive_J: float               #: sampled: integral of max(-F_active v, 0)
    active_work_negative_J: float               #: sampled: integral of min(-F_active v, 0)
    passive_element_work_J: float               #: parallel elastic element (with its viscosity), net
    viscous_work_J: float                       #: its viscous part, -integral(eta F0 V v) (<= 0)
    fascicle_work_positive_J: float             #: the whole contractile element, F_CE (active + parallel)
    fascicle_work_negative_J: float
    musculotendon_work_J: float                 #: the task's integral: work done on the leg, net
    musculotendon_work_positive_J: float        #: sampled: T r omega > 0
    musculotendon_work_negative_J: float
    tendon_energy_change_J: float               #: strain energy at the cycle's end minus its start
    tendon_energy_returned_J: float             #: sum of the decreases of the strain energy (elastic recoil)
    fascicle_kinetic_energy_change_J: float
    #: Metabolic energy spent while the muscle's knee moment opposes the knee's motion
    #: (r omega < 0): with a flexing moment while the knee extends, and with an extending one
    #: while it flexes.
    antagonist_energy_J: float
    braking_energy_J: float
    opposing_musculotendon_work_J: float        #: its work on the leg meanwhile (<= 0)
    excitation_amplitude: float                 #: largest excitation in the cycle (0..1)
    excited_fraction: float                     #: share of the cycle with excitation > EXCITED_THRESHOLD
    active_fraction: float                      #: share with active state > ACTIVE_THRESHOLD
    fascicle_length_range_L0: Tuple[float, float]
    fascicle_velocity_range_L0_per_s: Tuple[float, float]

    @property
    def opposing_energy_J(self) -> float:
        """Co-contraction: all the energy spent while the moment opposes the motion."""
        return self.antagonist_energy_J + self.braking_energy_J


@dataclasses.dataclass(frozen=True)
class LoadDecomposition:
    """One simulation (a load's winner) over its averaging cycle.

    Energies and works are per cycle (J); ``period_s`` converts. Efficiencies are over the
    cycle's metabolic energy ``metabolic_rate_W * period_s``:
    ``ergometer_efficiency`` = power the ergometer absorbs / metabolic rate;
    ``knee_net_efficiency`` = the muscles' net work on the leg / metabolic energy (the ergometer's
    work plus the change of the leg's mechanical energy);
    ``knee_positive_efficiency`` = positive work of the muscles' net knee moment / metabolic energy;
    ``muscle_positive_efficiency`` = the active elements' positive work / metabolic energy."""
    load_W: float
    period_s: float
    averaging_cycle: int
    movement_error_deg2s: float
    acceptable: bool
    knee_angle_range_deg: Tuple[float, float]   #: over the cycle (180 = straight)
    knee_speed_range_deg_s: Tuple[float, float]  #: + = extension
    metabolic_rate_W: float                     #: the task's integral, all muscles
    metabolic: TermRates                        #: ... per term
    slow_W: float                               #: all muscles' slow fibres (replay)
    fast_W: float
    quadriceps_metabolic_rate_W: float
    vo2_knee_extensors_L_min: float             #: the study's conversion (models/experimental/vo2_conversion.json)
    ergometer_mean_power_W: float
    ergometer_work_J: float
    mechanical_energy_change_J: float           #: the leg's kinetic + gravitational energy, end minus start
    musculotendon_work_J: float                 #: all muscles' net work on the leg (the task's integrals)
    knee_work_positive_J: float                 #: of the net muscle moment: integral of max(M omega, 0)
    knee_work_negative_J: float
    co_contraction_energy_J: float              #: all muscles' opposing energy
    antagonist_energy_J: float                  #: flexing moments while the knee extends
    braking_energy_J: float                     #: extending moments while the knee flexes
    unexcited_musculotendon_work_J: float       #: muscles never excited: passive tissue only
    passive_element_work_J: float               #: all parallel elastic elements, net
    viscous_work_J: float                       #: their viscous part (<= 0: dissipated)
    tendon_energy_returned_J: float             #: all tendons' elastic recoil
    ergometer_efficiency: float
    knee_net_efficiency: float
    knee_positive_efficiency: float
    muscle_positive_efficiency: float
    tolerance: float                            #: CVODE tolerance of the re-simulation
    muscles: Dict[str, MuscleDecomposition]

    @property
    def metabolic_energy_J(self) -> float:
        return self.metabolic_rate_W * self.period_s


def decompose(task, parameters, load_W: float, *, num_cycles: int = 4, averaging_cycle: int = -1,
              tolerance: float = DECOMPOSITION_TOLERANCE,
              output_interval_s: float = OUTPUT_INTERVAL_S) -> LoadDecomposition:
    """Simulate a parameter set (39 values, or the quadriceps' 12) at ``load_W`` and decompose its
    averaging cycle (see the module docstring). ``tolerance`` is CVODE's relative and absolute
    tolerance for the simulation and the replays."""
    p = task.full_parameters(parameters)
    r = task.simulate(p, load_W=load_W, num_cycles=num_cycles, averaging_cycle=averaging_cycle,
                      output_interval_s=output_interval_s, relative_tolerance=tolerance, absolute_tolerance=tolerance)
    return decompose_result(task, r, p, tolerance=tolerance)


def _window(t: np.ndarray, k: int, T: float) -> np.ndarray:
    """Indices of the samples of cycle k, both ends included."""
    return np.flatnonzero((t >= k * T - 1e-9) & (t <= (k + 1) * T + 1e-9))


def _integral(t: np.ndarray, y: np.ndarray) -> float:
    """Trapezoid rule over the samples."""
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _positive_negative(t: np.ndarray, power: np.ndarray) -> Tuple[float, float]:
    return _integral(t, np.maximum(power, 0.0)), _integral(t, np.minimum(power, 0.0))


def _replay(muscle, excitation, time_s: np.ndarray, length_m: np.ndarray, tolerance: float) -> dict:
    """The muscle alone on the task's musculotendon length (linear between the samples), from
    rest at its initial length as in the task, sampled on the task's grid."""
    exp = _core.MuscleExperiment(muscle, excitation, _core.LengthTrajectory.sampled(time_s, length_m))
    dt = float(time_s[1] - time_s[0])
    settings = _core.IntegratorSettings(relative_tolerance=tolerance, absolute_tolerance=tolerance)
    tr = exp.simulate(float(time_s[-1]), dt, settings)
    if tr.time_s.shape != time_s.shape or np.max(np.abs(tr.time_s - time_s)) > 1e-9:
        raise _core.InvalidParameterError("decomposition: the replay's samples do not fall on the task's")
    return tr


def decompose_result(task, result, parameters, *, tolerance: float = DECOMPOSITION_TOLERANCE) -> LoadDecomposition:
    """Decompose a finished :class:`vo2sim.TaskResult` of the pulse ``parameters`` (its time
    series at a uniform ``output_interval_s`` > 0, 1e-3 s recommended). ``tolerance``: the
    replays' CVODE tolerance."""
    p = task.full_parameters(parameters)
    t = np.asarray(result.time_s)
    if t.size < 3 or np.ptp(np.diff(t)) > 1e-9:
        raise _core.InvalidParameterError("decomposition: the result needs uniform time series "
                                          "(simulate with output_interval_s > 0, 1e-3 recommended)")
    T = task.period_s
    k = result.averaging_cycle
    w = _window(t, k, T)
    tw = t[w]
    q = to_knee_angle_rad(result.knee_angle_deg)
    omega = np.radians(np.asarray(result.knee_speed_deg_s))[w]  # rad/s, + = extension
    kin = _core.LegKinematics(task.model)
    muscles: Dict[str, MuscleDecomposition] = {}
    net_knee_power = np.zeros(tw.size)
    for i, code in enumerate(task.muscle_codes):
        muscles[code], mt_power = _muscle(task, i, code, result.per_muscle[code], p[3 * i:3 * i + 3], kin, t, q, w,
                                          omega, tolerance)
        net_knee_power += mt_power
    E = TermRates(result.activation_W, result.cross_bridge_W, result.recovery_W)
    energy = result.metabolic_rate_W * T
    quadriceps = sum(muscles[c].metabolic_rate_W for c in QUADRICEPS if c in muscles)
    knee_positive, knee_negative = _positive_negative(tw, net_knee_power)
    error = float(result.movement_error_deg2s_per_cycle[k])
    return LoadDecomposition(
        load_W=result.ergometer_load_W, period_s=T, averaging_cycle=k, movement_error_deg2s=error,
        acceptable=bool(error <= ERROR_LIMIT_DEG2S),
        knee_angle_range_deg=(float(np.min(result.knee_angle_deg[w])), float(np.max(result.knee_angle_deg[w]))),
        knee_speed_range_deg_s=(float(np.min(result.knee_speed_deg_s[w])), float(np.max(result.knee_speed_deg_s[w]))),
        metabolic_rate_W=result.metabolic_rate_W, metabolic=E,
        slow_W=sum(m.slow.total_W for m in muscles.values()), fast_W=sum(m.fast.total_W for m in muscles.values()),
        quadriceps_metabolic_rate_W=quadriceps,
        vo2_knee_extensors_L_min=vo2_from_rates(result.metabolic_rate_W, quadriceps)[1],
        ergometer_mean_power_W=result.ergometer_mean_power_W,
        ergometer_work_J=float(result.cycle_ergometer_work_J[k]),
        mechanical_energy_change_J=float(result.cycle_mechanical_energy_change_J[k]),
        musculotendon_work_J=result.musculotendon_work_J,
        knee_work_positive_J=knee_positive, knee_work_negative_J=knee_negative,
        co_contraction_energy_J=sum(m.opposing_energy_J for m in muscles.values()),
        antagonist_energy_J=sum(m.antagonist_energy_J for m in muscles.values()),
        braking_energy_J=sum(m.braking_energy_J for m in muscles.values()),
        unexcited_musculotendon_work_J=sum(m.musculotendon_work_J for m in muscles.values()
                                           if m.excitation_amplitude <= 0.0),
        passive_element_work_J=sum(m.passive_element_work_J for m in muscles.values()),
        viscous_work_J=sum(m.viscous_work_J for m in muscles.values()),
        tendon_energy_returned_J=sum(m.tendon_energy_returned_J for m in muscles.values()),
        ergometer_efficiency=result.ergometer_mean_power_W / result.metabolic_rate_W,
        knee_net_efficiency=result.musculotendon_work_J / energy,
        knee_positive_efficiency=knee_positive / energy,
        muscle_positive_efficiency=sum(m.active_work_positive_J for m in muscles.values()) / energy,
        tolerance=tolerance, muscles=muscles)


def _muscle(task, i: int, code: str, m, pulse, kin, t, q, w, omega, tolerance):
    """One muscle's decomposition, and its power on the leg over the cycle's samples (W)."""
    T = task.period_s
    tw = t[w]
    mu = task._core.muscle(i)
    L0, L0T = mu.L0_m, mu.tendon_length_at_F0_m
    length = kin.calc_path_lengths(code, q)
    arm = kin.calc_moment_arms(code, q)[w]  # m, + = extension
    tr = _replay(mu, _core.Excitation.pulse(float(pulse[0]), float(pulse[1]), float(pulse[2]), T), t, length, tolerance)
    series = {name: np.asarray(getattr(m, name))[w] for name in (
        "fascicle_velocity_L0_per_s", "fascicle_length_norm", "tendon_force_N", "active_force_N", "fiber_force_N",
        "excitation", "activation")}
    v = series["fascicle_velocity_L0_per_s"] * L0  # m/s, + = lengthening
    # Powers (W): on the leg T r omega = -T dL/dt; of the active element -F_active v; of the
    # parallel element (with its viscosity) -(F_CE - F_active) v.
    mt_power = series["tendon_force_N"] * arm * omega
    active_power = -series["active_force_N"] * v
    passive_power = -(series["fiber_force_N"] - series["active_force_N"]) * v
    # PE1's viscous force eta F0 V (V in L0/s) acts while F_CE is not clipped at 0
    # (docs/muscle_model.md, "parallel elastic").
    viscous_power = np.where(series["fiber_force_N"] > 0,
                             -mu.fiber_types.tissue.eta * mu.F0_N * series["fascicle_velocity_L0_per_s"] * v, 0.0)
    tendon_norm = (length[w] - series["fascicle_length_norm"] * L0) / L0T
    strain = np.asarray(mu.fiber_types.tissue.calc_tendon_strain_energy(tendon_norm)) * mu.F0_N * L0T  # J
    kinetic = 0.5 * _FASCICLE_MASS_FRACTION * mu.mass_kg * v ** 2
    rate = tr.metabolic_rate_W[w]
    e = tr.metabolic_energy_J
    # Shares of the cycle: each sample but the last stands for the interval after it.
    shares = slice(0, tw.size - 1)
    per_type = [TermRates(*(_integral(tw, getattr(tr, f"{term}_rate_{kind}_W")[w]) / T
                            for term in ("activation", "cross_bridge", "recovery")))
                for kind in ("slow", "fast")]
    active_pos, active_neg = _positive_negative(tw, active_power)
    fascicle_pos, fascicle_neg = _positive_negative(tw, active_power + passive_power)
    mt_pos, mt_neg = _positive_negative(tw, mt_power)
    L, V = series["fascicle_length_norm"], series["fascicle_velocity_L0_per_s"]
    d = MuscleDecomposition(
        code=code, group=task.model.muscle(code)["group"], metabolic_rate_W=m.metabolic_rate_W,
        metabolic=TermRates(m.activation_W, m.cross_bridge_W, m.recovery_W),
        slow=per_type[0], fast=per_type[1],
        replay_metabolic_rate_W=float(e[w[-1]] - e[w[0]]) / T,
        active_work_J=m.active_work_J, active_work_positive_J=active_pos, active_work_negative_J=active_neg,
        passive_element_work_J=_integral(tw, passive_power), viscous_work_J=_integral(tw, viscous_power),
        fascicle_work_positive_J=fascicle_pos, fascicle_work_negative_J=fascicle_neg,
        musculotendon_work_J=m.musculotendon_work_J,
        musculotendon_work_positive_J=mt_pos, musculotendon_work_negative_J=mt_neg,
        tendon_energy_change_J=float(strain[-1] - strain[0]),
        tendon_energy_returned_J=float(-np.sum(np.minimum(np.diff(strain), 0.0))),
        fascicle_kinetic_energy_change_J=float(kinetic[-1] - kinetic[0]),
        antagonist_energy_J=_integral(tw, np.where((arm < 0) & (omega > 0), rate, 0.0)),
        braking_energy_J=_integral(tw, np.where((arm > 0) & (omega < 0), rate, 0.0)),
        opposing_musculotendon_work_J=_integral(tw, np.where(arm * omega < 0, mt_power, 0.0)),
        excitation_amplitude=float(np.max(series["excitation"])),
        excited_fraction=float(np.mean(series["excitation"][shares] > EXCITED_THRESHOLD)),
        active_fraction=float(np.mean(series["activation"][shares] > ACTIVE_THRESHOLD)),
        fascicle_length_range_L0=(float(L.min()), float(L.max())),
        fascicle_velocity_range_L0_per_s=(float(V.min()), float(V.max())))
    return d, mt_power


# -- a run's results ---------------------------------------------------------------------------------

def has_decomposition_loads(doc: dict, loads_W: Sequence[float] = DECOMPOSITION_LOADS_W) -> bool:
    """Whether a results document (``vo2sim predict``'s results.json) holds every load of ``loads_W``."""
    have = {l["load_W"] for l in doc.get("loads", [])}
    return all(any(abs(h - w) < 1e-9 for h in have) for w in loads_W)


def decompose_results(doc: dict, task=None, loads_W: Sequence[float] = DECOMPOSITION_LOADS_W,
                      tolerance: float = DECOMPOSITION_TOLERANCE) -> List[LoadDecomposition]:
    """Decompose the winners of a results document at ``loads_W`` (each re-simulated with the
    run's cycle count; ``task`` default: :func:`vo2sim.predict.documents.task_for_results`). The Tsianos 2012 terms are
    decomposed whatever energetics the run minimized."""
    if not has_decomposition_loads(doc, loads_W):
        raise _core.InvalidParameterError(
            f"decomposition: invalid results: loads {[l['load_W'] for l in doc.get('loads', [])]} do not include "
            f"{list(loads_W)} W")
    task = task if task is not None else task_for_results(doc)
    by_load = {l["load_W"]: l for l in doc["loads"]}
    out = []
    for w in loads_W:
        load = by_load[min(by_load, key=lambda h: abs(h - w))]
        out.append(decompose(task, load["parameters"], load["load_W"], num_cycles=doc["settings"]["num_cycles"],
                             tolerance=tolerance))
    return out


def measured_thigh_vo2(load_W: float) -> Optional[Tuple[float, str]]:
    """The measured thigh VO2 (L/min) at a load, for a check only: a measured mean at that load,
    else the linear interpolation between the means of one source that bracket it
    (models/experimental/thigh_vo2_knee_extension.csv); None outside the measured loads."""
    data = load_thigh_vo2_data()
    for d in data:
        if abs(d["load_W"] - load_W) < 1e-9:
            return d["vo2_L_min"], f"measured at {d['load_W']:g} W ({d['source'].split(' J ')[0]})"
    for src in sorted({d["source"] for d in data}):
        pts = sorted((d["load_W"], d["vo2_L_min"]) for d in data if d["source"] == src)
        for (a, va), (b, vb) in zip(pts, pts[1:]):
            if a < load_W < b:
                return (va + (vb - va) * (load_W - a) / (b - a),
                        f"interpolated between {a:g} and {b:g} W ({src.split(' J ')[0]})")
    return None


def delta_efficiency(low: LoadDecomposition, high: LoadDecomposition, nominal: bool = False) -> float:
    """Delta efficiency between two loads: the rise of the power the ergometer absorbs (or, with
    ``nominal``, of the nominal load) over the rise of the metabolic rate."""
    dP = (high.load_W - low.load_W) if nominal else (high.ergometer_mean_power_W - low.ergometer_mean_power_W)
    return dP / (high.metabolic_rate_W - low.metabolic_rate_W)


# -- tables (rows of strings, rendered as HTML by the report and as Markdown by the script) ----------

def _f(x: float, digits: int = 1) -> str:
    text = f"{x:.{digits}f}"
    return text.lstrip("-") if float(text) == 0 else text  # no "-0.00"


def summary_rows(decs: Sequence[LoadDecomposition], reported_W: Optional[Sequence[Optional[float]]] = None
                 ) -> Tuple[List[str], List[List[str]]]:
    """(header, rows): one column per load; energies per cycle of 1 period (J = W s over 1 s)."""
    head = ["quantity"] + [f"{d.load_W:g} W" for d in decs]
    rows: List[List[str]] = []

    def row(name, values):
        rows.append([name] + list(values))

    if reported_W is not None:
        row("metabolic rate as the search saw it (W, at its tolerance)",
            ["-" if v is None else _f(v, 2) for v in reported_W])
    row(f"metabolic rate (W, re-simulated at tolerance {decs[0].tolerance:g})",
        [_f(d.metabolic_rate_W, 2) for d in decs])
    row("movement error (deg^2 s)", [_f(d.movement_error_deg2s, 2) for d in decs])
    row("knee angle range (deg)", [f"{_f(d.knee_angle_range_deg[0])} to {_f(d.knee_angle_range_deg[1])}" for d in decs])
    row("knee speed range (deg/s)", [f"{_f(d.knee_speed_range_deg_s[0], 0)} to {_f(d.knee_speed_range_deg_s[1], 0)}"
                                     for d in decs])
    row("activation (W)", [_f(d.metabolic.activation_W) for d in decs])
    row("cross-bridge (W)", [_f(d.metabolic.cross_bridge_W) for d in decs])
    row("recovery (W)", [_f(d.metabolic.recovery_W) for d in decs])
    row("slow fibres (W)", [_f(d.slow_W) for d in decs])
    row("fast fibres (W)", [_f(d.fast_W) for d in decs])
    row("quadriceps (W)", [_f(d.quadriceps_metabolic_rate_W) for d in decs])
    row("knee-extensor VO2 (L/min)", [_f(d.vo2_knee_extensors_L_min, 3) for d in decs])
    check = [measured_thigh_vo2(d.load_W) for d in decs]
    row("measured thigh VO2 (L/min, a check)", ["-" if c is None else _f(c[0], 3) for c in check])
    row("ergometer absorbs (W)", [_f(d.ergometer_mean_power_W, 2) for d in decs])
    row("muscles' net work on the leg (J)", [_f(d.musculotendon_work_J, 2) for d in decs])
    row("leg's mechanical energy change (J)", [_f(d.mechanical_energy_change_J, 3) for d in decs])
    row("knee: positive / negative work of the muscle moment (J)",
        [f"{_f(d.knee_work_positive_J, 2)} / {_f(d.knee_work_negative_J, 2)}" for d in decs])
    row("active elements: positive / negative work (J)",
        [f"{_f(sum(m.active_work_positive_J for m in d.muscles.values()), 2)} / "
         f"{_f(sum(m.active_work_negative_J for m in d.muscles.values()), 2)}" for d in decs])
    row("parallel elastic elements: net work (J)", [_f(d.passive_element_work_J, 3) for d in decs])
    row("... of which their viscosity (J)", [_f(d.viscous_work_J, 3) for d in decs])
    row("tendons: elastic energy returned (J)", [_f(d.tendon_energy_returned_J, 2) for d in decs])
    row("unexcited muscles: net work on the leg (J)", [_f(d.unexcited_musculotendon_work_J, 3) for d in decs])
    row("co-contraction energy (J): flexing moments in extension / extending in flexion",
        [f"{_f(d.antagonist_energy_J, 2)} / {_f(d.braking_energy_J, 2)}" for d in decs])
    row("co-contraction share of the metabolic energy",
        [f"{100 * d.co_contraction_energy_J / d.metabolic_energy_J:.1f} %" for d in decs])
    row("efficiency: ergometer power / metabolic rate", [_f(d.ergometer_efficiency, 3) for d in decs])
    row("efficiency: net knee work / metabolic energy", [_f(d.knee_net_efficiency, 3) for d in decs])
    row("efficiency: positive knee work / metabolic energy", [_f(d.knee_positive_efficiency, 3) for d in decs])
    row("efficiency: active elements' positive work / metabolic energy",
        [_f(d.muscle_positive_efficiency, 3) for d in decs])
    return head, rows


def muscle_rows(d: LoadDecomposition) -> Tuple[List[str], List[List[str]]]:
    """(header, rows) for one load: every muscle excited or spending energy, then the others summed."""
    head = ["muscle", "rate (W)", "activation", "cross-bridge", "recovery", "slow", "fast",
            "active work +/- (J)", "work on the leg (J)", "co-contraction (J)", "excited (share, amplitude)",
            "active (share)"]
    rows = []
    rest = [m for m in d.muscles.values() if m.excitation_amplitude <= 0.0 and m.metabolic_rate_W <= 0.0]
    for m in d.muscles.values():
        if any(m.code == r.code for r in rest):
            continue
        rows.append([m.code, _f(m.metabolic_rate_W, 2), _f(m.metabolic.activation_W, 2),
                     _f(m.metabolic.cross_bridge_W, 2), _f(m.metabolic.recovery_W, 2), _f(m.slow.total_W, 2),
                     _f(m.fast.total_W, 2),
                     f"{_f(m.active_work_positive_J, 2)} / {_f(m.active_work_negative_J, 2)}",
                     _f(m.musculotendon_work_J, 2), _f(m.opposing_energy_J, 2),
                     f"{m.excited_fraction:.3f} at {m.excitation_amplitude:.2f}", f"{m.active_fraction:.3f}"])
    if rest:
        rows.append([f"{len(rest)} unexcited ({' '.join(m.code for m in rest)})", "0", "0", "0", "0", "0", "0",
                     "0 / 0", _f(sum(m.musculotendon_work_J for m in rest), 3), "0", "0", "0"])
    return head, rows


def fascicle_rows(decs: Sequence[LoadDecomposition], codes: Sequence[str] = FASCICLE_MUSCLES
                  ) -> Tuple[List[str], List[List[str]]]:
    """(header, rows): fascicle length (L0) and velocity (L0/s, negative shortening) ranges."""
    head = (["muscle"] + [f"{d.load_W:g} W: length (L0)" for d in decs] +
            [f"{d.load_W:g} W: velocity (L0/s)" for d in decs])
    rows = []
    for c in codes:
        ls = [d.muscles[c].fascicle_length_range_L0 for d in decs]
        vs = [d.muscles[c].fascicle_velocity_range_L0_per_s for d in decs]
        rows.append([c] + [f"{_f(a, 2)} to {_f(b, 2)}" for a, b in ls + vs])
    return head, rows


def increment_rows(decs: Sequence[LoadDecomposition]) -> Tuple[List[str], List[List[str]]]:
    """(header, rows): what each step up in load adds, per term and per quadriceps muscle (W),
    and the delta efficiencies."""
    pairs = list(zip(decs, decs[1:]))
    head = ["change"] + [f"{a.load_W:g} to {b.load_W:g} W" for a, b in pairs]
    rows = [["metabolic rate (W)"] + [f"{b.metabolic_rate_W - a.metabolic_rate_W:+.1f}" for a, b in pairs]]
    for term in ("activation_W", "cross_bridge_W", "recovery_W"):
        rows.append([f"{term[:-2].replace('_', '-')} (W)"] +
                    [f"{getattr(b.metabolic, term) - getattr(a.metabolic, term):+.1f}" for a, b in pairs])
    rows.append(["slow fibres (W)"] + [f"{b.slow_W - a.slow_W:+.1f}" for a, b in pairs])
    rows.append(["fast fibres (W)"] + [f"{b.fast_W - a.fast_W:+.1f}" for a, b in pairs])
    for c in QUADRICEPS:
        rows.append([f"{c} (W)"] + [f"{b.muscles[c].metabolic_rate_W - a.muscles[c].metabolic_rate_W:+.1f}"
                                    for a, b in pairs])
    rows.append(["co-contraction (W)"] + [f"{(b.co_contraction_energy_J - a.co_contraction_energy_J) / a.period_s:+.1f}"
                                          for a, b in pairs])
    rows.append(["ergometer absorbs (W)"] + [f"{b.ergometer_mean_power_W - a.ergometer_mean_power_W:+.2f}"
                                             for a, b in pairs])
    rows.append(["delta efficiency: absorbed power"] + [f"{delta_efficiency(a, b):.3f}" for a, b in pairs])
    rows.append(["delta efficiency: nominal load"] + [f"{delta_efficiency(a, b, nominal=True):.3f}" for a, b in pairs])
    return head, rows


def _inside_residual_J(m: MuscleDecomposition) -> float:
    """A muscle's work on the leg less what its elements account for (J)."""
    return m.musculotendon_work_J - (m.active_work_J + m.passive_element_work_J - m.tendon_energy_change_J
                                     - m.fascicle_kinetic_energy_change_J)


def check_rows(decs: Sequence[LoadDecomposition]) -> Tuple[List[str], List[List[str]]]:
    """(header, rows): how well the decomposition's parts reproduce the simulation's own integrals."""
    head = ["check"] + [f"{d.load_W:g} W" for d in decs]

    def rel(a, b):
        return f"{(a - b) / b:+.1e}" if b else f"{a - b:+.1e} W"

    rows = [
        ["replayed muscles' rate / the task's, - 1"] +
        [rel(sum(m.replay_metabolic_rate_W for m in d.muscles.values()), d.metabolic_rate_W) for d in decs],
        ["slow + fast (sampled) / the task's rate, - 1"] + [rel(d.slow_W + d.fast_W, d.metabolic_rate_W) for d in decs],
        ["net knee work (sampled) - the task's (J)"] +
        [f"{d.knee_work_positive_J + d.knee_work_negative_J - d.musculotendon_work_J:+.1e}" for d in decs],
        ["muscles' work - ergometer - mechanical energy change (J)"] +
        [f"{d.musculotendon_work_J - d.ergometer_work_J - d.mechanical_energy_change_J:+.1e}" for d in decs],
        ["largest muscle: work on the leg - (active + parallel - tendon and fascicle energy change) (J)"] +
        [f"{max((_inside_residual_J(m) for m in d.muscles.values()), key=abs):+.1e}" for d in decs],
    ]
    return head, rows


def searched_tolerance(doc: dict) -> float:
    """The CVODE tolerance a results document's search simulated at: its search_tolerance (a
    converged run's), else its engine's, else the engine's default."""
    st = doc["settings"]
    return st.get("search_tolerance") or st.get("task_engine", {}).get("relative_tolerance", task_default_tolerance())


def tolerance_rows(doc: dict, task=None, tolerances: Sequence[float] = (DECOMPOSITION_TOLERANCE, 1e-10)
                   ) -> Tuple[List[str], List[List[str]]]:
    """(header, rows): every winner of a results document re-simulated at the tolerance its search
    simulated at (the run's search_tolerance, else its engine's) and at ``tolerances`` (metabolic
    rate in W, movement error in deg^2 s), and the search's rate's shortfall from the tightest."""
    task = task if task is not None else task_for_results(doc)
    searched = searched_tolerance(doc)
    tols = [searched] + [t for t in tolerances if t != searched]
    head = ["load (W)", "the search's rate (W)"] + [f"rate, error at {t:g}" for t in tols] + \
        [f"search's below {tols[-1]:g}"]
    rows = []
    for load in doc["loads"]:
        reported = search_rate_W(load)
        cells = [f"{load['load_W']:g}", _f(reported, 2)]
        rate = None
        for t in tols:
            r = task.simulate(np.asarray(load["parameters"], dtype=float), load_W=load["load_W"],
                              num_cycles=doc["settings"]["num_cycles"], output_interval_s=0,
                              relative_tolerance=t, absolute_tolerance=t)
            rate = r.metabolic_rate_W
            cells.append(f"{_f(rate, 3)}, {_f(r.movement_error_deg2s_per_cycle[r.averaging_cycle], 3)}")
        cells.append(f"{100 * (rate - reported) / rate:.2f} %")
        rows.append(cells)
    return head, rows


def task_default_tolerance() -> float:
    """The knee task's default CVODE relative tolerance (the engine's, vo2sim.task.DEFAULT_SETTINGS)."""
    from ..task import DEFAULT_SETTINGS
    return DEFAULT_SETTINGS["relative_tolerance"]
