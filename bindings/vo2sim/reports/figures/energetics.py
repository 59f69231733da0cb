"""Figures comparing energetics coefficient sets with the human data they are judged against
(models/energetics/human_energetics_literature.csv)."""
from __future__ import annotations

import csv
import os
from typing import List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ... import _core  # noqa: E402
from ...muscle import Muscle  # noqa: E402
from .muscle_curves import fiber_type_rates, save_figure  # noqa: E402

SETS = (("tsianos2012_human", "-", "human (default)"), ("tsianos2012_human_barclay96", "-.", "human, peak 0.425"),
        ("tsianos2012_transcribed", "--", "transcribed"))
COL = {"slow": "#b2182b", "fast": "#2166ac"}


def _table(path):
    return {r["id"]: r for r in csv.DictReader(open(path))}


def draw_energy_and_efficiency(out_dir: str, table_path: str) -> List[str]:
    t = _table(table_path)
    db = _core.FiberTypeDatabase.human_vm401()
    human = _core.Tsianos2012Energetics.human()
    deriv = {}  # the isometric tetanic initial rate the human set was derived to (e3/e4)
    for i, ft in enumerate(("slow", "fast")):
        c = human.coefficients(i)
        deriv[ft] = c["e3"] / c["e4"]
    fig1, ax1 = plt.subplots(1, 2, figsize=(12, 7))
    fig2, ax2 = plt.subplots(1, 2, figsize=(12, 7.5))
    for k, (ft, frac) in enumerate((("slow", 1.0), ("fast", 0.0))):
        V = np.linspace(getattr(db, ft).Vmax_L0_per_s * 0.98, 0.0, 150)
        for name, ls, label in SETS:
            r = fiber_type_rates(frac, V, energetics=name)
            init = r["activation"] + r["cross_bridge"]
            ax1[k].plot(V, init, color=COL[ft], ls=ls, lw=2, label=f"{label}: initial")
            ax1[k].plot(V, r["total"], color="0.3", ls=ls, label=f"{label}: total")
            with np.errstate(divide="ignore", invalid="ignore"):
                ax2[k].plot(V, np.where(V < 0, r["power"] / init, np.nan), color=COL[ft], ls=ls, lw=2,
                            label=f"{label}: initial")
                ax2[k].plot(V, np.where(V < 0, r["power"] / r["total"], np.nan), color="0.3", ls=ls,
                            label=f"{label}: overall")
        # The isometric point is the derivation's input, not a check; the mouse ratios are context
        # (docs/human_energetics.md: they do not transfer to human muscle at 37 C).
        ax1[k].plot([0], [deriv[ft]], "ko", ms=6, mfc="none",
                    label="derivation input: human quadriceps isometric (Hultman & Sjoholm 1983)")
        Vm = getattr(db, ft).Vmax_L0_per_s
        ratio = float(t[f"barclay93_ratio_{ft}"]["value"])
        ax1[k].plot([0, 0.95 * Vm], [deriv[ft], ratio * deriv[ft]], "^", color="#7570b3", ms=6,
                    label=f"mouse {'soleus' if ft == 'slow' else 'EDL'} ratio at 0.95 Vmax, {ratio:g}x "
                          "isometric (Barclay 1993, 21 C; context)")
        ax1[k].set(xlabel="fascicle velocity (L0/s, negative = shortening)", ylabel="energy rate (W per kg of fiber)",
                   title=f"{ft} fibres, full activation, L0", yscale="log", ylim=(5, 2e4))
        r = float(_core.Tsianos2012Energetics.human().coefficients(0)["recovery_ratio_r"])
        de = float(t["moseley01_delta_eff"]["value"])
        ax2[k].axhline(de * (1 + r), color="k", lw=1,
                       label=f"human cycling delta efficiency {de:g} x (1 + r) = {de * (1 + r):.3f} (Moseley 2001): target")
        ax2[k].axhline(de, color="k", ls=":", lw=1, label=f"the same, overall: {de:g}")
        hi = float(t["coyle92_delta_eff"]["value"].split("-")[1])
        ax2[k].axhline(hi, color="0.5", ls="--", lw=1, label=f"cycling delta efficiency, 76 % type I: {hi:g} (Coyle 1992)")
        eff_slow = float(t["barclay96_eff_slow"]["value"])
        ax2[k].axhline(eff_slow, color="#1b9e77", lw=1, label="mouse soleus 0.425, 25 C (Barclay 1996): alternative set")
        ax2[k].axhline(float(t["barclay96_eff_fast"]["value"]), color="#1b9e77", ls=":", lw=1,
                       label="mouse EDL 0.333 (Barclay 1996)")
        ax2[k].axhline(float(t["he_efficiency"]["value"]), color="#7570b3", ls="-.", lw=1,
                       label="human fibres ~0.4 at 20 C (He 2000)")
        ax2[k].axhline(float(t["krustrup_occ"]["value"]), color="#d95f02", ls="-.", lw=1,
                       label="human knee extension 0.52, occluded (Krustrup 2003; not fitted)")
        ax2[k].axhline(float(t["krustrup_con"]["value"]), color="#d95f02", ls=":", lw=1,
                       label="human knee extension 0.32 at 90 s (Krustrup 2003; not fitted)")
        ax2[k].set(xlabel="fascicle velocity (L0/s, negative = shortening)", ylabel="efficiency",
                   title=f"{ft} fibres, full activation, L0", ylim=(0, 0.9))
        for a in (ax1[k], ax2[k]):
            a.grid(alpha=0.3)
            a.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    fig1.suptitle("Energy rate against velocity: the built-in sets", y=1.02)
    fig2.suptitle("Initial (work / initial energy) and overall (work / total) efficiency", y=1.02)
    return [save_figure(fig1, out_dir, "energetics_rate_vs_velocity.png"),
            save_figure(fig2, out_dir, "energetics_efficiency_vs_velocity.png")]


def draw_isometric_vs_excitation(out_dir: str, table_path: str) -> str:
    t = _table(table_path)
    U = np.linspace(0.0, 1.0, 41)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for name, ls, label in SETS:
        m = Muscle.from_table("VL", energetics=name)
        c = m.core
        init, total = [], []
        for u in U:
            y = c.calc_steady_isometric_state(u, 1.0)
            o = c.calc_outputs(u, c.L0_m + c.tendon_length_at_F0_m, y)
            init.append((o.activation_rate_W + o.cross_bridge_rate_W) / c.mass_kg)
            total.append(o.metabolic_rate_W / c.mass_kg)
        ax.plot(U, init, "k", ls=ls, lw=2, label=f"{label}: initial")
        ax.plot(U, total, color="0.5", ls=ls, label=f"{label}: total")
    dH = float(t["pcr_enthalpy"]["value"])
    lo, hi = (float(x) for x in t["barclay17_iso"]["value"].split("-"))
    ax.fill_between([0.9, 1.0], lo / 60 * dH, hi / 60 * dH, color="#fdae61", alpha=0.5,
                    label="human in vivo isometric, initial (Barclay 2017 review)")
    ax.errorbar([1.0], [float(t["slade_mvc"]["value"]) * dH], yerr=[[0.69 * dH], [0.80 * dH]], fmt="s",
                color="#d7191c", label="dorsiflexor MVC, initial (Slade 2006, range)")
    ax.plot([1.0], [float(t["hultman_iso"]["value"]) / float(t["dry_wet"]["value"]) * dH], "ko", mfc="none",
            label="derivation input: quadriceps, stimulated (Hultman & Sjoholm 1983)")
    ax.set(xlabel="excitation U", ylabel="steady isometric energy rate (W/kg muscle)", yscale="log", ylim=(1, 3000),
           title="Vastus lateralis at L0, steady isometric (ATP x 34 kJ/mol for the data)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, out_dir, "energetics_isometric_vs_excitation.png")


def draw_all(out_dir: str, table_path: str) -> List[str]:
    os.makedirs(out_dir, exist_ok=True)
    return draw_energy_and_efficiency(out_dir, table_path) + [draw_isometric_vs_excitation(out_dir, table_path)]
