"""The report of ``vo2sim compare-energetics``: the comparison document
(vo2sim.analyses.compare_energetics.compare) as comparison.json and a self-contained
comparison.html, with its figures."""
from __future__ import annotations

import html
import os
from typing import List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analyses.compare_energetics import ALL_MODELS  # noqa: E402
from ..files import write_json_atomically, write_text_atomically  # noqa: E402
from .report import html_page, image_sections, plot_measured_thigh_vo2, png_base64  # noqa: E402

__all__ = ["write_comparison_report"]

COLORS = {"tsianos2012": "tab:red", "umberger2010": "tab:blue", "bhargava2004": "tab:green",
          "uchida2016": "tab:purple"}


def _vo2_figure(doc: dict, key: str, title: str, measured: bool) -> str:
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for run in doc["runs"]:
        m = run["energetics_model"]
        P = [l["load_W"] for l in run["loads"]]
        v = [l[key] for l in run["loads"]]
        ax.plot(P, v, "-o", color=COLORS.get(m), label=f"predicted, {m}")
        for p_, v_, l in zip(P, v, run["loads"]):
            if not l["acceptable"]:
                ax.plot([p_], [v_], "o", mfc="white", mec=COLORS.get(m), ms=9)
    if measured:
        plot_measured_thigh_vo2(ax, color="k", mfc="0.7")
    ax.set(xlabel="ergometer load (W)", ylabel="VO2 (L/min)", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return png_base64(fig)


def _cross_pricing_figure(doc: dict, k: int) -> str:
    runs = doc["runs"]
    fig, ax = plt.subplots(figsize=(7.5, 4))
    w = 0.8 / len(ALL_MODELS)
    x = np.arange(len(runs))
    for i, m in enumerate(ALL_MODELS):
        ax.bar(x + (i - (len(ALL_MODELS) - 1) / 2) * w, [r["loads"][k]["priced_by"][m]["total_W"] for r in runs], w,
               color=COLORS[m], label=f"priced by {m}")
    ax.set_xticks(x)
    ax.set_xticklabels([f"motion optimized\nfor {r['energetics_model']}" for r in runs], fontsize=8)
    ax.set(ylabel="metabolic rate (W)", title=f"every winner priced by every model, {doc['loads_W'][k]:g} W")
    ax.legend(fontsize=7)
    return png_base64(fig)


def _muscle_and_term_figure(doc: dict, k: int) -> str:
    priced = doc["runs"][0]["loads"][k]["priced_by"]
    codes = list(priced["tsianos2012"]["per_muscle_W"])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.2))
    w = 0.8 / len(ALL_MODELS)
    x = np.arange(len(codes))
    for i, m in enumerate(ALL_MODELS):
        a1.bar(x + (i - (len(ALL_MODELS) - 1) / 2) * w, [priced[m]["per_muscle_W"][c] for c in codes], w,
               color=COLORS[m], label=m)
    a1.set_xticks(x)
    a1.set_xticklabels(codes, fontsize=8)
    a1.set(ylabel="metabolic rate (W)", title="per muscle")
    a1.legend(fontsize=7)
    terms = sorted({t for m in ALL_MODELS for t in priced[m]["terms_W"]})
    for i, m in enumerate(ALL_MODELS):
        bottom = 0.0
        for term, v in priced[m]["terms_W"].items():
            a2.bar([i], [v], bottom=[bottom], color=plt.cm.tab20(terms.index(term) % 20), edgecolor="k", lw=0.3)
            if abs(v) > 3:
                a2.text(i, bottom + v / 2, term[:-2].replace("_", " "), ha="center", va="center", fontsize=6)
            bottom += v
    a2.set_xticks(range(len(ALL_MODELS)))
    a2.set_xticklabels(ALL_MODELS, fontsize=8)
    a2.set(ylabel="metabolic rate (W)", title="per term")
    fig.suptitle(f"the same motion (optimized for {doc['runs'][0]['energetics_model']}) at {doc['loads_W'][k]:g} W")
    return png_base64(fig)


def write_comparison_report(doc: dict, out_dir: str) -> List[str]:
    """comparison.json and a self-contained comparison.html in out_dir (atomically); their paths."""
    os.makedirs(out_dir, exist_ok=True)
    jpath = os.path.join(out_dir, "comparison.json")
    write_json_atomically(jpath, doc)
    k = len(doc["loads_W"]) // 2
    imgs = [("Knee-extensor VO2 against load", _vo2_figure(doc, "vo2_knee_extensors_L_min", "knee-extensor VO2 "
                                                            "(open: kinematics not acceptable)", True)),
            ("Pulmonary VO2 rise against load", _vo2_figure(doc, "vo2_pulmonary_rise_L_min",
                                                            "pulmonary VO2 rise (no measured data)", False)),
            ("Every winner priced by every model", _cross_pricing_figure(doc, k)),
            ("Where the models differ on one motion", _muscle_and_term_figure(doc, k))]
    head = "".join(f"<th>{html.escape(r['energetics_model'])}</th>" for r in doc["runs"])
    rows = "".join(
        f"<tr><td>{P:g}</td>" + "".join(
            f"<td>{r['loads'][i]['metabolic_rate_W']:.1f} W, {r['loads'][i]['vo2_knee_extensors_L_min']:.3f} L/min"
            f"{'' if r['loads'][i]['acceptable'] else ' (not acceptable)'}</td>" for r in doc["runs"]) + "</tr>"
        for i, P in enumerate(doc["loads_W"]))
    diff = "".join(
        f"<tr><td>{d['load_W']:g}</td>" + "".join(f"<td>{d['total_W'][m]:.1f}</td>" for m in ALL_MODELS) +
        f"<td>{d['largest_spread_term']} ({d['term_spread_W'][d['largest_spread_term']]:.1f} W; heat "
        + ", ".join(f"{d['heat_W'][m]:.1f}" for m in ALL_MODELS) + "; work "
        + ", ".join(f"{d['work_W'][m]:.1f}" for m in ALL_MODELS) + ")</td>"
        f"<td>{html.escape(d['largest_spread_muscle'])} ({d['muscle_spread_W'][d['largest_spread_muscle']]:.1f} W)</td></tr>"
        for d in doc["differences"])
    page = html_page("vo2sim: energetics models compared", f"""<h1>vo2sim: how much the energetics model matters</h1>
<p>vo2sim {html.escape(doc['vo2sim_version'])}. Each run optimized the excitations for its own energetics model
(<code>vo2sim predict --energetics</code>); below, its prediction, then every run's winning motions priced by every
model (docs/energetics_models.md).</p>
<h2>Predictions: leg metabolic rate, knee-extensor VO2</h2>
<table><tr><th>load (W)</th>{head}</tr>{rows}</table>
<h2>The same motion ({html.escape(doc['runs'][0]['energetics_model'])}'s winners) priced by every model (W)</h2>
<table><tr><th>load (W)</th>{''.join(f'<th>{m}</th>' for m in ALL_MODELS)}<th>term where they differ most (spread; heat and work per model, same order)</th><th>muscle where they differ most</th></tr>{diff}</table>
{image_sections(imgs)}""")
    hpath = os.path.join(out_dir, "comparison.html")
    write_text_atomically(hpath, page)
    return [jpath, hpath]
