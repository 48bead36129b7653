"""Texture elements: the 2D shapes a texture repeats over a surface.

An :class:`Element` is an immutable shapely ``Polygon`` or ``MultiPolygon`` in mesh
units (mm), centred so that its bounding-box centre is at the origin, with
counter-clockwise exteriors and clockwise holes. Elements come from presets
(:meth:`Element.circle`, :meth:`Element.rectangle`, :meth:`Element.polygon`,
:meth:`Element.star`), from an outline (:meth:`Element.from_points`), from an SVG file
(:meth:`Element.from_svg`) or from any shapely polygon (``Element(geometry)``).

Every element serialises to a JSON-able dict (:meth:`Element.to_dict`) that reads back
exactly (:meth:`Element.from_dict`): presets record their parameters, every other
element the coordinates of its rings.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping
from os import PathLike
from typing import Any, TypeAlias

import numpy as np
import shapely
from shapely.geometry import GeometryCollection, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from ._checks import number, shown
from .errors import ElementError
from .triangulate import triangulate as _triangulate

__all__ = ["Element"]

Geometry: TypeAlias = Polygon | MultiPolygon

#: Kinds of :meth:`Element.to_dict` records made by presets, with their parameter names.
PRESETS: dict[str, tuple[str, ...]] = {
    "circle": ("radius", "segments"),
    "rectangle": ("width", "height"),
    "polygon": ("n", "radius"),
    "star": ("points", "outer", "inner"),
}
#: Largest vertex count a preset may ask for.
MAX_VERTICES = 100_000
#: Parts (and holes) smaller than this fraction of the total area are dropped on import.
TINY_AREA = 1e-4
#: Ring edges shorter than this fraction of the element size are merged on import.
TINY_EDGE = 1e-4
#: Curve flattening tolerance on import, as a fraction of the element size.
FLATTEN_TOLERANCE = 1e-3
#: A repaired self-intersecting outline must keep its area to within this fraction.
REPAIR_AREA_TOLERANCE = 0.01


class Element:
    """An immutable 2D texture element in mesh units.

    Parameters
    ----------
    geometry : shapely.Polygon or shapely.MultiPolygon
        The element's shape. Invalid geometry is repaired with ``shapely.make_valid``;
        it is re-oriented and moved so that its bounding-box centre is the origin.
    name : str
        Short name shown to the designer.
    warnings : iterable of str
        Notes about what was changed to make the element (kept in :attr:`warnings`).

    Raises
    ------
    ElementError
        If the geometry is not polygonal, not finite, or has no area.
    """

    __slots__ = ("_dict_key", "_geometry", "_name", "_spec", "_warnings")
    _dict_key: str | None
    _geometry: Geometry
    _name: str
    _spec: dict[str, Any] | None
    _warnings: tuple[str, ...]

    def __init__(
        self, geometry: BaseGeometry, name: str = "custom", *, warnings: Iterable[str] = ()
    ) -> None:
        geom = _centred(_normalize(geometry))
        self._setup(geom, str(name), None, tuple(str(w) for w in warnings))

    # ------------------------------------------------------------------ construction

    def _setup(
        self,
        geometry: Geometry,
        name: str,
        spec: dict[str, Any] | None,
        warnings: tuple[str, ...],
    ) -> None:
        object.__setattr__(self, "_geometry", geometry)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_spec", spec)
        object.__setattr__(self, "_warnings", warnings)
        object.__setattr__(self, "_dict_key", None)

    @classmethod
    def _make(
        cls,
        geometry: Geometry,
        name: str,
        spec: dict[str, Any] | None = None,
        warnings: tuple[str, ...] = (),
    ) -> Element:
        """Wrap already normalised, centred geometry without touching its coordinates."""
        element = cls.__new__(cls)
        element._setup(geometry, name, spec, warnings)
        return element

    @classmethod
    def circle(cls, radius: float = 1.0, segments: int = 48) -> Element:
        """A regular ``segments``-gon inscribed in a circle of ``radius``.

        The first vertex is at angle 0 (on +x).

        Parameters
        ----------
        radius : float
            Circle radius, mesh units.
        segments : int
            Number of outline vertices, at least 3.
        """
        radius = number(radius, "radius", ElementError)
        segments = _count(segments, "segments", 3)
        angle = 2.0 * np.pi * np.arange(segments) / segments
        xy = radius * np.column_stack([np.cos(angle), np.sin(angle)])
        spec = {"kind": "circle", "radius": radius, "segments": segments}
        return cls._make(_centred(Polygon(xy)), "circle", spec)

    @classmethod
    def rectangle(cls, width: float = 2.0, height: float = 1.0) -> Element:
        """An axis-aligned ``width`` x ``height`` rectangle.

        Parameters
        ----------
        width, height : float
            Side lengths along x and y, mesh units.
        """
        width = number(width, "width", ElementError)
        height = number(height, "height", ElementError)
        w, h = width / 2.0, height / 2.0
        xy = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        spec = {"kind": "rectangle", "width": width, "height": height}
        return cls._make(_centred(Polygon(xy)), "rectangle", spec)

    @classmethod
    def polygon(cls, n: int = 6, radius: float = 1.0) -> Element:
        """A regular ``n``-gon with circumradius ``radius`` and a horizontal bottom edge.

        Parameters
        ----------
        n : int
            Number of sides, at least 3 (4 gives an axis-aligned square).
        radius : float
            Circumradius, mesh units.
        """
        n = _count(n, "n", 3)
        radius = number(radius, "radius", ElementError)
        angle = -np.pi / 2.0 + np.pi / n + 2.0 * np.pi * np.arange(n) / n
        xy = radius * np.column_stack([np.cos(angle), np.sin(angle)])
        spec = {"kind": "polygon", "n": n, "radius": radius}
        return cls._make(_centred(Polygon(xy)), "polygon", spec)

    @classmethod
    def star(cls, points: int = 5, outer: float = 1.0, inner: float = 0.45) -> Element:
        """A star with ``points`` tips, the first pointing up (+y).

        Its area is ``points * outer * inner * sin(pi / points)``.

        Parameters
        ----------
        points : int
            Number of tips, at least 3.
        outer : float
            Distance of the tips from the star's centre, mesh units.
        inner : float
            Distance of the inner corners from the centre, smaller than ``outer``.
        """
        points = _count(points, "points", 3)
        outer = number(outer, "outer", ElementError)
        inner = number(inner, "inner", ElementError)
        if not inner < outer:
            raise ElementError(
                f"a star's inner radius must be smaller than its outer radius, "
                f"got inner={inner!r} and outer={outer!r}"
            )
        k = np.arange(2 * points)
        angle = np.pi / 2.0 + np.pi * k / points
        r = np.where(k % 2 == 0, outer, inner)
        xy = np.column_stack([r * np.cos(angle), r * np.sin(angle)])
        spec = {"kind": "star", "points": points, "outer": outer, "inner": inner}
        return cls._make(_centred(Polygon(xy)), "star", spec)

    @classmethod
    def from_points(cls, xy: Any, name: str = "outline") -> Element:
        """An element from a closed outline.

        Parameters
        ----------
        xy : (n, 2) float
            Outline vertices in order, either orientation; repeating the first point at
            the end is optional. Consecutive duplicates are ignored.
        name : str
            Name of the element.

        Raises
        ------
        ElementError
            If there are fewer than 3 distinct points, a coordinate is not finite, the
            outline encloses no area, or it crosses itself in a way that cannot be
            repaired (``shapely.make_valid`` must give a single polygon whose area is
            within 1% of the area the outline implies).
        """
        pts = _points_array(xy)
        extent = float(np.max(np.ptp(pts, axis=0)))
        if not shapely.MultiPoint(pts).convex_hull.area > extent * extent * 1e-12:
            raise ElementError(
                "the outline encloses no area (its points lie on a line); draw a closed shape"
            )
        area = abs(_shoelace(pts))
        polygon = Polygon(pts)
        if not polygon.is_valid:
            polygon = _repair_outline(polygon, area)
        return cls._make(_centred(_normalize(polygon)), str(name))

    @classmethod
    def text(cls, text: str, height: float = 5.0, font: Any = None) -> Element:
        """A label from font outlines (DejaVu Sans by default); counters become holes.

        Parameters
        ----------
        text : str
          One line of text.
        height : float
          Height of the label's ink (its bounding box), in mesh units.
        font : str, path or matplotlib FontProperties, optional
          A .ttf/.otf file or a font family name.
        """
        from .text import text_element

        return text_element(text, height, font)

    @classmethod
    def braille(cls, text: str, **options: Any) -> Element:
        """Braille-like dots (grade-1 letters or Unicode braille patterns) as one element."""
        from .text import braille_element

        return braille_element(text, **options)

    @classmethod
    def from_svg(cls, source: str | PathLike[str], size: float = 10.0) -> Element:
        """An element from the filled shapes of an SVG drawing.

        The document is parsed with ``svgelements`` (``reify=True``, so transforms and
        units are applied). Every closed subpath of every shape (paths, rects, circles,
        ellipses, polygons) is used; open subpaths are ignored. Curves are flattened to
        within ``size / 1000``. Within one shape the fill is computed from the winding
        numbers of its subpaths following the shape's ``fill-rule`` (``nonzero`` by
        default, or ``evenodd``), so holes drawn as inner subpaths work either way; the
        shapes are then united (colours are ignored). Shapes with ``fill="none"`` are
        only used when nothing is filled. The y axis is flipped (SVG y points down), the
        drawing is scaled uniformly so that its larger bounding-box extent is ``size``,
        and centred.

        Tiny features are removed: parts and holes under 0.01% of the largest part's
        area (noted in :attr:`warnings`; many equal small parts are all kept) and ring
        edges shorter than ``size * 1e-4``. The file is refused (``ElementError``) if it
        declares XML entities, is over ``limits.max_file_bytes``, has more path segments
        than ``limits.max_svg_segments`` (counted before parsing) or more outline
        vertices than ``limits.max_element_vertices``.

        Parameters
        ----------
        source : str or os.PathLike
            A file path, or SVG text (a string starting with ``<``).
        size : float
            Larger bounding-box extent of the element, mesh units.

        Raises
        ------
        ElementError
            If the file cannot be read, is not SVG, or has no closed shape with area.
        """
        size = number(size, "size", ElementError)
        from .svg import read_svg

        name, geometry, warnings = read_svg(source)
        geometry, dropped = _drop_tiny(geometry)
        warnings.extend(dropped)
        geometry = _fit(geometry, size)
        try:
            geometry = shapely.remove_repeated_points(geometry, tolerance=size * TINY_EDGE)
        except shapely.errors.GEOSException:
            geometry = geometry.simplify(size * TINY_EDGE, preserve_topology=True)
        geometry = _fit(_normalize(geometry), size)
        return cls._make(geometry, name, None, tuple(warnings))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Element:
        """Rebuild an element from :meth:`to_dict` output.

        Parameters
        ----------
        data : dict
            A preset record such as ``{"kind": "circle", "radius": 1.0, "segments": 48}``,
            or ``{"kind": "rings", "name": ..., "polygons": [[ring, ...], ...],
            "warnings": [...]}`` where each ring is a list of ``[x, y]`` pairs.

        Raises
        ------
        ElementError
            If the record is malformed.
        """
        if not isinstance(data, Mapping):
            raise ElementError(f"an element record must be a dict, got {type(data).__name__}")
        kind = data.get("kind")
        if kind in PRESETS:
            names = PRESETS[kind]
            extra = sorted(set(data) - {"kind", *names})
            if extra:
                raise ElementError(f"unexpected keys in a {kind} element record: {extra}")
            return getattr(cls, kind)(**{k: data[k] for k in names if k in data})
        if kind == "rings":
            return cls._from_rings(data)
        raise ElementError(f"unknown element kind {kind!r}; expected one of {[*PRESETS, 'rings']}")

    @classmethod
    def _from_rings(cls, data: Mapping[str, Any]) -> Element:
        """Rebuild a ``"rings"`` record exactly (no re-centring)."""
        try:
            polygons = []
            for rings in data["polygons"]:
                shell, *holes = (np.asarray(r, dtype=np.float64).reshape(-1, 2) for r in rings)
                polygons.append(Polygon(shell, holes))
            name = str(data.get("name", "custom"))
            warnings = tuple(str(w) for w in data.get("warnings", ()))
        except (KeyError, TypeError, ValueError) as exc:
            raise ElementError(f"malformed element record: {exc}") from None
        if not polygons:
            raise ElementError("malformed element record: it has no polygons")
        geometry = polygons[0] if len(polygons) == 1 else MultiPolygon(polygons)
        if not np.all(np.isfinite(shapely.get_coordinates(geometry))):
            raise ElementError("malformed element record: a coordinate is not finite")
        if not geometry.is_valid or not geometry.area > 0:
            raise ElementError(
                f"malformed element record: the rings do not make a valid shape "
                f"({shapely.is_valid_reason(geometry)})"
            )
        return cls._make(_oriented(geometry), name, None, warnings)

    # ------------------------------------------------------------------ properties

    @property
    def geometry(self) -> Geometry:
        """The shapely ``Polygon`` or ``MultiPolygon``, mesh units."""
        return self._geometry

    @property
    def name(self) -> str:
        """Short name, e.g. ``"circle"``, ``"star"`` or ``"svg:logo"``."""
        return self._name

    @property
    def size(self) -> float:
        """Larger bounding-box extent, mesh units."""
        x0, y0, x1, y1 = self._geometry.bounds
        return float(max(x1 - x0, y1 - y0))

    @property
    def radius(self) -> float:
        """Largest distance of an outline vertex from the origin, mesh units."""
        xy = shapely.get_coordinates(self._geometry)
        return float(np.sqrt((xy * xy).sum(axis=1)).max())

    @property
    def area(self) -> float:
        """Area, square mesh units."""
        return float(self._geometry.area)

    @property
    def warnings(self) -> tuple[str, ...]:
        """What was changed while making the element (e.g. tiny parts dropped)."""
        return self._warnings

    # ------------------------------------------------------------------ operations

    def scaled(self, s: float) -> Element:
        """This element scaled by ``s`` about the origin.

        Parameters
        ----------
        s : float
            Positive finite scale factor. Presets stay presets (their sizes scale).
        """
        s = number(s, "scale factor", ElementError)
        if self._spec is not None:
            kind = self._spec["kind"]
            params = {k: self._spec[k] for k in PRESETS[kind]}
            for key in ("radius", "width", "height", "outer", "inner"):
                if key in params:
                    params[key] = params[key] * s
            return getattr(type(self), kind)(**params)
        geometry = _centred(shapely.transform(self._geometry, lambda xy: xy * s))
        return self._make(geometry, self._name, None, self._warnings)

    def rotated(self, degrees: float) -> Element:
        """This element rotated counter-clockwise by ``degrees``, then re-centred.

        Parameters
        ----------
        degrees : float
            Finite angle in degrees; the result records its rings (not a preset).
        """
        try:
            angle = math.radians(float(degrees))
        except (TypeError, ValueError):
            angle = math.nan
        if not math.isfinite(angle):
            raise ElementError(f"the rotation must be a finite number of degrees, got {degrees!r}")
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, s], [-s, c]])
        geometry = _centred(shapely.transform(self._geometry, lambda xy: xy @ rot))
        return self._make(geometry, self._name, None, self._warnings)

    def outline(self) -> list[np.ndarray]:
        """The rings of the element.

        Returns
        -------
        rings : list of (k, 2) float64
            For each polygon its exterior (counter-clockwise) then its holes
            (clockwise). Rings are open: the first vertex is not repeated at the end.
        """
        rings = []
        for polygon in _parts(self._geometry):
            for ring in (polygon.exterior, *polygon.interiors):
                rings.append(np.asarray(ring.coords, dtype=np.float64)[:-1].copy())
        return rings

    def triangulate(self, max_edge: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Quality triangulation, see :func:`tabby_widget.triangulate.triangulate`.

        Returns
        -------
        uv : (n, 2) float64
        faces : (m, 3) int64
        """
        return _triangulate(self._geometry, max_edge)

    # ------------------------------------------------------------------ serialisation

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able record that :meth:`from_dict` reads back exactly.

        Returns
        -------
        record : dict
            Presets: their parameters, e.g. ``{"kind": "star", "points": 5,
            "outer": 1.0, "inner": 0.45}``. Otherwise ``{"kind": "rings", "name": str,
            "polygons": [[exterior, *holes], ...], "warnings": [str, ...]}`` with each
            ring a list of ``[x, y]`` float pairs (open).
        """
        if self._spec is not None:
            return dict(self._spec)
        polygons = []
        for polygon in _parts(self._geometry):
            rings = [polygon.exterior, *polygon.interiors]
            polygons.append([np.asarray(r.coords)[:-1].tolist() for r in rings])
        return {
            "kind": "rings",
            "name": self._name,
            "polygons": polygons,
            "warnings": list(self._warnings),
        }

    def _key(self) -> str:
        if self._dict_key is None:
            key = json.dumps(self.to_dict(), sort_keys=True)
            object.__setattr__(self, "_dict_key", key)
            return key
        return self._dict_key

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Element):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Element is immutable; use scaled(), rotated() or a constructor")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("Element is immutable")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self).from_dict, (self.to_dict(),))

    def __repr__(self) -> str:
        parts = _parts(self._geometry)
        holes = sum(len(p.interiors) for p in parts)
        text = f"<Element {self._name!r} size={self.size:.4g} area={self.area:.4g}"
        if len(parts) > 1:
            text += f" parts={len(parts)}"
        if holes:
            text += f" holes={holes}"
        if self._warnings:
            text += f" warnings={len(self._warnings)}"
        return text + ">"


# ---------------------------------------------------------------------- validation


def _count(value: Any, name: str, minimum: int) -> int:
    """``value`` as an int, or ElementError unless it is a whole number >= ``minimum``."""
    whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    integral = isinstance(value, (float, np.floating)) and math.isfinite(value)
    number = int(value) if whole or (integral and value == int(value)) else None
    if number is None or number < minimum:
        raise ElementError(
            f"{name} must be a whole number of at least {minimum}, got {shown(value)}"
        )
    if number > MAX_VERTICES:
        raise ElementError(f"{name} must be at most {MAX_VERTICES}, got {number}")
    return number


def _points_array(xy: Any) -> np.ndarray:
    """An outline as an open ``(n, 2)`` float array without consecutive duplicates."""
    try:
        pts = np.asarray(xy, dtype=np.float64)
    except (TypeError, ValueError):
        raise ElementError("an outline must be an (n, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ElementError(f"an outline must be an (n, 2) array of points, got shape {pts.shape}")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ElementError(f"outline point {i} is not finite: ({pts[i, 0]}, {pts[i, 1]})")
    if len(pts):
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
        pts = pts[keep]
        if len(pts) > 1 and np.all(pts[-1] == pts[0]):
            pts = pts[:-1]
    if len(pts) < 3:
        raise ElementError(f"an outline needs at least 3 distinct points, got {len(pts)}")
    return pts


def _shoelace(xy: np.ndarray) -> float:
    """Signed area of the open ring ``xy (n, 2)`` (positive when counter-clockwise)."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _repair_outline(polygon: Polygon, area: float) -> Polygon:
    """Repair a self-intersecting outline, or raise ElementError saying where it crosses."""
    reason = shapely.is_valid_reason(polygon)
    repaired = _polygonal(shapely.make_valid(polygon))
    if (
        isinstance(repaired, Polygon)
        and not repaired.is_empty
        and abs(repaired.area - area) <= REPAIR_AREA_TOLERANCE * area
    ):
        return repaired
    match = re.search(r"\[\s*([-+0-9.eE]+)[ ,]+([-+0-9.eE]+)", reason)
    where = f" at ({float(match[1]):.2f}, {float(match[2]):.2f})" if match else ""
    verb = "touches" if reason.lower().startswith("ring self") else "crosses"
    raise ElementError(f"the outline {verb} itself{where}; draw it without crossings")


def _polygonal(geometry: BaseGeometry) -> Polygon | MultiPolygon:
    """The polygonal part of ``geometry`` (possibly empty)."""
    if isinstance(geometry, (Polygon, MultiPolygon)):
        return geometry
    polygons: list[Polygon] = []
    for part in getattr(geometry, "geoms", []):
        if isinstance(part, Polygon):
            polygons.append(part)
        elif isinstance(part, (MultiPolygon, GeometryCollection)):
            sub = _polygonal(part)
            polygons.extend(_parts(sub) if not sub.is_empty else [])
    polygons = [p for p in polygons if not p.is_empty]
    if len(polygons) == 1:
        return polygons[0]
    return MultiPolygon(polygons)


def _parts(geometry: BaseGeometry) -> list[Polygon]:
    """The polygons of a ``Polygon`` or ``MultiPolygon``."""
    if isinstance(geometry, Polygon):
        return [geometry]
    return list(geometry.geoms)


def _oriented(geometry: BaseGeometry) -> Geometry:
    """Counter-clockwise exteriors and clockwise holes."""
    parts = [orient(p, 1.0) for p in _parts(geometry)]
    return parts[0] if len(parts) == 1 else MultiPolygon(parts)


def _normalize(geometry: BaseGeometry) -> Geometry:
    """Valid, finite, oriented polygonal geometry with positive area, or ElementError."""
    if not isinstance(geometry, BaseGeometry):
        raise ElementError(
            f"an element needs a shapely Polygon or MultiPolygon, got {type(geometry).__name__}"
        )
    if geometry.is_empty:
        raise ElementError("the element's geometry is empty")
    if not np.all(np.isfinite(shapely.get_coordinates(geometry))):
        raise ElementError("the element's geometry has a coordinate that is not finite")
    if not geometry.is_valid:
        geometry = shapely.make_valid(geometry)
    geometry = _polygonal(geometry)
    parts = [p for p in _parts(geometry) if p.area > 0] if not geometry.is_empty else []
    if not parts:
        raise ElementError("the element's geometry has no area")
    return _oriented(parts[0] if len(parts) == 1 else MultiPolygon(parts))


def _centred(geometry: Geometry) -> Geometry:
    """``geometry`` moved so that its bounding-box centre is the origin."""
    x0, y0, x1, y1 = geometry.bounds
    centre = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    if not centre.any():
        return geometry
    return shapely.transform(geometry, lambda xy: xy - centre)


def _fit(geometry: Geometry, size: float) -> Geometry:
    """``geometry`` centred and scaled uniformly so that its larger extent is ``size``."""
    x0, y0, x1, y1 = geometry.bounds
    centre = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    scale = size / max(x1 - x0, y1 - y0)
    return shapely.transform(geometry, lambda xy: (xy - centre) * scale)


def _drop_tiny(geometry: Geometry) -> tuple[Geometry, list[str]]:
    """Drop specks: parts and holes smaller than :data:`TINY_AREA` of the largest part.

    Relative to the largest part, not to the total, so that a drawing of many equal
    small shapes keeps them all (each is a real part at the requested size).
    """
    parts = _parts(geometry)
    floor = max(p.area for p in parts) * TINY_AREA
    kept: list[Polygon] = []
    parts_dropped = holes_dropped = 0
    for polygon in parts:
        if polygon.area < floor:
            parts_dropped += 1
            continue
        holes = [r for r in polygon.interiors if Polygon(r).area >= floor]
        if len(holes) < len(polygon.interiors):
            holes_dropped += len(polygon.interiors) - len(holes)
            polygon = Polygon(polygon.exterior, holes)
        kept.append(polygon)
    notes = []
    if parts_dropped:
        notes.append(
            f"dropped {parts_dropped:,} tiny part{'s' * (parts_dropped > 1)} "
            f"(each under {TINY_AREA:.2%} of the largest part's area)"
        )
    if holes_dropped:
        notes.append(
            f"filled {holes_dropped:,} tiny hole{'s' * (holes_dropped > 1)} "
            f"(each under {TINY_AREA:.2%} of the largest part's area)"
        )
    geometry = kept[0] if len(kept) == 1 else MultiPolygon(kept)
    return _normalize(geometry), notes


# ---------------------------------------------------------------------- fill rules


def _winding(points: np.ndarray, rings: list[np.ndarray]) -> np.ndarray:
    """Winding numbers of ``points (p, 2)`` about a set of closed rings, ``(p,) int``.

    Counts signed crossings of the rightward horizontal ray from each point; an
    STRtree of edge boxes finds the edges each ray can cross.
    """
    a = np.concatenate(rings)
    b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    tree = shapely.STRtree(shapely.box(*np.minimum(a, b).T, *np.maximum(a, b).T))
    right = float(max(a[:, 0].max(), b[:, 0].max())) + 1.0
    rays = shapely.linestrings(
        np.stack([points, np.column_stack([np.full(len(points), right), points[:, 1]])], axis=1)
    )
    ray, edge = tree.query(rays)
    ea, eb = a[edge] - points[ray], b[edge] - points[ray]
    cross = ea[:, 0] * eb[:, 1] - eb[:, 0] * ea[:, 1]
    up = (ea[:, 1] <= 0) & (eb[:, 1] > 0) & (cross > 0)
    down = (ea[:, 1] > 0) & (eb[:, 1] <= 0) & (cross < 0)
    step = up.astype(np.int64) - down.astype(np.int64)
    return np.bincount(ray, weights=step, minlength=len(points)).astype(np.int64)


def _fill_region(rings: list[np.ndarray], rule: str) -> BaseGeometry:
    """The region one SVG shape fills, from its closed subpaths and fill rule."""
    lines = shapely.MultiLineString([np.vstack([r, r[:1]]) for r in rings])
    faces = np.asarray(
        shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.node(lines))))
    )
    if not len(faces):
        return Polygon()
    probes = shapely.get_coordinates(shapely.point_on_surface(faces))
    winding = _winding(probes, rings)
    inside = winding % 2 == 1 if rule == "evenodd" else winding != 0
    kept = faces[inside]
    if not len(kept):
        return Polygon()
    try:  # the faces of a polygonization share their edges exactly: a coverage
        return shapely.coverage_union_all(kept)
    except shapely.errors.GEOSException:
        return shapely.union_all(kept)
