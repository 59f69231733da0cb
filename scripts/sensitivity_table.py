#!/usr/bin/env python3
"""The table and figures of docs/sensitivity.md from a `vo2sim sensitivity` run.

    .venv/bin/python scripts/sensitivity_table.py DIR [--save-runs RUNS.json] [--figures PREFIX]

Prints the Markdown table (vo2sim.reports.sensitivity_report.markdown_table) of DIR/sensitivity.json;
--save-runs writes that document with every case's results.json (without the winners' time
series) beside it, the committed copy that test_documented_sensitivity_table re-simulates;
--figures writes PREFIX_knee_range_upper_limit.png and PREFIX_economy.png.
"""
from __future__ import annotations

import argparse
import os
import sys

from vo2sim.files import read_document, write_json_atomically
from vo2sim.predict.documents import compact, read_results
from vo2sim.reports.sensitivity_report import markdown_table, write_figures


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="the --out directory of a finished vo2sim sensitivity run")
    p.add_argument("--save-runs", metavar="RUNS.json", help="write the run's document and its cases' results")
    p.add_argument("--figures", metavar="PREFIX", help="write the report's two figures as PNG files")
    a = p.parse_args(argv)
    doc = read_document(os.path.join(a.dir, "sensitivity.json"), "sensitivity", "sensitivity run")
    print(markdown_table(doc))
    if a.save_runs:
        runs = {c["name"]: compact(read_results(os.path.join(a.dir, "cases", c["name"])))
                for c in doc["cases"] if "failed" not in c}
        write_json_atomically(a.save_runs, {"sensitivity": doc, "runs": runs})
    if a.figures:
        for path in write_figures(doc, os.path.dirname(a.figures) or ".", os.path.basename(a.figures)):
            print(path, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
