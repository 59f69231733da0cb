#!/usr/bin/env python3
"""Draw the leg model's figures into docs/figures/ (or --out DIR): moment arms against OpenSim
4.6 (from ../shared/reference/delp_knee_moment_arms.csv when present), passive fascicle
operating ranges, and the task's inverse dynamics at the study's loads.

    .venv/bin/python scripts/draw_knee_figures.py [--out docs/figures]
"""
import argparse
import pathlib

from vo2sim.reports.figures import knee

ROOT = pathlib.Path(__file__).resolve().parents[1]

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    a = ap.parse_args()
    csv_path = ROOT.parent / "shared/reference/delp_knee_moment_arms.csv"
    for path in knee.draw_all(a.out, str(csv_path)):
        print("wrote", path)
