"""Checks of the Python layer's own quantities (the ones the C++ core does not define: experiment
protocols, sample counts, optimizer sizes), worded as the core words its errors:
"<where>: invalid <name> = <value>: <requirement>".

Physical quantities the core defines (muscle parameters, masses, gravity, loads, the model's
task) are checked once, in C++, and bound; they are not re-checked here.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from . import _core

__all__ = ["is_integer", "is_number", "require_integer", "require_number"]


def is_integer(v) -> bool:
    """An int or NumPy integer, not a bool (True would pass for 1) and not a float (2.7 is no
    count, and 2.0 is refused too so that nothing is silently truncated)."""
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def is_number(v) -> bool:
    """A real number (int, float or their NumPy kinds), not a bool, a string or a complex."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _bad(where: str, name: str, v, requirement: str, error=None):
    raise (error or _core.InvalidParameterError)(f"{where}: invalid {name} = {v!r}: {requirement}")


def require_integer(where: str, name: str, v, lo: int, hi: int, why: str = "") -> int:
    """`v` as an int if it is an integer in [lo, hi], else InvalidParameterError."""
    if not (is_integer(v) and lo <= v <= hi):
        _bad(where, name, v, f"must be an integer in [{lo}, {hi}]" + (f" ({why})" if why else ""))
    return int(v)


def require_number(where: str, name: str, v, lo: float = -math.inf, hi: float = math.inf, *,
                   lo_open: bool = False, hi_open: bool = False, why: str = "", finite: bool = True,
                   error=None) -> float:
    """`v` as a float if it is a number in the interval (and finite, unless `finite` is False:
    an infinite limit may then mean "none"), else `error` (InvalidParameterError)."""
    ok = is_number(v) and not math.isnan(v) and (math.isfinite(v) or not finite) and \
        (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        interval = ("(" if lo_open else "[") + f"{lo:g}, {hi:g}" + (")" if hi_open else "]")
        _bad(where, name, v, f"must be a{' finite' if finite else ''} number in {interval}" +
             (f" ({why})" if why else ""), error)
    return float(v)


def optional_integer(where: str, name: str, v, lo: int, hi: int, why: str = "") -> Optional[int]:
    return None if v is None else require_integer(where, name, v, lo, hi, why)
