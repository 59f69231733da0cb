#!/usr/bin/env python3
"""The candidate causes of docs/validity.md, each a variant of the default prediction
(vo2sim.analyses.causes).

    .venv/bin/python scripts/causes.py list
    .venv/bin/python scripts/causes.py run NAME --out DIR [--resume] [--quiet]
    .venv/bin/python scripts/causes.py table DEFAULT.json [NAME=RESULTS ...] [--runs-file RUNS.json]
                                       [--save-runs RUNS.json] [--run K] [--json OUT] [--figure PNG]
                                       [--report DIR] [--variants NAME,...]

run: a re-optimized cause's vo2sim predict (the converged preset, seed 0, as the committed
default run; checkpointed, resumable; about as long as the default run). table: every cause on
the default run's loads: the conversion and same-motion variants computed here from DEFAULT.json
(a results.json, or docs/data_converged_runs.json's run K, default 0), the re-optimized ones read
from their results; prints the Markdown table of docs/validity.md and writes the numbers and the
figure.
"""
from __future__ import annotations

import argparse
import os
import sys

from vo2sim import jsonfile
from vo2sim.analyses import causes
from vo2sim.files import write_json_atomically
from vo2sim.predict.documents import compact, read_results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="the causes, their kinds and sources")
    r = sub.add_parser("run", help="run a re-optimized cause")
    r.add_argument("name")
    r.add_argument("--out", required=True)
    r.add_argument("--resume", action="store_true")
    r.add_argument("--quiet", action="store_true")
    t = sub.add_parser("table", help="the table of causes")
    t.add_argument("default")
    t.add_argument("runs", nargs="*", metavar="NAME=RESULTS")
    t.add_argument("--runs-file")
    t.add_argument("--save-runs")
    t.add_argument("--run", type=int, default=0)
    t.add_argument("--json")
    t.add_argument("--figure")
    t.add_argument("--report", metavar="DIR", help="write DIR/report.html: the default run's report with the "
                   "--variants drawn beside it in the knee-extensor VO2 figure")
    t.add_argument("--variants", default="", help="comma-separated cause names for --report and --figure "
                   "(default: every cause)")
    a = ap.parse_args(argv)
    if a.command == "list":
        for c in causes.CAUSES:
            print(f"{c.name} [{c.item}; {c.kind}]: {c.change}. Source: {c.source}")
        return 0
    if a.command == "run":
        doc = causes.run_reoptimized(causes.cause(a.name), a.out, resume=a.resume,
                                     log=open(os.devnull, "w") if a.quiet else sys.stderr)
        from vo2sim.reports.report import write_report
        write_report(doc, a.out)
        print(os.path.join(a.out, "results.json"))
        return 0
    runs = {}
    for item in a.runs:
        name, sep, path = item.partition("=")
        if not sep:
            ap.error(f"invalid run {item!r}: expected NAME=RESULTS")
        runs[name] = read_results(path)
    if a.runs_file:
        for name, doc in jsonfile.read(a.runs_file, "runs file")["runs"].items():
            jsonfile.validate(doc, "predict_results", f"{a.runs_file}: runs.{name}")
            runs[name] = doc
    if a.save_runs:
        write_json_atomically(a.save_runs, {"runs": {name: compact(doc) for name, doc in runs.items()}})
    table = causes.causes_table(read_results(a.default, a.run), runs)
    print(causes.markdown_table(table))
    if a.json:
        causes.write_table(table, a.json)
    names = [n for n in a.variants.split(",") if n] or None
    if a.figure:
        from vo2sim.reports.causes_figure import plot_table
        plot_table(table, a.figure, names)
    if a.report:
        from vo2sim.reports.report import write_report
        rows = [r for r in table["rows"] if r["name"] != "default" and (names is None or r["name"] in names)]
        print(write_report(read_results(a.default, a.run), a.report, variants=rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
