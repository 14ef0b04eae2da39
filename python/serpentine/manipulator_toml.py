"""The manipulator file as people read it: every key of :meth:`Manipulator.to_toml`, with what it
means, its unit and what it allows, so that a file written by ``serpentine init`` is the manual
of the format too. Reading stays in :mod:`serpentine.manipulator` (``from_toml``)."""

from __future__ import annotations

import textwrap

__all__ = ["commented_toml", "KEY_NOTES"]

HEADER = """\
# serpentine manipulator description: lengths in mm, angles in degrees (named so in the keys).
# Every key may be left out: a missing key takes the value of the paper's prototype. A value
# per section, per joint or per axis is one number for all, or a list with one per item.
# Check the file with `serpentine info FILE`; `serpentine init FILE --sections N` writes the
# per-section lists below for another number of sections."""

#: The comment of every ``(table, key)``: meaning, unit, what is allowed.
KEY_NOTES: dict[tuple[str, str], str] = {
    ("arm", "sections"): "N, sections; every per-section list below has N entries",
    ("arm", "length_mm"): "L_j, length of each section: one value, or one per section",
    ("joints", "yaw_limit_deg"): "|alpha_j| (yaw, about z) <= this, 0 < value < 90: one, or per joint",
    ("joints", "pitch_limit_deg"): "|theta_j| (pitch, about the yawed x) <= this, likewise",
    ("joints", "total_bend_limit_deg"): "optional: each joint's total bend <= this",
    ("cables", "radius_mm"): "r, radius of the circle the cables run on",
    ("cables", "disc_offset_mm"): "h, joint centre to each disc face (straight gap 2h); the discs "
    "touch at a bend of 2 atan(h/r), which every limit must stay below",
    ("cables", "phase_deg"): "angle of cable 0 of each section (its 3 cables are 120 deg apart)",
    ("rail", "stroke_mm"): "feed travel of the base along +Y",
    ("rail", "base_height_mm"): "constant height (Z) of the rail axis",
    ("drives", "cable_lead_mm"): "cable ball screw lead, mm per motor revolution",
    ("drives", "feed_lead_mm"): "feed ball screw lead, mm per motor revolution",
    ("drives", "counts_per_rev"): "motor position counts per revolution (every drive)",
    ("drives", "cable_direction"): "+1 or -1: sign from cable length change to counts; one or 3N "
    "(cable i of section k at 3(k-1)+i)",
    ("drives", "feed_direction"): "+1 or -1: sign from feed travel to counts",
    ("drives", "cable_node_ids"): "CANopen node id (1..127) of each cable drive, 3N, section-major",
    ("drives", "feed_node_id"): "CANopen node id (1..127) of the feed drive",
    ("drives", "cable_max_velocity_mm_s"): "profile velocity limit of every cable axis",
    ("drives", "cable_max_acceleration_mm_s2"): "profile acceleration limit of every cable axis",
    ("drives", "feed_max_velocity_mm_s"): "profile velocity limit of the feed",
    ("drives", "feed_max_acceleration_mm_s2"): "profile acceleration limit of the feed",
    ("encoders", "order"): "joint.axis each AS5048A measures, the device nearest the master's MOSI first",
    ("encoders", "zero_offset_counts"): "raw reading (0..16383) of each device at zero angle: one or "
    "one per device; `serpentine encoders --zero` measures it on the straight arm",
    ("encoders", "period_s"): "sampling period of the encoder chain, s",
    ("encoders", "spi_hz"): "SPI clock, Hz (the AS5048A allows at most 10 MHz)",
}

#: Keys written commented out when the description leaves them unset, with an example value.
OPTIONAL_EXAMPLES = {("joints", "total_bend_limit_deg"): "40.0"}

_COMMENT_COLUMN = 38  # where the comment of a short line starts
_WIDTH = 110  # longer lines put their comment above, and a long array wraps


def commented_toml(data: dict, value_text) -> str:
    """The TOML text of ``data`` (``Manipulator.to_dict()``: table -> key -> value in file units),
    every key with its comment; ``value_text(value)`` writes one value."""
    lines = [HEADER]
    for table in dict.fromkeys([t for t, _ in KEY_NOTES] + list(data)):
        values = data.get(table, {})
        lines.append(f"\n[{table}]")
        keys = [k for t, k in KEY_NOTES if t == table] + [k for k in values if (table, k) not in KEY_NOTES]
        for key in keys:
            note = KEY_NOTES.get((table, key), "")
            if key in values:
                lines += _entry(key, values[key], note, value_text)
            elif (table, key) in OPTIONAL_EXAMPLES:
                lines += _entry(f"# {key}", OPTIONAL_EXAMPLES[(table, key)], note, str)
    return "\n".join(lines) + "\n"


def _entry(key: str, value, note: str, value_text) -> list[str]:
    line = f"{key} = {value_text(value)}"
    above = textwrap.wrap(
        note, _WIDTH - 2, initial_indent="# ", subsequent_indent="#   ", break_on_hyphens=False
    )
    if len(line) > _WIDTH and isinstance(value, list):
        # a long array over several lines (TOML allows newlines inside arrays)
        rows, row = [], "   "
        for item in map(value_text, value):
            if len(row) + len(item) + 2 > _WIDTH:
                rows.append(row)
                row = "   "
            row += f" {item},"
        return above + [f"{key} = ["] + rows + [row, "]"]
    padded = f"{line:<{_COMMENT_COLUMN - 1}} # {note}"
    if not note:
        return [line]
    if len(padded) <= _WIDTH:
        return [padded]
    return above + [line]
