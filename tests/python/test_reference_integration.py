"""CVODE against an independent fixed-step integration written here: classical Runge-Kutta 4
with a 4 microsecond step on the model's right-hand side (vo2sim.Tsianos2012Muscle.calc_derivatives).
Tendon force must agree within 1e-4 relative (to max(F, 0.1 F0)).

(An implicit variable-step reference such as SciPy's Radau is a poor judge here: the model's
right-hand side switches branches (rise/fall time constants, sag), and Radau's error estimate
converges only slowly through those switches.)"""
import numpy as np

import vo2sim


def rk4_force(core, u, lmt, t_out, h):
    y = core.calc_resting_state(lmt)
    f = lambda yy: core.calc_derivatives(u, lmt, yy)  # noqa: E731
    forces = [core.calc_outputs(u, lmt, y).tendon_force_N]
    t = 0.0
    for t_next in t_out[1:]:
        n = int(round((t_next - t) / h))
        dt = (t_next - t) / n
        for _ in range(n):
            k1 = f(y)
            k2 = f(y + 0.5 * dt * k1)
            k3 = f(y + 0.5 * dt * k2)
            k4 = f(y + dt * k3)
            y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = t_next
        forces.append(core.calc_outputs(u, lmt, y).tendon_force_N)
    return np.array(forces)


def test_isometric_force_matches_runge_kutta_reference():
    vl = vo2sim.Muscle.from_table("VL")
    c = vl.core
    lmt = c.calc_isometric_musculotendon_length(0.7, 1.0)
    run = vl.simulate(vo2sim.Excitation.constant(0.7), vo2sim.LengthTrajectory.constant(lmt), 0.25, 0.01)
    ref = rk4_force(c, 0.7, lmt, run.time_s, 4e-6)
    scale = np.maximum(ref, 0.1 * c.F0_N)
    assert np.max(np.abs(run.tendon_force_N - ref) / scale) < 1e-4
