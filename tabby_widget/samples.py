"""Procedural demo meshes, ready to texture and print.

Every sample is a watertight, consistently wound :class:`trimesh.Trimesh` with positive
volume, in mm, centred on the origin: its bounding box is symmetric about ``z = 0``
and, but for the polygonisation of round shapes, about ``x = 0`` and ``y = 0``; solids
of revolution have the z axis as their axis. To put one on the print bed translate it
by ``-mesh.bounds[0, 2]`` along z. Triangles are
close to equilateral or right isosceles, about ``resolution`` mm across, with no long
slivers, so that geodesic tracing and curvature estimates behave. The same parameters
always give the same mesh, byte for byte, and every mesh records how to rebuild it in
``mesh.metadata["tabby_sample"] = {"sample": name, "params": {...}}``.

Solids of revolution (axis z) are built from a profile in the ``(r, z)`` half plane:
each profile point becomes a ring of about ``2 pi r / resolution`` vertices (or a
single pole vertex on the axis) and consecutive rings are zipped together.

========================= ============================================================
``plate``                 a flat box, top face at ``z = thickness / 2``
``cylinder_grip``         a tube with annular end caps (genus 1)
``sphere``                a solid icosphere
``cone``                  a solid cone (or frustum) standing on its base
``lampshade``             a thin open conical shell with annular rims (genus 1)
``phone_case``            a rounded slab like the back of a phone case
========================= ============================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import trimesh

from ._checks import number
from .errors import MeshError
from .provenance import register_sample

__all__ = [
    "cone",
    "cylinder_grip",
    "get",
    "lampshade",
    "names",
    "phone_case",
    "plate",
    "sphere",
]


def plate(
    width: float = 60.0, depth: float = 40.0, thickness: float = 3.0, resolution: float = 1.0
) -> trimesh.Trimesh:
    """A flat rectangular plate.

    The box spans ``x in [-width/2, width/2]``, ``y in [-depth/2, depth/2]`` and
    ``z in [-thickness/2, thickness/2]``: the top face (the one to texture) is at
    ``z = thickness / 2``. Every face, sides included, is a grid of squares of about
    ``resolution`` mm split into two triangles with alternating diagonals.

    Parameters
    ----------
    width, depth, thickness : float
        Extents along x, y and z, mm.
    resolution : float
        Target grid spacing, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About ``4 * width * depth / resolution**2`` faces (10,800 by default).
    """
    width = number(width, "width", MeshError)
    depth = number(depth, "depth", MeshError)
    thickness = number(thickness, "thickness", MeshError)
    h = number(resolution, "resolution", MeshError)
    axes = [_even(-s / 2.0, s / 2.0, h) for s in (width, depth, thickness)]
    vertices, faces = _box_surface(axes)
    params = {"width": width, "depth": depth, "thickness": thickness, "resolution": h}
    return _mesh(vertices, faces, "plate", params)


def cylinder_grip(
    radius: float = 15.0, height: float = 60.0, wall: float = 3.0, resolution: float = 1.0
) -> trimesh.Trimesh:
    """A tube (a grip or handle sleeve) along z with flat annular end caps.

    The solid is ``radius - wall <= r <= radius``, ``-height/2 <= z <= height/2``;
    its volume is ``pi * (radius**2 - (radius - wall)**2) * height`` (less the tiny
    polygonisation loss). Genus 1 (Euler number 0).

    Parameters
    ----------
    radius : float
        Outer radius, mm.
    height : float
        Length along z, mm.
    wall : float
        Wall thickness, mm, less than ``radius``.
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 25,000 faces by default.
    """
    radius = number(radius, "radius", MeshError)
    height = number(height, "height", MeshError)
    wall = number(wall, "wall", MeshError)
    h = number(resolution, "resolution", MeshError)
    if not wall < radius:
        raise MeshError(f"the wall ({wall:g} mm) must be thinner than the radius ({radius:g} mm)")
    inner, z = radius - wall, height / 2.0
    profile = np.array([[inner, -z], [radius, -z], [radius, z], [inner, z]])
    params = {"radius": radius, "height": height, "wall": wall, "resolution": h}
    return _mesh(*_revolve(profile, closed=True, spacing=h), "cylinder_grip", params)


def sphere(radius: float = 20.0, resolution: float = 1.0) -> trimesh.Trimesh:
    """A solid ball: an icosphere centred on the origin.

    Parameters
    ----------
    radius : float
        Radius, mm (every vertex is at this distance from the origin).
    resolution : float
        Longest wanted edge, mm; the subdivision level is the smallest whose edges are
        all at most this long (at most level 7).

    Returns
    -------
    mesh : trimesh.Trimesh
        ``20 * 4**level`` faces: 20,480 by default.
    """
    radius = number(radius, "radius", MeshError)
    h = number(resolution, "resolution", MeshError)
    level = 0
    # the longest icosphere edge is about 1.14 R / 2**level (1.05 R at level 0)
    while level < 7 and 1.15 * radius / 2**level > h:
        level += 1
    ico = trimesh.creation.icosphere(subdivisions=level, radius=radius)
    vertices = np.asarray(ico.vertices, dtype=np.float64)
    vertices *= radius / np.linalg.norm(vertices, axis=1, keepdims=True)
    params = {"radius": radius, "resolution": h}
    return _mesh(vertices, np.asarray(ico.faces, dtype=np.int64), "sphere", params)


def cone(
    radius: float = 20.0, height: float = 40.0, top_radius: float = 0.0, resolution: float = 1.0
) -> trimesh.Trimesh:
    """A solid cone standing on its base (axis z), or a frustum if ``top_radius > 0``.

    The base disc (radius ``radius``) is at ``z = -height/2`` and the apex (or the top
    disc) at ``z = height/2``. Volume ``pi * height * (R**2 + R*r + r**2) / 3``.

    Parameters
    ----------
    radius : float
        Base radius, mm.
    height : float
        Height, mm.
    top_radius : float
        Radius of the flat top, mm; 0 (the default) gives a pointed cone.
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 9,500 faces by default.
    """
    radius = number(radius, "radius", MeshError)
    height = number(height, "height", MeshError)
    h = number(resolution, "resolution", MeshError)
    top = float(top_radius)
    if not (math.isfinite(top) and top >= 0):
        raise MeshError(f"top_radius must be a finite number >= 0, got {top_radius!r}")
    z = height / 2.0
    points = [[0.0, -z], [radius, -z]]
    points += [[top, z], [0.0, z]] if top > 0 else [[0.0, z]]
    params = {"radius": radius, "height": height, "top_radius": top, "resolution": h}
    return _mesh(*_revolve(np.array(points), closed=False, spacing=h), "cone", params)


def lampshade(
    bottom_radius: float = 40.0,
    top_radius: float = 25.0,
    height: float = 50.0,
    wall: float = 1.6,
    resolution: float = 1.5,
) -> trimesh.Trimesh:
    """A thin conical shell, open at both ends, with flat annular rims.

    The outer surface runs from radius ``bottom_radius`` at ``z = -height/2`` to
    ``top_radius`` at ``z = height/2``. The inner surface is parallel to it at the
    normal distance ``wall`` (the thickness a slicer sees), so the rims are
    ``wall / cos(slope)`` wide. Genus 1 (Euler number 0).

    Parameters
    ----------
    bottom_radius, top_radius : float
        Outer radii at the bottom and the top, mm.
    height : float
        Height along z, mm.
    wall : float
        Wall thickness, mm, normal to the wall.
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 21,000 faces by default.
    """
    r0 = number(bottom_radius, "bottom_radius", MeshError)
    r1 = number(top_radius, "top_radius", MeshError)
    height = number(height, "height", MeshError)
    wall = number(wall, "wall", MeshError)
    h = number(resolution, "resolution", MeshError)
    rim = wall * math.hypot(r0 - r1, height) / height
    if not rim < min(r0, r1):
        raise MeshError(
            f"the wall ({wall:g} mm) is too thick for a shade of radii {r0:g} and {r1:g} mm"
        )
    z = height / 2.0
    profile = np.array([[r0 - rim, -z], [r0, -z], [r1, z], [r1 - rim, z]])
    params = {
        "bottom_radius": r0,
        "top_radius": r1,
        "height": height,
        "wall": wall,
        "resolution": h,
    }
    return _mesh(*_revolve(profile, closed=True, spacing=h), "lampshade", params)


def phone_case(
    width: float = 70.0,
    height: float = 140.0,
    depth: float = 9.0,
    corner: float = 8.0,
    resolution: float = 1.5,
) -> trimesh.Trimesh:
    """A rounded slab like the back of a phone case.

    The solid is every point within ``depth / 2`` of a flat rounded rectangle (in the
    plane ``z = 0``), so the long and short edges are full half-round sides and, seen
    from above, the outline is a ``width`` x ``height`` rectangle with corners of
    radius ``corner`` (at least ``depth / 2``). It is built by mapping a finely gridded
    box surface radially onto that offset surface (``p -> q + f (p - q) / |p - q|``,
    ``q`` the nearest point of the flat rounded rectangle); grid lines near the edges
    are spaced so that the rounded parts keep near-square cells (worst aspect ratio
    about 2.5 at the default corner, growing to about 6 for corners of 20 mm). The
    faces at ``z = +-depth/2`` are flat. Volume ``2 A f + pi P f**2 / 2 + 4 pi f**3 / 3``
    with ``f = depth / 2`` and ``A``, ``P`` the area and perimeter of the inner rounded
    rectangle.

    Parameters
    ----------
    width, height : float
        Extents along x and y, mm.
    depth : float
        Thickness along z, mm.
    corner : float
        Plan-view corner radius, mm; raised to ``depth / 2`` if smaller, and at most
        half the smaller of ``width`` and ``height``.
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 21,000 faces by default.
    """
    width = number(width, "width", MeshError)
    height = number(height, "height", MeshError)
    depth = number(depth, "depth", MeshError)
    corner_asked = number(corner, "corner", MeshError)
    h = number(resolution, "resolution", MeshError)
    f = depth / 2.0
    corner = max(corner_asked, f)
    if not corner <= min(width, height) / 2.0:
        raise MeshError(
            f"the corner radius ({corner:g} mm) must be at most half the smaller side "
            f"({min(width, height) / 2.0:g} mm) and at least depth/2"
        )
    axes = [
        _banded(width / 2.0, corner, f, h),
        _banded(height / 2.0, corner, f, h),
        _banded(f, f, f, h),
    ]
    vertices, faces = _box_surface(axes)
    core = np.array([width / 2.0 - corner, height / 2.0 - corner])
    vertices = _offset_map(vertices, core, corner - f, f)
    params = {
        "width": width,
        "height": height,
        "depth": depth,
        "corner": corner_asked,
        "resolution": h,
    }
    return _mesh(vertices, faces, "phone_case", params)


#: The samples by name, in display order.
SAMPLES: dict[str, Callable[..., trimesh.Trimesh]] = {
    "plate": plate,
    "cylinder_grip": cylinder_grip,
    "sphere": sphere,
    "cone": cone,
    "lampshade": lampshade,
    "phone_case": phone_case,
}


def names() -> list[str]:
    """Names accepted by :func:`get`, in display order.

    Returns
    -------
    names : list of str
    """
    return list(SAMPLES)


def get(name: str, **params: float) -> trimesh.Trimesh:
    """Build the sample called ``name`` with keyword parameters ``params``.

    Parameters
    ----------
    name : str
        One of :func:`names`.
    **params
        Keyword parameters of that sample's function.

    Returns
    -------
    mesh : trimesh.Trimesh

    Raises
    ------
    MeshError
        If the name is unknown, a parameter does not exist or is out of range.
    """
    if name not in SAMPLES:
        raise MeshError(f"unknown sample {name!r}; choose one of {', '.join(SAMPLES)}")
    try:
        return SAMPLES[name](**params)
    except TypeError as exc:
        raise MeshError(f"bad parameters for sample {name!r}: {exc}") from None


# ---------------------------------------------------------------------- helpers


def _mesh(
    vertices: np.ndarray, faces: np.ndarray, name: str, params: dict[str, float]
) -> trimesh.Trimesh:
    """Wrap arrays (already centred by construction) as a Trimesh.

    ``mesh.metadata["tabby_sample"]`` records ``{"sample": name, "params": params}``
    so that ``get(name, **params)`` rebuilds the same mesh (saved designs use it).
    """
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    mesh = trimesh.Trimesh(
        vertices=vertices, faces=np.ascontiguousarray(faces, dtype=np.int64), process=False
    )
    mesh.metadata["name"] = name
    mesh.metadata["tabby_sample"] = {
        "sample": name,
        "params": {k: float(v) for k, v in params.items()},
    }
    register_sample(mesh, name, params)  # what Surface trusts (metadata can be forged)
    return mesh


def _even(lo: float, hi: float, h: float) -> np.ndarray:
    """``lo..hi`` in equal steps of at most ``h``, ``(k,) float``."""
    n = max(1, math.ceil((hi - lo) / h - 1e-9))
    return np.linspace(lo, hi, n + 1)


def _banded(half: float, corner: float, fillet: float, h: float) -> np.ndarray:
    """Samples of ``[-half, half]`` along one axis of a rounded box, ``(k,) float``.

    From the centre out: even steps up to ``half - corner``; then steps that the radial
    map turns into even arcs around a plan corner of radius ``corner``
    (``corner * tan(psi)``, ``psi`` even) up to ``half - fillet``; then even arcs
    around the edge fillet (``fillet * tan(phi)``, ``phi`` even in ``[0, pi/4]``).
    """
    corner = max(corner, fillet)
    knots = [np.zeros(1)]
    flat = half - corner
    if flat > 0:
        knots.append(_even(0.0, flat, h)[1:])
    span = corner - fillet
    if span > 0:
        psi_max = math.atan(span / corner)
        m = max(1, math.ceil(corner * psi_max / h - 1e-9))
        psi = np.linspace(0.0, psi_max, m + 1)[1:]
        step = flat + corner * np.tan(psi)
        step[-1] = half - fillet
        knots.append(step)
    m = max(1, math.ceil(fillet * math.pi / 4.0 / h - 1e-9))
    phi = np.linspace(0.0, math.pi / 4.0, m + 1)[1:]
    end = (half - fillet) + fillet * np.tan(phi)
    end[-1] = half
    knots.append(end)
    positive = np.concatenate(knots)[1:]
    return np.concatenate([-positive[::-1], [0.0], positive])


def _grid_faces(nu: int, nv: int) -> np.ndarray:
    """Triangles of an ``nu`` x ``nv`` cell grid, CCW in (u, v), alternating diagonals.

    Vertex ``(i, j)`` of the ``(nu + 1) x (nv + 1)`` grid has index ``i * (nv + 1) + j``.

    Returns
    -------
    faces : (2 * nu * nv, 3) int64
    """
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.reshape(-1), j.reshape(-1)
    p00 = i * (nv + 1) + j
    p10 = p00 + (nv + 1)
    p01 = p00 + 1
    p11 = p10 + 1
    even = (i + j) % 2 == 0
    t1 = np.where(even[:, None], np.stack([p00, p10, p11], 1), np.stack([p00, p10, p01], 1))
    t2 = np.where(even[:, None], np.stack([p00, p11, p01], 1), np.stack([p10, p11, p01], 1))
    return np.stack([t1, t2], axis=1).reshape(-1, 3).astype(np.int64)


def _box_surface(axes: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Outward-wound grid surface of the box spanned by three sample arrays.

    Parameters
    ----------
    axes : list of three (k_i,) float
        Increasing grid coordinates along x, y and z (first and last are the faces).

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    """
    blocks_v: list[np.ndarray] = []
    blocks_f: list[np.ndarray] = []
    offset = 0
    for a in range(3):
        u, v = (a + 1) % 3, (a + 2) % 3  # e_u x e_v = +e_a
        cu, cv = axes[u], axes[v]
        gu, gv = np.meshgrid(cu, cv, indexing="ij")
        base = _grid_faces(len(cu) - 1, len(cv) - 1)
        for side, value in ((1, axes[a][-1]), (-1, axes[a][0])):
            pts = np.empty((gu.size, 3))
            pts[:, a] = value
            pts[:, u] = gu.reshape(-1)
            pts[:, v] = gv.reshape(-1)
            tri = base if side > 0 else base[:, ::-1]
            blocks_v.append(pts)
            blocks_f.append(tri + offset)
            offset += len(pts)
    vertices = np.concatenate(blocks_v)
    faces = np.concatenate(blocks_f)
    # weld the face grids along the box edges (shared coordinates are bit-identical)
    unique, first, inverse = np.unique(vertices, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return unique[order], rank[inverse.reshape(-1)][faces]


def _offset_map(points: np.ndarray, core: np.ndarray, plan_radius: float, f: float) -> np.ndarray:
    """Map box-surface ``points (n, 3)`` onto the surface at distance ``f`` of a plate.

    The plate is the flat rounded rectangle in ``z = 0`` whose corner circles of radius
    ``plan_radius`` are centred at ``(+-core[0], +-core[1])``. Each point ``p`` moves
    along the ray from its nearest plate point ``q`` to ``q + f (p - q) / |p - q|``.

    Returns
    -------
    mapped : (n, 3) float64
    """
    xy = points[:, :2]
    clamped = np.clip(xy, -core, core)
    d = xy - clamped
    dist = np.linalg.norm(d, axis=1, keepdims=True)
    outside = dist[:, 0] > plan_radius
    q_xy = xy.copy()
    safe = np.where(dist > 0, dist, 1.0)
    q_xy[outside] = clamped[outside] + plan_radius * d[outside] / safe[outside]
    q = np.column_stack([q_xy, np.zeros(len(points))])
    ray = points - q
    return q + f * ray / np.linalg.norm(ray, axis=1, keepdims=True)


def _resample_profile(profile: np.ndarray, closed: bool, step: float) -> np.ndarray:
    """Split every profile edge into equal pieces of at most ``step``, ``(k, 2) float``."""
    ends = np.roll(profile, -1, axis=0) if closed else profile[1:]
    starts = profile if closed else profile[:-1]
    out = []
    for a, b in zip(starts, ends, strict=True):
        m = max(1, math.ceil(float(np.linalg.norm(b - a)) / step - 1e-9))
        t = (np.arange(m) / m)[:, None]
        out.append(a + (b - a) * t)
    if not closed:
        out.append(profile[-1:])
    return np.concatenate(out)


def _revolve(profile: np.ndarray, closed: bool, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Surface of revolution about z of an ``(r, z)`` profile.

    Parameters
    ----------
    profile : (k, 2) float
        Profile corners ``(r, z)``, traversed with the solid on the left (counter-
        clockwise in the ``(r, z)`` plane). Open profiles start and end on the axis
        (``r = 0``); no other point may be on the axis.
    closed : bool
        Whether the last corner joins the first (a tube-like, genus 1 surface).
    spacing : float
        Target edge length along rings; profile steps are ``spacing * sqrt(3) / 2``
        so that triangles are near equilateral.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        Outward wound.
    """
    pts = _resample_profile(np.asarray(profile, dtype=np.float64), closed, spacing * 0.866)
    rings: list[np.ndarray] = []
    angles: list[np.ndarray] = []
    chunks: list[np.ndarray] = []
    offset = 0
    for k, (r, z) in enumerate(pts):
        if r <= 0.0:
            theta = np.zeros(1)
            xyz = np.array([[0.0, 0.0, z]])
        else:
            n = max(3, round(2.0 * math.pi * r / spacing))
            theta = 2.0 * math.pi * (np.arange(n) + 0.5 * (k % 2)) / n
            xyz = np.column_stack([r * np.cos(theta), r * np.sin(theta), np.full(n, z)])
        rings.append(np.arange(len(xyz)) + offset)
        angles.append(theta)
        chunks.append(xyz)
        offset += len(xyz)
    pairs = [(k, k + 1) for k in range(len(pts) - 1)]
    if closed:
        pairs.append((len(pts) - 1, 0))
    faces = [_zip(rings[a], angles[a], rings[b], angles[b]) for a, b in pairs]
    return np.concatenate(chunks), np.concatenate(faces)


def _zip(ia: np.ndarray, ta: np.ndarray, ib: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Triangles joining ring ``a`` to the next ring ``b`` (or a pole of one vertex).

    Parameters
    ----------
    ia, ib : (na,), (nb,) int
        Vertex indices of each ring, in increasing angle.
    ta, tb : (na,), (nb,) float
        Their angles, each in ``[0, 2 pi)``.

    Returns
    -------
    faces : (na + nb, 3) int64 (``nb`` or ``na`` faces when one ring is a pole)
        Counter-clockwise in the (angle, profile) parameter plane.
    """
    na, nb = len(ia), len(ib)
    if na == 1:
        return np.column_stack([np.full(nb, ia[0]), np.roll(ib, -1), ib]).astype(np.int64)
    if nb == 1:
        return np.column_stack([ia, np.roll(ia, -1), np.full(na, ib[0])]).astype(np.int64)
    ua = np.append(ta, ta[0] + 2.0 * math.pi)
    ub = np.append(tb, tb[0] + 2.0 * math.pi)
    out = np.empty((na + nb, 3), dtype=np.int64)
    i = j = 0
    for t in range(na + nb):
        if j == nb or (i < na and ua[i + 1] <= ub[j + 1]):
            out[t] = (ia[i % na], ia[(i + 1) % na], ib[j % nb])
            i += 1
        else:
            out[t] = (ia[i % na], ib[(j + 1) % nb], ib[j % nb])
            j += 1
    return out
