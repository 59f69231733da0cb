"""vo2sim's own JSON documents (results, trial records, checkpoints, run settings, sensitivity
files, comparisons), read safely and checked against their schemas.

Reading is plain data only: no pickle, no objects, nothing executed. Before a document is used it
must pass these limits (each refused with a DataFileError naming the file):

- at most MAX_BYTES (256 MiB; the largest vo2sim writes is a trial's checkpoint, bounded to about
  200 MB by optimize.common.MAX_EVALUATIONS) and nested at most MAX_DEPTH (64) deep;
- UTF-8 (a leading byte-order mark is read and ignored), strict JSON: no NaN or Infinity, every
  number finite (1e400 is refused, not read as inf), no duplicate keys in an object;
- then valid against its schema, ``vo2sim/schemas/<name>.schema.json`` (JSON Schema 2020-12): the
  error names the key path and what it should be.

The C++ data files (models, parameter sets, energetics, fibre types) have their own reader with
the same limits (plugin/src/io/JsonDocument.h).
"""
from __future__ import annotations

import functools
import json
import math
import os
from typing import Any, Optional

from . import _core, inputs

__all__ = ["MAX_BYTES", "MAX_DEPTH", "SCHEMA_DIR", "fail", "parse", "read", "schema", "validate"]

MAX_BYTES = 256 * 2 ** 20
MAX_DEPTH = 64
SCHEMA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "schemas")


def fail(origin: str, key_path: str, problem: str, line: int = 0):
    """Raise DataFileError as the C++ reader words it: "<file>:<line>: <key.path>: <problem>"."""
    where = f"{origin}:{line}" if line else origin
    e = _core.DataFileError(f"{where}: {key_path + ': ' if key_path else ''}{problem}")
    e.file, e.key_path, e.line = origin, key_path, line
    raise e


class _Refused(ValueError):
    """Raised inside the json module's hooks; turned into a DataFileError naming the file."""


def _pairs(pairs):
    d = {}
    for k, v in pairs:
        if k in d:
            raise _Refused(f"duplicate key {k[:60]!r}")
        d[k] = v
    return d


def _constant(name):
    raise _Refused(f"{name} is not JSON (write null for a missing number)")


def _float(text):
    v = float(text)
    if not math.isfinite(v):
        raise _Refused(f"number out of range: {text[:40]}")
    return v


def _depth(doc) -> int:
    """Nesting depth of a parsed document, without recursion."""
    deepest, stack = 0, [(doc, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, (dict, list)):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict) else node))
    return deepest


def parse(data, origin: str) -> Any:
    """A document from bytes or text; `origin` (a path, or a description) names it in errors."""
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    if len(data) > MAX_BYTES:
        fail(origin, "", f"{len(data):,} bytes, more than the {MAX_BYTES:,} vo2sim reads")
    try:
        text = data.decode("utf-8-sig")  # a leading byte-order mark is read and dropped
    except UnicodeDecodeError as e:
        fail(origin, "", f"not UTF-8 (byte 0x{data[e.start]:02x} at offset {e.start})", data.count(b"\n", 0, e.start) + 1)
    if "\ufeff" in text:
        fail(origin, "", "a byte-order mark inside the document (only one at its very start is allowed)",
             text.count("\n", 0, text.index("\ufeff")) + 1)
    try:
        doc = json.loads(text, object_pairs_hook=_pairs, parse_constant=_constant, parse_float=_float)
    except json.JSONDecodeError as e:
        fail(origin, "", f"malformed JSON: {e.msg} (column {e.colno})", e.lineno)
    except RecursionError:
        fail(origin, "", f"nested deeper than the {MAX_DEPTH} levels vo2sim reads")
    except (_Refused, ValueError) as e:  # ValueError: an integer of more than 4300 digits
        fail(origin, "", f"invalid JSON: {e}")
    if _depth(doc) > MAX_DEPTH:
        fail(origin, "", f"nested deeper than the {MAX_DEPTH} levels vo2sim reads")
    return doc


def read(path: str, what: str = "file") -> Any:
    """A document from a regular file (vo2sim.inputs: not a directory, FIFO or device), within
    MAX_BYTES, checked before it is read whole."""
    return parse(inputs.read_bytes(path, what, MAX_BYTES), os.fspath(path))


@functools.lru_cache(maxsize=None)
def schema(name: str) -> dict:
    """The packaged schema ``name`` (e.g. "predict_results")."""
    with open(os.path.join(SCHEMA_DIR, name + ".schema.json"), encoding="utf-8") as f:
        return json.load(f)


@functools.lru_cache(maxsize=None)
def _validator(name: str):
    import jsonschema
    from referencing import Registry, Resource
    # Schemas refer to each other by file name ("predict_trial.schema.json#/..."): resolved from
    # the package's folder only, never fetched.
    registry = Registry().with_resources(
        (f, Resource.from_contents(schema(f[:-len(".schema.json")]))) for f in sorted(os.listdir(SCHEMA_DIR))
        if f.endswith(".schema.json"))
    return jsonschema.Draft202012Validator(schema(name), registry=registry)


def _key_path(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (("." if out else "") + str(p))
    return out


def validate(doc: Any, name: str, origin: str, prefix: Optional[str] = None) -> None:
    """Raise DataFileError naming `origin` and the key path unless `doc` is valid against the
    schema `name` (the most relevant error is reported, jsonschema's best_match)."""
    from jsonschema.exceptions import best_match
    e = best_match(_validator(name).iter_errors(doc))
    if e is not None:
        message = e.message if len(e.message) <= 200 else e.message[:197] + "..."
        title = schema(name).get("title", name)
        fail(origin, _key_path(e.absolute_path) or (prefix or ""), f"{message} (not a valid {title})")
