"""``serpentine info [FILE]``: print a manipulator description as a readable table."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..manipulator import Manipulator

__all__ = ["add_parser", "info_text", "load"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``info`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser("info", help="print a manipulator description as a table")
    p.add_argument("file", nargs="?", help="manipulator TOML file (default: the built-in prototype)")
    p.set_defaults(run=_cmd_info)
    return p


def load(path: str | None) -> Manipulator:
    """The manipulator of a TOML file, or the built-in prototype for None."""
    return Manipulator.prototype() if path is None else Manipulator.from_toml(path)


def _values(array, unit: str, fmt: str = "{:g}", scale: float = 1.0) -> str:
    values = np.asarray(array) / scale
    if np.all(values == values.flat[0]):
        return fmt.format(values.flat[0]) + f" {unit}" + (f" (all {values.size})" if values.size > 1 else "")
    return ", ".join(fmt.format(v) for v in values) + f" {unit}"


def info_text(m: Manipulator, source: str) -> str:
    """The readable table that ``serpentine info`` prints."""
    deg = math.pi / 180
    rows = [
        ("source", source),
        ("sections", f"{m.sections}"),
        ("section length", _values(m.length, "mm")),
        ("arm length", f"{m.arm_length:g} mm"),
        ("yaw limit", _values(m.yaw_limit, "deg", "{:.4g}", deg)),
        ("pitch limit", _values(m.pitch_limit, "deg", "{:.4g}", deg)),
        ("total bend limit", "none" if m.total_bend_limit is None else f"{m.total_bend_limit / deg:.4g} deg"),
        ("cables", f"{3 * m.sections} (3 per section, 120 deg apart)"),
        ("cable circle radius r", f"{m.cable_radius:g} mm"),
        ("disc offset h", f"{m.disc_offset:g} mm (straight gap {2 * m.disc_offset:g} mm)"),
        ("cable phase", _values(m.cable_phase, "deg", "{:.4g}", deg)),
        ("rail stroke", f"{m.rail_stroke:g} mm along +Y"),
        ("base height", f"{m.base_height:g} mm"),
        (
            "cable drives",
            f"lead {m.cable_lead:g} mm/rev, {m.counts_per_rev} counts/rev, "
            f"max {m.cable_max_velocity:g} mm/s, {m.cable_max_acceleration:g} mm/s^2",
        ),
        (
            "feed drive",
            f"lead {m.feed_lead:g} mm/rev, {m.counts_per_rev} counts/rev, "
            f"max {m.feed_max_velocity:g} mm/s, {m.feed_max_acceleration:g} mm/s^2",
        ),
        ("cable node ids", _node_ranges(m.cable_node_ids)),
        ("feed node id", f"{m.feed_node_id}"),
        (
            "encoders",
            f"{2 * m.sections} AS5048A in one SPI chain, every {m.encoder_period * 1e3:g} ms "
            f"at {m.spi_frequency / 1e6:g} MHz",
        ),
        ("encoder order", " ".join(f"{j}.{a}" for j, a in m.encoder_order)),
        ("encoder zero", _values(m.encoder_zero, "counts")),  # raw reading at zero angle
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"{k:<{width}}  {v}" for k, v in rows]
    lines.append("")
    lines.append(f"{'axis':>4}  {'node':>4}  {'what':<18}{'phi deg':>8}  {'counts/mm':>10}")
    for k in range(1, m.sections + 1):
        for i in range(3):
            axis = 3 * (k - 1) + i
            counts = m.cable_direction[axis] * m.counts_per_rev / m.cable_lead
            lines.append(
                f"{axis:>4}  {m.cable_node_ids[axis]:>4}  {f'section {k} cable {i}':<18}"
                f"{math.degrees(m.cable_angle(k, i)) % 360:>8.2f}  {counts:>10g}"
            )
    feed = m.feed_direction * m.counts_per_rev / m.feed_lead
    lines.append(f"{m.axes - 1:>4}  {m.feed_node_id:>4}  {'feed':<18}{'':>8}  {feed:>10g}")
    return "\n".join(lines)


def _node_ranges(ids) -> str:
    ids = list(ids)
    if ids == list(range(ids[0], ids[0] + len(ids))):
        return f"{ids[0]}..{ids[-1]}"
    return ", ".join(map(str, ids))


def _cmd_info(args) -> int:
    m = load(args.file)
    print(info_text(m, args.file or "built-in prototype (the paper's arm)"))
    return 0
