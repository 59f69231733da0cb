#!/usr/bin/env python3
"""Draw the energetic muscle's characteristic curves into docs/figures/ (or --out DIR).

    .venv/bin/python scripts/draw_muscle_curves.py [--out docs/figures]

The figures are computed through the model (vo2sim.reports.figures.muscle_curves); see
docs/muscle_model.md for what each one shows.
"""
import argparse
import pathlib

from vo2sim.reports.figures import muscle_curves

ROOT = pathlib.Path(__file__).resolve().parents[1]

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    a = ap.parse_args()
    for path in muscle_curves.draw_all(a.out):
        print("wrote", path)
