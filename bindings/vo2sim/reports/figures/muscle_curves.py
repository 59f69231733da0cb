"""The energetic muscle's characteristic curves, drawn from the model itself.

Every curve is computed through the C++ model (fiber-type relations, steady states, outputs),
not re-implemented here. ``draw_all(out_dir)`` writes:

- ``fl_fv.png``: force-length and force-velocity per fiber type;
- ``activation_frequency.png``: activation Af against effective firing rate at L = 0.8, 1, 1.2;
- ``energy_velocity.png``: energy rate per kg against velocity per fiber type, with its
  activation, cross-bridge and recovery terms and the mechanical power;
- ``lumped_vs_discrete.png``: steady isometric force at L0 against excitation, lumped model vs
  a discrete pool of motor units.
"""
from __future__ import annotations

import os
from typing import List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ... import _core  # noqa: E402
from ...muscle import Muscle, load_energetics  # noqa: E402

COLORS = {"slow": "#b2182b", "fast": "#2166ac"}


def save_figure(fig, out_dir: str, name: str) -> str:
    path = os.path.join(out_dir, name)
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def draw_fl_fv(out_dir: str, n: int = 300) -> str:
    db = _core.FiberTypeDatabase.human_vm401()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    L = np.linspace(0.4, 1.7, n)
    for t in ("slow", "fast"):
        ft = getattr(db, t)
        a1.plot(L, ft.calc_force_length(L), color=COLORS[t], label=t)
        V = np.linspace(ft.Vmax_L0_per_s, 2.0, n)
        a2.plot(V, ft.calc_force_velocity(V, np.ones_like(V)), color=COLORS[t], label=f"{t}, L = 1")
        a2.plot(V, ft.calc_force_velocity(V, 0.8 * np.ones_like(V)), color=COLORS[t], ls="--",
                label=f"{t}, L = 0.8")
    pe = db.tissue.calc_parallel_elastic_force(L, np.zeros_like(L), 1.3865)
    a1.plot(L, pe, color="0.4", ls=":", label="PE1 (Lmax 1.39)")
    a1.plot(L, db.tissue.calc_compression_force(L), color="0.6", ls="-.", label="PE2")
    a1.set(xlabel="fascicle length L (L0)", ylabel="force (F0)", title="Force-length",
           ylim=(-0.5, 1.3))
    a2.set(xlabel="fascicle velocity V (L0/s, negative = shortening)", ylabel="FV",
           title="Force-velocity (Virtual Muscle 4.0.1 human)", ylim=(0, 1.8))
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return save_figure(fig, out_dir, "fl_fv.png")


def draw_activation_frequency(out_dir: str, n: int = 200) -> str:
    db = _core.FiberTypeDatabase.human_vm401()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    f = np.linspace(0, 4, n)
    for a, t in zip(axes, ("slow", "fast")):
        ft = getattr(db, t)
        for L, ls in ((0.8, "--"), (1.0, "-"), (1.2, ":")):
            a.plot(f, ft.calc_activation(f, L * np.ones_like(f)), color=COLORS[t], ls=ls,
                   label=f"L = {L}")
        a.axvline(ft.fmax_f05, color="0.5", lw=0.8)
        a.text(ft.fmax_f05, 0.05, " fmax", color="0.4", fontsize=8)
        a.set(xlabel=f"effective firing rate (f0.5 = {ft.f05_pps:g} pps)",
              title=f"{t} fibers: activation-frequency")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    axes[0].set_ylabel("activation Af")
    return save_figure(fig, out_dir, "activation_frequency.png")


def fiber_type_rates(slow_fraction: float, V: np.ndarray, energetics=None):
    """Rates per kg of a single-type muscle at full steady activation, L = 1, velocity V
    (one natural-discrete unit holds the whole cross-section, so its weight is exactly 1)."""
    mu = Muscle(1000.0, 0.1, 0.2, Lmax=1.4, slow_fraction=slow_fraction, energetics=energetics,
                recruitment="natural_discrete", units_per_fiber_type=1)
    c = mu.core
    y0 = c.calc_steady_isometric_state(1.0, 1.0)
    out = {k: [] for k in ("activation", "cross_bridge", "recovery", "total", "power")}
    for v in V:
        y = y0.copy()
        y[1] = v * c.L0_m
        o = c.calc_outputs(1.0, c.L0_m + c.tendon_length_at_F0_m, y)
        out["activation"].append(o.activation_rate_W)
        out["cross_bridge"].append(o.cross_bridge_rate_W)
        out["recovery"].append(o.recovery_rate_W)
        out["total"].append(o.metabolic_rate_W)
        out["power"].append(o.mechanical_power_W)
    return {k: np.array(v) / c.mass_kg for k, v in out.items()}


def draw_energy_velocity(out_dir: str, n: int = 120) -> str:
    db = _core.FiberTypeDatabase.human_vm401()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    for a, t, frac in zip(axes, ("slow", "fast"), (1.0, 0.0)):
        ft = getattr(db, t)
        V = np.linspace(ft.Vmax_L0_per_s, 1.0, n)
        r = fiber_type_rates(frac, V)
        a.plot(V, r["total"], color="k", lw=2, label="total")
        a.plot(V, r["activation"], color="#1b9e77", label="activation")
        a.plot(V, r["cross_bridge"], color="#d95f02", label="cross-bridge")
        a.plot(V, r["recovery"], color="#7570b3", label="recovery")
        a.plot(V, r["power"], color=COLORS[t], ls="--", label="mechanical power")
        a.axvline(0, color="0.5", lw=0.8)
        a.set(xlabel="fascicle velocity V (L0/s, negative = shortening)",
              ylabel="rate per kg of fiber (W/kg)",
              title=f"{t} fibers, full excitation, L = L0")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    # The set the rates were computed with (the default one), named as the muscle names it.
    fig.suptitle(f"Energy rate against velocity, energetics set {load_energetics(None).name}", y=1.02)
    return save_figure(fig, out_dir, "energy_velocity.png")


def draw_lumped_vs_discrete(out_dir: str, units: int = 200, n: int = 41) -> str:
    U = np.linspace(0.0, 1.0, n)
    lumped = Muscle.from_table("VL")
    discrete = Muscle.from_table("VL", recruitment="natural_discrete", units_per_fiber_type=units)
    Fl = np.array([lumped.core.calc_steady_isometric_force(u, 1.0) for u in U])
    Fd = np.array([discrete.core.calc_steady_isometric_force(u, 1.0) for u in U])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(U, Fd, color="k", lw=2, label=f"natural discrete ({units} units per type)")
    a1.plot(U, Fl, color="#e7298a", ls="--", label="lumped (Tsianos 2012)")
    a1.set(xlabel="excitation U", ylabel="steady isometric force at L0 (F0)",
           title="VL, 50 % slow, Ur = 0.8")
    sel = U >= 0.05
    a2.plot(U[sel], 100 * (Fl[sel] - Fd[sel]) / Fd[sel], color="#e7298a")
    a2.axhspan(-8, 8, color="0.9", label="+-8 % (test bound for U >= 0.2)")
    a2.axhline(0, color="0.5", lw=0.8)
    a2.set(xlabel="excitation U", ylabel="lumped - discrete (%)", title="Lumped model error")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return save_figure(fig, out_dir, "lumped_vs_discrete.png")


def draw_all(out_dir: str, quick: bool = False) -> List[str]:
    os.makedirs(out_dir, exist_ok=True)
    k = 3 if quick else 1
    return [
        draw_fl_fv(out_dir, n=300 // k),
        draw_activation_frequency(out_dir, n=200 // k),
        draw_energy_velocity(out_dir, n=120 // k),
        draw_lumped_vs_discrete(out_dir, units=100 if quick else 200, n=41 if not quick else 21),
    ]
