"""Figures of the leg model: moment arms (with OpenSim's when available), the muscles'
passive fascicle operating ranges over the task, and the task's inverse dynamics."""
from __future__ import annotations

import csv
import os
from typing import List, Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ...leg import Leg  # noqa: E402
from .muscle_curves import save_figure  # noqa: E402


def draw_moment_arms(out_dir: str, leg: Leg, opensim_csv: Optional[str] = None) -> str:
    angles = np.arange(60.0, 180.5, 1.0)
    g = leg.geometry(angles)
    ref = list(csv.DictReader(open(opensim_csv))) if opensim_csv and os.path.exists(opensim_csv) else None
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharex=True)
    for code, m in g.muscles.items():
        ax = axes[0] if m.moment_arm_m[60] > 0 else axes[1]
        line, = ax.plot(angles, 100 * m.moment_arm_m, label=code)
        if ref:
            a = [180 - float(r["knee_flexion_deg"]) for r in ref]
            ax.plot(a, [100 * float(r[f"{code}_ma_knee_m"]) for r in ref], "o", ms=3, color=line.get_color())
    for ax, title in zip(axes, ("extensors", "flexors")):
        ax.axvspan(90, 170, color="0.93", zorder=0)
        ax.set(xlabel="knee angle (deg, 180 = straight)", ylabel="moment arm (cm, + = extension)",
               title=f"{title}, hip flexion {leg.hip_flexion_deg:g} deg" + (" (dots: OpenSim 4.6)" if ref else ""))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, out_dir, "knee_moment_arms.png")


def draw_fascicle_ranges(out_dir: str, leg: Leg) -> str:
    angles = np.arange(60.0, 180.5, 1.0)
    g = leg.geometry(angles)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for code, m in g.muscles.items():
        ax.plot(angles, m.fascicle_length_norm, label=code, ls="-" if m.moment_arm_m[60] > 0 else "--")
    ax.axvspan(90, 170, color="0.93", zorder=0, label="task range")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set(xlabel="knee angle (deg, 180 = straight)", ylabel="passive fascicle length (L0)",
           title=f"Passive-equilibrium fascicle length, hip flexion {leg.hip_flexion_deg:g} deg")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    return save_figure(fig, out_dir, "knee_fascicle_lengths.png")


def draw_inverse_dynamics(out_dir: str, leg: Leg) -> str:
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for P in leg.model.ergometer["loads_W"]:
        r = leg.inverse_dynamics(P)
        a1.plot(r.time_s, r.moment_Nm, label=f"{P:g} W")
        a2.plot(r.time_s, r.joint_power_W, label=f"{P:g} W (ergometer absorbs {r.ergometer_mean_power_W:.1f} W)")
    a1.set(xlabel="time (s)", ylabel="net knee moment (N m, + = extension)",
           title="Target: 90-170 deg sinusoid, 1 s")
    a2.set(xlabel="time (s)", ylabel="knee joint power (W)", title="Joint power per ergometer load")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    return save_figure(fig, out_dir, "knee_inverse_dynamics.png")


def draw_all(out_dir: str, opensim_csv: Optional[str] = None) -> List[str]:
    os.makedirs(out_dir, exist_ok=True)
    leg = Leg()
    return [draw_moment_arms(out_dir, leg, opensim_csv), draw_fascicle_ranges(out_dir, leg),
            draw_inverse_dynamics(out_dir, leg)]
