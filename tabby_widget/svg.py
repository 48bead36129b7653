"""SVG import: the filled shapes of an SVG drawing as one shapely geometry.

:func:`read_svg` is what :meth:`tabby_widget.Element.from_svg` reads with. The document
is checked before it is parsed (size, XML entities, the number of path segments counted
from the raw attributes, NaN in path data), parsed with ``svgelements`` (``reify=True``,
so every shape's transform and units are applied), its curves flattened within a
tolerance of the drawing's extent, and each shape filled from the winding numbers of its
subpaths by its ``fill-rule``; the shapes are united. Sizes and vertex budgets come from
:data:`tabby_widget.limits`.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import ParseError

import numpy as np
import shapely

from .elements import FLATTEN_TOLERANCE, Geometry, _fill_region, _normalize, _polygonal
from .errors import ElementError
from .files import read_bytes
from .limits import limits

__all__ = ["read_svg"]


def read_svg(source: Any) -> tuple[str, Geometry, list[str]]:
    """The element name, the filled geometry and the warnings of an SVG drawing.

    Parameters
    ----------
    source : str, bytes or os.PathLike
        A file path, or SVG text (a string starting with ``<``).

    Returns
    -------
    name : str
        ``"svg"`` for text, ``"svg:<file stem>"`` for a file.
    geometry : Polygon or MultiPolygon
        In SVG units with y pointing up, not yet fitted or centred.
    warnings : list of str

    Raises
    ------
    ElementError
        If the source cannot be read, is not SVG, breaks a limit, or has no closed
        shape with area.
    """
    label, name, stream = _svg_source(source)
    geometry, warnings = _svg_geometry(stream, label)
    return name, geometry, warnings


def _svg_source(source: Any) -> tuple[str, str, io.BytesIO]:
    """A label for messages, the element name and a stream for ``source``."""
    if isinstance(source, bytes):
        source = source.decode("utf-8", errors="replace")
    if isinstance(source, str) and source.lstrip().startswith("<"):
        data = source.encode("utf-8")
        limits.check(
            "max_file_bytes", len(data), ElementError, f"the SVG text is {len(data):,} bytes"
        )
        return "the SVG text", "svg", io.BytesIO(data)
    if not isinstance(source, (str, PathLike)):
        raise ElementError(
            f"an SVG source must be a file path or SVG text, got {type(source).__name__}"
        )
    path = Path(source)
    label = path.name or str(path)
    data = read_bytes(path, ElementError, label)
    return label, f"svg:{path.stem}", io.BytesIO(data)


#: Arguments per segment of each SVG path command (Z takes none).
_PATH_ARGS = {"m": 2, "l": 2, "t": 2, "h": 1, "v": 1, "c": 6, "s": 4, "q": 4, "a": 7, "z": 0}
_PATH_ATTR = re.compile(rb"""\sd\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_POINTS_ATTR = re.compile(rb"""\spoints\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_COMMAND = re.compile(rb"([MmLlHhVvCcSsQqTtAaZz])([^MmLlHhVvCcSsQqTtAaZz]*)")
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_NOT_A_NUMBER = re.compile(rb"(?i)nan|inf(?:inity)?")
_SHAPE_TAG = re.compile(rb"<(?:rect|circle|ellipse|line)[\s/>]")


def _prescan(data: bytes, label: str) -> None:
    """Refuse, before parsing, what a parser should never be given.

    XML entity declarations (billion laughs, external entities that read other files),
    path data with NaN or infinite coordinates, and drawings with more path segments
    than ``limits.max_svg_segments``, counted from the raw ``d`` and ``points``
    attributes (the parse itself would take minutes).
    """
    if re.search(rb"<!ENTITY", data, re.IGNORECASE):
        raise ElementError(
            f"{label} declares XML entities (<!ENTITY ...>), which are refused: they can "
            f"expand to gigabytes or read other files. Save the SVG without a DTD."
        )
    for attr in (_PATH_ATTR, _POINTS_ATTR):
        for match in attr.finditer(data):
            value = match[1] if match[1] is not None else match[2]
            bad = _NOT_A_NUMBER.search(value)
            if bad:
                raise ElementError(
                    f"{label} has a coordinate that is not a number ({bad[0].decode()!r}) in "
                    f"its path data: {value[:40].decode(errors='replace')!r}"
                )
    segments = 4 * len(_SHAPE_TAG.findall(data))
    cap = limits.max_svg_segments
    for match in _PATH_ATTR.finditer(data):
        d = match[1] if match[1] is not None else match[2]
        for run in _COMMAND.finditer(d):
            per = _PATH_ARGS[run[1].decode().lower()]
            segments += max(1, -(-len(_NUMBER.findall(run[2])) // per)) if per else 1
            if segments > cap:
                break
        if segments > cap:
            break
    for match in _POINTS_ATTR.finditer(data):
        pts = match[1] if match[1] is not None else match[2]
        segments += len(_NUMBER.findall(pts)) // 2
        if segments > cap:
            break
    what = f"{label} has {segments:,}{'+' * (segments > cap)} path segments"
    limits.check("max_svg_segments", segments, ElementError, what)


def _svg_geometry(stream: io.BytesIO, label: str) -> tuple[Geometry, list[str]]:
    """The filled region of an SVG document, in SVG user units (y down)."""
    from svgelements import SVG, Shape, Text
    from svgelements import Path as SvgPath

    _prescan(stream.getvalue(), label)
    try:
        svg = SVG.parse(stream, reify=True)
    except ParseError as exc:
        raise ElementError(f"{label} is not valid SVG (not well-formed XML: {exc})") from None
    except RecursionError:
        raise ElementError(
            f"{label} is nested too deeply (groups inside groups, thousands of levels)"
        ) from None
    except Exception as exc:  # svgelements raises assorted errors on odd input
        raise ElementError(f"{label} could not be read as SVG: {exc}") from None
    if not isinstance(svg, SVG):
        raise ElementError(f"{label} is not an SVG document (its root element is not <svg>)")
    box = svg.viewbox
    sides = [getattr(box, "width", None), getattr(box, "height", None)]
    known = [float(x) for x in sides if isinstance(x, (int, float))]
    if len(known) == 2 and not min(known) > 0:
        raise ElementError(
            f"{label}'s viewBox has zero width or height ({box}): the drawing shows nothing"
        )

    shapes: list[tuple[list[list[Any]], str, bool]] = []
    texts = 0
    for element in svg.elements():
        if isinstance(element, Text):
            texts += 1
        if not isinstance(element, Shape):
            continue
        path = SvgPath(element)
        path.reify()  # apply the shape's transform (svgelements keeps it on rects, circles...)
        rule = str(element.values.get("fill-rule", "nonzero")).strip().lower()
        fill = element.fill
        filled = fill is not None and fill.value is not None
        subpaths = [list(sub) for sub in path.as_subpaths()]
        shapes.append((subpaths, rule, filled))
    n_segments = sum(len(sub) for subpaths, _, _ in shapes for sub in subpaths)
    limits.check(
        "max_svg_segments", n_segments, ElementError, f"{label} has {n_segments:,} path segments"
    )

    extent = _svg_extent(shapes)
    closed: list[tuple[list[np.ndarray], str, bool]] = []
    open_count = 0
    budget = [limits.max_element_vertices]
    for subpaths, rule, filled in shapes:
        rings = []
        for segments in subpaths:
            ring, is_closed = _flatten(segments, extent, budget, label)
            if ring is None:
                continue
            if not is_closed:
                open_count += 1
            elif len(ring) >= 3:
                rings.append(ring)
        if rings:
            closed.append((rings, rule, filled))

    warnings: list[str] = []
    if texts:
        warnings.append(
            f"ignored {texts} text element{'s' * (texts > 1)} (convert text to paths first)"
        )
    if not closed:
        found = f"{open_count} open path{'s' * (open_count != 1)}"
        raise ElementError(f"{label} has no closed shapes to use as an element (found {found})")
    used = [c for c in closed if c[2]]
    if not used:
        used = closed
        warnings.append(
            f"{label} has no filled shapes; used the insides of its {len(closed)} "
            f"unfilled closed shape{'s' * (len(closed) > 1)}"
        )
    elif len(used) < len(closed):
        n = len(closed) - len(used)
        warnings.append(f"ignored {n} unfilled shape{'s' * (n > 1)} (fill=none)")

    regions = [_fill_region(rings, rule) for rings, rule, _ in used]
    regions = [r for r in regions if not r.is_empty]
    union = regions[0] if len(regions) == 1 else shapely.union_all(regions)
    geometry = _polygonal(union)
    if geometry.is_empty or not geometry.area > 0:
        raise ElementError(f"{label}'s closed shapes enclose no area")
    geometry = shapely.transform(geometry, lambda xy: xy * np.array([1.0, -1.0]))
    return _normalize(geometry), warnings


def _svg_extent(shapes: Sequence[tuple[list[list[Any]], str, bool]]) -> float:
    """Larger extent of the bounding box of every segment end point (SVG units)."""
    pts = []
    for subpaths, _, _ in shapes:
        for segments in subpaths:
            for seg in segments:
                for attr in ("start", "end", "control1", "control2", "control"):
                    p = getattr(seg, attr, None)
                    if p is not None:
                        pts.append((p.x, p.y))
    if not pts:
        return 1.0
    arr = np.asarray(pts, dtype=np.float64)
    arr = arr[np.isfinite(arr).all(axis=1)]
    if not len(arr):
        return 1.0
    extent = float(np.max(np.ptp(arr, axis=0)))
    return extent if extent > 0 else 1.0


def _flatten(
    segments: list[Any], extent: float, budget: list[int], label: str
) -> tuple[np.ndarray | None, bool]:
    """One subpath as an open ``(k, 2)`` polyline and whether it is closed.

    Returns ``(None, False)`` for a subpath that draws nothing (a lone move).
    ``budget[0]`` is how many more vertices the element may have
    (``limits.max_element_vertices``); it is spent as points are made, and running out
    raises :class:`ElementError` at once.

    Curves are sampled at ``2**j`` equal parameter steps, ``j`` the smallest for which
    the middle of every step is within ``extent * FLATTEN_TOLERANCE`` of its chord.
    """
    from svgelements import Close, Linear, Move

    tol = extent * FLATTEN_TOLERANCE
    pts: list[np.ndarray] = []
    closed = False
    drawn = 0
    for seg in segments:
        if isinstance(seg, Move):
            if seg.end is not None and not pts:
                pts.append(np.array([[seg.end.x, seg.end.y]], dtype=np.float64))
            continue
        if seg.end is None:
            continue
        if not pts and seg.start is not None:
            pts.append(np.array([[seg.start.x, seg.start.y]], dtype=np.float64))
        if isinstance(seg, Close):
            closed = True
            continue
        drawn += 1
        if isinstance(seg, Linear):
            pts.append(np.array([[seg.end.x, seg.end.y]], dtype=np.float64))
            _spend(budget, 1, label)
            continue
        n = 4
        while True:
            t = np.linspace(0.0, 1.0, n + 1)
            xy = np.asarray(seg.npoint(t), dtype=np.float64).reshape(-1, 2)
            mid = np.asarray(seg.npoint((t[:-1] + t[1:]) / 2.0), dtype=np.float64).reshape(-1, 2)
            chord = (xy[:-1] + xy[1:]) / 2.0
            if n >= 1024 or np.max(np.linalg.norm(mid - chord, axis=1)) <= tol:
                break
            n *= 2
        pts.append(xy[1:])
        _spend(budget, n, label)
    if not drawn or not pts:
        return None, False
    ring = np.concatenate(pts)
    ring = ring[np.isfinite(ring).all(axis=1)]
    if len(ring) > 2 and np.linalg.norm(ring[-1] - ring[0]) <= extent * 1e-9:
        ring = ring[:-1]
        closed = True
    return ring, closed


def _spend(budget: list[int], n: int, label: str) -> None:
    """Take ``n`` vertices from ``budget``; refuse when the element would pass the limit."""
    budget[0] -= n
    if budget[0] < 0:
        made = limits.max_element_vertices - budget[0]
        limits.check(
            "max_element_vertices",
            made,
            ElementError,
            f"{label}'s outlines have {made:,}+ vertices",
        )
