"""``serpentine urdf [FILE]``: the command lives beside the exporter (:mod:`serpentine.urdf`)."""

from ..urdf import add_urdf_command as add_parser

__all__ = ["add_parser"]
