"""The manipulator description (docs/design.md §2): geometry, limits, cables, rail, drives, encoders.

A :class:`Manipulator` is immutable and validated when made. Lengths are in mm and angles in
radians; the TOML file, meant for people, uses degrees and says so in its key names.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from .errors import ManipulatorError

__all__ = ["Manipulator", "AXES"]

#: The two axes of every universal joint, in the order angles are stored.
AXES = ("yaw", "pitch")

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class _Key:
    """Where a keyword lives in the TOML file, and the factor from file units to API units."""

    section: str
    key: str
    scale: float = 1.0


# Keyword -> TOML key. The order is the order of the file that to_toml writes.
_TOML_KEYS: dict[str, _Key] = {
    "sections": _Key("arm", "sections"),
    "length": _Key("arm", "length_mm"),
    "yaw_limit": _Key("joints", "yaw_limit_deg", _DEG),
    "pitch_limit": _Key("joints", "pitch_limit_deg", _DEG),
    "total_bend_limit": _Key("joints", "total_bend_limit_deg", _DEG),
    "cable_radius": _Key("cables", "radius_mm"),
    "disc_offset": _Key("cables", "disc_offset_mm"),
    "cable_phase": _Key("cables", "phase_deg", _DEG),
    "rail_stroke": _Key("rail", "stroke_mm"),
    "base_height": _Key("rail", "base_height_mm"),
    "cable_lead": _Key("drives", "cable_lead_mm"),
    "feed_lead": _Key("drives", "feed_lead_mm"),
    "counts_per_rev": _Key("drives", "counts_per_rev"),
    "cable_direction": _Key("drives", "cable_direction"),
    "feed_direction": _Key("drives", "feed_direction"),
    "cable_node_ids": _Key("drives", "cable_node_ids"),
    "feed_node_id": _Key("drives", "feed_node_id"),
    "cable_max_velocity": _Key("drives", "cable_max_velocity_mm_s"),
    "cable_max_acceleration": _Key("drives", "cable_max_acceleration_mm_s2"),
    "feed_max_velocity": _Key("drives", "feed_max_velocity_mm_s"),
    "feed_max_acceleration": _Key("drives", "feed_max_acceleration_mm_s2"),
    "encoder_order": _Key("encoders", "order"),
    "encoder_zero": _Key("encoders", "zero_offset_counts"),
    "encoder_period": _Key("encoders", "period_s"),
    "spi_frequency": _Key("encoders", "spi_hz"),
}

ENCODER_COUNTS = 16384  # AS5048A: 14 bits per revolution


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

    __slots__ = tuple(_TOML_KEYS) + ("_model",)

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
        n = _integer("sections", sections, 1, _core.MAX_SECTIONS)
        put = object.__setattr__
        put(self, "sections", n)
        put(self, "length", _per("length", length, n, _positive))
        for name, value in (("yaw_limit", yaw_limit), ("pitch_limit", pitch_limit)):
            put(self, name, _per(name, value, n, _open_range(0.0, math.pi / 2, "rad")))
        if total_bend_limit is not None:
            total_bend_limit = _open_range(0.0, math.pi, "rad")("total_bend_limit", total_bend_limit)
        put(self, "total_bend_limit", total_bend_limit)
        put(self, "cable_radius", _positive("cable_radius", cable_radius))
        put(self, "disc_offset", _positive("disc_offset", disc_offset))
        _check_disc_contact(
            self.yaw_limit, self.pitch_limit, total_bend_limit, self.disc_offset, self.cable_radius
        )
        if cable_phase is None:
            step = 2 * math.pi / 3 / n
            cable_phase = [k * step for k in range(1, n + 1)]
        put(self, "cable_phase", _per("cable_phase", cable_phase, n, _finite, scalar_ok=False))
        put(self, "rail_stroke", _positive("rail_stroke", rail_stroke))
        put(self, "base_height", _finite("base_height", base_height))
        put(self, "cable_lead", _positive("cable_lead", cable_lead))
        put(self, "feed_lead", _positive("feed_lead", feed_lead))
        put(self, "counts_per_rev", _integer("counts_per_rev", counts_per_rev, 1, _core.MAX_COUNTS_PER_REV))
        put(self, "cable_direction", _per("cable_direction", cable_direction, 3 * n, _direction, dtype=int))
        put(self, "feed_direction", _direction("feed_direction", feed_direction))
        if cable_node_ids is None:
            cable_node_ids = list(range(1, 3 * n + 1))
        # CANopen ids 1..127; an arm with more axes than one bus addresses numbers them 1..3N+1.
        node_id = _integer_in(1, max(_core.LARGEST_NODE_ID, 3 * n + 1))
        put(
            self,
            "cable_node_ids",
            _per("cable_node_ids", cable_node_ids, 3 * n, node_id, dtype=int, scalar_ok=False),
        )
        put(
            self,
            "feed_node_id",
            node_id("feed_node_id", 3 * n + 1 if feed_node_id is None else feed_node_id),
        )
        ids = list(self.cable_node_ids) + [self.feed_node_id]
        dup = _first_repeat(ids)
        if dup is not None:
            raise ManipulatorError("cable_node_ids/feed_node_id", dup, "every node id used once")
        for name, value in (
            ("cable_max_velocity", cable_max_velocity),
            ("cable_max_acceleration", cable_max_acceleration),
            ("feed_max_velocity", feed_max_velocity),
            ("feed_max_acceleration", feed_max_acceleration),
        ):
            put(self, name, _positive(name, value))
        put(self, "encoder_order", _encoder_order(encoder_order, n))
        put(
            self,
            "encoder_zero",
            _per("encoder_zero", encoder_zero, 2 * n, _integer_in(0, ENCODER_COUNTS - 1), dtype=int),
        )
        put(self, "encoder_period", _positive("encoder_period", encoder_period))
        put(self, "spi_frequency", _positive("spi_frequency", spi_frequency))
        put(
            self,
            "_model",
            _core.Model(
                lengths=self.length,
                angle_limits=np.column_stack([self.yaw_limit, self.pitch_limit]),
                total_bend_limit=math.inf if total_bend_limit is None else total_bend_limit,
                cable_radius=self.cable_radius,
                disc_offset=self.disc_offset,
                cable_phase=self.cable_phase,
                rail_stroke=self.rail_stroke,
                base_height=self.base_height,
                cable_lead=self.cable_lead,
                feed_lead=self.feed_lead,
                counts_per_rev=float(self.counts_per_rev),
                axis_direction=np.append(self.cable_direction, self.feed_direction).astype(np.int32),
                node_id=np.array(ids, dtype=np.int32),
            ),
        )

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
        path = Path(path)
        try:
            with path.open("rb") as f:
                data = tomllib.load(f)
        except OSError as exc:
            raise ManipulatorError(str(path), "<file>", f"a readable file ({exc.strerror})") from None
        except tomllib.TOMLDecodeError as exc:
            raise ManipulatorError(str(path), "<file>", f"valid TOML ({exc})") from None
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> Manipulator:
        """Build from the nested dictionary of a TOML file (file units: mm, degrees)."""
        by_key = {(k.section, k.key): name for name, k in _TOML_KEYS.items()}
        sections_known = {k.section for k in _TOML_KEYS.values()}
        kwargs = {}
        for section, table in data.items():
            if section not in sections_known or not isinstance(table, dict):
                raise ManipulatorError(
                    f"{source}: [{section}]",
                    table if not isinstance(table, dict) else "...",
                    "one of the tables " + ", ".join(f"[{s}]" for s in sorted(sections_known)),
                )
            for key, value in table.items():
                name = by_key.get((section, key))
                if name is None:
                    allowed = sorted(k.key for k in _TOML_KEYS.values() if k.section == section)
                    raise ManipulatorError(
                        f"{source}: [{section}] {key}", value, "one of the keys " + ", ".join(allowed)
                    )
                kwargs[name] = value
        try:
            return cls(**{name: _from_file(name, value) for name, value in kwargs.items()})
        except ManipulatorError as exc:
            name, bracket, index = exc.field.partition("[")
            key = _TOML_KEYS.get(name)
            if key is None:
                raise ManipulatorError(f"{source}: {exc.field}", _short(exc.value), exc.allowed) from None
            value = kwargs.get(name, exc.value)  # in the file's units
            if bracket and index[:-1].isdigit() and isinstance(value, list):
                value = value[int(index[:-1])] if int(index[:-1]) < len(value) else exc.value
            raise ManipulatorError(
                f"{source}: [{key.section}] {key.key}{bracket}{index}",
                _short(value),
                _allowed_in_file_units(exc.allowed, key.scale),
            ) from None

    def to_dict(self) -> dict:
        """The nested dictionary of the TOML file, in file units (mm, degrees)."""
        out: dict[str, dict] = {}
        for name, key in _TOML_KEYS.items():
            value = getattr(self, name)
            if value is None:
                continue
            if name == "encoder_order":
                value = [f"{j}.{axis}" for j, axis in value]
            elif isinstance(value, np.ndarray):
                value = [_in_file_units(v, key.scale) for v in value.tolist()]
                if name != "cable_phase" and name != "cable_node_ids" and len(set(value)) == 1:
                    value = value[0]
            else:
                value = _in_file_units(value, key.scale)
            out.setdefault(key.section, {})[key.key] = value
        return out

    def to_toml(self, path: str | Path | None = None) -> str:
        """Write the description as TOML (to ``path`` when given) and return the text: every key,
        each with a comment saying what it is, its unit and what it allows (the template that
        ``serpentine init`` writes)."""
        from .manipulator_toml import commented_toml

        text = commented_toml(self.to_dict(), _toml_value)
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
        return np.column_stack([self.yaw_limit, self.pitch_limit])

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
        return np.append(self.cable_node_ids, self.feed_node_id)

    def cable_angle(self, section: int, cable: int) -> float:
        """Angle phi (rad) of cable ``cable`` (0..2) of section ``section`` (1..N)."""
        return float(self.cable_phase[section - 1] + cable * 2 * math.pi / 3)

    def __setattr__(self, name, value):
        raise AttributeError(f"Manipulator is immutable: cannot set {name!r}")

    def keywords(self) -> dict:
        """The constructor's keywords with this arm's exact values (API units)."""
        out = {}
        for name in _TOML_KEYS:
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


# -- validation helpers: each returns the clean value or raises ManipulatorError --------------


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ManipulatorError(name, value, "a number")
    try:
        return float(value)
    except OverflowError:  # an integer beyond the range of a double
        raise ManipulatorError(name, _short(value), "a finite number") from None


def _finite(name: str, value) -> float:
    v = _number(name, value)
    if not math.isfinite(v):
        raise ManipulatorError(name, value, "a finite number")
    return v


def _positive(name: str, value) -> float:
    v = _finite(name, value)
    if not v > 0:
        raise ManipulatorError(name, value, "a finite number > 0")
    return v


def _open_range(lo: float, hi: float, unit: str):
    def check(name: str, value) -> float:
        v = _finite(name, value)
        if not lo < v < hi:
            raise ManipulatorError(name, value, f"{lo!r} < value < {hi!r} {unit}")
        return v

    return check


def _integer(name: str, value, lo: int | None, hi: int | None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ManipulatorError(name, value, "a whole number")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        bounds = (
            f"{lo} <= value" + (f" <= {hi}" if hi is not None else "") if lo is not None else f"value <= {hi}"
        )
        raise ManipulatorError(name, _short(value), f"a whole number, {bounds}")
    return int(value)


def _integer_in(lo: int, hi: int):
    return lambda name, value: _integer(name, value, lo, hi)


def _direction(name: str, value) -> int:
    if isinstance(value, bool) or value not in (1, -1):
        raise ManipulatorError(name, value, "+1 or -1")
    return int(value)


def _per(name: str, value, count: int, check, *, dtype=float, scalar_ok: bool = True) -> np.ndarray:
    """A per-section / per-axis array: a scalar for all (where allowed) or exactly ``count`` values."""
    if isinstance(value, (list, tuple, np.ndarray)):
        values = (
            list(np.asarray(value, dtype=object).ravel()) if isinstance(value, np.ndarray) else list(value)
        )
        if len(values) != count:
            raise ManipulatorError(
                name, _short(value), f"{count} values (one per {_unit_of(name)}), got {len(values)}"
            )
        clean = [check(f"{name}[{i}]", v) for i, v in enumerate(values)]
    elif scalar_ok:
        clean = [check(name, value)] * count
    else:
        raise ManipulatorError(name, _short(value), f"a list of {count} values")
    array = np.array(clean, dtype=dtype)
    array.flags.writeable = False
    return array


def _check_disc_contact(yaw, pitch, total_bend, h, r) -> None:
    """Beyond a bend of 2 atan(h/r) neighbouring discs touch at the cable circle and the
    straight-cable model no longer holds: the joint limits must stay below it."""
    contact = 2 * math.atan(h / r)
    bend = np.arccos(np.cos(yaw) * np.cos(pitch))
    if total_bend is not None:
        bend = np.minimum(bend, total_bend)
    if np.any(bend >= contact):
        j = int(np.argmax(bend >= contact))
        raise ManipulatorError(
            f"yaw_limit[{j}], pitch_limit[{j}]",
            (float(yaw[j]), float(pitch[j])),
            f"a largest bend acos(cos(yaw) cos(pitch)) = {math.degrees(bend[j]):.2f} deg below the disc "
            f"contact 2 atan(disc_offset / cable_radius) = {math.degrees(contact):.2f} deg",
        )


def _unit_of(name: str) -> str:
    if name.startswith("cable_"):
        return "cable"
    if name.startswith("encoder"):
        return "encoder"
    return "section"


def _encoder_order(order, n: int) -> tuple[tuple[int, str], ...]:
    if order is None:
        return tuple((j, axis) for j in range(1, n + 1) for axis in AXES)
    if not isinstance(order, (list, tuple)) or len(order) != 2 * n:
        count = len(order) if isinstance(order, (list, tuple)) else type(order).__name__
        raise ManipulatorError(
            "encoder_order", _short(order), f"a list of {2 * n} entries (two per joint), got {count}"
        )
    out = []
    for i, entry in enumerate(order):
        if isinstance(entry, str):  # the file's form: the C++ rule, so that both readers agree
            parsed = _core.encoder_entry(entry, n)
        else:
            try:
                joint, axis = entry
            except (TypeError, ValueError):
                joint, axis = None, None
            ok = isinstance(joint, (int, np.integer)) and not isinstance(joint, bool)
            parsed = (int(joint), axis) if ok and 1 <= joint <= n and axis in AXES else None
        if parsed is None:
            raise ManipulatorError(
                f"encoder_order[{i}]", _short(entry), f"'J.yaw' or 'J.pitch' with J in 1..{n}"
            )
        out.append(parsed)
    dup = _first_repeat(out)
    if dup is not None:
        raise ManipulatorError(
            "encoder_order", f"{dup[0]}.{dup[1]}", "every joint axis measured by one device"
        )
    return tuple(out)


def _first_repeat(items):
    """The first item seen twice, or None (linear)."""
    seen = set()
    for item in items:
        if item in seen:
            return item
        seen.add(item)
    return None


def _short(value):
    """A value as an error message shows it: very long ones (a huge integer, a long string) cut."""
    text = repr(value)
    return value if len(text) <= 60 else _Cut(text[:57] + "...")


class _Cut(str):
    """Text shown as is (no quotes) in place of a value too long to show."""

    def __repr__(self) -> str:
        return str(self)


def _from_file(name: str, value):
    """TOML value (file units) -> keyword value (API units)."""
    scale = _TOML_KEYS[name].scale
    if scale == 1.0:
        return value
    if isinstance(value, list):
        return [_scaled(v, scale) for v in value]
    return _scaled(value, scale)


def _scaled(value, scale: float):
    # An integer beyond a double stays as it is: the checks refuse it by name.
    if not _is_number(value):
        return value
    try:
        return value * scale
    except OverflowError:
        return value


def _in_file_units(value, scale: float):
    """API value -> file value; degrees keep 12 digits so that 30 deg is written as 30.0."""
    if scale == 1.0:
        return value
    return float(f"{value / scale:.12g}")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _allowed_in_file_units(allowed: str, scale: float) -> str:
    if scale == 1.0:
        return allowed
    # The only scaled limits are angle ranges "lo < value < hi rad": restate them in degrees.
    words = allowed.split()
    try:
        if words[-1] == "rad":
            lo, hi = float(words[0]) / scale, float(words[-2]) / scale
            return f"{lo:g} < value < {hi:g} deg"
    except (ValueError, IndexError):
        pass
    return allowed


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")
