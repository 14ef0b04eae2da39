"""URDF export of a manipulator (issue 5), for RViz, MoveIt, simulators and anything else that
reads a robot description.

The kinematic tree, root first (docs/design.md §3 conventions, in URDF units: **metres** and radians)::

    rail --feed (prismatic, +Y, [0, rail_stroke])--> carriage
         --base_lift (fixed, +Z base_height)--> base                 frame 0, at a_0
         --joint1_yaw (revolute about z)--> joint1_cross             universal joint 1
         --joint1_pitch (revolute about the yawed x)--> section1     frame 1, at a_0
         --joint2_yaw (origin (0, L_1, 0) in section1)--> joint2_cross --joint2_pitch--> section2
         ...
         --tip_mount (fixed, origin (0, L_N, 0) in sectionN)--> tip  at a_N

so ``joint{j}_yaw`` then ``joint{j}_pitch`` realise ``Rz(alpha_j) Rx(theta_j)`` and the origin of
the next yaw joint ``Trans(0, L_j, 0)``: the link ``section{j}`` has its origin at a_{j-1} and the
orientation R_j of :func:`serpentine.forward_frames`, the link ``joint{j}_cross`` (the massless
cross of the universal joint) has its origin at a_{j-1} too, and ``tip`` sits at a_N with R_N.
:func:`joint_values` maps a configuration ``(angles, base)`` to the URDF's joint values.

Geometry: each section is a cylinder of length L_j along its local +Y (URDF cylinders lie along
local z, hence the visual/collision origin ``rpy = (-pi/2, 0, 0)`` centred at (0, L_j/2, 0)) and
radius ``cable_radius + margin``: the discs must enclose the cable circle, so the default
:data:`SECTION_MARGIN_MM` stands for the disc rim outside it. Adjacent sections' cylinders overlap
at a bent joint; a collision checker should skip adjacent pairs as usual (SRDF). The rail and the
carriage have a visual box but no collision geometry. No link carries an ``<inertial>``: the
description has no masses, so this is a kinematic and visual model.

Limits: the joint limits and the stroke are the manipulator's. Velocities default to what the
drives allow: the feed's ``feed_max_velocity``; a joint's ``cable_max_velocity / cable_radius``,
the rate at which a cable on the cable circle moves at its drive's limit (an estimate: the
coupled cables of distal sections change with several joints at once). Efforts are
placeholders (:data:`DEFAULT_JOINT_EFFORT`, :data:`DEFAULT_FEED_EFFORT`) since the description
has no actuator forces; pass real values when a consumer uses them. URDF cannot express the
optional total bend limit; the file says so in a comment.
"""

from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from ._arrays import as_array
from .errors import InputError
from .manipulator import Manipulator

__all__ = [
    "to_urdf",
    "write_urdf",
    "joint_names",
    "joint_values",
    "SECTION_MARGIN_MM",
    "DEFAULT_JOINT_EFFORT",
    "DEFAULT_FEED_EFFORT",
]

#: Radial margin (mm) of the section cylinders beyond the cable circle: the disc rim that holds
#: the cables' guide holes.
SECTION_MARGIN_MM = 5.0
#: Placeholder effort limit of every revolute joint, N m (the description has no torques).
DEFAULT_JOINT_EFFORT = 10.0
#: Placeholder effort limit of the feed, N (the description has no forces).
DEFAULT_FEED_EFFORT = 500.0

_MM_PER_M = 1000.0  # divide, not multiply by 1e-3: a quotient is correctly rounded
_RAIL_BED_MM = (60.0, 20.0)  # width (x) and thickness (z) of the drawn rail bed
_CARRIAGE_MM = (80.0, 60.0, 15.0)  # x, y, z of the drawn carriage plate

# name -> RGBA; sections alternate two colours so that the joints are visible.
_MATERIALS = {
    "serpentine_rail": (0.35, 0.35, 0.38, 1.0),
    "serpentine_carriage": (0.55, 0.57, 0.60, 1.0),
    "serpentine_section_a": (0.90, 0.45, 0.10, 1.0),
    "serpentine_section_b": (0.20, 0.45, 0.80, 1.0),
}


def joint_names(m: Manipulator) -> list[str]:
    """The URDF's movable joints in configuration order: ``feed``, then ``joint{j}_yaw`` and
    ``joint{j}_pitch`` for j = 1..N."""
    names = ["feed"]
    for j in range(1, m.sections + 1):
        names += [f"joint{j}_yaw", f"joint{j}_pitch"]
    return names


def joint_values(m: Manipulator, angles, base: float = 0.0) -> dict[str, float]:
    """URDF joint values of one configuration, e.g. for a ``sensor_msgs/JointState``.

    Parameters
    ----------
    m : Manipulator
    angles : array_like, shape (N, 2)
        Rows (alpha_j, theta_j), rad: ``joint{j}_yaw`` = alpha_j, ``joint{j}_pitch`` = theta_j.
    base : float
        Base displacement along the rail, mm; ``feed`` = base / 1000 (metres).

    Returns
    -------
    dict[str, float]
        Keyed by :func:`joint_names`, in that order. Limits are not checked here.
    """
    q = as_array("angles", angles, (m.sections, 2), batched=False)
    b = as_array("base", base, (), batched=False)
    values = {"feed": float(b) / _MM_PER_M}
    for j, (alpha, theta) in enumerate(q.tolist(), start=1):
        values[f"joint{j}_yaw"] = alpha
        values[f"joint{j}_pitch"] = theta
    return values


def to_urdf(
    m: Manipulator,
    *,
    name: str = "serpentine",
    margin: float = SECTION_MARGIN_MM,
    joint_effort: float = DEFAULT_JOINT_EFFORT,
    joint_velocity: float | None = None,
    feed_effort: float = DEFAULT_FEED_EFFORT,
    feed_velocity: float | None = None,
) -> str:
    """The manipulator as a URDF document (see the module docstring for its layout).

    Parameters
    ----------
    m : Manipulator
    name : str
        The ``<robot name>``.
    margin : float
        Section cylinder radius beyond the cable circle, mm (>= 0).
    joint_effort, feed_effort : float
        Effort limits, N m for the revolute joints and N for the feed (placeholders by default).
    joint_velocity, feed_velocity : float, optional
        Velocity limits, rad/s and m/s. Default: ``cable_max_velocity / cable_radius`` and
        ``feed_max_velocity / 1000``.

    Returns
    -------
    str
        The XML text, lengths in metres.
    """
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"name: expected a non-empty robot name, got {name!r}")
    margin = _checked("margin", margin, allow_zero=True)
    joint_effort = _checked("joint_effort", joint_effort)
    feed_effort = _checked("feed_effort", feed_effort)
    if joint_velocity is None:
        joint_velocity = m.cable_max_velocity / m.cable_radius
    if feed_velocity is None:
        feed_velocity = m.feed_max_velocity / _MM_PER_M
    joint_velocity = _checked("joint_velocity", joint_velocity)
    feed_velocity = _checked("feed_velocity", feed_velocity)

    robot = ET.Element("robot", name=name)
    robot.append(ET.Comment(_header(m, margin)))
    for material, rgba in _MATERIALS.items():
        ET.SubElement(ET.SubElement(robot, "material", name=material), "color", rgba=_vec(rgba))

    radius = (m.cable_radius + margin) / _MM_PER_M
    h = m.base_height / _MM_PER_M
    stroke = m.rail_stroke / _MM_PER_M
    # Drawn only: the carriage plate right under the straight arm, the rail bed under the plate,
    # long enough for the plate's whole travel.
    plate_top = h - radius
    bed_w, bed_t = (v / _MM_PER_M for v in _RAIL_BED_MM)
    cx, cy, cz = (v / _MM_PER_M for v in _CARRIAGE_MM)
    rail = _link(robot, "rail")
    _box(rail, (0.0, stroke / 2, plate_top - cz - bed_t / 2), (bed_w, stroke + cy, bed_t), "serpentine_rail")

    feed = _joint(robot, "feed", "prismatic", "rail", "carriage", axis=(0, 1, 0))
    ET.SubElement(
        feed,
        "limit",
        lower=_num(0.0),
        upper=_num(stroke),
        effort=_num(feed_effort),
        velocity=_num(feed_velocity),
    )
    carriage = _link(robot, "carriage")
    _box(carriage, (0.0, 0.0, plate_top - cz / 2), (cx, cy, cz), "serpentine_carriage")

    _joint(robot, "base_lift", "fixed", "carriage", "base", xyz=(0.0, 0.0, h))
    _link(robot, "base")

    parent, offset = "base", 0.0
    for j in range(1, m.sections + 1):
        length = float(m.length[j - 1]) / _MM_PER_M
        cross, section = f"joint{j}_cross", f"section{j}"
        yaw = _joint(
            robot, f"joint{j}_yaw", "revolute", parent, cross, xyz=(0.0, offset, 0.0), axis=(0, 0, 1)
        )
        _limit(yaw, float(m.yaw_limit[j - 1]), joint_effort, joint_velocity)
        _link(robot, cross)
        pitch = _joint(robot, f"joint{j}_pitch", "revolute", cross, section, axis=(1, 0, 0))
        _limit(pitch, float(m.pitch_limit[j - 1]), joint_effort, joint_velocity)
        link = _link(robot, section)
        colour = "serpentine_section_a" if j % 2 else "serpentine_section_b"
        for kind in ("visual", "collision"):
            element = ET.SubElement(link, kind)
            _origin(element, (0.0, length / 2, 0.0), (-math.pi / 2, 0.0, 0.0))
            ET.SubElement(
                ET.SubElement(element, "geometry"), "cylinder", radius=_num(radius), length=_num(length)
            )
            if kind == "visual":
                ET.SubElement(element, "material", name=colour)
        parent, offset = section, length

    _joint(robot, "tip_mount", "fixed", parent, "tip", xyz=(0.0, offset, 0.0))
    _link(robot, "tip")

    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_urdf(m: Manipulator, path, **options) -> Path:
    """Write :func:`to_urdf` ``(m, **options)`` to ``path``; returns the path."""
    path = Path(path)
    path.write_text(to_urdf(m, **options), encoding="utf-8")
    return path


# -- the command line: ``serpentine urdf [FILE] [-o OUT.urdf] [--name NAME]`` ----------------------


def add_urdf_command(sub) -> argparse.ArgumentParser:
    """Register the ``urdf`` subcommand on the CLI's subparsers."""
    cmd = sub.add_parser("urdf", help="export the manipulator as URDF (metres, radians)")
    cmd.add_argument("file", nargs="?", help="manipulator TOML file (default: the built-in prototype)")
    cmd.add_argument(
        "-o",
        "--output",
        metavar="OUT.urdf",
        help="where to write; '-' for stdout (default: FILE with .urdf, or ./NAME.urdf)",
    )
    cmd.add_argument("--name", default="serpentine", help="robot name (default: serpentine)")
    cmd.add_argument(
        "--margin",
        type=float,
        default=SECTION_MARGIN_MM,
        metavar="MM",
        help=f"section radius beyond the cable circle, mm (default: {SECTION_MARGIN_MM:g})",
    )
    cmd.set_defaults(run=_cmd_urdf)
    return cmd


def _cmd_urdf(args) -> int:
    m = Manipulator.prototype() if args.file is None else Manipulator.from_toml(args.file)
    text = to_urdf(m, name=args.name, margin=args.margin)
    if args.output == "-":
        sys.stdout.write(text)
        return 0
    if args.output is not None:
        out = Path(args.output)
    elif args.file is not None:
        out = Path(args.file).with_suffix(".urdf")
    else:
        out = Path(f"{args.name}.urdf")
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"cannot write {out}: {exc.strerror}") from None
    print(
        f"wrote {out.resolve()}: robot {args.name!r}, {m.sections} sections, "
        f"{2 * m.sections + 1} movable joints (feed + {2 * m.sections} revolute)"
    )
    return 0


# -- helpers ------------------------------------------------------------------------------------


def _header(m: Manipulator, margin: float) -> str:
    from . import __version__

    bend = (
        "none"
        if m.total_bend_limit is None
        else f"{math.degrees(m.total_bend_limit):g} deg per joint, not expressible in URDF"
    )
    lines = [
        f"Generated by serpentine {__version__}. Sections: {m.sections}, arm length: {m.arm_length:g} mm.",
        "Units: m, rad. Base frame (link rail): Y along the rail, Z up.",
        "Universal joint j: joint{j}_yaw about z, then joint{j}_pitch about the yawed x.",
        f"Section radius: cable circle {m.cable_radius:g} mm + margin {margin:g} mm.",
        f"Total bend limit: {bend}.",
        "Effort limits are placeholders; no link has an inertial (no masses in the description).",
    ]
    return "\n    " + "\n    ".join(lines) + "\n  "


def _checked(name: str, value, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InputError(f"{name}: expected a finite number {'>=' if allow_zero else '>'} 0, got {value!r}")
    return v


def _num(x: float) -> str:
    # repr is the shortest text that reads back as the same double; + 0.0 turns -0.0 into 0.0.
    return repr(float(x) + 0.0)


def _vec(values) -> str:
    return " ".join(_num(v) for v in values)


def _link(robot: ET.Element, name: str) -> ET.Element:
    return ET.SubElement(robot, "link", name=name)


def _origin(element: ET.Element, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> None:
    ET.SubElement(element, "origin", xyz=_vec(xyz), rpy=_vec(rpy))


def _joint(robot, name, kind, parent, child, *, xyz=(0.0, 0.0, 0.0), axis=None) -> ET.Element:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    _origin(joint, xyz)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if axis is not None:
        ET.SubElement(joint, "axis", xyz=_vec(axis))
    return joint


def _limit(joint: ET.Element, limit: float, effort: float, velocity: float) -> None:
    ET.SubElement(
        joint, "limit", lower=_num(-limit), upper=_num(limit), effort=_num(effort), velocity=_num(velocity)
    )


def _box(link: ET.Element, xyz, size, material: str) -> None:
    visual = ET.SubElement(link, "visual")
    _origin(visual, xyz)
    ET.SubElement(ET.SubElement(visual, "geometry"), "box", size=_vec(size))
    ET.SubElement(visual, "material", name=material)
