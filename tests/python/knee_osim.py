"""OpenSim model files (.osim) of the knee task's right leg, written from committed numbers, and
the comparison of vo2sim's importer with OpenSim's reading of a file.

The project holds no .osim of gait2392 (the gait2392 model distributed with OpenSim, Delp et al.
1990); these files are written in a temporary directory, for checks that must run on a clone:

- ``leg_from_model_file``: the right leg of models/knee/tsianos2016_knee.json (its bodies,
  CustomJoints, coordinates and the 13 muscles' paths, which the importer took from gait2392) with
  gait2392's own muscle parameters (the model file's ``gait2392_parameters``; the Thelen 2003
  constants from tests/data/opensim_gait2392_right_leg.json). OpenSim 4.6 runs
  vo2sim.benchmarks.opensim_knee_forward on it (test_knee_task.py), to compare with the same
  script on gait2392 (tests/data/opensim_knee_forward_gait2392.json).
- ``leg_from_opensim_reading``: the right leg as OpenSim 4.6 reads gait2392
  (tests/data/opensim_gait2392_right_leg.json), for scripts/models/build_knee_model.py to
  rebuild the committed model from (test_knee_geometry.py), and for OpenSim to read back
  (test_osim_importer.py: the written file is the leg OpenSim read).

The pelvis is welded to the ground (``ground_joint=True``, a WeldJoint named ``ground_weld``,
which the importer lists as unsupported and the model build ignores): in the benchmark every
coordinate but the knee is locked, the pelvis's at 0, so the pelvis frame is the ground frame
there too.

``differences(reading, imported)`` lists where a vo2sim.osim.OsimModel differs from OpenSim's
reading of the same file (as scripts/make_test_reference_data.py records it); every number must
be equal, not close.

Plain XML and dicts: this module imports neither vo2sim nor opensim.
"""
from __future__ import annotations

import json
import pathlib
from typing import Iterable, List

#: The Thelen 2003 properties written for every muscle (OpenSim property names), besides
#: max_isometric_force, optimal_fiber_length, tendon_slack_length and pennation_angle_at_optimal.
THELEN_PROPERTIES = ("max_contraction_velocity", "FmaxTendonStrain", "FmaxMuscleStrain", "KshapeActive",
                     "KshapePassive", "Af", "Flen", "activation_time_constant", "deactivation_time_constant")
AXES = ("rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3")


def _num(v: float) -> str:
    return repr(float(v))  # the shortest text that reads back as the same double


def _vec(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _function(f: dict, name: str = "function") -> str:
    attr = f' name="{name}"' if name else ""
    if f["type"] == "constant":
        return f"<Constant{attr}><value>{_num(f['value'])}</value></Constant>"
    if f["type"] == "linear":
        return f"<LinearFunction{attr}><coefficients>{_num(f['slope'])} {_num(f['intercept'])}</coefficients></LinearFunction>"
    if f["type"] == "simm_spline":
        return f"<SimmSpline{attr}><x>{_vec(f['x'])}</x><y>{_vec(f['y'])}</y></SimmSpline>"
    raise ValueError(f"function type {f['type']!r} cannot be written")


def _offset(name: str, parent: str, offset: dict) -> str:
    return (f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
            f"<translation>{_vec(offset['translation_m'])}</translation>"
            f"<orientation>{_vec(offset['orientation_xyz_rad'])}</orientation></PhysicalOffsetFrame>")


def osim_text(leg: dict, ground_joint: bool = True) -> str:
    """The .osim text of `leg`: {"name", "gravity_m_s2" (3 numbers), "bodies" {name: mass_kg,
    mass_center_m, inertia_about_com_kgm2}, "joints" [name, parent, child, parent_offset,
    child_offset, transform (6 axes: axis, coordinate, function)], "coordinates" {name:
    {range_rad, default_value (0), locked (False)}}, "muscles" [osim_name, path (model-file points), parameters {max_isometric_force,
    optimal_fiber_length, tendon_slack_length, pennation_angle_at_optimal, the
    THELEN_PROPERTIES}]}."""
    owner = {}  # coordinate -> its joint
    for j in leg["joints"]:
        for t in j["transform"]:
            if t["coordinate"] is not None:
                owner.setdefault(t["coordinate"], j["name"])
    out = ['<?xml version="1.0" encoding="UTF-8" ?>', '<OpenSimDocument Version="40000">',
           f'<Model name="{leg["name"]}">', f"<gravity>{_vec(leg['gravity_m_s2'])}</gravity>",
           '<BodySet name="bodyset"><objects>']
    for name, b in leg["bodies"].items():
        out.append(f'<Body name="{name}"><mass>{_num(b["mass_kg"])}</mass>'
                   f"<mass_center>{_vec(b['mass_center_m'])}</mass_center>"
                   f"<inertia>{_vec(b['inertia_about_com_kgm2'])}</inertia></Body>")
    out.append("</objects></BodySet>")
    out.append('<JointSet name="jointset"><objects>')
    if ground_joint:
        base = leg["joints"][0]["parent"]
        zero = {"translation_m": [0, 0, 0], "orientation_xyz_rad": [0, 0, 0]}
        out.append(f'<WeldJoint name="ground_weld"><socket_parent_frame>ground_offset</socket_parent_frame>'
                   f"<socket_child_frame>{base}_offset</socket_child_frame><frames>"
                   + _offset("ground_offset", "/ground", zero) + _offset(f"{base}_offset", f"/bodyset/{base}", zero)
                   + "</frames></WeldJoint>")
    for j in leg["joints"]:
        out.append(f'<CustomJoint name="{j["name"]}">'
                   f"<socket_parent_frame>{j['parent']}_offset</socket_parent_frame>"
                   f"<socket_child_frame>{j['child']}_offset</socket_child_frame><coordinates>")
        for c in (c for c, jn in owner.items() if jn == j["name"]):
            coordinate = leg["coordinates"][c]
            lo, hi = coordinate["range_rad"]
            locked = "true" if coordinate.get("locked", False) else "false"
            out.append(f'<Coordinate name="{c}"><default_value>{_num(coordinate.get("default_value", 0.0))}</default_value>'
                       f"<default_speed_value>0</default_speed_value><range>{_num(lo)} {_num(hi)}</range>"
                       f"<clamped>false</clamped><locked>{locked}</locked></Coordinate>")
        out.append("</coordinates><frames>"
                   + _offset(f"{j['parent']}_offset", f"/bodyset/{j['parent']}", j["parent_offset"])
                   + _offset(f"{j['child']}_offset", f"/bodyset/{j['child']}", j["child_offset"])
                   + "</frames><SpatialTransform>")
        for name, t in zip(AXES, j["transform"]):
            out.append(f'<TransformAxis name="{name}"><coordinates>{t["coordinate"] or ""}</coordinates>'
                       f"<axis>{_vec(t['axis'])}</axis>{_function(t['function'])}</TransformAxis>")
        out.append("</SpatialTransform></CustomJoint>")
    out.append("</objects></JointSet>")
    out.append('<ForceSet name="forceset"><objects>')
    for m in leg["muscles"]:
        out.append(f'<Thelen2003Muscle name="{m["osim_name"]}"><GeometryPath name="geometrypath"><PathPointSet><objects>')
        for p in m["path"]:
            frame = f"<socket_parent_frame>/bodyset/{p['body']}</socket_parent_frame>"
            if p["type"] == "fixed":
                out.append(f'<PathPoint name="{p["name"]}">{frame}<location>{_vec(p["location_m"])}</location></PathPoint>')
            elif p["type"] == "conditional":
                c = p["coordinate"]
                out.append(f'<ConditionalPathPoint name="{p["name"]}">{frame}<location>{_vec(p["location_m"])}</location>'
                           f"<socket_coordinate>/jointset/{owner[c]}/{c}</socket_coordinate>"
                           f"<range>{_vec(p['range_rad'])}</range></ConditionalPathPoint>")
            elif p["type"] == "moving":
                parts = [f'<MovingPathPoint name="{p["name"]}">{frame}']
                for axis in "xyz":
                    c = p[f"{axis}_coordinate"]
                    parts.append(f"<socket_{axis}_coordinate>/jointset/{owner[c]}/{c}</socket_{axis}_coordinate>")
                for axis in "xyz":
                    parts.append(f"<{axis}_location>{_function(p[axis], name='')}</{axis}_location>")
                out.append("".join(parts) + "</MovingPathPoint>")
            else:
                raise ValueError(f"path point type {p['type']!r} cannot be written")
        out.append("</objects></PathPointSet></GeometryPath>")
        out.extend(f"<{k}>{_num(v)}</{k}>" for k, v in m["parameters"].items())
        out.append("</Thelen2003Muscle>")
    out.append("</objects></ForceSet></Model></OpenSimDocument>")
    return "\n".join(out) + "\n"


def _joints_from_opensim(joints: dict) -> List[dict]:
    return [{"name": name, "parent": j["parent_frame"]["body"], "child": j["child_frame"]["body"],
             "parent_offset": {k: j["parent_frame"][k] for k in ("translation_m", "orientation_xyz_rad")},
             "child_offset": {k: j["child_frame"][k] for k in ("translation_m", "orientation_xyz_rad")},
             "transform": j["transform"]} for name, j in joints.items()]


def leg_from_model_file(model: dict, opensim_leg: dict) -> dict:
    """The right leg of a vo2sim.knee_model document, with gait2392's muscle parameters."""
    muscles = []
    for m in model["muscles"]:
        g = m["gait2392_parameters"]
        thelen = opensim_leg["muscles"][m["osim_name"]]["thelen2003"]
        muscles.append({"osim_name": m["osim_name"], "path": m["path"],
                        "parameters": {"max_isometric_force": g["F0_N"], "optimal_fiber_length": g["L0_m"],
                                       "tendon_slack_length": g["tendon_slack_length_m"],
                                       "pennation_angle_at_optimal": g["pennation_rad"],
                                       **{k: thelen[k] for k in THELEN_PROPERTIES}}})
    bodies = {name: {k: b[k] for k in ("mass_kg", "mass_center_m", "inertia_about_com_kgm2")}
              for name, b in model["bodies"].items()}
    return {"name": model["name"] + "_right_leg", "gravity_m_s2": [0.0, -model["gravity_m_s2"]["value"], 0.0],
            "bodies": bodies, "joints": model["joints"],
            "coordinates": {c: {"range_rad": v["range_rad"]} for c, v in model["coordinates"].items()},
            "muscles": muscles}


def leg_from_opensim_reading(opensim_leg: dict) -> dict:
    """The right leg as tests/data/opensim_gait2392_right_leg.json records OpenSim's reading."""
    muscles = [{"osim_name": name, "path": m["path_points"],
                "parameters": {"max_isometric_force": m["max_isometric_force_N"],
                               "optimal_fiber_length": m["optimal_fiber_length_m"],
                               "tendon_slack_length": m["tendon_slack_length_m"],
                               "pennation_angle_at_optimal": m["pennation_angle_at_optimal_rad"],
                               **{k: m["thelen2003"][k] for k in THELEN_PROPERTIES}}}
               for name, m in opensim_leg["muscles"].items()]
    return {"name": "gait2392_right_leg", "gravity_m_s2": opensim_leg["gravity_m_s2"], "bodies": opensim_leg["bodies"],
            "joints": _joints_from_opensim(opensim_leg["joints"]),
            "coordinates": {c: {k: v[k] for k in ("range_rad", "default_value", "locked")}
                            for c, v in opensim_leg["coordinates"].items()},
            "muscles": muscles}


def differences(reading: dict, imported, complete: bool = True) -> List[str]:
    """Where `imported` (a vo2sim.osim.OsimModel) differs from `reading` (OpenSim's reading of the
    same file, as scripts/make_test_reference_data.py records it). Every number must be equal.
    With ``complete``, the importer must also have read nothing more (bodies, joints, coordinates,
    muscles; the ground, a body in 3.x files, aside); without, only what `reading` holds is
    compared (a part of a model)."""
    out = []

    def same(a, b, where):
        if a != b:
            out.append(f"{where}: importer {a!r}, OpenSim {b!r}")

    if "gravity_m_s2" in reading:
        same(imported.gravity_m_s2, reading["gravity_m_s2"], "gravity")
    kinds = {"bodies": imported.bodies, "joints": imported.joints, "coordinates": imported.coordinates,
             "muscles": imported.muscles}
    for kind, mine in kinds.items():
        missing = sorted(set(reading[kind]) - set(mine))
        extra = sorted(set(mine) - set(reading[kind]) - {"ground"})
        if missing or (complete and extra):
            out.append(f"{kind}: the importer lacks {missing} and has {extra if complete else []} besides")
    for name, b in reading["bodies"].items():
        for key in ("mass_kg", "mass_center_m", "inertia_about_com_kgm2"):
            if name in imported.bodies:
                same(imported.bodies[name][key], b[key], f"body {name} {key}")
    for name, j in reading["joints"].items():
        mine = imported.joints.get(name)
        if mine is None:
            continue
        for side in ("parent_frame", "child_frame"):
            same(mine[side], j[side], f"joint {name} {side}")
        same(len(mine["transform"]), len(j["transform"]), f"joint {name} number of transform axes")
        for t, r in zip(mine["transform"], j["transform"]):
            for key in ("name", "axis", "coordinate", "function"):
                same(t[key], r[key], f"joint {name} {r['name']} {key}")
    for name, c in reading["coordinates"].items():
        mine = imported.coordinates.get(name)
        if mine is None:
            continue
        same(mine["joint"], c["joint"], f"coordinate {name} joint")
        same(mine["range"], c["range_rad"], f"coordinate {name} range")
        same(mine["default_value"], c["default_value"], f"coordinate {name} default value")
        same(mine["locked"], c["locked"], f"coordinate {name} locked")
    for name, m in reading["muscles"].items():
        mine = imported.muscles.get(name)
        if mine is None:
            continue
        same(mine["osim_type"], m["class"], f"muscle {name} class")
        for key, ref in (("max_isometric_force", "max_isometric_force_N"),
                         ("optimal_fiber_length", "optimal_fiber_length_m"),
                         ("tendon_slack_length", "tendon_slack_length_m"),
                         ("pennation_angle_at_optimal", "pennation_angle_at_optimal_rad")):
            same(mine.get(key), m[ref], f"muscle {name} {key}")
        same(len(mine["path_points"]), len(m["path_points"]), f"muscle {name} number of path points")
        for p, r in zip(mine["path_points"], m["path_points"]):
            same(sorted(p), sorted(r), f"muscle {name} point {r['name']} fields")
            for key in r:
                same(p.get(key), r[key], f"muscle {name} point {r['name']} {key}")
    return out


def write(leg: dict, out: pathlib.Path, ground_joint: bool = True) -> pathlib.Path:
    pathlib.Path(out).write_text(osim_text(leg, ground_joint))
    return pathlib.Path(out)


def read_json(path) -> dict:
    return json.loads(pathlib.Path(path).read_text())
