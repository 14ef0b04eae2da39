"""The manipulator file as people read it: the comment of every key of :meth:`Manipulator.to_toml`,
with what it means, its unit and what it allows. The writer and the reader are the C++ core's
(``serpentine/manipulator_toml.hpp``); this module shows its notes to Python."""

from __future__ import annotations

from . import _core

__all__ = ["KEY_NOTES"]

#: The comment of every ``(table, key)``: meaning, unit, what is allowed.
KEY_NOTES: dict[tuple[str, str], str] = {
    (table, key): note for _, table, key, _, note in _core.description_keys()
}
