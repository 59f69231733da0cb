"""Variants of a knee model file: the same JSON with chosen values replaced, each new value's
source saying why (``vo2sim sensitivity``'s cases, ``vo2sim.analyses.causes``' re-optimized variants).
A variant travels as JSON text (``TaskSpec.model_json``), so a Dask worker rebuilds the same
model, and a results file records it."""
from __future__ import annotations

import json
from typing import Dict, Optional

from . import _core

__all__ = ["ERGOMETER_CONSTANTS", "MUSCLE_PARAMETERS", "MUSCLE_KEYS", "base_model_json", "model_variant"]

#: The study's Table 2 quantities per muscle (the sensitivity's quadriceps configurations).
MUSCLE_PARAMETERS = ("L0_m", "tendon_slack_length_m", "slow_fraction")
#: Every per-muscle value a variant may set: those, and L0T over the tendon length of the file
#: (MuscleParameters' tendon_length_at_F0_over_slack, 1.05 unless the file gives it).
MUSCLE_KEYS = MUSCLE_PARAMETERS + ("tendon_length_at_F0_over_slack",)


def base_model_json() -> str:
    """The built-in knee model (models/knee/tsianos2016_knee.json) as JSON text."""
    return _core.builtin_data_file("knee/tsianos2016_knee.json")


def model_variant(model_json: str, *, hip_flexion_deg: Optional[float] = None,
                  knee_angle_min_deg: Optional[float] = None, knee_angle_max_deg: Optional[float] = None,
                  quadriceps: Optional[Dict[str, Dict[str, float]]] = None,
                  ergometer_constant: "Optional[float | str]" = None, every_muscle: Optional[Dict[str, float]] = None,
                  why: str = "sensitivity case") -> str:
    """The knee model's JSON with the given values replaced (each new value's source says `why`
    and the old value); the result parses (KneeModel.parse checks every range, naming the key).
    `quadriceps` maps a muscle code to new MUSCLE_KEYS values, `every_muscle` gives MUSCLE_KEYS
    values to all the model's muscles; `ergometer_constant` is the c of the ergometer law
    F = (P / c) omega (KneeExtensionErgometer): a number, "calibrated" (the c at which the law
    absorbs the nominal load on the task's target motion, computed for the variant's own geometry
    and target; the built-in model's default) or "study" (the study's 2.62, the file's
    study_constant)."""
    doc = json.loads(model_json)

    def put(node: dict, key: str, value: "float | str"):
        was = node[key]["value"] if key in node else "its default"
        text = lambda v: v if isinstance(v, str) else f"{v:g}"  # noqa: E731
        node[key] = {"value": value if isinstance(value, str) else float(value),
                     "source": f"{why}: {key} {text(was)} -> {text(value)}"}

    if hip_flexion_deg is not None:
        put(doc["posture"], "hip_flexion_deg", hip_flexion_deg)
    if knee_angle_min_deg is not None:
        put(doc["task"], "knee_angle_min_deg", knee_angle_min_deg)
    if knee_angle_max_deg is not None:
        put(doc["task"], "knee_angle_max_deg", knee_angle_max_deg)
    if ergometer_constant is not None:
        put(doc["ergometer"], "constant", _ergometer_constant(doc, ergometer_constant))
    changes = {m["code"]: dict(every_muscle) for m in doc["muscles"]} if every_muscle else {}
    for code, values in (quadriceps or {}).items():
        changes.setdefault(code, {}).update(values)
    for code, values in changes.items():
        muscle = next((m for m in doc["muscles"] if m["code"] == code), None)
        if muscle is None:
            raise _core.InvalidParameterError(f"model variant: invalid muscle = {code!r}: not in the model")
        for key, v in values.items():
            if key not in MUSCLE_KEYS:
                raise _core.InvalidParameterError(f"model variant: invalid parameter = {key!r} of {code}: "
                                                  f"expected one of {', '.join(MUSCLE_KEYS)}")
            put(muscle, key, v)
    text = json.dumps(doc, indent=1)
    _core.KneeModel.parse(text, "<model variant>")  # a bad variant fails here, named
    return text


#: The named values of a model variant's ergometer constant (model_variant).
ERGOMETER_CONSTANTS = ("calibrated", "study")


def _ergometer_constant(doc: dict, value: "float | str") -> "float | str":
    """The model file's "constant" value for a variant's `ergometer_constant`: "calibrated" as
    is, "study" the file's study_constant, a number as given (KneeModel.parse checks its range)."""
    if value == "study":
        study = doc["ergometer"].get("study_constant")
        if study is None:
            raise _core.InvalidParameterError("model variant: invalid ergometer_constant = 'study': the model file "
                                              "gives no study_constant")
        return float(study["value"])
    if isinstance(value, str) and value not in ERGOMETER_CONSTANTS:
        raise _core.InvalidParameterError(f"model variant: invalid ergometer_constant = {value!r}: a number (c of "
                                          f"F = (P / c) omega) or one of {', '.join(ERGOMETER_CONSTANTS)}")
    return value
