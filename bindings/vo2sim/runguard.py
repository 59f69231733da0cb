"""A long run's safety (vo2sim predict, vo2sim sensitivity; docs/running.md): one live run per
output directory, a stop on SIGINT, SIGTERM or SIGHUP at the next checkpoint, and a write that
fails (a full disk) ending the run with the way to resume.

- **The directory's lock.** A run holds an advisory lock (flock) on ``OUT/.vo2sim.lock`` for its
  whole life; a second run on the same directory (a ``--resume`` too) is refused, naming the
  process that holds it. The kernel releases the lock when its process ends, however it ends, so
  a lock left by a killed run never blocks the resume. While a run holds the lock, the file's
  text names it; a run that ends empties it. The file itself stays: deleting a file another
  process has locked would let a third one lock a new file of the same name.
- **Signals.** The first SIGINT, SIGTERM or SIGHUP (Ctrl-C, a cluster scheduler, a closed
  terminal) is noted and the run goes on to the end of its current generation, whose checkpoint
  is then written; at that checkpoint it stops with RunStopped. A second signal stops it at once;
  the previous generation's checkpoint is then the last one, whole, because every file is written
  atomically (vo2sim.files). A signal the process was started ignoring (``nohup`` ignores SIGHUP)
  stays ignored.
- **Write failures.** A checkpoint or results write that fails (ENOSPC, EDQUOT, EIO, EROFS)
  leaves the file it would have replaced whole (vo2sim.files.write_bytes_atomically) and ends the
  run with RunWriteError, which says so and how to resume.

The lock and the signal handlers are the process's, as the kernel's are: a guard is entered in the
main thread (elsewhere Python cannot install signal handlers, and the guard then only locks).
"""
from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import os
import signal
import socket
import sys
import threading
from typing import Iterator, Optional

from . import _core

__all__ = ["LOCK_NAME", "STOP_SIGNALS", "WRITE_FAILURES", "RunLockedError", "RunStopped", "RunWriteError",
           "DirectoryLock", "StopOnSignal", "guarded_run"]

#: The lock file in a run's output directory.
LOCK_NAME = ".vo2sim.lock"
#: The signals that stop a run at its next checkpoint.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: The errors of a write that more room, or a working disk, would let succeed.
WRITE_FAILURES = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS)


class RunLockedError(_core.InvalidParameterError):
    """Another live process runs in the output directory."""


class RunStopped(Exception):
    """The run was stopped by a signal; its checkpoints are whole and a resume continues it."""

    def __init__(self, signum: int, message: str):
        super().__init__(message)
        self.signum = signum

    @property
    def exit_status(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + its number."""
        return 128 + self.signum


class RunWriteError(OSError):
    """A file of the run could not be written; the one it would replace is whole."""


def _holder_text() -> str:
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    command = " ".join(["vo2sim", *sys.argv[1:]]) if sys.argv and sys.argv[0] else "python"
    return f"pid {os.getpid()} on {socket.gethostname()}, started {started}: {command}\n"


def _read_holder(fd: int) -> str:
    """The holder's text in a lock file another process holds ("" if it cannot be read)."""
    try:
        return os.pread(fd, 4096, 0).decode("utf-8", "replace").strip()
    except OSError:
        return ""


class DirectoryLock:
    """The advisory lock on ``directory/.vo2sim.lock`` (see the module docstring); `what` names
    the run in the refusal ("predict")."""

    def __init__(self, directory: str, what: str):
        self.directory, self.what = directory, what
        self.path = os.path.join(directory, LOCK_NAME)
        self._fd: Optional[int] = None

    def acquire(self) -> None:
        os.makedirs(self.directory, exist_ok=True)
        try:
            # O_NOFOLLOW: a symbolic link planted as the lock is refused, not followed elsewhere.
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o666)
        except OSError as e:
            raise self._cannot(e) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            held = e.errno in (errno.EWOULDBLOCK, errno.EACCES)  # another open file holds it
            holder = _read_holder(fd) if held else ""
            os.close(fd)
            if not held:
                raise self._cannot(e) from None
            raise RunLockedError(f"{self.what}: --out {self.directory!r} is in use by another run "
                                 f"({holder or 'its process did not say which'}); wait for it to end, stop it, "
                                 f"or choose another --out") from None
        try:
            text = _holder_text().encode("utf-8")
            os.ftruncate(fd, 0)
            os.pwrite(fd, text, 0)
        except OSError:
            pass  # the lock holds without its description (a full disk: the run's writes will say so)
        self._fd = fd

    def _cannot(self, e: OSError) -> Exception:
        return _core.InvalidParameterError(f"{self.what}: cannot lock {self.path}: {e.strerror or e}")

    def release(self) -> None:
        if self._fd is not None:
            try:  # the text says who holds the lock, so it goes with the lock
                os.ftruncate(self._fd, 0)
            except OSError:
                pass
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "DirectoryLock":
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


class StopOnSignal:
    """Notes the first of STOP_SIGNALS and stops the run at its next check(); a second one stops
    it at once. Installed by ``with``: the previous handlers are restored on leaving. `stream`
    receives the one-line notice (written to its file descriptor directly: a handler may run in
    the middle of another write to the same stream)."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.signum: Optional[int] = None
        self._previous = {}

    def _say(self, text: str) -> None:
        try:
            os.write(self.stream.fileno(), (text + "\n").encode("utf-8", "replace"))
        except (AttributeError, OSError, ValueError):
            pass  # no descriptor, or the terminal is gone (SIGHUP): the run goes on silently

    def _handle(self, signum, frame) -> None:
        name = signal.Signals(signum).name
        if self.signum is None:
            self.signum = signum
            self._say(f"vo2sim: {name}: stopping once this generation's checkpoint is written "
                      f"(send it again to stop at once)")
            return
        raise RunStopped(signum, f"stopped at once by a second {name}: the previous generation's checkpoint is the "
                                 f"last; run the same command with --resume to continue")

    def check(self) -> None:
        """Raise RunStopped if a stop was asked for (called where a checkpoint has just been
        written)."""
        if self.signum is not None:
            name = signal.Signals(self.signum).name
            raise RunStopped(self.signum, f"stopped by {name} after a checkpoint was written; run the same "
                                          f"command with --resume to continue")

    def __enter__(self) -> "StopOnSignal":
        if threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                old = signal.getsignal(s)
                if old == signal.SIG_IGN:
                    continue  # e.g. SIGHUP under nohup: the user asked for the run to survive it
                self._previous[s] = old
                signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._previous.items():
            signal.signal(s, old if old is not None else signal.SIG_DFL)
        self._previous = {}


@contextlib.contextmanager
def guarded_run(out_dir: str, what: str, stop: Optional[StopOnSignal] = None, stream=None) -> Iterator[StopOnSignal]:
    """The lock on `out_dir` and the signal handlers for a run's life, yielding the StopOnSignal
    whose check() the run calls after each checkpoint. `stop`, if given, is an enclosing run's
    (a sensitivity study's case): its handlers stay, and a signal it noted is not lost. A write
    that fails inside (WRITE_FAILURES) becomes RunWriteError naming the file and the resume."""
    with DirectoryLock(out_dir, what):
        with contextlib.ExitStack() as stack:
            guard = stop if stop is not None else stack.enter_context(StopOnSignal(stream))
            try:
                yield guard
            except RunWriteError:
                raise
            except OSError as e:
                if e.errno not in WRITE_FAILURES:
                    raise
                error = RunWriteError(f"{what}: {e}. The file it would have replaced is whole, and so is every "
                                      f"earlier checkpoint in {out_dir!r}: make room (or mend the disk) and run the "
                                      f"same command with --resume to continue")
                error.errno = e.errno
                raise error from None
