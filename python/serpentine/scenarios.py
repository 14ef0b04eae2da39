"""Reference scenarios: target paths (and one scripted manoeuvre) used by tests, benchmarks and
the CLI. Every path starts at the tip of the straight arm, where the rail exit is, and heads
along +Y; all of them are feasible for the arm they name.

======================  =========================================================================
name                    what
======================  =========================================================================
``helix``               the prototype (6 x 185 mm) following a helix of 40 target points:
                        radius 50 mm, one turn over 900 mm (turning radius 460 mm), its axis
                        tilted 19 deg from +Y so that it starts tangent to the arm
``sine``                the prototype following a sine in the XY plane: amplitude 20 mm,
                        wavelength 600 mm, 1.5 periods, a target every 10 mm
``sbend-185``           6 x 185 mm through an S-bend of two corners of 30 deg (yaw), 2.4 L apart
``sbend-90``            10 x 90 mm through the same S-bend scaled to L = 90 mm
``quarter-185``         6 x 185 mm turning pi/2 in three corners of 30 deg, 1.2 L apart
``quarter-90``          10 x 90 mm through the same profile at L = 90 mm
``chamber``             10 x 185 mm entering a chamber through a hole in a wall, about 500 steps:
                        steer towards the hole (mode 2), bend back, aim the distal section
                        (mode 4), enter along the tip direction (mode 1)
======================  =========================================================================

The corner profiles turn by exactly the joint limit, so the closed forms of
:mod:`serpentine.analysis` apply: the section straddling a corner deviates at most
(L/2) tan(theta/2) from the path.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .manipulator import Manipulator
from .planner import Arrangement, Planner

__all__ = ["Scenario", "Chamber", "SCENARIOS", "get", "helix", "sine", "corner_profile", "load_points"]


@dataclass(frozen=True)
class Chamber:
    """A wall across +Y with a circular hole, and the chamber behind it.

    Attributes
    ----------
    wall_y : float
        The wall plane y = wall_y, mm.
    centre : numpy.ndarray, shape (3,)
        Centre of the hole (on the wall plane).
    radius : float
        Hole radius, mm.
    """

    wall_y: float
    centre: np.ndarray
    radius: float

    def crossing_offsets(self, joints: np.ndarray) -> np.ndarray:
        """Distance from the hole centre of every point where the backbone crosses the wall."""
        y = joints[:, 1] - self.wall_y
        out = []
        for j in range(len(joints) - 1):
            if (y[j] <= 0.0 < y[j + 1]) or (y[j + 1] <= 0.0 < y[j]):
                s = y[j] / (y[j] - y[j + 1])
                point = joints[j] + s * (joints[j + 1] - joints[j])
                out.append(np.linalg.norm(point - self.centre))
        return np.array(out)


@dataclass(frozen=True)
class Scenario:
    """A named reference run.

    Attributes
    ----------
    name, description : str
    manipulator : Manipulator
    targets : numpy.ndarray, shape (M, 3)
        The target points for mode 3 (for a scripted scenario: its nominal path).
    step : float
        Largest tip move per step, mm.
    script : callable or None
        For scripted scenarios, ``script(planner) -> list[Arrangement]`` in place of follow.
    chamber : Chamber or None
    """

    name: str
    description: str
    manipulator: Manipulator
    targets: np.ndarray
    step: float
    script: Callable[[Planner], list[Arrangement]] | None = None
    chamber: Chamber | None = field(default=None)

    def for_manipulator(self, m: Manipulator) -> Scenario:
        """The same scenario on another arm: the path keeps its shape and starts at that arm's tip."""
        shift = _start(m) - _start(self.manipulator)
        chamber = self.chamber
        if chamber is not None:
            chamber = Chamber(chamber.wall_y + shift[1], chamber.centre + shift, chamber.radius)
        return Scenario(self.name, self.description, m, self.targets + shift, self.step, self.script, chamber)

    def run(self, planner: Planner | None = None, *, progress=None) -> tuple[Planner, list[Arrangement]]:
        """Plan the scenario (on a new planner with deviation tracking unless one is given);
        ``progress`` goes to :meth:`Planner.follow` (a scripted scenario takes it as a whole)."""
        planner = planner or Planner(self.manipulator, track_deviation=True)
        if self.script is not None:
            return planner, self.script(planner)
        return planner, planner.follow(self.targets, self.step, progress=progress)


def _start(m: Manipulator) -> np.ndarray:
    return np.array([0.0, m.arm_length, m.base_height])


def helix(m: Manipulator, points: int = 40, radius: float = 50.0, pitch: float = 900.0, turns: float = 1.0):
    """A helix that starts at the tip of the straight arm, tangent to it.

    About its own axis it has the given radius and pitch; the axis is tilted from +Y (about x) by
    the helix angle atan(2 pi radius / pitch), so that the first piece of the helix continues the
    arm straight on instead of meeting it at a corner.
    """
    phi = np.linspace(0.0, 2 * math.pi * turns, points + 1)[1:]
    lead = pitch / (2 * math.pi)
    local = np.column_stack([radius * (1 - np.cos(phi)), lead * phi, radius * np.sin(phi)])
    tilt = -math.atan2(radius, lead)  # turns the start tangent (0, lead, radius) onto +Y
    c, s = math.cos(tilt), math.sin(tilt)
    rot = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return _start(m) + local @ rot.T


def sine(
    m: Manipulator,
    amplitude: float = 20.0,
    wavelength: float = 600.0,
    periods: float = 1.5,
    spacing: float = 10.0,
):
    """A sine in the XY plane ahead of the tip: x = A sin(2 pi y / wavelength)."""
    y = np.arange(spacing, wavelength * periods + spacing / 2, spacing)
    return _start(m) + np.column_stack(
        [amplitude * np.sin(2 * math.pi * y / wavelength), y, np.zeros_like(y)]
    )


def corner_profile(m: Manipulator, turns: list[float], spacing: float, lead: float, tail: float):
    """A polyline from the tip: ``lead`` mm straight, then a corner of each yaw turn (rad)
    separated by ``spacing`` mm, then ``tail`` mm; returns its vertices after the start."""
    heading, point, out = 0.0, _start(m), []
    for k, turn in enumerate(turns):
        point = point + (lead if k == 0 else spacing) * np.array([-math.sin(heading), math.cos(heading), 0.0])
        out.append(point)
        heading += turn
    out.append(point + tail * np.array([-math.sin(heading), math.cos(heading), 0.0]))
    return np.array(out)


def _corner_scenario(name: str, sections: int, length: float, turns: list[float], spacing: float, what: str):
    m = Manipulator(sections=sections, length=length)
    targets = corner_profile(m, turns, spacing * length, lead=0.3 * length, tail=3 * length)
    return Scenario(name, what, m, targets, step=1.0)


# -- the chamber manoeuvre --------------------------------------------------------------------

_CHAMBER_ARC_RADIUS = 600.0  # mm, well above the arm's minimum turning radius (357 mm)
_CHAMBER_TURN = math.radians(20.0)
_CHAMBER_HEADING = math.atan2(0.5, -1.0)  # direction of the hole off the rail axis, in the XZ plane


def _s_curve(m: Manipulator, step: float):
    """Nominal tip path of the chamber manoeuvre: straight, arc towards the hole, straight,
    arc back (parallel to +Y again), straight to the wall and into the chamber."""
    lateral = np.array([math.cos(_CHAMBER_HEADING), 0.0, math.sin(_CHAMBER_HEADING)])
    forward = np.array([0.0, 1.0, 0.0])
    pieces = [("line", 150.0), ("arc", +1), ("line", 150.0), ("arc", -1), ("line", 120.0)]
    point, angle, out, tangents = _start(m), 0.0, [], []
    for kind, arg in pieces:
        if kind == "line":
            n = max(1, round(arg / step))
            d = math.cos(angle) * forward + math.sin(angle) * lateral
            for _ in range(n):
                point = point + (arg / n) * d
                out.append(point)
                tangents.append(d)
        else:
            length = _CHAMBER_ARC_RADIUS * _CHAMBER_TURN
            n = max(1, round(length / step))
            for _ in range(n):
                mid = angle + arg * _CHAMBER_TURN / (2 * n)  # chord direction of this piece
                angle += arg * _CHAMBER_TURN / n
                chord = 2 * _CHAMBER_ARC_RADIUS * math.sin(_CHAMBER_TURN / (2 * n))
                d = math.cos(mid) * forward + math.sin(mid) * lateral
                point = point + chord * d
                out.append(point)
                tangents.append(d)
    return np.array(out), np.array(tangents)


def _chamber_scenario() -> Scenario:
    m = Manipulator(sections=10, length=185.0)
    step = 2.5
    nominal, tangents = _s_curve(m, step)
    hole = nominal[-1] + np.array([0.0, 80.0, 0.0])
    chamber = Chamber(wall_y=float(hole[1]), centre=hole, radius=50.0)
    enter = 500.0  # mm beyond the end of the S-curve

    def script(planner: Planner) -> list[Arrangement]:
        out = []
        # steer towards the hole and bend back (mode 2): the operator's heading at every step
        for d in tangents:
            out.append(planner.steer(d, step))
        # aim the distal section at the hole axis (mode 4), then enter (mode 1)
        out.append(planner.aim([0.0, 1.0, 0.0]))
        for _ in range(round(enter / step)):
            out.append(planner.advance(step))
        return out

    targets = np.vstack([nominal, nominal[-1] + np.array([0.0, enter, 0.0])])
    return Scenario(
        "chamber",
        "10 x 185 mm arm entering a chamber through a 50 mm hole",
        m,
        targets,
        step,
        script=script,
        chamber=chamber,
    )


def _build() -> dict[str, Scenario]:
    proto = Manipulator.prototype()
    theta = math.pi / 6
    scenarios = [
        Scenario("helix", "prototype following a helix of 40 target points", proto, helix(proto), step=5.0),
        Scenario("sine", "prototype following a sine curve", proto, sine(proto), step=5.0),
        _corner_scenario(
            "sbend-185", 6, 185.0, [theta, -theta], 2.4, "S-bend of two 30 deg corners, L = 185 mm"
        ),
        _corner_scenario(
            "sbend-90", 10, 90.0, [theta, -theta], 2.4, "S-bend of two 30 deg corners, L = 90 mm"
        ),
        _corner_scenario(
            "quarter-185", 6, 185.0, [theta] * 3, 1.2, "pi/2 turn in three 30 deg corners, L = 185 mm"
        ),
        _corner_scenario(
            "quarter-90", 10, 90.0, [theta] * 3, 1.2, "pi/2 turn in three 30 deg corners, L = 90 mm"
        ),
        _chamber_scenario(),
    ]
    return {s.name: s for s in scenarios}


SCENARIOS: dict[str, Scenario] = _build()


def get(name: str) -> Scenario:
    """The scenario called ``name``; raises ``KeyError`` listing the names there are."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise KeyError(f"no scenario {name!r}; there are: {', '.join(SCENARIOS)}") from None


def load_points(path) -> np.ndarray:
    """Target points from a CSV file: one ``x, y, z`` row (mm, base frame) per line.

    A first line that is not numeric is taken as a header; blank lines and lines starting with
    ``#`` are skipped. Raises :class:`InputError` naming the line at fault.
    """
    from pathlib import Path

    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file ({exc.strerror})") from None
    lines = text.splitlines()
    delimiter = ";" if ";" in text and "," not in text else ","  # a spreadsheet's other CSV
    rows, header_seen = [], False
    reader = csv.reader(lines, delimiter=delimiter)
    for fields in reader:
        number = reader.line_num
        line = lines[number - 1].strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in fields]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not rows and not header_seen and not any(_is_float(f) for f in fields):
                header_seen = True  # a header: the first line, with no number in it
                continue
            raise InputError(f"{path}:{number}: expected three numbers x, y, z, got {line!r}") from None
        if len(values) != 3:
            raise InputError(f"{path}:{number}: expected three numbers x, y, z, got {len(values)}")
        if not all(math.isfinite(v) for v in values):
            raise InputError(f"{path}:{number}: expected finite numbers, got {line!r}")
        rows.append(values)
    if not rows:
        raise InputError(f"{path}: expected at least one x, y, z row, found none")
    return np.array(rows)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
