"""The .osim importer: a model in the 4.0 and 3.x formats reads to OpenSim 4.6's numbers, gait2392's
right leg as OpenSim reads it reads back exactly; what it cannot represent is reported by name;
malformed files name the line.

The reference readings are OpenSim's, committed in tests/data (tests/data/README.md:
scripts/make_test_reference_data.py regenerates them, and checks there that the importer reads
both gait2392 files, 4.0 and 3.x, to exactly OpenSim's numbers)."""
import csv
import hashlib

import pytest

import knee_osim
from conftest import DATA, data_json, opensim_reading
from vo2sim import osim

FIXTURES = ("importer_fixture_40000.osim", "importer_fixture_20303.osim")


@pytest.fixture(scope="module")
def fixture_readings():
    """OpenSim 4.6's reading of the hand-written fixtures (one small model, two formats)."""
    return data_json("opensim_importer_fixtures.json")["files"]


@pytest.fixture(scope="module")
def gait2392_leg():
    """gait2392's right leg as OpenSim 4.6 reads it."""
    return data_json("opensim_gait2392_right_leg.json")


@pytest.mark.parametrize("filename", FIXTURES)
def test_a_model_in_either_format_reads_to_opensims_numbers(fixture_readings, filename):
    path = DATA / filename
    ref = fixture_readings[filename]
    assert hashlib.sha256(path.read_bytes()).hexdigest() == ref["sha256"], \
        f"{filename} changed since OpenSim read it: run scripts/make_test_reference_data.py"
    m = osim.read_osim(path)
    assert m.version == int(filename.split("_")[-1].split(".")[0]) and m.unsupported == []
    assert knee_osim.differences(ref["reading"], m) == []
    # What OpenSim read is the model the fixture describes (so an empty reading cannot pass).
    r = ref["reading"]
    assert (len(r["bodies"]), len(r["joints"]), len(r["coordinates"]), len(r["muscles"])) == (3, 3, 5, 3)
    assert r["joints"]["hip_r"]["parent_frame"] == {"body": "pelvis", "translation_m": [-0.07, -0.066, 0.083],
                                                    "orientation_xyz_rad": [0.0, 0.0, 0.1]}
    assert r["joints"]["hip_r"]["child_frame"]["translation_m"] == [0.0, 0.012, 0.0]
    assert r["coordinates"]["pelvis_tilt"]["locked"] is True and r["coordinates"]["knee_angle_r"]["range_rad"] == [-2.1, 0.17]
    assert r["bodies"]["tibia_r"]["inertia_about_com_kgm2"] == [0.05, 0.005, 0.051, 0.0001, -0.0002, 0.0003]
    assert [p["type"] for p in r["muscles"]["vas_lat_r"]["path_points"]] == ["fixed", "conditional", "moving"]
    assert r["muscles"]["vas_lat_r"]["path_points"][2]["z"] == {"type": "constant", "value": 0.016}
    assert r["muscles"]["rect_fem_r"]["class"] == "Millard2012EquilibriumMuscle"
    if m.version < 40000:
        assert m.bodies["ground"]["mass_kg"] == 0.0  # in 3.x files the ground is a body


def test_both_formats_are_one_model_and_a_changed_number_is_found(fixture_readings, tmp_path):
    assert fixture_readings[FIXTURES[0]]["reading"] == fixture_readings[FIXTURES[1]]["reading"]
    changed = tmp_path / "changed.osim"
    changed.write_text((DATA / FIXTURES[1]).read_text().replace("<location>0.036 -0.403 0.02</location>",
                                                                "<location>0.036 -0.4031 0.02</location>"))
    assert knee_osim.differences(fixture_readings[FIXTURES[1]]["reading"], osim.read_osim(changed)) == [
        "muscle vas_lat_r point VL-condyle location_m: importer [0.036, -0.4031, 0.02], OpenSim [0.036, -0.403, 0.02]"]


def test_gait2392s_right_leg_as_opensim_reads_it_reads_back_exactly(gait2392_leg, tmp_path):
    """The leg written as a 4.0 file (tests/python/knee_osim.py) from OpenSim's reading: every
    body, joint, coordinate and muscle of it, the real model's splines and moving points."""
    path = knee_osim.write(knee_osim.leg_from_opensim_reading(gait2392_leg), tmp_path / "leg.osim")
    m = osim.read_osim(path)
    assert m.unsupported == ["joint ground_weld (WeldJoint)"]
    assert knee_osim.differences(gait2392_leg, m) == []
    assert len(m.muscles) == 13 and len(m.muscles["vas_lat_r"]["path_points"][-1]["x"]["x"]) == 17


def test_opensim_reads_the_written_leg_as_the_leg_it_read_from_gait2392(gait2392_leg, tmp_path):
    """The written .osim (the file the build and forward-simulation tests use) is gait2392's right
    leg to OpenSim too: the same reading, and the same lengths and moment arms
    (tests/data/opensim_gait2392_knee_paths.csv), to the last bit."""
    path = knee_osim.write(knee_osim.leg_from_opensim_reading(gait2392_leg), tmp_path / "leg.osim")
    back = opensim_reading(path, knee=True)
    for key in ("gravity_m_s2", "bodies", "joints", "coordinates", "muscles", "composite_shank_foot_neutral"):
        assert back["reading"][key] == gait2392_leg[key], key
    rows = list(csv.DictReader((DATA / "opensim_gait2392_knee_paths.csv").open()))
    assert len(back["paths"]) == len(rows) == 50
    for mine, ref in zip(back["paths"], rows):
        assert {k: float(v) for k, v in ref.items()} == mine


_CONSTANT_AXES = "".join(
    f'          <TransformAxis name="{n}"><coordinates></coordinates><axis>{a}</axis>'
    f'<Constant name="function"><value>0</value></Constant></TransformAxis>\n'
    for n, a in (("rotation2", "0 1 0"), ("rotation3", "1 0 0"), ("translation1", "1 0 0"),
                 ("translation2", "0 1 0"), ("translation3", "0 0 1")))


def test_unrepresentable_parts_are_reported_by_name(tmp_path):
    text = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="tiny">
    <gravity>0 -9.81 0</gravity>
    <BodySet name="bodyset"><objects>
      <Body name="a"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia>
        <WrapObjectSet name="w"><objects><WrapCylinder name="cyl"/></objects></WrapObjectSet></Body>
      <Body name="b"><mass>2</mass><mass_center>0 -0.1 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>
    </objects></BodySet>
    <JointSet name="jointset"><objects>
      <WeldJoint name="weld"/>
      <CustomJoint name="cj">
        <socket_parent_frame>/bodyset/a</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>
        <coordinates><Coordinate name="q"><default_value>0</default_value><range>-1 1</range></Coordinate></coordinates>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates>q</coordinates><axis>0 0 1</axis><PiecewiseLinearFunction name="function"/></TransformAxis>
{axes}        </SpatialTransform>
      </CustomJoint>
      <CustomJoint name="cj2">
        <socket_parent_frame>/bodyset/a/side_frame</socket_parent_frame><socket_child_frame>b_offset</socket_child_frame>
        <frames><PhysicalOffsetFrame name="b_offset"><socket_parent>/bodyset/a/side_frame</socket_parent>
          <translation>0 0 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame></frames>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates></coordinates><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
{axes}        </SpatialTransform>
      </CustomJoint>
    </objects></JointSet>
    <ForceSet name="forceset"><objects>
      <DeGrooteFregly2016Muscle name="m2"><FunctionBasedPath name="path"/></DeGrooteFregly2016Muscle>
      <Millard2012EquilibriumMuscle name="m1"><GeometryPath name="path">
        <PathPointSet><objects>
          <PathPoint name="p1"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0 0 0</location></PathPoint>
          <PathPoint name="p2"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0 0 0</location></PathPoint>
          <PathPoint name="p3"><socket_parent_frame>/bodyset/b/marker_frame</socket_parent_frame><location>0 0 0</location></PathPoint>
        </objects></PathPointSet>
        <PathWrapSet><objects><PathWrap name="wrap1"/></objects></PathWrapSet>
      </GeometryPath><max_isometric_force>100</max_isometric_force></Millard2012EquilibriumMuscle>
    </objects></ForceSet>
    <ConstraintSet name="constraintset"><objects><CoordinateCouplerConstraint name="cc"/></objects></ConstraintSet>
  </Model>
</OpenSimDocument>
""".replace("{axes}", _CONSTANT_AXES)
    p = tmp_path / "tiny.osim"
    p.write_text(text)
    m = osim.read_osim(p)
    joined = "\n".join(m.unsupported)
    for name in ("wrap object cyl", "joint weld (WeldJoint)", "function PiecewiseLinearFunction",
                 "path wrap wrap1 of m1", "constraint cc",
                 "force m2 (DeGrooteFregly2016Muscle): its path is a FunctionBasedPath",
                 "joint cj2: socket_parent_frame '/bodyset/a/side_frame' is a frame outside the joint",
                 "joint cj2: offset frame b_offset is attached to '/bodyset/a/side_frame'",
                 "path point p3 of m1: frame 'marker_frame' is not a body"):
        assert name in joined, joined
    assert m.muscles["m1"]["max_isometric_force"] == 100


def test_malformed_xml_names_the_file_and_line(tmp_path):
    p = tmp_path / "broken.osim"
    p.write_text('<?xml version="1.0"?>\n<OpenSimDocument Version="40000">\n<Model name="x">\n<BodySet>\n</Model>\n')
    with pytest.raises(osim.OsimImportError, match=r"broken\.osim:5:\d+: malformed XML"):
        osim.read_osim(p)
    with pytest.raises(osim.OsimImportError, match="cannot read"):
        osim.read_osim(tmp_path / "missing.osim")


_MINIMAL = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="minimal">
    <gravity>{gravity}</gravity>
    <BodySet name="bodyset"><objects>
      <Body name="a"><mass>{mass}</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>
    </objects></BodySet>
    <JointSet name="jointset"><objects>
      <CustomJoint name="cj">
        <socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/a</socket_child_frame>
        <coordinates><Coordinate name="q"><default_value>0</default_value><range>-1 1</range></Coordinate></coordinates>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates>q</coordinates><axis>0 0 1</axis>
            <SimmSpline name="function"><x>{x}</x><y>0 1</y></SimmSpline></TransformAxis>
{axes}        </SpatialTransform>
      </CustomJoint>
    </objects></JointSet>
  </Model>
</OpenSimDocument>
"""


def test_a_minimal_model_reads(tmp_path):
    p = tmp_path / "minimal.osim"
    p.write_text(_MINIMAL.format(gravity="0 -9.81 0", mass="1", x="-1 1", axes=_CONSTANT_AXES))
    m = osim.read_osim(p)
    assert m.bodies["a"]["mass_kg"] == 1.0 and m.gravity_m_s2 == [0.0, -9.81, 0.0]
    assert m.joints["cj"]["transform"][0]["function"] == {"type": "simm_spline", "x": [-1.0, 1.0], "y": [0.0, 1.0]}


@pytest.mark.parametrize("field,value,named", [
    ("mass", "inf", "BodySet/a/mass: not a finite number"), ("mass", "nan", "BodySet/a/mass: not a finite number"),
    ("mass", "-5", "BodySet/a/mass: -5 kg: a mass must be >= 0"),
    ("gravity", "0 -inf 0", "Model/gravity: not a list of finite numbers"),
    ("gravity", "0 nan 0", "Model/gravity: not a list of finite numbers"),
    ("x", "-1 nan", "SimmSpline/x: not a list of finite numbers"),
    ("x", "-inf 1", "SimmSpline/x: not a list of finite numbers"),
])
def test_non_finite_and_negative_values_are_refused_by_name(tmp_path, field, value, named):
    p = tmp_path / "hostile.osim"
    values = {"gravity": "0 -9.81 0", "mass": "1", "x": "-1 1", field: value}
    p.write_text(_MINIMAL.format(axes=_CONSTANT_AXES, **values))
    with pytest.raises(osim.OsimImportError, match=f"{p}: .*{named}".replace("/", ".")):
        osim.read_osim(p)
