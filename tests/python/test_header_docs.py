"""The bound result fields carry their public header's words (one source,
bindings/src/header_docs.py): every docstring of a data field of these classes is written, word
for word, in the C++ headers; only the properties the bindings compute (no C++ field of that
name) have words of their own."""
import pytest

from conftest import ROOT
from vo2sim import _core

HEADERS = " ".join(" ".join(p.read_text().replace("///<", " ").replace("///", " ").split())
                   for p in sorted((ROOT / "plugin" / "include" / "vo2sim").glob("*.h")))
#: Properties computed by the bindings, with no C++ field to document them.
COMPUTED = {("MuscleTrajectory", "solver_stats"), ("MuscleOutputs", "slow"), ("MuscleOutputs", "fast"),
            ("TaskResult", "per_muscle"), ("TaskResult", "integrator_statistics"), ("TaskResult", "acceptable")}
CLASSES = (_core.MuscleTrajectory, _core.MuscleOutputs, _core.FiberTypeOutputs, _core.MuscleTaskResult,
           _core.TaskResult, _core.MuscleParameters)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_a_result_fields_docstring_is_its_headers(cls):
    fields = {k: v for k, v in vars(cls).items() if isinstance(v, property)}
    assert len(fields) >= 5
    own = []
    for name, prop in fields.items():
        doc = " ".join((prop.__doc__ or "").split())
        if (cls.__name__, name) in COMPUTED:
            continue
        if not doc or doc not in HEADERS:
            own.append(f"{name}: {doc!r}")
    assert not own, f"{cls.__name__} fields documented by the binding, not the header:\n" + "\n".join(own)
