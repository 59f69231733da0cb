"""The sensitivity analysis's self-contained report (sensitivity.html): the study's two sensitivity
figures (VO2 against the upper limit of the knee range; nominal against the least and the most
economical quadriceps configurations, with the measured data) and the table of every case."""
from __future__ import annotations

import html
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..files import write_text_atomically  # noqa: E402
from .report import png_base64, describe_search, html_page, image_sections, plot_measured_thigh_vo2, write_pngs  # noqa: E402

__all__ = ["write_sensitivity_report"]


def _by_name(doc: dict) -> dict:
    return {c["name"]: c for c in doc["cases"]}


def _upper_limit_figure(doc: dict) -> str:
    cases = _by_name(doc)
    pts = [(doc["nominal_values"]["knee_angle_max_deg"], cases["nominal"])] + [(c["value"], c) for c in doc["cases"]
                                         if c["parameter"] == "knee_angle_max_deg" and "failed" not in c]
    pts.sort(key=lambda p: p[0])
    fig, ax = plt.subplots(figsize=(6.5, 4))
    loads = [l["load_W"] for l in cases["nominal"]["loads"]]
    for k, P in enumerate(loads):
        x = [p for p, _ in pts]
        y = [c["loads"][k]["vo2_knee_extensors_L_min"] for _, c in pts]
        ax.plot(x, y, "-o", label=f"{P:g} W")
        for xi, (_, c) in zip(x, pts):
            if not c["loads"][k]["acceptable"]:
                ax.plot([xi], [c["loads"][k]["vo2_knee_extensors_L_min"]], "o", mfc="white", mec="k", ms=9)
    ax.set(xlabel="upper limit of the knee range (deg, 180 = straight)", ylabel="knee-extensor VO2 (L/min)",
           title="VO2 against the knee range's upper limit (open: not acceptable)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return png_base64(fig)


def _economy_figure(doc: dict) -> str:
    cases = _by_name(doc)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, color in (("nominal", "tab:red"), ("least_economical", "tab:orange"), ("most_economical", "tab:green")):
        if name not in cases or "failed" in cases[name]:
            continue
        c = cases[name]
        x = [l["load_W"] for l in c["loads"]]
        y = [l["vo2_knee_extensors_L_min"] for l in c["loads"]]
        ax.plot(x, y, "-o", color=color, label=name.replace("_", " "))
        for xi, yi, l in zip(x, y, c["loads"]):
            if not l["acceptable"]:
                ax.plot([xi], [yi], "o", mfc="white", mec=color, ms=9)
    plot_measured_thigh_vo2(ax, color="k", mfc="0.7")
    ax.set(xlabel="ergometer load (W)", ylabel="knee-extensor VO2 (L/min)",
           title="nominal, least and most economical quadriceps")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return png_base64(fig)


def _cost(doc: dict) -> str:
    if "search_wall_time_s" not in doc:
        return f"Wall time {doc['wall_time_s'] / 60:.1f} min."
    return (f"The searches: {doc['simulations']:,} simulations, {doc['search_wall_time_s'] / 60:.1f} min (each trial's "
            f"time summed over the processes that ran it).")


def _capacity_row(case: dict) -> str:
    cells = []
    for l in case["moment_capacity"]["loads"]:
        short = l["short_knee_angles_deg"]
        where = f"{short[0]:.0f}-{short[1]:.0f} deg" if short else "none"
        cells.append(f"<td>{l['largest_required_to_capacity']:.2f} ({l['at_knee_angle_deg']:.0f} deg); {where}</td>")
    return f"<tr><td style='text-align:left'>{html.escape(case['name'])}</td>{''.join(cells)}</tr>"


def markdown_table(doc: dict) -> str:
    """The table of docs/sensitivity.md from a sensitivity.json: per case the knee-extensor VO2
    (L/min) at every load and its change from nominal (\\* not acceptable, with the last cycle's
    movement error in deg^2 s), the simulations and the search's minutes."""
    loads = [l["load_W"] for l in doc["cases"][0]["loads"]]
    head = ["case"] + [f"{w:g} W" for w in loads] + ["simulations", "search (min)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in doc["cases"]:
        if "failed" in c:
            cells = ["failed" for _ in loads]
        else:
            cells = []
            for l in c["loads"]:
                v = f"{l['vo2_knee_extensors_L_min']:.3f}"
                if c["name"] != "nominal":
                    v += f", {l['vo2_knee_extensors_change_percent']:+.1f} %"
                if not l["acceptable"]:
                    v += f"\\* ({l['movement_error_deg2s']:.3g})"
                cells.append(v)
        cost = ([f"{c['simulations']:,}", f"{c['search_wall_time_s'] / 60:.1f}"] if "simulations" in c else ["", ""])
        lines.append("| " + " | ".join([c["description"] if c["name"] != "nominal" else "nominal"] + cells + cost) + " |")
    if "simulations" in doc:
        lines.append("| all cases | " + " | ".join("" for _ in loads) +
                     f" | {doc['simulations']:,} | {doc['search_wall_time_s'] / 60:.1f} |")
    return "\n".join(lines)


def write_figures(doc: dict, out_dir: str, prefix: str) -> list:
    """The report's two figures as PNG files in out_dir (prefix_knee_range_upper_limit.png,
    prefix_economy.png), for documents; their paths."""
    return write_pngs((("knee_range_upper_limit", _upper_limit_figure(doc)), ("economy", _economy_figure(doc))),
                      out_dir, prefix)


def write_sensitivity_report(doc: dict, out_dir: str) -> str:
    """out_dir/sensitivity.html, atomically; its path."""
    imgs = [("VO2 against the upper limit of the knee range", _upper_limit_figure(doc)),
            ("Nominal, least and most economical configurations", _economy_figure(doc))]
    loads = [l["load_W"] for l in doc["cases"][0]["loads"]]
    head = "".join(f"<th>{P:g} W: VO2 (L/min), change</th>" for P in loads)
    def cell(c, l):
        if "failed" in c:
            return "<td>failed</td>"
        return (f"<td>{l['vo2_knee_extensors_L_min']:.3f}, {l['vo2_knee_extensors_change_percent']:+.1f} %"
                f"{'' if l['acceptable'] else ' (n.a.)'}</td>")
    rows = "".join(
        f"<tr><td style='text-align:left'>{html.escape(c['name'])}</td><td style='text-align:left'>"
        f"{html.escape(c['description'])}</td>" + "".join(cell(c, l) for l in c["loads"]) + "</tr>"
        for c in doc["cases"])
    failures = "".join(f"<li>{html.escape(c['name'])}: {html.escape(c['failed'])}</li>" for c in doc["cases"] if "failed" in c)
    if failures:
        rows += f"</table><p>Cases the model could not simulate:</p><ul>{failures}</ul><table>"
    eco = doc.get("economy") or {}
    eco_rows = "".join(
        f"<tr><td>{k}</td><td>{eco[k]['capacity_Nm']:.1f}</td><td>{eco[k]['cost_W']:.1f}</td>"
        f"<td>{eco[k]['economy_Nm_per_W']:.3f}</td><td style='text-align:left'>"
        + html.escape("; ".join(f"{m}: L0 {v['L0_m'] * 100:.2f} cm, tendon {v['tendon_slack_length_m'] * 100:.2f} cm, "
                                f"{v['slow_fraction'] * 100:.0f} % slow" for m, v in eco[k]["configuration"].items()))
        + "</td></tr>" for k in ("least", "nominal", "most") if k in eco)
    cap_rows = "".join(_capacity_row(c) for c in doc["cases"] if c.get("moment_capacity"))
    s = doc["settings"]
    page = html_page("vo2sim sensitivity analysis", f"""<h1>vo2sim: sensitivity of the predicted VO2</h1>
<p>vo2sim {html.escape(doc['vo2sim_version'])}; every case re-optimized ({html.escape(s['optimizer'])},
{html.escape(describe_search(s))}) with the nominal case's seeds; knee-extensor VO2
and its change from nominal (n.a.: kinematics not acceptable at this budget). {_cost(doc)}</p>
<table><tr><th>case</th><th>change</th>{head}</tr>{rows}</table>
<h2>Quadriceps economy at maximal excitation (within the study's Table 2 ranges)</h2>
<p>{html.escape(eco.get('definition', ''))}; {eco.get('combinations_searched', 0)} combinations searched.</p>
<table><tr><th>configuration</th><th>capacity (N m)</th><th>cost (W)</th><th>economy (N m/W)</th><th>parameters</th></tr>
{eco_rows}</table>
<h2>Can the leg make the movement? Need against capacity</h2>
<p>Per case and load: the largest ratio, while the knee extends, of the net knee moment the target motion needs
(inverse dynamics) to the quadriceps' summed maximal isometric moment at that angle (full excitation; shortening
only lowers it), and the knee angles where the need exceeds it. Above 1, no excitation can follow the target
there.</p>
<table><tr><th>case</th>{"".join(f"<th>{P:g} W: need / capacity (at angle); angles short</th>" for P in loads)}</tr>
{cap_rows}</table>
{image_sections(imgs)}""")
    path = os.path.join(out_dir, "sensitivity.html")
    write_text_atomically(path, page)
    return path
