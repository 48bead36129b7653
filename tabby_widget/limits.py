"""Resource limits: how much one file or one call may ask of the machine.

A design tool opens files from strangers, and one slider can ask for a million elements.
Every loader and every operation that can create work in proportion to its input checks
its size against these limits *before* the expensive work, and refuses with a
:class:`~tabby_widget.TabbyError` that names the limit and how to raise it::

    import tabby_widget as tw
    tw.limits.max_elements = 50_000          # for this process
    with tw.limits.override(max_faces=10_000_000):
        surface = tw.Surface.load("scan.ply")

The defaults fit a 2-core, few-GB notebook machine: a few seconds and well under 2 GB.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, fields
from typing import Any

from .errors import TabbyError


@dataclass
class Limits:
    """Caps on input sizes and on what one call may create.

    Attributes
    ----------
    max_file_bytes : int
      Largest mesh, SVG or saved-design file read from disk.
    max_inflated_bytes : int
      Largest total a compressed container (3MF/zip, embedded mesh) may inflate to;
      checked from the archive's directory before inflating.
    max_faces : int
      Largest triangle count of a loaded mesh.
    max_faces_to_decimate : int
      Largest triangle count of a mesh file read in order to be simplified on loading
      (``Surface.load(path, decimate=N)``): the hard ceiling on what decimation may read.
      Reading, merging and simplifying cost about 1.2 kB per triangle at the peak
      (measured: 1.4 GB for 0.97M triangles, 5.0 GB for 3.96M).
    max_elements : int
      Most placements one design may hold (placements plus generated patterns).
    max_svg_segments : int
      Most path segments (lines, curves, arcs) an SVG element may have.
    max_element_vertices : int
      Most outline vertices of one element after flattening curves.
    max_json_depth : int
      Deepest nesting of a saved design's JSON.
    max_log_records : int
      Most operations one saved design may replay.
    max_stroke_points : int
      Most points of one line drawn across the surface (``Design.suggest_stroke``).
    max_grid_points : int
      Most points of a volume grid sampled to build a mesh (the ``animal`` sample's level
      set); memory grows with the cube of its resolution.
    """

    max_file_bytes: int = 512 * 1024**2
    max_inflated_bytes: int = 1024**3
    max_faces: int = 3_000_000
    max_faces_to_decimate: int = 4_000_000
    max_elements: int = 10_000
    max_svg_segments: int = 200_000
    max_element_vertices: int = 20_000
    max_json_depth: int = 64
    max_log_records: int = 100_000
    max_stroke_points: int = 500
    max_grid_points: int = 16_000_000

    def check(self, name: str, value: int, error: type[TabbyError], what: str) -> None:
        """Raise ``error`` if ``value`` exceeds limit ``name``.

        ``what`` says what was counted, in the designer's terms ("the mesh has 4,000,000
        triangles"); the message adds the limit and how to raise it.
        """
        cap = getattr(self, name)
        if value > cap:
            raise error(
                f"{what}, over the limit of {cap:,} (raise it with "
                f"tabby_widget.limits.{name} = N, or tabby_widget.limits.override({name}=N))"
            )

    @contextlib.contextmanager
    def override(self, **changes: Any) -> Iterator[Limits]:
        """Temporarily change some limits (a context manager)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise TypeError(f"unknown limit(s) {', '.join(unknown)}; known: {', '.join(known)}")
        old = {k: getattr(self, k) for k in changes}
        for k, v in changes.items():
            setattr(self, k, int(v))
        try:
            yield self
        finally:
            for k, v in old.items():
                setattr(self, k, v)


#: The process-wide limits every loader and operation checks.
limits = Limits()
