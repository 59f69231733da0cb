#!/usr/bin/env python3
"""Compare converged runs of `vo2sim predict` with the reference run, per load (docs/predict.md,
"Converged predictions").

    .venv/bin/python scripts/summarize_converged.py --reference REF/results.json \\
        RUN0/results.json RUN1/results.json RUN2/results.json [--docs docs --name converged]

Each rate is taken twice: as the search saw it (the trials' rates, at the task's tolerance) and
re-simulated at vo2sim.predict.documents.WINNER_TOLERANCE (what results.json reports since that
constant exists; older results are re-simulated here). The reference's best acceptable rate at a
load over all its restarts is that load's **best known rate** (searched: the lowest of its
restarts' rates; re-simulated: the lowest of the same restarts' rates re-simulated). Each run's
winner is compared with it in %, and the runs' knee-extensor VO2 with each other (the spread,
(max - min) / min). Prints Markdown tables. With --docs, writes DOCS/data_NAME_reference.json and
DOCS/data_NAME_runs.json (the results without the winners' time series, which results.json keeps
for the report: valid results documents, with the winners' parameters, so a documented rate can
be re-simulated, and each load's re-simulated numbers under `resimulated`)
and, from the first run, DOCS/figures/predict_NAME_convergence.png and
predict_NAME_knee_extensor_vo2.png.
"""
from __future__ import annotations

import argparse
import os
import sys

from vo2sim.files import read_document, write_json_atomically
from vo2sim.predict.documents import WINNER_TOLERANCE, compact, search_rate_W, simulate_winner
from vo2sim.reports.report import write_figures
from vo2sim.study import ERROR_LIMIT_DEG2S, vo2_from_rates
from vo2sim.predict.documents import spec_for_results, task_for_results
from vo2sim.task import QUADRICEPS


class Resimulator:
    """Rates of parameter sets at WINNER_TOLERANCE, each simulated once, with the leg of the run
    that found them (vo2sim.predict.documents.spec_for_results)."""

    def __init__(self, num_cycles: int):
        self.num_cycles, self._memo = num_cycles, {}

    def __call__(self, parameters, load_W: float, doc: dict) -> dict:
        key = (spec_for_results(doc), tuple(parameters), load_W)
        if key not in self._memo:
            r = simulate_winner(task_for_results(doc), parameters, load_W, self.num_cycles)
            quad = sum(r.per_muscle[c].metabolic_rate_W for c in QUADRICEPS)
            pul, ke = vo2_from_rates(r.metabolic_rate_W, quad, doc["vo2_conversion"])
            self._memo[key] = {"tolerance": WINNER_TOLERANCE, "metabolic_rate_W": r.metabolic_rate_W,
                               "vo2_knee_extensors_L_min": ke, "vo2_pulmonary_rise_L_min": pul,
                               "movement_error_deg2s": float(r.movement_error_deg2s_per_cycle[-1])}
        return self._memo[key]


def resimulated(load: dict, doc: dict, sim: Resimulator) -> dict:
    """The load's winner at WINNER_TOLERANCE: as results.json reports it, or re-simulated."""
    if load.get("winner_tolerance") == WINNER_TOLERANCE:
        return {"tolerance": WINNER_TOLERANCE, "metabolic_rate_W": load["metabolic_rate_W"],
                "vo2_knee_extensors_L_min": load["vo2_knee_extensors_L_min"],
                "vo2_pulmonary_rise_L_min": load["vo2_pulmonary_rise_L_min"],
                "movement_error_deg2s": load["movement_error_deg2s_per_cycle"][-1]}
    return sim(load["parameters"], load["load_W"], doc)


def best_known(reference: dict, sim: Resimulator) -> dict:
    """{load W: (searched, re-simulated) best acceptable rate of the reference's trials}: the
    lowest rate the search accepted, and the lowest re-simulated rate among the trials whose
    re-simulated movement error is acceptable too."""
    best = {}
    for load in reference["loads"]:
        ok = [t for t in load["trials"] if t["acceptable"]]
        again = [sim(t["parameters"], load["load_W"], reference) for t in ok]
        again = [a["metabolic_rate_W"] for a in again if a["movement_error_deg2s"] <= ERROR_LIMIT_DEG2S]
        best[load["load_W"]] = (min((t["metabolic_rate_W"] for t in ok), default=None), min(again, default=None))
    return best


def _pct(x, ref) -> str:
    return "-" if x is None or not ref else f"{100 * (x / ref - 1):+.2f} %"


def tables(reference: dict, runs: list, names: list, sim: Resimulator) -> str:
    """The Markdown comparison (see the module docstring)."""
    best = best_known(reference, sim)
    per_run = [{l["load_W"]: l for l in r["loads"]} for r in runs]
    out = ["Rates (W): the winner re-simulated at the winner tolerance, its difference from the best known "
           "re-simulated rate, and in brackets the search's difference from the best known searched rate.", "",
           "| load (W) | best known: searched, re-simulated | " + " | ".join(names) + " |",
           "|" + "---|" * (2 + len(names))]
    for load_W in sorted(best):
        cells = []
        for doc, pl in zip(runs, per_run):
            l = pl.get(load_W)
            if l is None:
                cells.append("not run")
                continue
            again = resimulated(l, doc, sim)
            searched = search_rate_W(l)
            flag = "" if l["acceptable"] else " (not acceptable)"
            cells.append(f"{again['metabolic_rate_W']:.2f}{flag}, {_pct(again['metabolic_rate_W'], best[load_W][1])} "
                         f"({_pct(searched, best[load_W][0])})")
        b = best[load_W]
        bk = "none acceptable" if b[1] is None else f"{b[0]:.2f}, {b[1]:.2f}"
        out.append(f"| {load_W:g} | {bk} | " + " | ".join(cells) + " |")
    out += ["", "Knee-extensor VO2 (L/min, re-simulated) and the runs' spread:", "",
            "| load (W) | " + " | ".join(names) + " | spread |", "|" + "---|" * (2 + len(names))]
    for load_W in sorted(best):
        vo2 = [resimulated(pl[load_W], doc, sim)["vo2_knee_extensors_L_min"]
               for doc, pl in zip(runs, per_run) if load_W in pl]
        spread = f"{100 * (max(vo2) - min(vo2)) / min(vo2):.2f} %" if len(vo2) >= 2 else "-"
        out.append(f"| {load_W:g} | " + " | ".join(f"{v:.4f}" for v in vo2) + f" | {spread} |")
    out += ["", f"Movement error of each prediction's last cycle (deg^2 s, re-simulated; acceptable up to "
                f"{ERROR_LIMIT_DEG2S:g}):", "", "| load (W) | " + " | ".join(names) + " |", "|" + "---|" * (1 + len(names))]
    for load_W in sorted(best):
        errors = [resimulated(pl[load_W], doc, sim)["movement_error_deg2s"] for doc, pl in zip(runs, per_run)
                  if load_W in pl]
        out.append(f"| {load_W:g} | " + " | ".join(f"{e:.3f}" + ("" if e <= ERROR_LIMIT_DEG2S else " (over)")
                                                      for e in errors) + " |")
    out += ["", "Simulations and minutes at each load (restarts and refinement):", "",
            "| load (W) | reference | " + " | ".join(names) + " |", "|" + "---|" * (2 + len(names))]
    ref_pl = {l["load_W"]: l for l in reference["loads"]}
    for load_W in sorted(best):
        cells = []
        for pl in [ref_pl] + per_run:
            l = pl.get(load_W)
            cells.append("-" if l is None else f"{sum(t['evaluations'] for t in l['trials'])}, "
                                               f"{sum(t['wall_time_s'] for t in l['trials']) / 60:.1f}")
        out.append(f"| {load_W:g} | " + " | ".join(cells) + " |")
    totals = ", ".join(f"{n} {r['wall_time_s'] / 60:.1f} min" for n, r in zip(names, runs))
    out += ["", f"Wall time: reference {reference['wall_time_s'] / 60:.1f} min, {totals}."]
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", required=True, help="the reference run's results.json")
    ap.add_argument("runs", nargs="+", help="the converged runs' results.json files")
    ap.add_argument("--docs", default=None, help="write the documented copies and figures in this directory")
    ap.add_argument("--name", default="converged", help="the documented files' name (default: converged)")
    a = ap.parse_args(argv)
    reference = read_document(a.reference, "predict_results", "reference results")
    runs = [read_document(p, "predict_results", "results") for p in a.runs]
    sim = Resimulator(reference["settings"]["num_cycles"])
    names = [f"seed {r['settings']['seed']}" for r in runs]
    print(tables(reference, runs, names, sim))
    if a.docs:
        os.makedirs(a.docs, exist_ok=True)

        def documented(doc):
            c = compact(doc)
            for load in c["loads"]:
                load["resimulated"] = resimulated(load, doc, sim)
            return c

        write_json_atomically(os.path.join(a.docs, f"data_{a.name}_reference.json"), documented(reference))
        write_json_atomically(os.path.join(a.docs, f"data_{a.name}_runs.json"),
                              {"runs": [documented(r) for r in runs]})
        for path in write_figures(runs[0], os.path.join(a.docs, "figures"), f"predict_{a.name}"):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
