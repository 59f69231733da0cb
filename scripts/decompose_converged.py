#!/usr/bin/env python3
"""Decompose a `vo2sim predict` run's winners at 0, 11 and 23.5 W (docs/validity.md).

    .venv/bin/python scripts/decompose_converged.py RESULTS.json [--run K] [--json OUT.json]

RESULTS.json: a results.json of vo2sim predict, or docs/data_converged_runs.json (its run K,
default 0: the seed-0 run of docs/predict.md, "Converged predictions").

Re-simulates each winner (vo2sim.analyses.decomposition.decompose_results: CVODE tolerance 1e-8, each
muscle replayed for the split by fibre type) and prints the Markdown tables of docs/validity.md:
the winners' quadriceps pulses, every winner's rate at the run's tolerance and tighter, the
summary with the three loads, what each step up in load adds, the fascicle ranges of the
vasti and rectus femoris, per muscle at each load, and the decomposition's checks. With --json,
also writes every number (the dataclasses as JSON). About 15 s on one core.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys

from vo2sim.analyses import decomposition as dc
from vo2sim import InvalidParameterError
from vo2sim.files import write_json_atomically
from vo2sim.predict.documents import read_results, search_rate_W, task_for_results


def markdown(head, rows) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def pulse_rows(doc: dict, codes=dc.FASCICLE_MUSCLES):
    """(header, rows): the winners' pulses of `codes` (amplitude, onset phase s, duration s), the
    largest amplitude of the other muscles, and the reported rate and knee-extensor VO2."""
    task = task_for_results(doc)
    head = ["load (W)"] + list(codes) + ["other muscles' largest amplitude", "reported rate (W)",
                                         "knee-extensor VO2 (L/min)"]
    rows = []
    for load in doc["loads"]:
        p = load["parameters"]
        idx = [task.muscle_codes.index(c) for c in codes]
        others = [p[3 * j] for j in range(len(task.muscle_codes)) if j not in idx]
        pulses = [f"{p[3 * j]:.3f}, {p[3 * j + 1]:+.3f}, {p[3 * j + 2]:.3f}" for j in idx]
        rows.append([f"{load['load_W']:g}"] + pulses +
                    [f"{max(others):g}", f"{load['metabolic_rate_W']:.2f}", f"{load['vo2_knee_extensors_L_min']:.3f}"])
    return head, rows


def tables(doc: dict, decs) -> str:
    """Every table of the decomposition, headed, as Markdown."""
    by_load = {l["load_W"]: l for l in doc["loads"]}
    reported = [search_rate_W(by_load[min(by_load, key=lambda h: abs(h - d.load_W))]) for d in decs]
    parts = ["The winners:", markdown(*pulse_rows(doc)),
             "The winners at the run's tolerance and tighter:", markdown(*dc.tolerance_rows(doc)),
             "Summary:", markdown(*dc.summary_rows(decs, reported)),
             "What each step up in load adds:", markdown(*dc.increment_rows(decs)),
             "Fascicle ranges:", markdown(*dc.fascicle_rows(decs))]
    for d in decs:
        parts += [f"Per muscle at {d.load_W:g} W:", markdown(*dc.muscle_rows(d))]
    parts += ["Checks:", markdown(*dc.check_rows(decs))]
    return "\n\n".join(parts) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="a results.json of vo2sim predict holding the loads 0, 11 and 23.5 W")
    ap.add_argument("--run", type=int, default=0, help="with a file of several runs, which one (default: 0)")
    ap.add_argument("--json", help="also write every number of the decomposition to this file")
    a = ap.parse_args(argv)
    try:
        doc = read_results(a.results, a.run)
    except InvalidParameterError as e:
        ap.error(str(e))
    decs = dc.decompose_results(doc)
    sys.stdout.write(tables(doc, decs))
    if a.json:
        write_json_atomically(a.json, {"source": a.results, "loads": [dataclasses.asdict(d) for d in decs]})
    return 0


if __name__ == "__main__":
    sys.exit(main())
