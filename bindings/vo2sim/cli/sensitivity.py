"""vo2sim sensitivity: the study's one-at-a-time sensitivity analysis (vo2sim.analyses.sensitivity)."""
from __future__ import annotations

import dataclasses
import os
import sys

from .common import CliError, HelpFormatter, check_out_dir, dumps
from .predict import preset_default, preset_population, worker_timeout


def _cmd(a) -> None:
    from ..analyses.sensitivity import CASES, SENSITIVITY_PRESETS, run_sensitivity
    s = SENSITIVITY_PRESETS[a.preset]
    overrides = {k: v for k, v in (("trials", a.trials), ("max_generations", a.max_generations),
                                   ("population_size", a.population_size), ("num_cycles", a.cycles)) if v is not None}
    s = dataclasses.replace(s, **overrides)
    cases = CASES
    if a.cases:
        names = [c.strip() for c in a.cases.split(",") if c.strip()]
        known = {c.name: c for c in CASES}
        unknown = [n for n in names if n not in known]
        if unknown:
            raise CliError(f"--cases {a.cases}: unknown case {unknown[0]!r} (known: {', '.join(known)})")
        # Repeated names reach run_sensitivity, which refuses them (before writing anything).
        cases = tuple(known[n] for n in (["nominal"] if "nominal" not in names else []) + names)
    out = a.out
    check_out_dir(out)
    doc = run_sensitivity(out, s, cases=cases, resume=a.resume, scheduler=a.scheduler,
                          log=sys.stderr if not a.quiet else open(os.devnull, "w"), **worker_timeout(a))
    from ..reports.sensitivity_report import write_sensitivity_report
    write_sensitivity_report(doc, out)  # the study returns, the command writes
    if a.json:
        print(dumps({"sensitivity": os.path.join(out, "sensitivity.json"), "report": os.path.join(out, "sensitivity.html"),
                     "cases": [{"name": c["name"], "loads": [{k: l[k] for k in ("load_W", "vo2_knee_extensors_L_min",
                                                                                 "vo2_knee_extensors_change_percent",
                                                                                 "acceptable")} for l in c["loads"]]}
                               for c in doc["cases"]]}))
    else:
        loads = [l["load_W"] for l in doc["cases"][0]["loads"]]
        print("  case                " + "".join(f"  {P:>5g} W: VO2, change" for P in loads))
        for c in doc["cases"]:
            if "failed" in c:
                print(f"  {c['name']:<20s}  failed: {c['failed']}")
                continue
            print(f"  {c['name']:<20s}" + "".join(
                f"  {l['vo2_knee_extensors_L_min']:6.3f} {l['vo2_knee_extensors_change_percent']:+6.1f} %"
                f"{' ' if l['acceptable'] else '*'}" for l in c["loads"]))
        print("  (* kinematics not acceptable)")
        print(f"results: {os.path.join(out, 'sensitivity.json')}\nreport:  {os.path.join(out, 'sensitivity.html')}")


def add_parsers(sub) -> None:
    from ..evaluate import DEFAULT_WORKER_TIMEOUT_S
    from ..analyses.sensitivity import CASES, SENSITIVITY_CONVERGED_RESTARTS, SENSITIVITY_LOADS_W, SENSITIVITY_PRESETS
    P = SENSITIVITY_PRESETS
    loads = ", ".join(f"{x:g}" for x in SENSITIVITY_LOADS_W)
    p = sub.add_parser("sensitivity", help="the study's sensitivity analysis: one input at a time, re-optimized",
                       description="Perturb hip flexion, the knee range and the quadriceps' configuration one at a time, "
                                   f"re-optimize and re-predict VO2 at {loads} W; write sensitivity.json and "
                                   "sensitivity.html. Cases: " + ", ".join(c.name for c in CASES) + ".",
                       formatter_class=HelpFormatter)
    p.add_argument("--out", required=True, help="output directory (sensitivity.json, sensitivity.html, cases/)")
    p.add_argument("--preset", choices=sorted(P), default="quick",
                   help=f"the vo2sim predict preset of that name (see its --help), at {loads} W; converged "
                        f"with at most {SENSITIVITY_CONVERGED_RESTARTS} restarts per load")
    p.add_argument("--cases", default=None, metavar="NAME,NAME,...",
                   help="comma-separated case names (default: all; nominal is always run)")
    p.add_argument("--trials", type=int, default=None,
                   help="trials per load; with the converged strategy, the most restarts (" + preset_default(P, "trials")
                        + ")")
    p.add_argument("--max-generations", type=int, default=None,
                   help="generations per trial, at most (" + preset_default(P, "max_generations") + ")")
    p.add_argument("--population-size", type=int, default=None,
                   help="individuals per generation (" + preset_default(P, preset_population) + ")")
    p.add_argument("--cycles", type=int, default=None,
                   help="cycles per simulation from rest, the last averaged (" + preset_default(P, "num_cycles") + ")")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: none, all local cores)")
    p.add_argument("--worker-timeout-s", type=float, default=None, metavar="S",
                   help="with --scheduler: give up when no Dask worker has joined, or none is left, for S seconds "
                        f"(default: {DEFAULT_WORKER_TIMEOUT_S:g}); the checkpoints are kept for --resume")
    p.add_argument("--resume", action="store_true", help="continue a killed run: finished cases are read, not redone")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true",
                   help="print the output paths and every case's per-load VO2 as JSON")
    p.set_defaults(func=_cmd)
