"""Errors a designer can read.

Every failure the toolkit reports on purpose is a :class:`TabbyError` subclass whose
message says what was wrong in the designer's terms (sizes in mesh units, which element,
what to do instead). Operations that raise leave the :class:`~tabby_widget.Design`
unchanged.
"""

from __future__ import annotations


class TabbyError(Exception):
    """Base class of every error the toolkit raises on purpose."""


class MeshError(TabbyError):
    """The mesh cannot be read, or cannot be made into a closed printable surface."""


class ElementError(TabbyError):
    """A texture element (preset, points, SVG, sketch) is invalid."""


class PlacementError(TabbyError):
    """An element cannot be placed where asked (not finite, off the surface, too large)."""


class BuildError(TabbyError):
    """The texture cannot be turned into a watertight solid with these settings."""


class ExportError(TabbyError):
    """A file could not be written, or did not read back as a watertight solid."""


class LogError(TabbyError):
    """A saved design or log record is malformed or from an unknown schema version."""


class ProtocolError(TabbyError):
    """A message from the browser view is malformed."""
