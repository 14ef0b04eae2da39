"""The drawing: one step of a :class:`~serpentine.view.sources.Track` as a viser scene.

What is drawn (scene units metres, the browser's three.js convention; Z up, Y along the rail as
in docs/design.md §3):

- the rail bed and the base carriage, as the URDF draws them (:mod:`serpentine.urdf`);
- every section as a cylinder of its real diameter (cable circle plus
  :data:`serpentine.urdf.SECTION_MARGIN_MM`), oriented by :func:`serpentine.forward_frames`, in
  the colour of its chord deviation as a fraction of the closed-form worst case
  (L/2) tan(limit/2) (:func:`serpentine.analysis.max_deviation_bound`): green on the path,
  yellow at half the bound, red at it;
- every joint as a sphere in the colour of the fraction of its nearest limit it uses (the same
  ramp: green free, yellow half way, red at the limit), and a label at the joint closest to its
  limit;
- the path the tip travelled (dark blue), the path it is planned to take (light blue) and the
  target points (grey);
- where encoder data exist, the measured arm: thinner violet cylinders inside the planned arm,
  which is then drawn translucent.
"""

from __future__ import annotations

import numpy as np
import viser
import viser.transforms as vtf

from ..analysis import max_deviation_bound
from ..kinematics import forward_frames, forward_kinematics
from ..urdf import _CARRIAGE_MM, _RAIL_BED_MM, SECTION_MARGIN_MM
from .sources import Track

__all__ = ["ArmScene", "ramp", "extent_points", "COLOURS", "M_PER_MM"]

M_PER_MM = 1e-3

#: Fixed colours (RGB 0..255) of what is not coloured by a value.
COLOURS = {
    "rail": (90, 90, 97),
    "carriage": (140, 145, 153),
    "travelled": (25, 55, 150),
    "ahead": (120, 175, 235),
    "targets": (110, 110, 110),
    "measured": (150, 60, 200),
}

# The value ramp: 0 -> green, 0.5 -> yellow, 1 (and beyond) -> red.
_RAMP = np.array([(30, 160, 70), (235, 195, 30), (215, 35, 35)], dtype=float)

# Rotation taking a cylinder's axis (viser: local +Z) onto a section's axis (local +Y of its frame).
_Z_TO_Y = vtf.SO3.from_x_radians(-np.pi / 2).as_matrix()


def ramp(fraction) -> np.ndarray:
    """Colours (..., 3) uint8 of values in [0, 1] (clipped; NaN counts as 0)."""
    f = np.clip(np.nan_to_num(np.asarray(fraction, dtype=float)), 0.0, 1.0)
    lo = np.where(f < 0.5, 0, 1)
    w = (f - 0.5 * lo) * 2.0
    rgb = _RAMP[lo] * (1.0 - w[..., None]) + _RAMP[lo + 1] * w[..., None]
    return np.round(rgb).astype(np.uint8)


class ArmScene:
    """The viser scene of one track; :meth:`show` draws entry t."""

    def __init__(self, server: viser.ViserServer, track: Track, *, margin: float = SECTION_MARGIN_MM):
        self.server = server
        self.track = track
        m = track.manipulator
        self.radius = (m.cable_radius + margin) * M_PER_MM
        limit = np.minimum(m.yaw_limit, m.pitch_limit)
        if m.total_bend_limit is not None:
            limit = np.minimum(limit, m.total_bend_limit)
        #: (N,) the closed-form largest chord deviation of every section, mm: the ramp's red end.
        self.deviation_bound = np.asarray(max_deviation_bound(m.length, limit), dtype=float)
        scene = server.scene
        scene.set_up_direction("+z")
        # Plain lights instead of an environment map: true colours (the map washes them out, and
        # is fetched from the network, which a plant's PC may not have).
        scene.configure_environment_map(hdri=None)
        scene.add_light_ambient("/lights/ambient", intensity=1.2)
        scene.add_light_directional("/lights/key", intensity=2.0, position=(1.0, -1.5, 3.0))
        self._rail_and_grid()
        self.carriage = scene.add_box(
            "/arm/carriage",
            color=COLOURS["carriage"],
            dimensions=tuple(v * M_PER_MM for v in _CARRIAGE_MM),
        )
        # With a measured arm inside, the planned one is translucent so that the measured shows.
        measured = track.measured_joints is not None
        self.sections = [
            scene.add_cylinder(
                f"/arm/section{j}",
                radius=self.radius,
                height=float(m.length[j - 1]) * M_PER_MM,
                color=tuple(ramp(0.0)),
                radial_segments=24,
                opacity=0.45 if measured else None,
            )
            for j in range(1, m.sections + 1)
        ]
        self.joints = [
            scene.add_icosphere(
                f"/arm/joint{j}", radius=1.08 * self.radius, color=tuple(ramp(0.0)), subdivisions=2
            )
            for j in range(1, m.sections + 1)
        ]
        self.tip = scene.add_icosphere("/arm/tip", radius=0.5 * self.radius, color=(40, 40, 40))
        self.measured = []
        if measured:
            self.measured = [
                scene.add_cylinder(
                    f"/measured/section{j}",
                    radius=0.5 * self.radius,
                    height=float(m.length[j - 1]) * M_PER_MM,
                    color=COLOURS["measured"],
                    radial_segments=16,
                )
                for j in range(1, m.sections + 1)
            ]
        if track.targets is not None and len(track.targets):
            scene.add_point_cloud(
                "/path/targets",
                np.asarray(track.targets) * M_PER_MM,
                colors=COLOURS["targets"],
                point_size=0.4 * self.radius,
                point_shape="circle",
            )
        self.limit_label = scene.add_label("/arm/limit_label", "", font_screen_scale=0.8)
        self.shown: int | None = None

    def _rail_and_grid(self) -> None:
        m = self.track.manipulator
        bed_w, bed_t = (v * M_PER_MM for v in _RAIL_BED_MM)
        cx, cy, cz = (v * M_PER_MM for v in _CARRIAGE_MM)
        stroke = m.rail_stroke * M_PER_MM
        self.plate_top = m.base_height * M_PER_MM - self.radius
        floor = self.plate_top - cz - bed_t
        self.server.scene.add_box(
            "/rail",
            color=COLOURS["rail"],
            dimensions=(bed_w, stroke + cy, bed_t),
            position=(0.0, stroke / 2, floor + bed_t / 2),
        )
        joints = self.extent_points()
        span = float(np.ptp(joints[:, :2], axis=0).max()) + 0.4
        centre = joints[:, :2].min(axis=0) + np.ptp(joints[:, :2], axis=0) / 2
        self.server.scene.add_grid(
            "/grid",
            width=span,
            height=span,
            cell_size=0.1,
            section_size=0.5,
            position=(float(centre[0]), float(centre[1]), floor),
            shadow_opacity=0.0,
        )

    def extent_points(self) -> np.ndarray:
        return extent_points(self.track)

    def show(self, t: int) -> None:
        """Draw entry ``t`` of the track (clipped to the entries there are)."""
        track = self.track
        if track.steps == 0:
            return
        t = int(min(max(t, 0), track.steps - 1))
        m = track.manipulator
        joints = track.joints[t] * M_PER_MM
        frames = forward_frames(m, track.angles[t])
        deviation = ramp(track.deviation[t] / self.deviation_bound)
        used = track.limit_usage(t)
        usage = ramp(used)
        with self.server.atomic():
            a0 = joints[0]
            cz = _CARRIAGE_MM[2] * M_PER_MM
            self.carriage.position = (0.0, float(a0[1]), self.plate_top - cz / 2)
            for j, (cylinder, sphere) in enumerate(zip(self.sections, self.joints, strict=True)):
                _place(cylinder, joints[j], joints[j + 1], frames[j + 1])
                cylinder.color = tuple(int(c) for c in deviation[j])
                sphere.position = tuple(joints[j])
                sphere.color = tuple(int(c) for c in usage[j])
            self.tip.position = tuple(joints[-1])
            if self.measured:
                measured = track.measured_joints[t] * M_PER_MM
                for j, cylinder in enumerate(self.measured):
                    _place(cylinder, measured[j], measured[j + 1], None)
            closest = track.closest_limit(t)
            self.limit_label.text = f"closest limit: {closest}"
            # above the joint, clear of the arm
            self.limit_label.position = tuple(joints[closest.joint - 1] + (0.0, 0.0, 4.0 * self.radius))
            self._line("/path/travelled", track.travelled(t), COLOURS["travelled"], 3.0)
            self._line("/path/ahead", track.ahead(t), COLOURS["ahead"], 2.0)
        self.shown = t

    def show_measured(self, visible: bool) -> None:
        for cylinder in self.measured:
            cylinder.visible = bool(visible)

    def _line(self, name: str, points_mm: np.ndarray, colour, width: float) -> None:
        p = np.asarray(points_mm) * M_PER_MM
        if len(p) < 2:  # nothing travelled or nothing ahead: a zero-length piece at the tip
            p = np.vstack([p[:1], p[:1]])
        segments = np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)
        # Adding under the same name replaces the line (viser sends the new points only).
        self.server.scene.add_line_segments(
            name, segments, colors=colour, thickness=width, thickness_units="screen"
        )


def extent_points(track: Track) -> np.ndarray:
    """The points the cameras frame (metres): the rail, the straight arm at the start of the rail
    and every planned tip; fixed for a track, so that a live view's cameras stay put."""
    m = track.manipulator
    rail = np.array([[0.0, 0.0, m.base_height], [0.0, m.rail_stroke, m.base_height]])
    straight = forward_kinematics(m, np.zeros((m.sections, 2)), 0.0)
    return np.vstack([rail, straight, track.planned_tips]) * M_PER_MM


def _place(cylinder, start: np.ndarray, end: np.ndarray, frame: np.ndarray | None) -> None:
    """A cylinder from ``start`` to ``end``: centred between them, its axis along the section
    (``frame``: the section frame R_j, whose +Y is the section's axis; None: from the two ends)."""
    if frame is None:
        d = end - start
        d = d / max(float(np.linalg.norm(d)), 1e-12)
        rotation = _rotation_z_to(d).as_matrix()
    else:
        rotation = frame @ _Z_TO_Y
    cylinder.position = tuple(float(v) for v in (start + end) / 2)
    cylinder.wxyz = tuple(float(v) for v in vtf.SO3.from_matrix(rotation).wxyz)


def _rotation_z_to(d: np.ndarray) -> vtf.SO3:
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s = float(np.linalg.norm(axis))
    angle = float(np.arctan2(s, z @ d))
    if s < 1e-12:
        return vtf.SO3.identity() if angle < 1.0 else vtf.SO3.from_x_radians(np.pi)
    return vtf.SO3.exp(axis / s * angle)
