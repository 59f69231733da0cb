"""``vo2sim predict``: the study's prediction of VO2 at several ergometer loads."""
from __future__ import annotations

import dataclasses
import os
import sys

from .common import CliError, check_out_dir, dumps

EXIT_BEYOND_TOLERANCE = 1


ESTABLISHED = ("umberger2010", "bhargava2004", "uchida2016")


def _task_spec(model, energetics) -> "TaskSpec":
    """--energetics: an established model, tsianos2012 (the default set), or a Tsianos set."""
    from .. import _core
    from ..evaluate import TaskSpec
    names = ("tsianos2012",) + ESTABLISHED + tuple(_core.Tsianos2012Energetics.builtin_names())
    if energetics is not None and energetics not in names and not os.path.isfile(energetics):
        raise CliError(f"--energetics {energetics}: unknown (expected one of {', '.join(names)}, or a JSON file)")
    if energetics in ESTABLISHED:
        return TaskSpec(model, None, established=energetics)
    return TaskSpec(model, None if energetics in (None, "tsianos2012") else energetics)


def _loads(text: str):
    """Comma-separated loads in W (their range is the ergometer's, checked by PredictSettings)."""
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise CliError(f"--loads {text!r}: expected comma-separated numbers in W, e.g. 0,11,23.5")


def cmd_predict(a):
    from ..evaluate import TaskSpec
    from ..predict import PRESETS, check_baseline, compare_results, predict
    s = PRESETS[a.preset]
    overrides = {}
    if a.loads is not None:
        overrides["loads_W"] = _loads(a.loads)
    if a.cycles is not None:
        overrides["num_cycles"] = a.cycles
    for name in ("trials", "optimizer", "cost", "energy_weight", "population_size", "max_generations", "seed", "start",
                 "sigma0", "strategy", "stall_generations", "stall_tolerance", "restart_agreement",
                 "restart_population_growth", "refine_sigma0"):
        v = getattr(a, name)
        if v is not None:
            overrides[name] = v
    if a.quadriceps_only:
        overrides["quadriceps_only"] = True
    if a.ga_option:
        overrides["ga_options"] = tuple(_ga_option(t) for t in a.ga_option)
    s = dataclasses.replace(s, **overrides)
    s.validate()
    baseline = None
    if a.compare:
        from .. import jsonfile
        baseline = jsonfile.read(a.compare, "baseline")
        check_baseline(baseline, a.compare)
    out = a.out
    check_out_dir(out)
    doc = predict(s, out, resume=a.resume, scheduler=a.scheduler, spec=_task_spec(a.model, a.energetics),
                  report=not a.no_report, log=sys.stderr if not a.quiet else open(os.devnull, "w"),
                  **worker_timeout(a))
    summary = [{k: l[k] for k in ("load_W", "metabolic_rate_W", "vo2_pulmonary_rise_L_min", "vo2_knee_extensors_L_min",
                                  "acceptable")} for l in doc["loads"]]
    if a.json:
        print(dumps({"results": os.path.join(out, "results.json"), "loads": summary}))
    else:
        per_load = (f"{s.trials} trial(s) per load" if s.strategy == "trials"
                    else f"up to {s.trials} restarts and a refinement per load")
        print(f"vo2sim predict ({a.preset} preset, {s.optimizer}, {per_load}): {doc['wall_time_s'] / 60:.1f} min")
        print("  load (W)  leg rate (W)  pulmonary VO2 rise (L/min)  knee-extensor VO2 (L/min)  acceptable")
        for l in summary:
            print(f"  {l['load_W']:8.1f}  {l['metabolic_rate_W']:12.1f}  {l['vo2_pulmonary_rise_L_min']:26.3f}  "
                  f"{l['vo2_knee_extensors_L_min']:25.3f}  {'yes' if l['acceptable'] else 'no'}")
        print(f"results: {os.path.abspath(os.path.join(out, 'results.json'))}")
        if not a.no_report:
            print(f"report:  {os.path.abspath(os.path.join(out, 'report.html'))}")
    if baseline is not None:
        ok, lines = compare_results(doc, baseline)
        print("\n".join(lines), file=sys.stderr if a.json else sys.stdout)
        if not ok:
            raise SystemExit(EXIT_BEYOND_TOLERANCE)


def worker_timeout(a) -> dict:
    """--worker-timeout-s as predict's keyword (absent: predict's default)."""
    return {} if a.worker_timeout_s is None else {"worker_timeout_s": a.worker_timeout_s}


def _ga_option(text: str):
    """NAME=VALUE: the value as an int, else a float, else the text (GAOptions checks it)."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise CliError(f"--ga-option {text!r}: expected NAME=VALUE, e.g. crossover_fraction=0.6")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def add_parsers(sub) -> None:
    from ..predict import PRESETS, STARTS, STRATEGIES
    p = sub.add_parser("predict", help="predict metabolic rate and VO2 at ergometer loads (the study's pipeline)",
                       description="Optimize the muscle excitations at each load (several trials), pick the "
                                   "lowest-energy acceptable one, convert to VO2; write results.json and report.html.")
    p.add_argument("--preset", choices=sorted(PRESETS), default="quick",
                   help="quick: about 8 min, one CMA-ES trial per load (continuation start); paper: the study's 10 trials")
    p.add_argument("--out", required=True, help="output directory (results.json, report.html, checkpoints/)")
    p.add_argument("--loads", default=None, help="comma-separated loads in W (default: the study's 0,11,23.5,35.5,47)")
    p.add_argument("--trials", type=int, default=None, help="trials per load")
    p.add_argument("--optimizer", choices=["cmaes", "ga"], default=None)
    p.add_argument("--cost", choices=["constrained", "weighted"], default=None)
    p.add_argument("--energy-weight", type=float, default=None, help="Ew of the weighted cost (deg^2 s per W)")
    p.add_argument("--population-size", type=int, default=None)
    p.add_argument("--max-generations", type=int, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--start", choices=list(STARTS), default=None,
                   help="random; typical (the built-in set); continuation (the best at this load of the typical "
                        "set, the finished loads' winners and the interpolation between the finished neighbours' "
                        "winners; loads visited from the typical set's best outward, docs/predict.md)")
    p.add_argument("--sigma0", type=float, default=None,
                   help="CMA-ES initial step, a fraction of each parameter's range in (0, 1] (default 0.25; the "
                        "quick preset 0.05)")
    p.add_argument("--ga-option", action="append", default=None, metavar="NAME=VALUE",
                   help="a MATLAB ga option for --optimizer ga (repeatable): crossover_fraction, crossover "
                        "(scattered|intermediate), intermediate_ratio, mutation (adaptfeasible|gaussian), "
                        "gaussian_scale, gaussian_shrink, elite_count, stall_generations, function_tolerance, "
                        "fitness_limit, time_limit_s (docs/predict.md)")
    p.add_argument("--strategy", choices=list(STRATEGIES), default=None,
                   help="trials: independent trials of max-generations each; converged: CMA-ES restarts in the "
                        "quadriceps' 12 parameters until two agree, then a refinement in all 39 (docs/predict.md)")
    p.add_argument("--stall-generations", type=int, default=None, metavar="N",
                   help="stop a CMA-ES run when its best cost improved by less than --stall-tolerance in N "
                        "generations (0: never; converged preset 50)")
    p.add_argument("--stall-tolerance", type=float, default=None, metavar="FRACTION",
                   help="the stagnation rule's improvement, a fraction of the best cost (converged preset 0.005)")
    p.add_argument("--restart-agreement", type=float, default=None, metavar="FRACTION",
                   help="converged: stop restarting when the two best acceptable rates agree within this fraction "
                        "(converged preset 0.005; 0: run every restart)")
    p.add_argument("--restart-population-growth", type=float, default=None, metavar="FACTOR",
                   help="converged: each restart's population is the last one's times FACTOR (2: IPOP; 1: same size)")
    p.add_argument("--refine-sigma0", type=float, default=None, metavar="FRACTION",
                   help="converged: the all-muscle refinement's first step, a fraction of each range (0.02)")
    p.add_argument("--cycles", type=int, default=None, help="cycles per simulation (default 4, the last averaged)")
    p.add_argument("--quadriceps-only", action="store_true", help="12 free parameters, the other muscles unexcited")
    p.add_argument("--model", default=None, help="knee model file")
    p.add_argument("--energetics", default=None, metavar="MODEL_OR_SET",
                   help="the energetics the optimizer minimizes and VO2 is predicted from: tsianos2012 (the "
                        "default human set), umberger2010, bhargava2004, uchida2016 (established models computed "
                        "from the same muscle states), or a Tsianos 2012 coefficient set (built-in name or JSON file)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--worker-timeout-s", type=float, default=None, metavar="S",
                   help="with --scheduler: give up when no Dask worker has joined, or none is left, for S seconds "
                        "(default 60); the checkpoints are kept for --resume")
    p.add_argument("--resume", action="store_true", help="continue the run whose checkpoints are in --out")
    p.add_argument("--compare", default=None, metavar="BASELINE.json",
                   help="compare with a baseline results.json; exit 1 beyond the tolerances")
    p.add_argument("--no-report", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_predict)


def _cmd_compare(a) -> None:
    from ..compare_energetics import compare, read_results, write_comparison_report
    out = a.out
    check_out_dir(out)
    docs = [read_results(p) for p in a.results]  # every input read before anything is written
    doc = compare(docs)
    paths = write_comparison_report(doc, out)
    if a.json:
        print(dumps({"comparison": paths[0], "report": paths[1], "differences": doc["differences"]}))
    else:
        models = [r["energetics_model"] for r in doc["runs"]]
        print("  load (W)  " + "  ".join(f"{m:>22s}" for m in models) + "   (knee-extensor VO2, L/min)")
        for i, P in enumerate(doc["loads_W"]):
            print(f"  {P:8g}  " + "  ".join(f"{r['loads'][i]['vo2_knee_extensors_L_min']:22.3f}" for r in doc["runs"]))
        print(f"comparison: {paths[0]}\nreport:     {paths[1]}")


def add_compare_parser(sub) -> None:
    p = sub.add_parser("compare-energetics", help="compare predictions made with different energetics models",
                       description="Line up vo2sim predict results made with different --energetics, price every "
                                   "run's winning motions with every model, and say where the models differ; "
                                   "write comparison.json and comparison.html.")
    p.add_argument("results", nargs="+", help="results.json files or the directories holding them")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_compare)

