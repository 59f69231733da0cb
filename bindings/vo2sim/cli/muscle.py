"""``vo2sim muscle ...``: virtual experiments on one energetic muscle."""
from __future__ import annotations

import argparse
import os


import numpy as np

from ..muscle import Muscle, MuscleTrajectory
from .common import CliError, HelpFormatter, dumps, fmt, help_text, write_atomically


# -- muscle options ----------------------------------------------------------------------------

def _add_muscle_options(p: argparse.ArgumentParser) -> None:
    from .. import _core
    codes = _core.MuscleParameters.tsianos2016_codes()
    vl = _core.MuscleParameters.tsianos2016("VL")  # the defaults' example, read so that it cannot drift
    g = p.add_argument_group("muscle (defaults: the study's vastus lateralis, Table 1)")
    g.add_argument("--muscle", default="VL", metavar="CODE",
                   help="Tsianos & MacFadden 2016 Table 1 muscle: " + " ".join(codes))
    g.add_argument("--F0-N", type=float,
                   help=f"maximal isometric force (N; default: the muscle's Table 1 value, VL {vl.F0_N:g})")
    g.add_argument("--L0-m", type=float,
                   help=f"optimal fascicle length (m; default: the muscle's Table 1 value, VL {vl.L0_m:g})")
    g.add_argument("--tendon-slack-m", type=float,
                   help="tendon + aponeurosis slack length (m; default: the muscle's Table 1 value, "
                        f"VL {vl.tendon_slack_length_m:g})")
    g.add_argument("--slow-fraction", type=float,
                   help=help_text(f"PCSA fraction of slow fibers, 0..1 (default: the muscle's, VL "
                                  f"{vl.slow_fraction:g}: the study's 50 % slow)"))
    g.add_argument("--Ur", type=float,
                   help=f"excitation that recruits all motor units, (0, 1] (default: Virtual Muscle's {vl.Ur:g})")
    g.add_argument("--Lmax", type=float,
                   help="maximal fascicle length (L0), which places the passive element (default: from the "
                        "maximal path length by Virtual Muscle's rule)")
    g.add_argument("--path-length-max-m", type=float,
                   help="maximal musculotendon path length (m), gives Lmax (default: the muscle's gait2392 path, "
                        f"VL {vl.path_length_max_m:.4g}; muscles that also cross the hip or ankle have none: "
                        "give this or --Lmax)")
    g.add_argument("--tendon-ratio", type=float,
                   help="tendon length at F0 / slack length (default: Virtual Muscle's "
                        f"{vl.tendon_length_at_F0_over_slack:g})")
    m = p.add_argument_group("model options (docs/muscle_model.md, \"Documented choices\")")
    o, choices = _core.MuscleOptions(), _core.MuscleOptions.choices  # the C++ defaults and name tables
    m.add_argument("--recruitment", default=o.recruitment, choices=choices["recruitment"],
                   help="lumped: one unit per fiber type (Tsianos 2012, 9 states, fast); natural_discrete: "
                        "--units-per-type equal-PCSA motor units per type, recruited in order (the reference)")
    m.add_argument("--units-per-type", type=int, default=o.units_per_fiber_type,
                   help="motor units per fiber type with --recruitment natural_discrete")
    m.add_argument("--energetics", default="tsianos2012_human",
                   help="Tsianos 2012 coefficient set: built-in "
                        + ", ".join(_core.Tsianos2012Energetics.builtin_names())
                        + " (docs/human_energetics.md), or a JSON file")
    m.add_argument("--fiber-types", default=None, metavar="FILE.json",
                   help="fiber-type database JSON file (default: the built-in human VM 4.0.1 database)")
    m.add_argument("--activation-scaling", default=o.activation_scaling, choices=choices["activation_scaling"],
                   help="what scales the activation (ion-pumping) energy: af_at_optimal_length: Af at the "
                        "current firing but at L0 (pumping follows activation, not overlap); af_at_current_length: "
                        "Af at the fascicle's length; firing_rate: f_eff/fmax")
    m.add_argument("--lengthening", default=o.lengthening, choices=choices["lengthening"],
                   help="cross-bridge rate while lengthening: from_coefficients: the set's declared model; "
                        "linear_clamped: the shortening curve continued linearly, clamped at 0; linear_with_floor: "
                        "continued, held at a floor of 1/3 of the isometric rate")
    m.add_argument("--recovery", default=o.recovery, choices=choices["recovery"],
                   help="recovery energy: instantaneous: r x the initial energy at every instant (steady-state "
                        "averages); first_order_lag: lags it by the set's time constant (30 s in the built-in sets; for heat "
                        "time courses)")
    m.add_argument("--velocity-normalization", default=o.velocity_normalization,
                   choices=choices["velocity_normalization"],
                   help="velocity unit of the energy-rate curve: from_coefficients: the set's declared unit (the "
                        "human sets fix theirs); L0_per_s: L0/s; V05, Vmax: the fiber type's |V0.5|, |Vmax|")
    m.add_argument("--basal", action="store_true",
                   help="add the set's resting (basal) metabolic rate (default: the net cost of contraction)")


def _build_muscle(a: argparse.Namespace) -> Muscle:
    overrides = {}
    for arg, key in (("F0_N", "F0_N"), ("L0_m", "L0_m"), ("tendon_slack_m", "tendon_slack_length_m"),
                     ("slow_fraction", "slow_fraction"), ("Ur", "Ur"), ("Lmax", "Lmax"),
                     ("path_length_max_m", "path_length_max_m"),
                     ("tendon_ratio", "tendon_length_at_F0_over_slack")):
        v = getattr(a, arg)
        if v is not None:
            overrides[key] = v
    return Muscle.from_table(
        a.muscle, recruitment=a.recruitment, units_per_fiber_type=a.units_per_type,
        energetics=a.energetics, fiber_types=a.fiber_types,
        activation_scaling=a.activation_scaling, lengthening=a.lengthening,
        recovery=a.recovery, velocity_normalization=a.velocity_normalization,
        include_basal=a.basal, **overrides)


#: Each experiment's sampling interval of the time series when --output-interval-s is not given (s).
OUTPUT_INTERVAL_S = {"isometric": 1e-3, "isovelocity": 5e-4, "ramp": 1e-3, "workloop": 5e-4}


def _add_output_options(p: argparse.ArgumentParser, experiment: str) -> None:
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print the JSON summary (docs/cli.md) instead of the table")
    g.add_argument("--trajectory", metavar="FILE",
                   help="also write the time series to FILE (.csv or .npz) (default: not written)")
    g.add_argument("--output-interval-s", type=float, default=None,
                   help=f"sampling interval of the time series (s; default: {OUTPUT_INTERVAL_S[experiment]:g} "
                        f"for {experiment})")
    g.add_argument("--rtol", type=float, default=1e-6, help="CVODE relative tolerance")


def _write_trajectory(path: str, tr: MuscleTrajectory) -> None:
    import io
    arrays = tr.series()
    if path.endswith(".npz"):
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        write_atomically(path, buf.getvalue())
    elif path.endswith(".csv"):
        names = list(arrays)
        table = np.column_stack([arrays[n] for n in names])
        buf = io.StringIO()
        np.savetxt(buf, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
        write_atomically(path, buf.getvalue().encode())
    else:
        raise CliError(f"--trajectory {path}: the file name must end in .csv or .npz")


def _report(a: argparse.Namespace, tr: MuscleTrajectory) -> None:
    summary = tr.summary()
    if a.trajectory:
        _write_trajectory(a.trajectory, tr)
    if a.json:
        print(dumps(summary))
    else:
        _print_human(summary)


def _print_human(s: dict) -> None:
    skip = {"muscle", "protocol", "solver_stats", "per_fiber_type", "cycles", "window"}
    m = s["muscle"]
    print(f"{s['experiment']} experiment, muscle {m['name']}: F0 {m['F0_N']:.0f} N, "
          f"L0 {m['L0_m'] * 100:.1f} cm, mass {m['mass_kg'] * 1000:.0f} g, "
          f"{100 * m['slow_fraction']:.0f} % slow, energetics {m['energetics']}")
    for k, v in s.items():
        if k in skip:
            continue
        if isinstance(v, dict):
            print(f"  {k}:")
            for k2, v2 in v.items():
                print(f"    {k2:32s} {fmt(v2)}")
        else:
            print(f"  {k:34s} {fmt(v)}")
    if "per_fiber_type" in s:
        for t, d in s["per_fiber_type"].items():
            print(f"  {t}: " + ", ".join(f"{k} {fmt(v)}" for k, v in d.items()))


def _dt(a: argparse.Namespace, experiment: str) -> float:
    return a.output_interval_s if a.output_interval_s is not None else OUTPUT_INTERVAL_S[experiment]


# -- subcommands -------------------------------------------------------------------------------

def cmd_info(a):
    info = _build_muscle(a).info()
    print(dumps(info) if a.json else "\n".join(f"{k:28s} {fmt(v)}" for k, v in info.items()))


def cmd_isometric(a):
    mu = _build_muscle(a)
    _report(a, mu.isometric(excitation=a.excitation, fascicle_length_norm=a.fascicle_length_norm,
                            duration_s=a.duration_s, output_interval_s=_dt(a, "isometric"),
                            relative_tolerance=a.rtol))


def cmd_isovelocity(a):
    mu = _build_muscle(a)
    _report(a, mu.isovelocity(a.velocity_L0_per_s, excitation=a.excitation,
                              fascicle_length_norm=a.fascicle_length_norm,
                              excursion_L0=a.excursion_L0, hold_s=a.hold_s,
                              output_interval_s=_dt(a, "isovelocity"), relative_tolerance=a.rtol))


def cmd_ramp(a):
    mu = _build_muscle(a)
    _report(a, mu.ramp(excitation_start=a.excitation_start, excitation_end=a.excitation_end,
                       ramp_duration_s=a.ramp_duration_s,
                       fascicle_length_norm=a.fascicle_length_norm,
                       output_interval_s=_dt(a, "ramp"), relative_tolerance=a.rtol))


def cmd_workloop(a):
    mu = _build_muscle(a)
    _report(a, mu.workloop(frequency_Hz=a.frequency_Hz, amplitude_L0=a.amplitude_L0,
                           excitation=a.excitation, onset_phase=a.onset_phase, duty=a.duty,
                           cycles=a.cycles, fascicle_length_norm=a.fascicle_length_norm,
                           output_interval_s=_dt(a, "workloop"), relative_tolerance=a.rtol))


def cmd_curves(a):
    from ..reports.figures import muscle_curves
    written = muscle_curves.draw_all(a.out, quick=a.quick)
    if a.json:
        print(dumps({"figures": written}))
    else:
        print(f"wrote {len(written)} figures to {os.path.abspath(a.out)}:")
        for path in written:
            print(f"  {path}")




def add_parsers(sub) -> None:
    mp = sub.add_parser("muscle", help="virtual experiments on one energetic muscle",
                        description="Virtual experiments on one energetic muscle (docs/cli.md).",
                        formatter_class=HelpFormatter)
    msub = mp.add_subparsers(dest="experiment", required=True)

    def experiment(name, func, help_):
        p = msub.add_parser(name, help=help_, description=help_, formatter_class=HelpFormatter)
        _add_muscle_options(p)
        _add_output_options(p, name)
        p.set_defaults(func=func)
        return p.add_argument_group(f"{name} experiment")

    p = msub.add_parser("info", help="the muscle's parameters and derived quantities",
                        description="The muscle's parameters and derived quantities.", formatter_class=HelpFormatter)
    _add_muscle_options(p)
    p.add_argument("--json", action="store_true", help="print them as JSON instead of the table")
    p.set_defaults(func=cmd_info)

    g = experiment("isometric", cmd_isometric, "constant excitation at fixed length, from rest to steady state")
    g.add_argument("--excitation", type=float, default=1.0, help="excitation U, 0..1")
    g.add_argument("--fascicle-length-norm", type=float, default=1.0,
                   help="fascicle length once steady (L0), which fixes the musculotendon length")
    g.add_argument("--duration-s", type=float, default=1.5, help="simulated time from rest (s)")

    g = experiment("isovelocity", cmd_isovelocity,
                   "constant-velocity shortening (negative) or lengthening under constant excitation")
    g.add_argument("--velocity-L0-per-s", type=float, default=-1.0,
                   help="musculotendon velocity (L0/s), negative = shortening")
    g.add_argument("--excitation", type=float, default=1.0, help="constant excitation U, 0..1")
    g.add_argument("--fascicle-length-norm", type=float, default=1.0,
                   help="fascicle length at which the summary is taken (L0); the movement is centred on it")
    g.add_argument("--excursion-L0", type=float, default=0.3,
                   help="distance of the constant-velocity movement (L0)")
    g.add_argument("--hold-s", type=float, default=1.0,
                   help="isometric hold before the movement, while the excitation builds force (s)")

    g = experiment("ramp", cmd_ramp, "slow excitation ramp at fixed length: force vs excitation")
    g.add_argument("--excitation-start", type=float, default=0.0, help="excitation at the ramp's start, 0..1")
    g.add_argument("--excitation-end", type=float, default=1.0, help="excitation at the ramp's end, 0..1")
    g.add_argument("--ramp-duration-s", type=float, default=10.0,
                   help="duration of the linear rise (s), between holds at the start and end excitations")
    g.add_argument("--fascicle-length-norm", type=float, default=1.0,
                   help="steady fascicle length at the end excitation (L0), which fixes the musculotendon length")

    g = experiment("workloop", cmd_workloop, "sinusoidal length change with a periodic excitation pulse")
    g.add_argument("--frequency-Hz", type=float, default=1.0, help="cycle frequency (Hz)")
    g.add_argument("--amplitude-L0", type=float, default=0.25, help="musculotendon length amplitude (L0)")
    g.add_argument("--excitation", type=float, default=0.5, help="pulse height, 0..1")
    g.add_argument("--onset-phase", type=float, default=-0.05,
                   help="pulse onset, a fraction of the cycle in (-0.5, 0.5]; negative = before the length maximum")
    g.add_argument("--duty", type=float, default=0.5, help="pulse duration, a fraction of the cycle")
    g.add_argument("--cycles", type=int, default=4, help="cycles simulated; the summary covers the last")
    g.add_argument("--fascicle-length-norm", type=float, default=1.0,
                   help="passive fascicle length at the mean musculotendon length (L0)")

    p = msub.add_parser("curves", help="draw the model's characteristic curves as PNGs",
                        description="Draw the model's characteristic curves as PNGs (docs/muscle_model.md).",
                        formatter_class=HelpFormatter)
    p.add_argument("--out", required=True, help="output directory (created if missing)")
    p.add_argument("--quick", action="store_true", help="coarser curves, fewer motor units")
    p.add_argument("--json", action="store_true", help="print the written files as JSON")
    p.set_defaults(func=cmd_curves)
