#!/usr/bin/env python3
"""Draw the leg model's figures into docs/figures/ (or --out DIR): moment arms against OpenSim
4.6 (from REFERENCE/delp_knee_moment_arms.csv when a reference folder is given: --reference DIR
or $VO2SIM_REFERENCE_DIR), passive fascicle operating ranges, and the task's inverse dynamics at
the study's loads.

    .venv/bin/python scripts/draw_knee_figures.py [--reference DIR] [--out docs/figures]
"""
import argparse
import os
import pathlib

from vo2sim.inputs import REFERENCE_ENVIRONMENT, reference_dir
from vo2sim.reports.figures import knee

ROOT = pathlib.Path(__file__).resolve().parents[1]

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--reference", metavar="DIR", help=f"the reference folder (default: ${REFERENCE_ENVIRONMENT})")
    a = ap.parse_args()
    given = a.reference or os.environ.get(REFERENCE_ENVIRONMENT)
    csv_path = str(pathlib.Path(reference_dir(given)) / "delp_knee_moment_arms.csv") if given else None
    for path in knee.draw_all(a.out, csv_path):
        print("wrote", path)
