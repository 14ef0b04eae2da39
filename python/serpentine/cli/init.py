"""``serpentine init FILE``: write the manipulator file of a new arm to edit, every key commented.

The file is the prototype's description (or that of ``--sections`` / ``--length``, with the
per-section lists made for that many sections) as :meth:`Manipulator.to_toml` writes it; it reads
back to the same description. An existing file is kept unless ``--force``.
"""

from __future__ import annotations

import argparse

from .types import UsageError, output_file, positive_float, positive_int

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``init`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser(
        "init",
        help="write a commented manipulator file (TOML) to edit for your own arm",
        description="Write the full manipulator description, every key with a comment saying what it "
        "is, its unit and what it allows: the prototype's values, or those of --sections/--length. "
        "Edit it, then check it with `serpentine info FILE`.",
    )
    p.add_argument("file", metavar="FILE", help="the TOML file to write, e.g. arm.toml")
    p.add_argument("--sections", type=positive_int, help="number of sections (per-section lists follow)")
    p.add_argument("--length", type=positive_float, help="length of every section, mm")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.set_defaults(run=_cmd_init)
    return p


def _cmd_init(args) -> int:
    from ..manipulator import Manipulator
    from .follow import resized

    path = output_file(args.file, "FILE")
    if path.exists() and not args.force:
        raise UsageError(f"{path} exists: not overwritten (--force overwrites it)")
    m = Manipulator.prototype()
    if args.sections is not None or args.length is not None:
        m = resized(m, args.sections or m.sections, args.length or float(m.length[0]))
    path.write_text(m.to_toml(), encoding="utf-8")
    what = "the prototype" if m == Manipulator.prototype() else "an arm"
    keys = sum(len(table) for table in m.to_dict().values())
    print(f"wrote {path}: {what}, {m.sections} sections x {m.length[0]:g} mm, {keys} keys, each commented")
    print(f"next: edit it for your arm, then check it with `serpentine info {path}`")
    return 0
