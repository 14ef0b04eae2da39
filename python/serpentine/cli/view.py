"""``serpentine view``: the command lives with the viewer (:mod:`serpentine.view`), whose options
``run`` and ``demo`` share."""

from ..view import add_view_command as add_parser

__all__ = ["add_parser"]
