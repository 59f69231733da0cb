#!/usr/bin/env python3
"""Draw the energetics comparison figures into docs/figures/ (or --out DIR): energy rate and
efficiency against shortening velocity per fibre type for the human and transcribed sets with
the human data points, and isometric energy rate against excitation.

    .venv/bin/python scripts/draw_energetics_figures.py [--out docs/figures]
"""
import argparse
import pathlib

from vo2sim.reports.figures import energetics

ROOT = pathlib.Path(__file__).resolve().parents[1]

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    a = ap.parse_args()
    for path in energetics.draw_all(a.out, str(ROOT / "models/energetics/human_energetics_literature.csv")):
        print("wrote", path)
