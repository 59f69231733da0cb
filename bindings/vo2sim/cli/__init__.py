"""The ``vo2sim`` command line.

    vo2sim muscle info|isometric|isovelocity|ramp|workloop [options] [--json]
    vo2sim muscle curves --out DIR
    vo2sim model info|geometry|inverse [options] [--json]
    vo2sim simulate --load-W P (--params FILE.json | --zero) [--json]
    vo2sim bench [--json]
    vo2sim predict --out DIR [--preset NAME] [--resume] [--scheduler ADDRESS] [--compare BASELINE.json]
                   [--energetics tsianos2012|umberger2010|bhargava2004|uchida2016]
    vo2sim compare-energetics RESULTS... --out DIR
    vo2sim sensitivity --out DIR [--preset NAME] [--resume] [--scheduler ADDRESS]
    vo2sim numerics [--env] [--json]

Every subcommand documents its options, with units and defaults, in ``--help`` (every parser
uses common.HelpFormatter; tests/python/test_cli_help.py checks them all); the presets are
listed by ``vo2sim predict --help``; the JSON summaries are documented in docs/cli.md. Errors
are reported on stderr as ``vo2sim: error: ...`` with exit status 2 and no partial output files;
a run stopped by SIGINT, SIGTERM or SIGHUP exits with 128 + the signal's number
(vo2sim.runguard).
"""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from .. import _core
from ..progress import tell  # the last word, unless the terminal is gone (after a SIGHUP)
from ..runguard import RunStopped
from . import model as _model
from . import muscle as _muscle
from . import numerics as _numerics
from . import predict as _predict
from . import sensitivity as _sensitivity
from . import task as _task
from .common import EXIT_USAGE, CliError, HelpFormatter, dumps, write_atomically  # noqa: F401


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vo2sim", description="Predict metabolic energy and oxygen uptake by simulating "
                                   "energetic muscles (Tsianos 2012 / Virtual Muscle 4).",
        formatter_class=HelpFormatter)
    parser.add_argument("--version", action="version", version=f"vo2sim {_core.__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True)

    _muscle.add_parsers(sub)
    _model.add_parsers(sub)
    _task.add_parsers(sub)
    _predict.add_parsers(sub)
    _predict.add_compare_parser(sub)
    _sensitivity.add_parsers(sub)
    _numerics.add_parsers(sub)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    if argv is None:  # the command line itself: a search re-executes with pinned numerics
        from ..reproducibility import pin_command_line
        pin_command_line(sys.argv[1:])
    parser = build_parser()
    a = parser.parse_args(argv)
    try:
        a.func(a)
    except RunStopped as e:  # a signal: the checkpoints are whole, a resume continues (docs/running.md)
        tell(sys.stderr, f"vo2sim: {e}")
        return e.exit_status
    except (CliError, _core.Vo2simError, ValueError, OSError) as e:
        tell(sys.stderr, f"vo2sim: error: {e}")
        return EXIT_USAGE
    return 0


if __name__ == "__main__":
    sys.exit(main())
