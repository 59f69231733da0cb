"""The .osim importer: gait2392 (3.x and 4.0 files) reads back exactly; what it cannot represent
is reported by name; malformed files name the line."""
import json

import pytest

from conftest import require_shared
from vo2sim import osim

CODES = {"VL": "vas_lat_r", "VI": "vas_int_r", "VM": "vas_med_r", "RF": "rect_fem_r", "SM": "semimem_r",
         "BFlh": "bifemlh_r", "BFsh": "bifemsh_r", "ST": "semiten_r", "GRA": "grac_r", "TFL": "tfl_r",
         "SAR": "sar_r", "LG": "lat_gas_r", "MG": "med_gas_r"}


@pytest.fixture(scope="module")
def reference():
    """The reference extraction of gait2392's right leg (an independent XML parse)."""
    return json.loads(require_shared("knee_model_delp1990.json").read_text())


@pytest.mark.parametrize("filename", ["gait2392_thelen2003muscle.osim", "gait2392_simbody.osim"])
def test_gait2392_reads_back_exactly(reference, filename):
    m = osim.read_osim(require_shared("osim/" + filename))
    assert m.unsupported == []
    for name, ref in reference["bodies"].items():
        b = m.bodies[name]
        assert b["mass_kg"] == ref["mass_kg"]
        assert b["mass_center_m"] == ref["mass_center_m"]
        I = ref["inertia_kgm2_about_COM"]
        assert b["inertia_about_com_kgm2"] == [I[k] for k in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")]
    knee = m.joints["knee_r"]
    for mine, ref in zip(knee["transform"], reference["joints"]["knee_r"]["spatial_transform"]):
        assert mine["axis"] == ref["axis"]
        f, rf = mine["function"], ref["function"]
        if rf["type"] == "SimmSpline":
            assert (f["type"], f["x"], f["y"]) == ("simm_spline", rf["x"], rf["y"])
        elif rf["type"] == "Constant":
            assert (f["type"], f["value"]) == ("constant", rf["value"])
        else:
            assert (f["type"], [f["slope"], f["intercept"]]) == ("linear", rf["coefficients"])
    assert m.coordinates["knee_angle_r"]["range"] == pytest.approx(reference["joints"]["knee_r"]["coordinates"]["knee_angle_r"]["range"], abs=1e-12)
    for code, name in CODES.items():
        ref_points = reference["muscles"][code]["path_points"]
        points = m.muscles[name]["path_points"]
        assert [p["name"] for p in points] == [p["name"] for p in ref_points]
        for p, rp in zip(points, ref_points):
            assert p["body"] == rp["body"]
            if rp["type"] == "MovingPathPoint":
                assert p["type"] == "moving"
                for axis in "xyz":
                    rf = rp[f"{axis}_location_function_m"]
                    assert (p[axis]["x"], p[axis]["y"]) == (rf["x"], rf["y"])
                    assert p[f"{axis}_coordinate"] == rp[f"{axis}_coordinate"]
            else:
                assert p["location_m"] == rp["location_m"]
                if rp["type"] == "ConditionalPathPoint":
                    assert p["type"] == "conditional" and p["coordinate"] == rp["coordinate"]
                    assert p["range_rad"] == pytest.approx(rp["active_range_rad"], abs=1e-12)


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
