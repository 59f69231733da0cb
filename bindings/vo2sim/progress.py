"""Progress of the long commands (vo2sim predict, vo2sim sensitivity). On a terminal: one status
line that updates in place (tqdm), with the lasting events (a finished trial, a case begun)
printed above it. Elsewhere (a log file, CI): the lasting events, and the status at most once
per `interval_s` seconds, so that a log holds tens of lines per hour, not one per generation."""
from __future__ import annotations

import math
import os
import time
from typing import Callable, Optional

__all__ = ["Progress", "tell"]

_NO_CUT = 100000  # characters: a status line tqdm never shortens


def _columns(stream) -> int:
    """The terminal's width in characters (0 if it does not say)."""
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


def tell(stream, text: str) -> None:
    """One line on `stream`, flushed; a stream that fails (a terminal closed under the run) is
    passed over, as Progress does."""
    try:
        print(text, file=stream, flush=True)
    except OSError:
        pass


class Progress:
    """Status line and events on `stream` (a terminal or not; see the module docstring)."""

    def __init__(self, stream, interval_s: float = 30.0, clock: Callable[[], float] = time.monotonic):
        self.stream, self.interval_s, self.clock = stream, float(interval_s), clock
        isatty = getattr(stream, "isatty", None)
        self._bar = None
        if isatty is not None and isatty():
            from tqdm import tqdm
            # tqdm fits the line to the terminal's size, and a terminal that reports none (a bare
            # pseudo-terminal: 0 x 0) would get every status hidden: then a size is given.
            width = {"dynamic_ncols": True} if _columns(stream) > 0 else {"ncols": _NO_CUT, "nrows": 24}
            self._bar = tqdm(bar_format="{desc}", file=stream, leave=False, **width)
        self._last = -math.inf
        self._pending: Optional[str] = None  # the latest status not yet printed (not a terminal)

    def status(self, text: str) -> None:
        """The current state, e.g. a generation's best: replaces the previous one."""
        self._quietly(self._status, text)

    def event(self, text: str) -> None:
        """Something that lasts (a trial finished, a case begun): always printed, on its own line."""
        self._quietly(self._event, text)

    def _quietly(self, write, text: str) -> None:
        # A stream that fails (the terminal closed under a run, after its SIGHUP) ends the
        # display, not the run.
        if self.stream is None:
            return
        try:
            write(text)
        except OSError:
            self._bar, self.stream = None, None

    def _status(self, text: str) -> None:
        if self._bar is not None:
            self._bar.set_description_str(text, refresh=True)
            return
        now = self.clock()
        if now - self._last >= self.interval_s:
            print(text, file=self.stream, flush=True)
            self._last, self._pending = now, None
        else:
            self._pending = text

    def _event(self, text: str) -> None:
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
            return
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """End the status line (on a terminal, it is cleared)."""
        if self._bar is not None:
            try:
                self._bar.close()
            except OSError:
                pass
            self._bar = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
