"""The figure of the causes table (vo2sim.analyses.causes.causes_table; docs/validity.md): VO2
against load for the default and each variant, with the measured thigh VO2."""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .report import plot_measured_thigh_vo2

__all__ = ["plot_table", "table_figure"]


def plot_table(table: dict, path: str, names: Optional[Sequence[str]] = None) -> None:
    """Write table_figure(table, names) to `path` (PNG)."""
    import matplotlib.pyplot as plt
    fig = table_figure(table, names)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def table_figure(table: dict, names: Optional[Sequence[str]] = None):
    """VO2 against load for the default and each variant (open markers: not acceptable), with the
    measured thigh VO2 (mean +- SD): the energetics variants in the right panel, the others in
    the left, the default in both; a variant above 1 L/min is named instead of drawn. `names`:
    the variants to draw (default: every one). Returns the matplotlib Figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.5), sharey=True)
    top = 1.0  # L/min: the data's range with room; a variant above it is named, not drawn off the scale
    off_scale = []
    for r in table["rows"]:
        if names is not None and r["name"] not in names and r["name"] != "default":
            continue
        x, y = np.asarray(r["loads_W"]), np.asarray(r["vo2_knee_extensors_L_min"])
        ok = np.asarray(r["acceptable"])
        panels = axes if r["name"] == "default" else [axes[1] if r["item"] == "energetics" else axes[0]]
        if np.nanmax(y) > top:
            off_scale.append(f"{r['name']}: {np.nanmin(y):.2f}-{np.nanmax(y):.2f} L/min")
            continue
        for ax in panels:
            if r["name"] == "default":
                style = dict(lw=2.5, color="k")
            else:
                style = dict(lw=1.2, ls="--" if r["kind"] in ("same motions", "conversion") else "-")
            line, = ax.plot(x, y, marker="o", label=f"{r['name']} ({r['kind']})", **style)
            ax.plot(x[~ok], y[~ok], "o", mfc="white", color=line.get_color())
    for ax, title in zip(axes, ("ergometer, movement error, tendon, VO2 conversion", "energetics")):
        plot_measured_thigh_vo2(ax)
        ax.set_xlabel("ergometer load (W)")
        ax.set_title(f"{title} (open: kinematics not acceptable)", fontsize=10)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("knee-extensor VO2 (L/min)")
    axes[0].set_ylim(0, top)
    if off_scale:
        axes[1].text(0.98, 0.02, "off the scale: " + "; ".join(off_scale), transform=axes[1].transAxes,
                     ha="right", va="bottom", fontsize=7)
    return fig
