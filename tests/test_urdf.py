"""URDF export (issue 5): the file parses, and an independent evaluator of its kinematic tree
reproduces forward_kinematics / forward_frames for random configurations."""

import io
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import serpentine as sp
from conftest import random_angles
from serpentine.cli import main
from serpentine.urdf import SECTION_MARGIN_MM, joint_names, joint_values, to_urdf, write_urdf

POSITION_TOL_MM = 1e-9
ROTATION_TOL = 1e-12

# -- an independent URDF forward-kinematics evaluator, from the parsed XML only -----------------


def _floats(text, default):
    return np.array([float(v) for v in text.split()]) if text is not None else np.array(default, float)


def _rpy(r, p, y):
    # URDF: fixed-axis roll about x, then pitch about y, then yaw about z, i.e. Rz(y) Ry(p) Rx(r).
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _homogeneous(rotation=None, translation=(0.0, 0.0, 0.0)):
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def _origin(element):
    o = element.find("origin")
    if o is None:
        return np.eye(4)
    return _homogeneous(_rpy(*_floats(o.get("rpy"), [0, 0, 0])), _floats(o.get("xyz"), [0, 0, 0]))


def link_poses(root: ET.Element, values: dict[str, float]) -> dict[str, np.ndarray]:
    """World (root link) pose, 4x4 in metres, of every link for the joint values given."""
    joints = {}
    for j in root.findall("joint"):
        child = j.find("child").get("link")
        assert child not in joints, f"link {child} has two parent joints"
        joints[child] = j
    links = [link.get("name") for link in root.findall("link")]
    roots = [name for name in links if name not in joints]
    assert len(roots) == 1, f"expected one root link, got {roots}"
    poses = {roots[0]: np.eye(4)}

    def pose(name):
        if name not in poses:
            j = joints[name]
            motion = np.eye(4)
            kind = j.get("type")
            if kind != "fixed":
                axis = _floats(j.find("axis").get("xyz") if j.find("axis") is not None else None, [1, 0, 0])
                q = values[j.get("name")]
                if kind == "prismatic":
                    motion = _homogeneous(translation=q * axis / np.linalg.norm(axis))
                else:
                    assert kind in ("revolute", "continuous"), kind
                    motion = _homogeneous(_axis_angle(axis, q))
            poses[name] = pose(j.find("parent").get("link")) @ _origin(j) @ motion
        return poses[name]

    for name in links:
        pose(name)
    return poses


def _parse(m, **options):
    return ET.fromstring(to_urdf(m, **options))


def _manipulators():
    rng = np.random.default_rng(5)
    yield sp.Manipulator(sections=1)
    yield sp.Manipulator.prototype()
    yield sp.Manipulator(sections=6, base_height=240.0, rail_stroke=900.0)
    yield sp.Manipulator(
        sections=10,
        length=rng.uniform(60.0, 220.0, 10),
        yaw_limit=rng.uniform(0.1, 1.4, 10),
        pitch_limit=rng.uniform(0.1, 1.4, 10),
        disc_offset=60.0,  # wide gaps: the discs would touch at 2 atan(h/r) = 135 deg
        base_height=-35.5,
    )


MANIPULATORS = list(_manipulators())
IDS = ["N1", "prototype", "N6-lifted", "N10-mixed"]


def _check_against_kinematics(m, root, q, base):
    values = joint_values(m, q, base)
    poses = {name: (t[:3, :3], t[:3, 3] * 1000.0) for name, t in link_poses(root, values).items()}
    a = sp.forward_kinematics(m, q, base=base)
    frames = sp.forward_frames(m, q)
    n = m.sections
    assert np.abs(poses["base"][1] - a[0]).max() < POSITION_TOL_MM
    assert np.abs(poses["base"][0] - frames[0]).max() < ROTATION_TOL
    for j in range(1, n + 1):
        rotation, origin = poses[f"section{j}"]
        assert np.abs(origin - a[j - 1]).max() < POSITION_TOL_MM, f"section{j} origin"
        assert np.abs(rotation - frames[j]).max() < ROTATION_TOL, f"section{j} orientation"
        assert np.abs(poses[f"joint{j}_cross"][1] - a[j - 1]).max() < POSITION_TOL_MM
    assert np.abs(poses["tip"][1] - a[n]).max() < POSITION_TOL_MM
    assert np.abs(poses["tip"][0] - frames[n]).max() < ROTATION_TOL
    # the carriage rides the rail at the base displacement, the rail itself stays put
    assert np.abs(poses["carriage"][1] - [0.0, base, 0.0]).max() < POSITION_TOL_MM
    assert np.array_equal(poses["rail"][1], np.zeros(3))


@pytest.mark.parametrize("m", MANIPULATORS, ids=IDS)
def test_urdf_frames_reproduce_forward_kinematics(m, rng):
    root = _parse(m)
    q = random_angles(m, rng, 25)
    bases = rng.uniform(0.0, m.rail_stroke, 25)
    for k in range(25):
        _check_against_kinematics(m, root, q[k], float(bases[k]))
    # the corners of the limit box and the ends of the stroke
    for sign in (-1.0, 1.0):
        _check_against_kinematics(m, root, sign * m.angle_limits, 0.0)
        _check_against_kinematics(m, root, m.angle_limits * [sign, -sign], m.rail_stroke)


def test_a_long_arm_exports_and_still_matches(rng):
    m = sp.Manipulator(sections=1000, length=20.0)
    root = _parse(m)
    assert len([j for j in root.findall("joint") if j.get("type") == "revolute"]) == 2000
    _check_against_kinematics(m, root, random_angles(m, rng, fraction=0.2), 321.0)


@pytest.mark.parametrize("m", MANIPULATORS, ids=IDS)
def test_section_cylinders_span_their_sections(m, rng):
    margin = 7.5
    root = _parse(m, margin=margin)
    q = random_angles(m, rng)
    poses = link_poses(root, joint_values(m, q, 100.0))
    a = sp.forward_kinematics(m, q, base=100.0)
    links = {link.get("name"): link for link in root.findall("link")}
    for j in range(1, m.sections + 1):
        link = links[f"section{j}"]
        for kind in ("visual", "collision"):
            (element,) = link.findall(kind)
            cylinder = element.find("geometry/cylinder")
            assert float(cylinder.get("length")) * 1000 == pytest.approx(m.length[j - 1], rel=1e-15)
            assert float(cylinder.get("radius")) * 1000 == pytest.approx(m.cable_radius + margin, rel=1e-15)
            # a URDF cylinder lies along its local z: its two end centres must be a_{j-1} and a_j
            half = float(cylinder.get("length")) / 2
            world = poses[f"section{j}"] @ _origin(element)
            ends = [(world @ [0.0, 0.0, z, 1.0])[:3] * 1000 for z in (-half, half)]
            ends.sort(key=lambda p: np.linalg.norm(p - a[j - 1]))
            assert np.abs(ends[0] - a[j - 1]).max() < POSITION_TOL_MM
            assert np.abs(ends[1] - a[j]).max() < POSITION_TOL_MM


@pytest.mark.parametrize("m", MANIPULATORS, ids=IDS)
def test_limits_are_the_manipulators(m):
    root = _parse(m)
    joints = {j.get("name"): j for j in root.findall("joint")}
    movable = [name for name, j in joints.items() if j.get("type") != "fixed"]
    assert movable == joint_names(m)
    feed = joints["feed"]
    assert feed.get("type") == "prismatic"
    assert _floats(feed.find("axis").get("xyz"), None).tolist() == [0.0, 1.0, 0.0]
    assert float(feed.find("limit").get("lower")) == 0.0
    assert float(feed.find("limit").get("upper")) == m.rail_stroke / 1000
    for j in range(1, m.sections + 1):
        for axis_name, axis, limits in (("yaw", [0, 0, 1], m.yaw_limit), ("pitch", [1, 0, 0], m.pitch_limit)):
            joint = joints[f"joint{j}_{axis_name}"]
            assert joint.get("type") == "revolute"
            assert _floats(joint.find("axis").get("xyz"), None).tolist() == axis
            limit = joint.find("limit")
            assert float(limit.get("lower")) == -limits[j - 1]  # repr round-trips exactly
            assert float(limit.get("upper")) == limits[j - 1]
            assert float(limit.get("effort")) > 0 and float(limit.get("velocity")) > 0


def test_document_structure_and_options():
    m = sp.Manipulator(sections=3, total_bend_limit=0.7)
    text = to_urdf(m, name="snake_arm", joint_velocity=1.5, feed_velocity=0.02, joint_effort=3.0)
    assert text.startswith('<?xml version="1.0"?>')
    root = ET.fromstring(text)
    assert root.tag == "robot" and root.get("name") == "snake_arm"
    names = [e.get("name") for e in root.findall("link")] + [e.get("name") for e in root.findall("joint")]
    assert len(names) == len(set(names))
    assert {e.get("name") for e in root.findall("link")} >= {"rail", "carriage", "base", "tip"}
    defined = {e.get("name") for e in root.findall("material")}
    used = {e.get("name") for e in root.iter("material") if e.find("color") is None}
    assert used and used <= defined
    assert not any(link.find("inertial") is not None for link in root.findall("link"))
    limits = {j.get("name"): j.find("limit") for j in root.findall("joint") if j.get("type") != "fixed"}
    assert float(limits["joint2_pitch"].get("velocity")) == 1.5
    assert float(limits["joint2_pitch"].get("effort")) == 3.0
    assert float(limits["feed"].get("velocity")) == 0.02
    assert "not expressible in URDF" in text  # the total bend limit is called out
    # default velocities come from the drives
    default = {j.get("name"): j.find("limit") for j in _parse(sp.Manipulator.prototype()).findall("joint")}
    assert float(default["feed"].get("velocity")) == pytest.approx(0.05)
    assert float(default["joint1_yaw"].get("velocity")) == pytest.approx(20.0 / 25.0)
    radius = float(_parse(m).find("link[@name='section1']/collision/geometry/cylinder").get("radius"))
    assert radius * 1000 == pytest.approx(m.cable_radius + SECTION_MARGIN_MM)


def test_bad_options_are_refused():
    m = sp.Manipulator.prototype()
    with pytest.raises(sp.InputError, match="name"):
        to_urdf(m, name="  ")
    with pytest.raises(sp.InputError, match="margin: expected a finite number >= 0, got -1"):
        to_urdf(m, margin=-1)
    with pytest.raises(sp.InputError, match="joint_velocity"):
        to_urdf(m, joint_velocity=0.0)
    with pytest.raises(sp.InputError, match=r"angles: expected shape \(6, 2\), got \(5, 2\)"):
        joint_values(m, np.zeros((5, 2)))


def test_joint_values_map_the_configuration(prototype, rng):
    q = random_angles(prototype, rng)
    values = joint_values(prototype, q, base=250.0)
    assert list(values) == joint_names(prototype)
    assert values["feed"] == 0.25
    assert values["joint4_yaw"] == q[3, 0] and values["joint4_pitch"] == q[3, 1]


def test_write_urdf(tmp_path):
    m = sp.Manipulator(sections=2)
    out = write_urdf(m, tmp_path / "arm.urdf", name="two")
    assert out == tmp_path / "arm.urdf"
    assert out.read_text() == to_urdf(m, name="two")


# -- a real URDF parser, when one is installed ----------------------------------------------------


@pytest.mark.parametrize("m", MANIPULATORS, ids=IDS)
def test_yourdfpy_loads_and_agrees(m, rng):
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(io.BytesIO(to_urdf(m).encode()), load_meshes=False)
    assert robot.validate(), robot.errors
    assert robot.base_link == "rail"
    assert robot.actuated_joint_names == joint_names(m)
    for _ in range(5):
        q = random_angles(m, rng)
        base = float(rng.uniform(0.0, m.rail_stroke))
        robot.update_cfg(joint_values(m, q, base))
        a = sp.forward_kinematics(m, q, base=base)
        frames = sp.forward_frames(m, q)
        for j in range(1, m.sections + 1):
            t = robot.get_transform(f"section{j}", "rail")
            assert np.abs(t[:3, 3] * 1000 - a[j - 1]).max() < POSITION_TOL_MM
            assert np.abs(t[:3, :3] - frames[j]).max() < ROTATION_TOL
        assert np.abs(robot.get_transform("tip", "rail")[:3, 3] * 1000 - a[-1]).max() < POSITION_TOL_MM
    joint = robot.joint_map["joint1_yaw"]
    assert (joint.limit.lower, joint.limit.upper) == (-m.yaw_limit[0], m.yaw_limit[0])


# -- the command line -----------------------------------------------------------------------------


def test_cli_writes_the_prototype(tmp_path, capsys):
    out = tmp_path / "proto.urdf"
    assert main(["urdf", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out.resolve()}" in printed and "6 sections" in printed
    root = ET.parse(out).getroot()
    assert root.get("name") == "serpentine"
    assert len(root.findall("joint[@type='revolute']")) == 12


def test_cli_reads_a_file_and_writes_beside_it(tmp_path, capsys):
    arm = tmp_path / "arm.toml"
    arm.write_text("[arm]\nsections = 10\nlength_mm = 90\n[rail]\nbase_height_mm = 50\n")
    assert main(["urdf", str(arm), "--name", "arm10"]) == 0
    out = tmp_path / "arm.urdf"
    assert str(out.resolve()) in capsys.readouterr().out
    root = ET.parse(out).getroot()
    assert root.get("name") == "arm10"
    assert root.find("joint[@name='base_lift']/origin").get("xyz") == "0.0 0.0 0.05"
    assert root.find("link[@name='section10']/visual/geometry/cylinder").get("length") == "0.09"


def test_cli_to_stdout_and_errors(tmp_path, capsys):
    assert main(["urdf", "-o", "-"]) == 0
    assert ET.fromstring(capsys.readouterr().out).get("name") == "serpentine"
    bad = tmp_path / "bad.toml"
    bad.write_text("[joints]\nyaw_limit_deg = 120\n")
    assert main(["urdf", str(bad)]) == 1  # an invalid input file
    assert "yaw_limit_deg = 120" in capsys.readouterr().err
    assert main(["urdf", "-o", str(tmp_path / "missing" / "x.urdf")]) == 2
    assert "serpentine urdf: error: cannot write" in capsys.readouterr().err
