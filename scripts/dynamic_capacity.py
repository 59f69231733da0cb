#!/usr/bin/env python3
"""The quadriceps' dynamic moment capacity against the target motion's need (docs/validity.md,
"47 W under the calibrated ergometer"): vo2sim.analyses.sensitivity.dynamic_moment_capacity for the built-in
leg with the ergometer law's constant calibrated and as the study gives it, and with the
quadriceps tendons' other reading (L0T = the file's tendon length), as a Markdown table, and each
muscle at the binding sample of the calibrated law at 47 W.

    .venv/bin/python scripts/dynamic_capacity.py [--loads 0,11,23.5,35.5,47,60]
"""
from __future__ import annotations

import argparse

from vo2sim.model_variant import base_model_json, model_variant
from vo2sim.analyses.sensitivity import dynamic_moment_capacity
from vo2sim.task import QUADRICEPS

VARIANTS = (
    ("calibrated law (c = 2.0012)", {"ergometer_constant": "calibrated"}),
    ("the study's c = 2.62", {"ergometer_constant": "study"}),
    ("calibrated law, quadriceps L0T = the file's tendon length",
     {"ergometer_constant": "calibrated", "quadriceps": {m: {"tendon_length_at_F0_over_slack": 1.0} for m in QUADRICEPS}}),
)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--loads", default="0,11,23.5,35.5,47,60", help="comma-separated loads (W)")
    a = p.parse_args(argv)
    loads = tuple(float(x) for x in a.loads.split(","))
    print("| leg | load (W) | largest need / capacity | at (deg, deg/s) | need, capacity, isometric (N m) | "
          "share of the cycle short |")
    print("|---|---|---|---|---|---|")
    binding = None
    for name, change in VARIANTS:
        cap = dynamic_moment_capacity(model_variant(base_model_json(), why=name, **change), loads)
        for load in cap["loads"]:
            print(f"| {name} | {load['load_W']:g} | {load['largest_required_to_capacity']:.3f} | "
                  f"{load['at_knee_angle_deg']:.1f}, {load['at_knee_speed_deg_s']:.0f} | {load['required_Nm']:.1f}, "
                  f"{load['capacity_Nm']:.1f}, {load['isometric_capacity_Nm']:.1f} | {load['short_fraction_of_cycle']:.2f} |")
            if binding is None and name.startswith("calibrated law (") and load["load_W"] == 47.0:
                binding = load
    if binding is not None:
        print()
        print(f"At the calibrated law's binding sample at 47 W ({binding['at_knee_angle_deg']:.1f} deg, "
              f"{binding['at_knee_speed_deg_s']:.0f} deg/s):")
        print()
        print("| muscle | fascicle length (L0) | fascicle velocity (L0/s) | force (F0) | moment (N m) |")
        print("|---|---|---|---|---|")
        for code, m in binding["muscles_there"].items():
            print(f"| {code} | {m['fascicle_length_L0']:.3f} | {m['fascicle_velocity_L0_per_s']:.2f} | "
                  f"{m['force_over_F0']:.3f} | {m['moment_Nm']:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
