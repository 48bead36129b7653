"""Element plane <-> surface: exponential-map patches and log coordinates.

An element lives in its own plane with the placement point at the origin. A
:class:`Patch` is that element triangulated in the plane and bent onto the surface by
the exponential map at the placement point: every vertex ``(u, v)`` goes to the end of the
geodesic leaving the point in direction ``u x + v y`` for length ``|(u, v)|``. This is
exact on developable surfaces (plates, cylinders, cones) and curvature-limited elsewhere
(DESIGN.md section 3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
import triangle as tr
from shapely import affinity

from .errors import PlacementError
from .surface import Surface, SurfacePoint
from .triangulate import boundary_edges, triangulate


@dataclass(frozen=True, eq=False)
class Patch:
    """An element footprint bent onto the surface.

    Attributes
    ----------
    uv : (n, 2) float
      Plane coordinates of the vertices.
    triangles : (m, 3) int
      Counter-clockwise in the plane, so outward on the surface.
    points : (n, 3) float
      Vertex positions on the surface.
    normals : (n, 3) float
      Outward unit surface normals at the vertices.
    faces : (n,) int
      Surface face of each vertex.
    boundary : (k, 2) int
      Outline edges, oriented with the patch on their left.
    cap : (c, 3) int
      A coarse triangulation of the same outline using only boundary vertices, for
      faces of a solid that end up hidden inside the body (a bump's floor).
    """

    uv: np.ndarray
    triangles: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    boundary: np.ndarray
    cap: np.ndarray

    @property
    def area(self) -> float:
        """Area of the bent patch."""
        t = self.points[self.triangles]
        return float(
            0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
        )

    @property
    def plane_area(self) -> float:
        """Area of the patch in its plane."""
        t = self.uv[self.triangles]
        a, b = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        return float(0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())


#: Smallest angle of patch triangles. Bending needs short edges, not fat triangles; 20
#: degrees instead of Triangle's usual 30 saves a third of the vertices (and of the
#: geodesics traced and of the triangles in the boolean) for round elements.
PATCH_MIN_ANGLE = 20.0


def default_max_edge(geom: shapely.Geometry) -> float:
    """Interior edge length for bending: a quarter of the footprint's larger extent."""
    x0, y0, x1, y1 = geom.bounds
    return max(x1 - x0, y1 - y0) / 4.0


PlaneMesh = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
_PLANE_MESHES: dict[tuple[bytes, float | None], PlaneMesh] = {}


def plane_mesh(geom: shapely.Geometry, max_edge: float | None = None) -> PlaneMesh:
    """``uv (n, 2), triangles (m, 3), boundary (k, 2), cap (c, 3)`` of a footprint, memoised.

    Patterns repeat one element many times; triangulating it once matters (2 ms each).
    """
    key = (shapely.to_wkb(geom), max_edge)
    hit = _PLANE_MESHES.get(key)
    if hit is None:
        edge = max_edge if max_edge is not None else default_max_edge(geom)
        uv, tri = triangulate(geom, edge, PATCH_MIN_ANGLE)
        boundary = boundary_edges(tri)
        hit = (uv, tri, boundary, _cap(geom, uv, tri, boundary))
        for a in hit:
            a.flags.writeable = False
        if len(_PLANE_MESHES) > 256:
            _PLANE_MESHES.clear()
        _PLANE_MESHES[key] = hit
    return hit


def _cap(
    geom: shapely.Geometry, uv: np.ndarray, fine: np.ndarray, boundary: np.ndarray
) -> np.ndarray:
    """Constrained triangulation of the outline vertices alone (no interior points).

    Falls back to the fine triangles ``fine`` if Triangle needs extra points.
    """
    verts = np.unique(boundary)
    local = np.searchsorted(verts, boundary)
    out = tr.triangulate({"vertices": uv[verts], "segments": local}, "pQ")
    if len(out["vertices"]) != len(verts):
        return fine
    tri = verts[np.asarray(out["triangles"], dtype=np.int64)]
    c = uv[tri].mean(axis=1)
    tri = tri[shapely.contains_xy(geom, c[:, 0], c[:, 1])]
    t = uv[tri]
    ccw = (t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 1, 1] - t[:, 0, 1]) * (
        t[:, 2, 0] - t[:, 0, 0]
    ) > 0
    tri = np.where(ccw[:, None], tri, tri[:, ::-1])
    # The cap must close the very outline the walls are built on; a sliver dropped by the
    # centroid test (or a flat triangle) would leave the prism open: use the fine mesh then.
    if not _same_edges(boundary_edges(tri), boundary):
        return fine
    return tri


def _same_edges(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two ``(k, 2)`` directed edge lists hold the same edges."""
    if len(a) != len(b):
        return False
    return bool(np.array_equal(np.unique(a, axis=0), np.unique(b, axis=0)))


def map_patch(
    surface: Surface,
    origin: SurfacePoint,
    x_axis: np.ndarray,
    y_axis: np.ndarray,
    geom: shapely.Geometry,
    max_edge: float | None = None,
) -> Patch:
    """Triangulate ``geom`` in the plane and bend it onto the surface at ``origin``.

    Raises
    ------
    PlacementError
      When the bent patch folds over itself or stretches badly: the element does not fit
      on the surface there.
    """
    uv, tri, boundary, cap = plane_mesh(geom, max_edge)
    points, faces, bary = surface.exp_map(origin, x_axis, y_axis, uv)
    normals = surface.normals(faces, bary)
    patch = Patch(uv, tri, points, normals, faces, boundary, cap)
    _check_patch(surface, patch, geom)
    return patch


def map_patches(
    surface: Surface,
    jobs: Sequence[tuple[SurfacePoint, np.ndarray, np.ndarray, shapely.Geometry]],
    max_edge: float | None = None,
) -> list[Patch | PlacementError]:
    """:func:`map_patch` of many elements at once (a pattern), with the same patches.

    Parameters
    ----------
    jobs : sequence of ``(origin, x_axis (3,), y_axis (3,), geom)``

    Returns
    -------
    list of Patch or PlacementError
      One per job, in order: the patch, or the error :func:`map_patch` would raise.
    """
    if not jobs:
        return []
    # a pattern repeats a few footprints: look each one up (and measure it) once
    slot: dict[int, int] = {}
    meshes: list[PlaneMesh] = []
    plane_area: list[float] = []
    size: list[float] = []
    for _, _, _, geom in jobs:
        if id(geom) not in slot:
            slot[id(geom)] = len(meshes)
            mesh = plane_mesh(geom, max_edge)
            meshes.append(mesh)
            plane_area.append(_signed_area(mesh[0], mesh[1]))
            size.append(_size(geom))
    which = np.array([slot[id(geom)] for _, _, _, geom in jobs])
    nv = np.array([len(m[0]) for m in meshes])[which]
    nt = np.array([len(m[1]) for m in meshes])[which]
    starts = np.r_[0, np.cumsum(nv)]
    points, faces, bary = surface.exp_map_many(
        [j[0] for j in jobs],
        np.array([j[1] for j in jobs], dtype=np.float64),
        np.array([j[2] for j in jobs], dtype=np.float64),
        [meshes[w][0] for w in which],
    )
    normals = surface.normals(faces, bary)
    # the fold/stretch test of _check_patch, on every triangle of the batch at once,
    # component by component (contiguous rows, no short-axis reductions)
    tris = np.concatenate([meshes[w][1] for w in which]) + np.repeat(starts[:-1], nt)[:, None]
    first = np.r_[0, np.cumsum(nt)[:-1]]
    p, n = np.ascontiguousarray(points.T), np.ascontiguousarray(normals.T)
    i0, i1, i2 = np.ascontiguousarray(tris.T)
    a = np.take(p, i1, axis=1) - np.take(p, i0, axis=1)
    b = np.take(p, i2, axis=1) - np.take(p, i0, axis=1)
    cross = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    mid = np.take(n, i0, axis=1) + np.take(n, i1, axis=1) + np.take(n, i2, axis=1)
    facing = cross[0] * mid[0] + cross[1] * mid[1] + cross[2] * mid[2]
    flipped = np.add.reduceat((facing <= 0.0).astype(np.float64), first) / nt
    areas = 0.5 * np.add.reduceat(
        np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]), first
    )
    across = float(np.sort(surface.extent)[-1])
    # the refusal of _fold_problem for all at once; asked (for its message) where it may refuse
    ratio = areas / np.maximum(np.array(plane_area)[which], 1e-300)
    maybe = (flipped > 0.02) | ~((ratio > 0.6) & (ratio < 1.6)) | (np.array(size)[which] > across)
    out: list[Patch | PlacementError] = []
    for i, w in enumerate(which):
        if maybe[i]:
            problem = _fold_problem(jobs[i][3], flipped[i], areas[i], plane_area[w], across)
            if problem is not None:
                out.append(PlacementError(problem))
                continue
        uv, tri, boundary, cap = meshes[w]
        s, e = starts[i], starts[i + 1]
        out.append(Patch(uv, tri, points[s:e], normals[s:e], faces[s:e], boundary, cap))
    return out


def _signed_area(uv: np.ndarray, triangles: np.ndarray) -> float:
    """Area of a plane triangulation ``uv (n, 2)``, ``triangles (m, 3)`` (counter-clockwise)."""
    t = uv[triangles]
    a, b = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return float(0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())


def _size(geom: shapely.Geometry) -> float:
    """The larger extent of a footprint's bounding box."""
    x0, y0, x1, y1 = geom.bounds
    return float(max(x1 - x0, y1 - y0))


def _check_patch(surface: Surface, patch: Patch, geom: shapely.Geometry) -> None:
    """Refuse patches that wrap over the surface or fold (the element is too big there)."""
    t = patch.points[patch.triangles]
    tri_n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n_mid = patch.normals[patch.triangles].sum(axis=1)
    flipped = (tri_n * n_mid).sum(axis=1) <= 0.0
    area = 0.5 * float(np.sqrt((tri_n * tri_n).sum(axis=1)).sum())
    across = float(np.sort(surface.extent)[-1])
    problem = _fold_problem(geom, float(flipped.mean()), area, patch.plane_area, across)
    if problem is not None:
        raise PlacementError(problem)


def _fold_problem(
    geom: shapely.Geometry, flipped: float, area: float, plane_area: float, across: float
) -> str | None:
    """Why a bent patch is refused (``flipped`` share of triangles, areas in mm²), or None."""
    size = _size(geom)
    ratio = area / max(plane_area, 1e-300)
    if flipped > 0.02 or not 0.6 < ratio < 1.6 or size > across:
        return (
            f"the element ({size:.3g} mm across) does not fit on the surface here: bent onto "
            f"it, it would fold or wrap over itself (the part is {across:.3g} mm across at "
            f"most). Use a smaller element or scale."
        )
    return None


def log_coords(
    surface: Surface,
    origin: SurfacePoint,
    x_axis: np.ndarray,
    y_axis: np.ndarray,
    target: np.ndarray,
    tol: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Plane coordinates of a surface point in the chart at ``origin`` (inverse exp map).

    Newton's method on the exponential map, started from the tangent-plane projection.

    Parameters
    ----------
    target : (3,) float
      A point on the surface.

    Returns
    -------
    uv : (2,) float
      ``exp_map(uv) == target`` to within ``tol``.
    jacobian : (3, 2) float
      d exp / d uv at ``uv``: the chart's axes at the target, for carrying directions.
    """
    target = np.asarray(target, dtype=np.float64)
    start = surface.point(origin)
    tol = 1e-9 * surface.scale if tol is None else tol
    h = 1e-5 * surface.scale
    d = target - start
    uv = np.array([d @ x_axis, d @ y_axis])
    jac = np.stack([x_axis, y_axis], axis=1)
    for _ in range(12):
        probe = np.stack([uv, uv + np.array([h, 0.0]), uv + np.array([0.0, h])])
        q = surface.exp_map(origin, x_axis, y_axis, probe)[0]
        jac = np.stack([(q[1] - q[0]) / h, (q[2] - q[0]) / h], axis=1)
        r = target - q[0]
        if np.linalg.norm(r) < tol:
            break
        step, *_ = np.linalg.lstsq(jac, r, rcond=None)
        uv = uv + step
    return uv, jac


def in_chart(
    geom: shapely.Geometry,
    uv: np.ndarray,
    jacobian: np.ndarray,
    direction: np.ndarray,
    scale: float,
) -> shapely.Geometry:
    """Place an element's plane geometry into another chart.

    Parameters
    ----------
    geom : shapely geometry
      The element in its own plane (unscaled).
    uv : (2,) float
      Its anchor in the chart.
    jacobian : (3, 2) float
      The chart's axes at the anchor (from :func:`log_coords`).
    direction : (3,) float
      The element's own x axis at its anchor.
    scale : float
    """
    a, *_ = np.linalg.lstsq(jacobian, direction, rcond=None)
    angle = float(np.degrees(np.arctan2(a[1], a[0])))
    g = affinity.scale(geom, scale, scale, origin=(0.0, 0.0))
    g = affinity.rotate(g, angle, origin=(0.0, 0.0))
    return affinity.translate(g, float(uv[0]), float(uv[1]))
