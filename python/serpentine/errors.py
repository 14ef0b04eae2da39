"""The exceptions of serpentine. Every exception the package raises on purpose derives from
:class:`SerpentineError`, a ``ValueError``, so that ``except SerpentineError`` catches them all
and callers catching bad input with ``except ValueError`` catch them too. (The few that report a
failure at run time rather than bad input, such as ``HistoryError``, are ``RuntimeError`` s as
well.)"""

from __future__ import annotations

__all__ = ["SerpentineError", "InputError", "ManipulatorError", "CableSolveError"]


class SerpentineError(ValueError):
    """The base of every exception serpentine raises on purpose."""


class InputError(SerpentineError):
    """An array argument of the wrong shape, dtype or content (NaN, infinity)."""


class ManipulatorError(SerpentineError):
    """A manipulator description value outside what is allowed.

    Attributes
    ----------
    field : str
        The keyword argument (or ``[section] key`` of a TOML file) at fault.
    value : object
        The value given.
    allowed : str
        What is allowed, in words.
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: expected {allowed}")


class CableSolveError(SerpentineError):
    """The cable inverse found no angles that reproduce the given cable displacements."""
