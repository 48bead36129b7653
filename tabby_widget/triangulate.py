"""Quality triangulation of planar polygons.

Texture elements are shapely polygons in mesh units; before they can be pressed into a
surface they are meshed here with Jonathan Shewchuk's Triangle (the ``triangle``
package): a conforming constrained Delaunay triangulation with no angle under 30
degrees, whose boundary is made of the polygon's own ring vertices (plus, when
``max_edge`` is given, evenly spaced points splitting long boundary segments).

The output is deterministic: the same geometry and ``max_edge`` give the same arrays,
byte for byte.

Everything handed to Triangle is checked first (finite, valid, no feature finer than
:data:`MIN_FEATURE` of the extent): near-coincident vertices or a vertex almost on another
ring's edge make its quality refinement run out of double precision and crash the whole
interpreter (issue 9, item 2), so such geometry is snap-rounded to a fine grid first.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import triangle as _triangle
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from ._checks import number
from .errors import ElementError

__all__ = ["boundary_edges", "triangulate"]

#: Minimum angle, in degrees, asked of Triangle.
MIN_ANGLE = 30.0
#: Refinement passes used to bring every edge under ``max_edge``.
_REFINE_PASSES = 8
#: Smallest feature (ring edge, gap between a vertex and another edge) Triangle is given,
#: as a fraction of the geometry's larger extent; finer ones are snapped away first.
MIN_FEATURE = 2.0**-20


def triangulate(
    geom: BaseGeometry, max_edge: float | None = None, min_angle: float = MIN_ANGLE
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate a polygon or multipolygon (with holes).

    Parameters
    ----------
    geom : shapely.Polygon or shapely.MultiPolygon
        The region to mesh, in mesh units.
    max_edge : float or None
        Longest allowed triangle edge. ``None`` adds only the interior points the
        30 degree quality bound needs; otherwise boundary segments are split evenly
        to at most ``max_edge`` and triangles are refined until no edge is longer.
    min_angle : float
        Smallest triangle angle asked of Triangle, in degrees (at most about 33). Lower
        values add fewer interior points near short boundary edges.

    Returns
    -------
    uv : (n, 2) float64
        Vertex positions. Boundary vertices are the ring vertices of ``geom`` (exact
        coordinates), plus the points splitting long segments when ``max_edge`` is set;
        a geometry with features finer than :data:`MIN_FEATURE` of its extent is first
        snap-rounded to a grid of that size (and its vertices are the snapped ones).
    faces : (m, 3) int64
        Triangles as indices into ``uv``, counter-clockwise (positive signed area).

    Raises
    ------
    ElementError
        If ``geom`` is empty, not polygonal, invalid (e.g. self-intersecting), has no
        area, or ``max_edge`` is not a positive finite number.
    """
    polygons = _polygons(geom)
    if max_edge is not None:
        max_edge = number(max_edge, "max_edge", ElementError)
    region = MultiPolygon(polygons) if len(polygons) > 1 else polygons[0]
    if not region.is_valid:
        raise ElementError(
            f"the element geometry is not a valid polygon ({shapely.is_valid_reason(region)})"
        )
    region, polygons = _separated(region, polygons)

    vertices, segments = _pslg(polygons, max_edge)
    holes = _hole_points(region)
    uv, faces = _mesh(region, vertices, segments, holes, max_edge, min_angle)
    if len(holes) and not _covers(region, uv, faces):
        # a hole point that Triangle sees on a segment (a hair-thin gap between merged
        # parts) eats into the region: mesh the hull and drop the outside instead
        uv, faces = _mesh(region, vertices, segments, holes[:0], max_edge, min_angle)
    if len(faces) == 0 or not _covers(region, uv, faces):
        raise ElementError("the element could not be triangulated: it has no area")
    return uv, faces


def _mesh(
    region: BaseGeometry,
    vertices: np.ndarray,
    segments: np.ndarray,
    holes: np.ndarray,
    max_edge: float | None,
    min_angle: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Triangle's quality mesh of the PSLG, cleaned to ``region``."""
    data: dict[str, np.ndarray] = {"vertices": vertices, "segments": segments}
    if len(holes):
        data["holes"] = holes
    opts = f"pq{min_angle:g}Q"
    if max_edge is not None:
        area = max_edge * max_edge * math.sqrt(3.0) / 4.0
        opts += "a" + np.format_float_positional(area, trim="-")
    result = _triangle.triangulate(data, opts)
    if max_edge is not None and "triangles" in result:
        result = _refine(result, max_edge, min_angle)
    uv = np.asarray(result.get("vertices", np.zeros((0, 2))), dtype=np.float64)
    faces = np.asarray(result.get("triangles", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    return _clean(region, uv, faces)


def _covers(region: BaseGeometry, uv: np.ndarray, faces: np.ndarray) -> bool:
    """Whether the triangles cover ``region`` (their area equals its area)."""
    return bool(abs(_signed_areas(uv, faces).sum() - region.area) <= 1e-9 * region.area)


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """Edges used by exactly one triangle.

    Parameters
    ----------
    faces : (m, 3) int
        Triangles as vertex indices.

    Returns
    -------
    edges : (k, 2) int64
        Each boundary edge once, oriented as in its triangle (so for counter-clockwise
        triangles the region lies to the left of every edge), in face order.
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    edges = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inverse.reshape(-1)] == 1]


def _polygons(geom: BaseGeometry) -> list[Polygon]:
    """The non-empty polygons of ``geom``, counter-clockwise exteriors."""
    if geom is None or not isinstance(geom, BaseGeometry):
        raise ElementError(f"expected a shapely Polygon or MultiPolygon, got {type(geom).__name__}")
    if geom.is_empty:
        raise ElementError("the element geometry is empty: there is nothing to triangulate")
    if isinstance(geom, Polygon):
        parts = [geom]
    elif isinstance(geom, MultiPolygon):
        parts = list(geom.geoms)
    else:
        raise ElementError(f"expected a shapely Polygon or MultiPolygon, got a {geom.geom_type}")
    parts = [orient(p, 1.0) for p in parts if not p.is_empty]
    parts = [p for p in parts if p.area > 0]
    if not parts:
        raise ElementError("the element geometry has no area: there is nothing to triangulate")
    coords = shapely.get_coordinates(MultiPolygon(parts))
    if not np.all(np.isfinite(coords)):
        raise ElementError("the element geometry has non-finite coordinates")
    return parts


def _separated(region: BaseGeometry, polygons: list[Polygon]) -> tuple[BaseGeometry, list[Polygon]]:
    """``region`` with no feature finer than :data:`MIN_FEATURE` of its extent.

    GEOS snap rounding (``set_precision``) puts every vertex on the grid and reroutes any
    edge passing within half a cell of another vertex through it, so the result keeps
    vertices a cell apart and edges half a cell away from other vertices.
    """
    x0, y0, x1, y1 = region.bounds
    grid = max(x1 - x0, y1 - y0) * MIN_FEATURE
    if shapely.minimum_clearance(region) >= grid:
        return region, polygons
    snapped = shapely.set_precision(region, grid)
    parts = [p for p in getattr(snapped, "geoms", [snapped]) if isinstance(p, Polygon)]
    parts = [orient(p, 1.0) for p in parts if p.area > 0]
    if not parts:
        raise ElementError("the element geometry has no area: there is nothing to triangulate")
    out = MultiPolygon(parts) if len(parts) > 1 else parts[0]
    if not out.is_valid or shapely.minimum_clearance(out) < 0.25 * grid:
        raise ElementError(
            f"the element geometry has details finer than {grid:.2g} mm that cannot be "
            "meshed safely; simplify the shape"
        )
    return out, parts


def _pslg(polygons: list[Polygon], max_edge: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and segments of every ring, exact duplicates merged.

    Returns
    -------
    vertices : (n, 2) float64
    segments : (s, 2) int32
    """
    points: list[np.ndarray] = []
    links: list[np.ndarray] = []
    offset = 0
    for polygon in polygons:
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords, dtype=np.float64)[:-1]
            if max_edge is not None:
                xy = _split_ring(xy, max_edge)
            k = len(xy)
            if k < 3:
                continue
            idx = np.arange(k) + offset
            points.append(xy)
            links.append(np.stack([idx, np.roll(idx, -1)], axis=1))
            offset += k
    xy = np.concatenate(points)
    seg = np.concatenate(links)
    # merge exactly coincident vertices (parts touching at a point), first occurrence wins
    _, first, inverse = np.unique(xy, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    vertices = xy[first[order]]
    seg = rank[inverse.reshape(-1)][seg]
    seg = seg[seg[:, 0] != seg[:, 1]]
    _, keep = np.unique(np.sort(seg, axis=1), axis=0, return_index=True)
    seg = seg[np.sort(keep)]
    return vertices, seg.astype(np.int32)


def _split_ring(xy: np.ndarray, max_edge: float) -> np.ndarray:
    """Split every edge of an open ring ``xy (k, 2)`` into equal pieces <= ``max_edge``."""
    nxt = np.roll(xy, -1, axis=0)
    length = np.linalg.norm(nxt - xy, axis=1)
    pieces = np.maximum(1, np.ceil(length / max_edge * (1.0 - 1e-12)).astype(np.int64))
    if np.all(pieces == 1):
        return xy
    out = []
    for a, b, m in zip(xy, nxt, pieces, strict=True):
        out.append(a[None, :])
        if m > 1:
            t = (np.arange(1, m) / m)[:, None]
            out.append(a + (b - a) * t)
    return np.concatenate(out)


def _hole_points(region: BaseGeometry) -> np.ndarray:
    """One point strictly inside each part of ``convex hull - region``.

    This marks every hole, every gap enclosed by several parts, and (harmlessly)
    every concavity, so Triangle removes exactly the triangles outside ``region``.

    Returns
    -------
    points : (h, 2) float64
    """
    outside = region.convex_hull.difference(region)
    if outside.is_empty:
        return np.zeros((0, 2))
    parts = getattr(outside, "geoms", [outside])
    floor = region.area * 1e-12
    points = [
        part.representative_point().coords[0]
        for part in parts
        if isinstance(part, Polygon) and part.area > floor
    ]
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


def _edge_lengths(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Longest edge of every triangle, ``(m,) float``."""
    tri = uv[faces]
    return np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).max(axis=1)


def _signed_areas(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Signed area of every triangle, ``(m,) float``."""
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def _refine(result: dict, max_edge: float, min_angle: float) -> dict:
    """Refine triangles with an edge longer than ``max_edge`` until none is left."""
    for _ in range(_REFINE_PASSES):
        uv = np.asarray(result["vertices"], dtype=np.float64)
        faces = np.asarray(result["triangles"], dtype=np.int64)
        longest = _edge_lengths(uv, faces)
        bad = longest > max_edge
        if not bad.any():
            break
        area = np.abs(_signed_areas(uv, faces))
        limit = np.where(bad, area * (max_edge / longest) ** 2 * 0.9, -1.0)
        data = {
            "vertices": uv,
            "segments": result["segments"],
            "triangles": faces.astype(np.int32),
            "triangle_max_area": limit,
        }
        result = _triangle.triangulate(data, f"rpq{min_angle:g}Qa")
    return result


def _clean(
    region: BaseGeometry, uv: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Drop triangles outside ``region`` and unused vertices; orient triangles CCW."""
    if len(faces):
        centroid = uv[faces].mean(axis=1)
        faces = faces[shapely.contains_xy(region, centroid[:, 0], centroid[:, 1])]
    if len(faces):
        area = _signed_areas(uv, faces)
        flip = area < 0
        faces[flip] = faces[flip][:, ::-1]
        faces = faces[area != 0]
    used = np.zeros(len(uv), dtype=bool)
    used[faces.reshape(-1)] = True
    remap = np.cumsum(used) - 1
    return np.ascontiguousarray(uv[used]), np.ascontiguousarray(remap[faces].astype(np.int64))
