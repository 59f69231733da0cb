"""The files vo2sim reads, named on a command line or read back by a resume: refused unless each
is a regular file, before anything is read (docs/running.md).

A path that does not exist, is a directory, a FIFO, a device or a socket, or whose symbolic links
loop, is refused with a DataFileError naming the file and what it is; a FIFO is never opened for
a blocking read (which would wait for a writer forever), because every file is opened
non-blocking and checked on the open descriptor itself, so a file swapped between a check and
the open cannot pass. The C++ reader applies the same rules (plugin/src/io/JsonDocument.cpp,
readTextFile).
"""
from __future__ import annotations

import errno
import os
import stat
from typing import Optional

from . import _core

__all__ = ["read_bytes", "read_text", "check_readable", "REFERENCE_ENVIRONMENT", "reference_dir"]

#: The environment variable naming the folder of reference material that the maintainers' scripts
#: regenerate committed data from (scripts/models/, scripts/make_test_reference_data.py): OpenSim's
#: gait2392 model (Delp et al. 1990), as osim/gait2392_thelen2003muscle.osim, and OpenSim 4.6's
#: knee moment arms and path lengths of it, delp_knee_moment_arms.csv; read-only, never copied
#: into the project (tests/data/README.md). vo2sim's commands never read it.
REFERENCE_ENVIRONMENT = "VO2SIM_REFERENCE_DIR"


def _refuse(path: str, what: str, problem: str):
    e = _core.DataFileError(f"{path}: cannot read the {what}: {problem}")
    e.file, e.key_path, e.line = path, "", 0
    raise e


def _kind(mode: int) -> Optional[str]:
    """What a file that is not a regular one is, in words (None for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "it is a directory, not a file"
    if stat.S_ISFIFO(mode):
        return "it is a FIFO (named pipe), not a regular file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "it is a device, not a regular file"
    if stat.S_ISSOCK(mode):
        return "it is a socket, not a regular file"
    return "it is not a regular file"


def _os_problem(e: OSError) -> str:
    if e.errno == errno.ENOENT:
        return "it does not exist"
    if e.errno == errno.ELOOP:
        return "its symbolic links loop (or nest deeper than the system follows)"
    if e.errno == errno.EISDIR:
        return "it is a directory, not a file"
    if e.errno == errno.ENOTDIR:
        return "a folder on its path is a file"
    return e.strerror or str(e)


def check_readable(path: "str | os.PathLike", what: str = "file") -> str:
    """`path` if it names a regular file that can be opened for reading; DataFileError otherwise."""
    path = os.fspath(path)
    os.close(_open(path, what))
    return path


def _open(path: str, what: str) -> int:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        _refuse(path, what, _os_problem(e))
    try:
        problem = _kind(os.fstat(fd).st_mode)
    except OSError as e:
        problem = _os_problem(e)
    if problem is not None:
        os.close(fd)
        _refuse(path, what, problem)
    return fd


def read_bytes(path: "str | os.PathLike", what: str, limit: int) -> bytes:
    """At most `limit` + 1 bytes of the regular file `path` (so a caller sees that it is longer)."""
    path = os.fspath(path)
    fd = _open(path, what)
    try:
        with os.fdopen(fd, "rb") as f:
            return f.read(limit + 1)
    except OSError as e:
        _refuse(path, what, _os_problem(e))


def read_text(path: "str | os.PathLike", what: str, limit: int) -> str:
    """The UTF-8 text of the regular file `path`, refused past `limit` bytes or if not UTF-8."""
    data = read_bytes(path, what, limit)
    if len(data) > limit:
        _refuse(os.fspath(path), what, f"more than the {limit:,} bytes vo2sim reads")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        _refuse(os.fspath(path), what, f"not UTF-8 (byte 0x{data[e.start]:02x} at offset {e.start})")


def reference_dir(explicit: Optional[str] = None) -> str:
    """The reference folder: ``explicit`` (a script's --reference), else $VO2SIM_REFERENCE_DIR;
    a DataFileError naming both when neither is given or the folder is not one."""
    path = explicit or os.environ.get(REFERENCE_ENVIRONMENT, "")
    if not path:
        e = _core.DataFileError(f"no reference folder: give --reference DIR or ${REFERENCE_ENVIRONMENT} (the folder "
                                f"holding osim/gait2392_thelen2003muscle.osim and delp_knee_moment_arms.csv)")
        e.file, e.key_path, e.line = "", "", 0
        raise e
    if not os.path.isdir(path):
        _refuse(path, "reference folder", "it is not a directory")
    return path
