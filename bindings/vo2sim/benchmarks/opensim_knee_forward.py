#!/usr/bin/env python3
"""OpenSim 4.6 reference forward simulation of the 13-muscle right-knee extension.

The baseline of ``vo2sim bench`` (opensim_ratio). OpenSim bundles its own Simbody, so this
script runs in its own process, started by path (``python .../opensim_knee_forward.py``), and
must never be imported together with vo2sim: importing it raises ImportError.

Setup (the OpenSim side of the comparison in docs/benchmarks.md, "The 13-muscle knee task:
`vo2sim bench`"):

* gait2392_thelen2003muscle.osim with every force removed except the 13 right
  knee muscles (Thelen2003Muscle);
* a PrescribedController giving each muscle a Constant excitation;
* all coordinates locked except knee_angle_r: hip_flexion_r = 70 deg
  (1.2217 rad), every other locked coordinate 0 (pelvis_ty included);
* knee_angle_r starts at -90 deg (90 deg flexion) with speed 0;
* activations set to the excitation, then model.equilibrateMuscles(state);
* gravity on (the model's default, -9.80665 m/s^2 in y);
* opensim.Manager integrates for --duration-s; only Manager.integrate() is
  timed (time.perf_counter), --repeats times from the same initial state, and
  the median wall time is reported.

Install: .venv/bin/pip install opensim   (PyPI wheel opensim 4.6, cp311 manylinux)
Usage:   .venv/bin/python bindings/vo2sim/benchmarks/opensim_knee_forward.py \
             --osim gait2392_thelen2003muscle.osim [--integrator cpodes] [--json]

The reported knee angle uses the study convention: 180 + degrees(knee_angle_r),
i.e. 180 = full extension, 90 = 90 deg flexion.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

if __name__ != "__main__":
    raise ImportError("opensim_knee_forward.py runs in its own process (OpenSim bundles its own Simbody); "
                      "start it by path, never import it")

KNEE_MUSCLES = (
    "vas_lat_r", "vas_int_r", "vas_med_r", "rect_fem_r",
    "semimem_r", "bifemlh_r", "bifemsh_r", "semiten_r",
    "grac_r", "tfl_r", "sar_r", "lat_gas_r", "med_gas_r",
)
FREE_COORDINATE = "knee_angle_r"
HIP_FLEXION_R_RAD = 1.2217          # 70 deg
KNEE_ANGLE_R_START_RAD = math.radians(-90.0)   # 90 deg flexion

INTEGRATORS = {
    # CLI name -> opensim.Manager.IntegratorMethod_<name>
    "rkmerson": "RungeKuttaMerson",
    "cpodes": "CPodes",
    "rk3": "RungeKutta3",
    "semiexplicit": "SemiExplicitEuler2",
}


def fail(msg: str) -> "NoReturn":  # noqa: F821
    print(f"knee_forward_sim: error: {msg}", file=sys.stderr)
    sys.exit(2)


@contextlib.contextmanager
def stdout_to_stderr():
    """Send everything written to fd 1 (OpenSim's logger, Simbody prints) to fd 2,
    so that --json output on stdout stays clean."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def build_model(osim, osim_path: Path, excitation: float):
    """Return (model, initial_state) for the seated knee-extension task."""
    model = osim.Model(str(osim_path))
    model.setUseVisualizer(False)

    # Keep only the 13 right-knee muscles.
    fs = model.updForceSet()
    names = [fs.get(i).getName() for i in range(fs.getSize())]
    missing = [m for m in KNEE_MUSCLES if m not in names]
    if missing:
        fail(f"muscles not found in {osim_path}: {', '.join(missing)}")
    for i in reversed(range(fs.getSize())):
        if fs.get(i).getName() not in KNEE_MUSCLES:
            fs.remove(i)
    if fs.getSize() != len(KNEE_MUSCLES):
        fail(f"expected {len(KNEE_MUSCLES)} forces after removal, got {fs.getSize()}")
    for i in range(fs.getSize()):
        cls = fs.get(i).getConcreteClassName()
        if cls != "Thelen2003Muscle":
            fail(f"{fs.get(i).getName()} is a {cls}, expected Thelen2003Muscle")

    # Constant excitation for every muscle.
    controller = osim.PrescribedController()
    controller.setName("constant_excitation")
    for name in KNEE_MUSCLES:
        controller.addActuator(osim.Muscle.safeDownCast(fs.get(name)))
        controller.prescribeControlForActuator(name, osim.Constant(excitation))
    model.addController(controller)

    # Coordinates: everything locked except the right knee.
    cs = model.updCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        name = c.getName()
        if name == FREE_COORDINATE:
            c.setDefaultValue(KNEE_ANGLE_R_START_RAD)
            c.setDefaultLocked(False)
        else:
            c.setDefaultValue(HIP_FLEXION_R_RAD if name == "hip_flexion_r" else 0.0)
            c.setDefaultLocked(True)
        c.setDefaultSpeedValue(0.0)

    state = model.initSystem()

    # Same settings in the state (defaults already applied; kept explicit).
    for i in range(cs.getSize()):
        c = cs.get(i)
        if c.getName() == FREE_COORDINATE:
            c.setLocked(state, False)
            c.setValue(state, KNEE_ANGLE_R_START_RAD, False)
        else:
            c.setLocked(state, False)
            c.setValue(state, HIP_FLEXION_R_RAD if c.getName() == "hip_flexion_r" else 0.0, False)
            c.setLocked(state, True)
        c.setSpeedValue(state, 0.0)
    model.assemble(state)

    muscles = model.getMuscles()
    for i in range(muscles.getSize()):
        muscles.get(i).setActivation(state, excitation)
    model.equilibrateMuscles(state)
    state.setTime(0.0)
    return model, state


def run(args) -> dict:
    try:
        with stdout_to_stderr():
            import opensim as osim  # noqa: PLC0415  (separate process only!)
    except Exception as exc:  # ImportError, or a broken shared library
        fail(f"cannot import opensim ({type(exc).__name__}: {exc}). "
             f"Install it with: {sys.executable} -m pip install opensim")

    osim_path = Path(args.osim).expanduser()
    if not osim_path.is_file():
        fail(f".osim model file not found: {osim_path}")
    if args.duration_s <= 0 or args.repeats < 1 or args.accuracy <= 0:
        fail("--duration-s and --accuracy must be > 0 and --repeats >= 1")
    if not 0.0 <= args.excitation <= 1.0:
        fail("--excitation must be in [0, 1]")

    method = getattr(osim.Manager, "IntegratorMethod_" + INTEGRATORS[args.integrator])

    with stdout_to_stderr():
        # OpenSim's logger otherwise creates ./opensim.log at its first message.
        osim.Logger.removeFileSink()
        # "error": hides the 20 "Couldn't find file '*.vtp'" mesh warnings.
        osim.Logger.setLevelString("error")
        model, init_state = build_model(osim, osim_path, args.excitation)
        knee = model.getCoordinateSet().get(FREE_COORDINATE)
        initial_knee_deg = 180.0 + math.degrees(knee.getValue(init_state))

        wall_times, cpu_times, finals, steps = [], [], [], []
        for _ in range(args.repeats):
            state = osim.State(init_state)
            state.setTime(0.0)
            manager = osim.Manager(model)
            manager.setIntegratorMethod(method)
            manager.setIntegratorAccuracy(args.accuracy)
            manager.initialize(state)
            t0, c0 = time.perf_counter(), time.thread_time()
            final = manager.integrate(args.duration_s)
            wall_times.append(time.perf_counter() - t0)
            # The integrating thread's CPU time: unlike the wall time, it does not count the
            # waits for a core on a shared machine.
            cpu_times.append(time.thread_time() - c0)
            finals.append(180.0 + math.degrees(knee.getValue(final)))
            steps.append(manager.getStatesTable().getNumRows() - 1)
            final_time = final.getTime()

    median = statistics.median(wall_times)
    median_cpu = statistics.median(cpu_times)
    return {
        "software": f"opensim {osim.__version__}",
        "opensim_build": osim.GetVersion(),
        "python": sys.version.split()[0],
        "model": str(osim_path),
        "integrator": INTEGRATORS[args.integrator],
        "accuracy": args.accuracy,
        "duration_s": args.duration_s,
        "final_time_s": final_time,
        "wall_time_s_median": median,
        "wall_times_s": wall_times,
        "real_time_factor": args.duration_s / median if median > 0 else float("inf"),
        "cpu_times_s": cpu_times,
        "real_time_factor_cpu": args.duration_s / median_cpu if median_cpu > 0 else float("inf"),
        "knee_angle_initial_deg": initial_knee_deg,
        "knee_angle_final_deg": finals[-1],
        "knee_angle_final_spread_deg": max(finals) - min(finals),
        # number of continuous state variables (q + u + z) of the system
        "num_states": init_state.getNY(),
        "n_q": init_state.getNQ(),
        "n_u": init_state.getNU(),
        "n_z": init_state.getNZ(),
        # steps recorded by the Manager (states table rows - 1) in the last repeat
        "num_steps": steps[-1],
        "excitation": args.excitation,
        "repeats": args.repeats,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--osim", required=True,
                   help="gait2392_thelen2003muscle.osim: gait2392 (Delp et al. 1990) with Thelen 2003 muscles, "
                        "distributed with OpenSim")
    p.add_argument("--duration-s", type=float, default=1.0, help="simulated time [s]")
    p.add_argument("--excitation", type=float, default=0.2,
                   help="constant excitation of all 13 muscles")
    p.add_argument("--integrator", choices=sorted(INTEGRATORS), default="rkmerson")
    p.add_argument("--accuracy", type=float, default=1e-5, help="integrator accuracy")
    p.add_argument("--repeats", type=int, default=3, help="timed repetitions")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)

    r = run(args)
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"{r['software']} {r['integrator']} acc={r['accuracy']:g} "
              f"excitation={r['excitation']:g}: {r['duration_s']:g} s simulated in "
              f"{r['wall_time_s_median']:.3f} s (median of {r['repeats']}: "
              + ", ".join(f"{t:.3f}" for t in r["wall_times_s"])
              + f"), real-time factor {r['real_time_factor']:.2f}; knee "
              f"{r['knee_angle_initial_deg']:.2f} -> {r['knee_angle_final_deg']:.2f} deg "
              f"(study convention, 180 = extended); {r['num_states']} states "
              f"(q={r['n_q']} u={r['n_u']} z={r['n_z']}), {r['num_steps']} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
