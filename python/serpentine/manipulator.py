"""The manipulator description (docs/design.md §2): geometry, limits, cables, rail, drives, encoders.

A :class:`Manipulator` is immutable and validated when made. Lengths are in mm and angles in
radians; the TOML file, meant for people, uses degrees and says so in its key names. The rules,
the TOML reader and the writer are the C++ core's (``serpentine/manipulator_description.hpp``,
``manipulator_toml.hpp``): a Manipulator is a view of the C++ model, its fields read once.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from . import _core
from .errors import ManipulatorError

__all__ = ["Manipulator", "AXES"]

#: The two axes of every universal joint, in the order angles are stored.
AXES = ("yaw", "pitch")

#: The constructor's keywords, in the order of the file.
_KEYWORDS = tuple(k[0] for k in _core.description_keys())

ENCODER_COUNTS = _core.ENCODER_COUNTS  # AS5048A: 14 bits per revolution


class Manipulator:
    """An immutable, validated description of a serpentine manipulator.

    Every argument is keyword-only and defaults to the paper's prototype (docs/design.md §2).
    Per-section and per-axis values accept a scalar (the same for all) or a sequence.

    Parameters
    ----------
    sections : int
        Number of sections N, 1 .. 10000 (``_core.MAX_SECTIONS``).
    length : float or sequence of float
        Section lengths L_j, mm.
    yaw_limit, pitch_limit : float or sequence of float
        Per-joint limits on abs(alpha_j) and abs(theta_j), rad, in (0, pi/2).
    total_bend_limit : float or None
        Limit on each joint's total bend (angle between consecutive sections), rad; None for none.
    cable_radius, disc_offset : float
        Radius r of the cable circle and joint-centre-to-disc offset h, mm.
    cable_phase : sequence of float, optional
        Angle of cable 0 of every section, rad. Default: section k at k * 120/N deg.
    rail_stroke, base_height : float
        Feed travel along +Y and the constant height of the rail axis, mm.
    cable_lead, feed_lead : float
        Ball screw leads, mm per revolution.
    counts_per_rev : int
        Motor position counts per revolution, 1 .. 2^32 - 1.
    cable_direction : int or sequence of int
        +1 or -1 per cable axis (3N, section-major): the sign from length change to counts.
    feed_direction : int
        +1 or -1 for the feed axis.
    cable_node_ids : sequence of int, optional
        CANopen node id of every cable drive, 1..127, each used once; default 3(k-1)+i+1 for
        cable i of section k. (An arm of more than 42 sections, more axes than one CAN bus can
        address, is for planning only: its ids may run to 3N+1, and plan files refuse it.)
    feed_node_id : int, optional
        Node id of the feed drive; default 3N+1.
    cable_max_velocity, cable_max_acceleration : float
        Drive limits of every cable axis, mm/s and mm/s^2.
    feed_max_velocity, feed_max_acceleration : float
        Drive limits of the feed axis, mm/s and mm/s^2.
    encoder_order : sequence of (joint, axis), optional
        For each device of the encoder daisy chain, from the device nearest the master's MOSI,
        the 1-based joint and axis name ("yaw"/"pitch") it measures. Default: joint 1 yaw,
        joint 1 pitch, joint 2 yaw, ...
    encoder_zero : int or sequence of int
        Raw reading (0..16383) of each device at zero angle.
    encoder_period : float
        Encoder sampling period, s.
    spi_frequency : float
        SPI clock, Hz (the AS5048A allows at most 10 MHz).
    """

    __slots__ = _KEYWORDS + ("_model",)

    def __init__(
        self,
        *,
        sections: int = 6,
        length=185.0,
        yaw_limit=math.pi / 6,
        pitch_limit=math.pi / 6,
        total_bend_limit: float | None = None,
        cable_radius: float = 25.0,
        disc_offset: float = 10.0,
        cable_phase=None,
        rail_stroke: float = 1500.0,
        base_height: float = 0.0,
        cable_lead: float = 5.0,
        feed_lead: float = 10.0,
        counts_per_rev: int = 10000,
        cable_direction=1,
        feed_direction: int = 1,
        cable_node_ids=None,
        feed_node_id: int | None = None,
        cable_max_velocity: float = 20.0,
        cable_max_acceleration: float = 100.0,
        feed_max_velocity: float = 50.0,
        feed_max_acceleration: float = 200.0,
        encoder_order=None,
        encoder_zero=0,
        encoder_period: float = 0.05,
        spi_frequency: float = 1.0e6,
    ):
        model, error = _core.build_model(
            {
                "sections": sections,
                "length": length,
                "yaw_limit": yaw_limit,
                "pitch_limit": pitch_limit,
                "total_bend_limit": total_bend_limit,
                "cable_radius": cable_radius,
                "disc_offset": disc_offset,
                "cable_phase": cable_phase,
                "rail_stroke": rail_stroke,
                "base_height": base_height,
                "cable_lead": cable_lead,
                "feed_lead": feed_lead,
                "counts_per_rev": counts_per_rev,
                "cable_direction": cable_direction,
                "feed_direction": feed_direction,
                "cable_node_ids": cable_node_ids,
                "feed_node_id": feed_node_id,
                "cable_max_velocity": cable_max_velocity,
                "cable_max_acceleration": cable_max_acceleration,
                "feed_max_velocity": feed_max_velocity,
                "feed_max_acceleration": feed_max_acceleration,
                "encoder_order": encoder_order,
                "encoder_zero": encoder_zero,
                "encoder_period": encoder_period,
                "spi_frequency": spi_frequency,
            }
        )
        if error is not None:
            raise _error(error)
        _view(self, model)

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def prototype(cls) -> Manipulator:
        """The paper's prototype: 6 sections of 185 mm, +-30 deg per axis, 18 cables + feed."""
        return cls()

    @classmethod
    def from_toml(cls, path: str | Path) -> Manipulator:
        """Read a manipulator description file (see :meth:`to_toml` for its layout).

        Missing keys take the prototype's values. Raises :class:`ManipulatorError` naming the
        file, the ``[section] key``, the value in the file's units and what is allowed.
        """
        return _of(*_core.read_model_file(str(path)))

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> Manipulator:
        """Build from the nested dictionary of a TOML file (file units: mm, degrees)."""
        return _of(*_core.build_model_file(data, source))

    def to_dict(self) -> dict:
        """The nested dictionary of the TOML file, in file units (mm, degrees)."""
        return tomllib.loads("\n".join(f"{key} = {value}" for key, value in _core.model_entries(self._model)))

    def to_toml(self, path: str | Path | None = None) -> str:
        """Write the description as TOML (to ``path`` when given) and return the text: every key,
        each with a comment saying what it is, its unit and what it allows (the template that
        ``serpentine init`` writes)."""
        text = _core.model_toml(self._model)
        if path is not None:
            Path(path).write_text(text)
        return text

    # -- derived values -------------------------------------------------------------------------

    @property
    def model(self):
        """The validated C++ model (``serpentine._core.Model``)."""
        return self._model

    @property
    def angle_limits(self) -> np.ndarray:
        """(N, 2) limits on abs(alpha_j), abs(theta_j), rad."""
        return self._model.angle_limits

    @property
    def arm_length(self) -> float:
        """Sum of the section lengths, mm."""
        return float(self.length.sum())

    @property
    def axes(self) -> int:
        """Number of drive axes: 3N cables and the feed."""
        return 3 * self.sections + 1

    @property
    def node_ids(self) -> np.ndarray:
        """CANopen node id of every axis: 3N cables (section-major), then the feed."""
        return self._model.node_id

    def cable_angle(self, section: int, cable: int) -> float:
        """Angle phi (rad) of cable ``cable`` (0..2) of section ``section`` (1..N)."""
        return float(self.cable_phase[section - 1] + cable * 2 * math.pi / 3)

    def __setattr__(self, name, value):
        raise AttributeError(f"Manipulator is immutable: cannot set {name!r}")

    def keywords(self) -> dict:
        """The constructor's keywords with this arm's exact values (API units)."""
        out = {}
        for name in _KEYWORDS:
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        out["encoder_order"] = list(self.encoder_order)
        return out

    def __eq__(self, other) -> bool:
        if not isinstance(other, Manipulator):
            return NotImplemented
        return self.keywords() == other.keywords()  # exact: file round trips compare with a tolerance

    def __hash__(self):
        return hash(repr(sorted(self.keywords().items())))

    def __repr__(self) -> str:
        lengths = (
            f"{self.length[0]:g}"
            if np.all(self.length == self.length[0])
            else "[" + ", ".join(f"{v:g}" for v in self.length) + "]"
        )
        return f"Manipulator(sections={self.sections}, length={lengths})"

    def __reduce__(self):
        return (_from_keywords, (self.keywords(),))


def _from_keywords(keywords: dict) -> Manipulator:
    return Manipulator(**keywords)


def _of(model, error) -> Manipulator:
    """The Manipulator of a C++ model, or the ManipulatorError of its (field, value, allowed)."""
    if error is not None:
        raise _error(error)
    m = Manipulator.__new__(Manipulator)
    _view(m, model)
    return m


def _view(m: Manipulator, model) -> None:
    """Read the model's fields once (read-only arrays that view it), so attribute access is plain."""
    put = object.__setattr__
    n = model.sections
    cables = 3 * n
    limits = model.angle_limits
    direction = model.axis_direction
    ids = model.node_id
    bend = model.total_bend_limit
    speeds = model.speeds
    put(m, "_model", model)
    put(m, "sections", n)
    put(m, "length", model.lengths)
    put(m, "yaw_limit", limits[:, 0])
    put(m, "pitch_limit", limits[:, 1])
    put(m, "total_bend_limit", None if bend == math.inf else bend)
    put(m, "cable_radius", model.cable_radius)
    put(m, "disc_offset", model.disc_offset)
    put(m, "cable_phase", model.cable_phase)
    put(m, "rail_stroke", model.rail_stroke)
    put(m, "base_height", model.base_height)
    put(m, "cable_lead", model.cable_lead)
    put(m, "feed_lead", model.feed_lead)
    put(m, "counts_per_rev", int(model.counts_per_rev))
    put(m, "cable_direction", direction[:cables])
    put(m, "feed_direction", int(direction[cables]))
    put(m, "cable_node_ids", ids[:cables])
    put(m, "feed_node_id", int(ids[cables]))
    put(m, "cable_max_velocity", speeds[0])
    put(m, "cable_max_acceleration", speeds[1])
    put(m, "feed_max_velocity", speeds[2])
    put(m, "feed_max_acceleration", speeds[3])
    put(
        m,
        "encoder_order",
        tuple(zip(model.encoder_joint.tolist(), [AXES[a] for a in model.encoder_axis.tolist()], strict=True)),
    )
    put(m, "encoder_zero", model.encoder_zero)
    put(m, "encoder_period", model.encoder_period)
    put(m, "spi_frequency", model.spi_frequency)


def _error(error: tuple) -> ManipulatorError:
    field, value, allowed = error
    return ManipulatorError(field, _Shown(value), allowed)


class _Shown(str):
    """A value as the C++ rules show it (Python's repr, long ones cut): printed as is."""

    def __repr__(self) -> str:
        return str(self)
