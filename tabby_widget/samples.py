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
``blob``                  a sphere displaced by smooth noise (a pebble, a scan)
``animal``                a bunny-like body, a smooth union of ellipsoids
``torus_knot``            a tube along a (2, 3) torus knot (genus 1)
``chess_head``            a pawn-like head: ball, knob, neck, collar, base (revolution)
========================= ============================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable

import manifold3d as m3d
import numpy as np
import shapely
import trimesh
from scipy.spatial import cKDTree
from shapely import affinity

from ._checks import number
from .errors import MeshError
from .limits import limits
from .provenance import register_sample

__all__ = [
    "animal",
    "blob",
    "chess_head",
    "cone",
    "cylinder_grip",
    "get",
    "lampshade",
    "names",
    "phone_case",
    "plate",
    "sphere",
    "torus_knot",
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
    _fits("plate", lambda r: _box_faces([_cells(s, r) for s in (width, depth, thickness)]), h)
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
    _fits("cylinder_grip", lambda r: _revolved_faces(profile, True, r), h)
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
    level = _ico_level(radius, h)
    _fits("sphere", lambda r: 20.0 * 4.0 ** _ico_level(radius, r), h)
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
    top = number(top_radius, "top_radius", MeshError, allow_zero=True)
    z = height / 2.0
    points = [[0.0, -z], [radius, -z]]
    points += [[top, z], [0.0, z]] if top > 0 else [[0.0, z]]
    _fits("cone", lambda r: _revolved_faces(np.array(points), False, r), h)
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
    _fits("lampshade", lambda r: _revolved_faces(profile, True, r), h)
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
    halves = ((width / 2.0, corner), (height / 2.0, corner), (f, f))
    _fits("phone_case", lambda r: _box_faces([_banded_cells(a, c, f, r) for a, c in halves]), h)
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


def blob(
    radius: float = 22.0,
    amplitude: float = 0.22,
    seed: int = 0,
    resolution: float = 1.0,
) -> trimesh.Trimesh:
    """A lumpy closed body like a pebble or a scan: a sphere displaced by smooth noise.

    Each vertex of an icosphere of ``radius`` moves along its direction ``d`` to the
    distance ``radius * (1 + amplitude * n(d))``, where ``n`` is a sum of six plane waves
    ``sin(w . d + phase)`` with random directions, frequencies 1.2-2.2 (a few bumps over
    the body) and phases drawn from ``numpy.random.default_rng(seed)``, normalised to
    ``|n| <= 1``. Star-shaped, so never self-intersecting; no symmetry axis.

    Parameters
    ----------
    radius : float
        Mean radius, mm.
    amplitude : float
        Largest relative displacement, in ``[0, 0.5]``.
    seed : int
        Noise seed; the same seed gives the same body.
    resolution : float
        Longest wanted edge of the underlying icosphere, mm (at most level 7).

    Returns
    -------
    mesh : trimesh.Trimesh
        ``20 * 4**level`` faces: 20,480 by default.
    """
    radius = number(radius, "radius", MeshError)
    amp = number(amplitude, "amplitude", MeshError, allow_zero=True)
    if amp > 0.5:
        raise MeshError(f"amplitude must be at most 0.5, got {amp:g}")
    s = _seed(seed)
    h = number(resolution, "resolution", MeshError)
    _fits("blob", lambda r: 20.0 * 4.0 ** _ico_level(1.0, r / radius), h)
    base = sphere(radius=1.0, resolution=h / radius)
    d = np.asarray(base.vertices)
    rng = np.random.default_rng(s)
    w = rng.normal(size=(6, 3))
    w *= rng.uniform(1.2, 2.2, size=(6, 1)) / np.linalg.norm(w, axis=1, keepdims=True)
    noise = np.sin(d @ w.T + rng.uniform(0.0, 2.0 * math.pi, size=6)).sum(axis=1)
    noise /= np.abs(noise).max()
    vertices = _centred(d * (radius * (1.0 + amp * noise))[:, None])
    params = {"radius": radius, "amplitude": amp, "seed": s, "resolution": h}
    return _mesh(vertices, np.asarray(base.faces), "blob", params)


def animal(scale: float = 1.0, resolution: float = 0.9) -> trimesh.Trimesh:
    """A bunny-like body: a smooth union of ellipsoids (body, haunches, head, ears, tail,
    paws, feet), about 50 mm long and 46 mm tall at ``scale = 1``.

    The surface is the zero level of the parts' blended distance fields (a polynomial
    smooth maximum, blend width 4.5 mm), meshed by manifold3d's marching tetrahedra
    (:meth:`manifold3d.Manifold.level_set`), so it has no creases where the parts meet.
    The field is evaluated with numpy on the level set's own grid first, so meshing
    costs one table look-up per grid point. Genus 0 with no symmetry axis (only the
    left-right mirror plane ``y = 0``). The haunches (centred near ``(-11, +-7, -5)`` mm
    after centring, facing ``+-y``) are the broad, gently curved parts to texture.

    Parameters
    ----------
    scale : float
        Uniform size factor.
    resolution : float
        Largest edge of the marching grid, mm (triangles are about this size or smaller).

    Returns
    -------
    mesh : trimesh.Trimesh
        About 28,000 faces by default.
    """
    k = number(scale, "scale", MeshError)
    h = number(resolution, "resolution", MeshError)
    lo = np.array([-24.0, -14.5, -16.5]) * k  # the body's box and 1 mm or more
    hi = np.array([27.5, 14.5, 32.0]) * k
    _fits("animal", lambda r: _ANIMAL_FACES_PER_AREA * _ANIMAL_AREA * (k / r) * (k / r), h)

    def grid_points(r: float) -> float:
        with np.errstate(over="ignore", invalid="ignore"):
            return float(np.prod(2.0 * np.floor((hi - lo) / r + 1.0) + 1.0))

    _fits("animal", grid_points, h, limit="max_grid_points", counted="level-set grid points")
    # the level set samples a body-centred cubic grid: the corners of cells of
    # ``step`` and their centres; tabulate the field on the half-step grid once
    n = np.floor((hi - lo) / h + 1.0)
    step = (hi - lo) / (n - 1)
    # half-step indices 0 .. 2 n: cell corners at the odd ones, centres at the even ones
    # (the centres reach half a step beyond the bounds)
    shape = [2 * int(c) + 1 for c in n]
    table = np.full(shape, np.nan)
    for first in (1, 0):
        axes = [lo[a] + 0.5 * step[a] * (np.arange(first, shape[a], 2) - 1) for a in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        part = table[first::2, first::2, first::2]
        part[...] = _animal_field(grid.reshape(-1, 3) / k).reshape(part.shape) * k
    table = table.reshape(-1)
    values = table.tolist()
    x0, y0, z0 = (float(c) for c in lo)
    ix, iy, iz = (float(c) for c in 2.0 / step)
    nx, ny, nz = shape

    def sdf(x: float, y: float, z: float) -> float:
        fi, fj, fk = (x - x0) * ix + 1.0, (y - y0) * iy + 1.0, (z - z0) * iz + 1.0
        i, j, m = int(fi + 0.5), int(fj + 0.5), int(fk + 0.5)
        if (
            abs(fi - i) + abs(fj - j) + abs(fk - m) < 1e-6
            and 0 <= i < nx
            and 0 <= j < ny
            and 0 <= m < nz
        ):
            v = values[(i * ny + j) * nz + m]
            if v == v:  # tabulated (not nan)
                return v
        return float(_animal_field(np.array([[x, y, z]]) / k)[0] * k)

    solid = m3d.Manifold.level_set(sdf, [*lo, *hi], h)
    mesh = solid.to_mesh()
    vertices = _centred(np.asarray(mesh.vert_properties[:, :3], dtype=np.float64))
    params = {"scale": k, "resolution": h}
    return _mesh(vertices, np.asarray(mesh.tri_verts, dtype=np.int64), "animal", params)


#: The animal's parts: centre (mm), semi-axes (mm), tilt about y (degrees).
_ANIMAL_PARTS = (
    ((2.0, 0.0, 0.0), (17.0, 11.0, 12.0), 0.0),  # body
    ((-9.0, 7.0, -3.0), (11.0, 6.0, 10.0), 0.0),  # haunches
    ((-9.0, -7.0, -3.0), (11.0, 6.0, 10.0), 0.0),
    ((18.0, 0.0, 11.0), (8.5, 7.0, 7.5), 0.0),  # head
    ((15.0, 3.5, 23.0), (2.6, 1.8, 8.5), -15.0),  # ears
    ((15.0, -3.5, 23.0), (2.6, 1.8, 8.5), -15.0),
    ((-19.0, 0.0, 3.0), (4.0, 4.0, 4.0), 0.0),  # tail
    ((13.0, 5.0, -11.0), (5.5, 3.2, 3.0), 0.0),  # paws
    ((13.0, -5.0, -11.0), (5.5, 3.2, 3.0), 0.0),
    ((-10.0, 7.5, -12.5), (8.0, 3.8, 2.6), 0.0),  # hind feet
    ((-10.0, -7.5, -12.5), (8.0, 3.8, 2.6), 0.0),
)
#: Blend width of the animal's smooth union, mm.
_ANIMAL_BLEND = 4.5
#: Surface area of the animal at ``scale = 1``, mm^2 (4,322 measured at resolution 0.9).
_ANIMAL_AREA = 4322.0
#: Triangles the level set makes per ``resolution**2`` of area (5.0-5.4 measured for
#: resolutions 2-0.5 mm): the estimate that is checked before meshing.
_ANIMAL_FACES_PER_AREA = 5.4


def _animal_field(p: np.ndarray) -> np.ndarray:
    """(k,) blended inside-positive distance of points ``p (k, 3)`` to the animal's parts.

    Each ellipsoid contributes the usual first-order distance estimate
    ``k0 (1 - k0) / k1`` (``k0 = |q / a|``, ``k1 = |q / a**2|``), held at its value for
    ``k0 = 1/2`` deeper inside (it would fall back to 0 at the centre); parts are
    combined in order by the polynomial smooth maximum of width :data:`_ANIMAL_BLEND`.
    """
    b = _ANIMAL_BLEND
    best = np.full(len(p), -np.inf)
    for centre, semi, tilt in _ANIMAL_PARTS:
        t = math.radians(tilt)
        d = p - np.asarray(centre)
        x = math.cos(t) * d[:, 0] - math.sin(t) * d[:, 2]
        z = math.sin(t) * d[:, 0] + math.cos(t) * d[:, 2]
        q = np.column_stack([x, d[:, 1], z]) / np.asarray(semi)
        k0 = np.sqrt((q * q).sum(axis=1))
        k1 = np.sqrt(((q / np.asarray(semi)) ** 2).sum(axis=1))
        # k0 / k1 is constant along rays from the centre: past half way in, hold the
        # estimate there (k0 (1 - k0) / k1 falls back to 0 at the centre itself)
        ray = np.divide(k0, k1, out=np.full(len(k0), float(min(semi))), where=k1 > 0)
        f = np.where(k0 >= 0.5, (1.0 - k0) * ray, 0.5 * ray)
        g = np.maximum(b - np.abs(best - f), 0.0) / b
        best = np.maximum(best, f) + 0.25 * b * g * g
    return best


def torus_knot(
    radius: float = 15.0,
    winding_radius: float = 7.0,
    tube: float = 4.0,
    resolution: float = 0.65,
) -> trimesh.Trimesh:
    """A tube of radius ``tube`` along the (2, 3) torus knot (a trefoil).

    The centre line is ``((R + r cos 3t) cos 2t, (R + r cos 3t) sin 2t, r sin 3t)`` for
    ``R = radius``, ``r = winding_radius``. Rings of vertices follow a rotation-minimising
    frame, its closing twist spread evenly along the knot, so cells stay square. Genus 1
    (Euler number 0); everywhere curved, no symmetry axis a loop could follow.

    Parameters
    ----------
    radius, winding_radius : float
        The torus the knot lies on, mm.
    tube : float
        Tube radius, mm; small enough that the tube does not touch itself.
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 36,000 faces by default.
    """
    R = number(radius, "radius", MeshError)
    r = number(winding_radius, "winding_radius", MeshError)
    a = number(tube, "tube", MeshError)
    h = number(resolution, "resolution", MeshError)
    if not r < R:
        raise MeshError(f"winding_radius ({r:g} mm) must be smaller than radius ({R:g} mm)")

    def curve(t: np.ndarray) -> np.ndarray:
        return np.column_stack(
            [
                (R + r * np.cos(3 * t)) * np.cos(2 * t),
                (R + r * np.cos(3 * t)) * np.sin(2 * t),
                r * np.sin(3 * t),
            ]
        )

    fine = curve(np.linspace(0.0, 2.0 * math.pi, 4097)[:-1])
    arc = np.linalg.norm(np.roll(fine, -1, axis=0) - fine, axis=1)

    def sizes(r: float) -> tuple[float, float]:
        """Stations along the knot and around the tube at resolution ``r``."""
        with np.errstate(over="ignore"):
            along = max(12.0, float(np.round(float(arc.sum()) / r)))
            return along, max(6.0, float(np.round(2.0 * math.pi * a / r)))

    _fits("torus_knot", lambda r: 2.0 * sizes(r)[0] * sizes(r)[1], h)
    n_u, n_v = (int(x) for x in sizes(h))
    # equal arc-length stations along the knot
    cum = np.r_[0.0, np.cumsum(arc)]
    t_fine = np.linspace(0.0, 2.0 * math.pi, 4097)
    t = np.interp(np.linspace(0.0, cum[-1], n_u + 1)[:-1], cum, t_fine)
    c = curve(t)
    tangent = np.roll(c, -1, axis=0) - np.roll(c, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # the tube must stay clear of itself: no two far-apart stations closer than 2 a
    # pairs of stations within 2.2 a of each other (a k-d tree: memory grows with the
    # pairs found, about n_u * n_v / 3 at most, not with n_u**2)
    pairs = cKDTree(c).query_pairs(2.2 * a, output_type="ndarray")
    apart = np.abs(pairs[:, 0] - pairs[:, 1])
    apart = np.minimum(apart, n_u - apart) * float(cum[-1]) / n_u > math.pi * a
    if apart.any():
        raise MeshError(f"a tube of {a:g} mm would touch itself on this knot; make it thinner")
    frame = _rotation_minimising(c, tangent)
    # close the frame: spread the holonomy angle along the knot
    b0 = np.cross(tangent[0], frame[0])
    end = frame[-1] - (frame[-1] @ tangent[0]) * tangent[0]
    twist = math.atan2(float(end @ b0), float(end @ frame[0]))
    phase = -twist * np.arange(n_u) / n_u
    normal = frame
    binormal = np.cross(tangent, normal)
    theta = 2.0 * math.pi * np.arange(n_v) / n_v
    ang = theta[None, :] + phase[:, None]  # (n_u, n_v)
    ring = np.cos(ang)[..., None] * normal[:, None] + np.sin(ang)[..., None] * binormal[:, None]
    vertices = _centred((c[:, None] + a * ring).reshape(-1, 3))
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    p00 = i * n_v + j
    p10 = ((i + 1) % n_u) * n_v + j
    p01 = i * n_v + (j + 1) % n_v
    p11 = ((i + 1) % n_u) * n_v + (j + 1) % n_v
    faces = np.concatenate(
        [np.stack([p00, p11, p10], -1).reshape(-1, 3), np.stack([p00, p01, p11], -1).reshape(-1, 3)]
    )
    tri = vertices[faces]
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()
    if signed < 0:
        faces = faces[:, ::-1]
    params = {"radius": R, "winding_radius": r, "tube": a, "resolution": h}
    return _mesh(vertices, faces.astype(np.int64), "torus_knot", params)


def chess_head(height: float = 50.0, resolution: float = 0.55) -> trimesh.Trimesh:
    """A chess-piece-like head (a pawn's): a ball on a slender neck with a collar, a
    small knob on top and a flared base, as a smooth solid of revolution about z.

    The profile is a union of discs, boxes and trapezoids in the ``(r, z)`` half plane,
    rounded with a fillet of 3% of the height wherever two parts meet (a shapely closing
    and opening), then revolved. At the default 50 mm: the ball has radius 10 mm
    (centre 13 mm above the middle), the base radius 12 mm.

    Parameters
    ----------
    height : float
        Overall height, mm (the other sizes scale with it).
    resolution : float
        Target edge length, mm.

    Returns
    -------
    mesh : trimesh.Trimesh
        About 35,000 faces by default.
    """
    H = number(height, "height", MeshError)
    h = number(resolution, "resolution", MeshError)
    parts = [
        shapely.Point(0.0, 12.0).buffer(10.0, quad_segs=64),  # the head
        shapely.Point(0.0, 22.0).buffer(3.0, quad_segs=32),  # the knob
        shapely.Polygon([(0, -19), (7.5, -19), (4.2, 4), (0, 4)]),  # the neck
        shapely.box(0, 0.5, 7.5, 2.5),  # the collar
        shapely.box(0, -25, 12.0, -21),  # the base
        shapely.Polygon([(0, -21), (12.0, -21), (8.0, -17), (0, -17)]),
    ]
    fillet = 1.5
    # round the whole (mirrored) outline so the axis stays a clean cut
    whole = shapely.union_all(parts)
    whole = whole.union(affinity.scale(whole, xfact=-1.0, origin=(0.0, 0.0)))
    shape = whole.buffer(fillet, quad_segs=16).buffer(-2 * fillet, quad_segs=16)
    shape = shape.buffer(fillet, quad_segs=16)
    _, z0, _, z1 = shape.bounds
    u = H / (z1 - z0)  # drawn 50 units tall
    shape = affinity.scale(shape, u, u, origin=(0.0, 0.0))
    half = shape.intersection(shapely.box(0.0, -H, H, H))
    # the outline from the bottom of the axis round to the top, solid on the left
    pts = np.asarray(half.exterior.coords)[:-1]
    on_axis = np.flatnonzero(np.abs(pts[:, 0]) < 1e-9)
    bottom = on_axis[np.argmin(pts[on_axis, 1])]
    top = on_axis[np.argmax(pts[on_axis, 1])]
    if not half.exterior.is_ccw:
        pts = pts[::-1]
        bottom, top = len(pts) - 1 - bottom, len(pts) - 1 - top
    order = np.r_[np.arange(bottom, len(pts)), np.arange(0, bottom)]
    walk = pts[order]
    walk = walk[: int(np.flatnonzero(order == top)[0]) + 1]
    line = shapely.LineString(walk)

    def stations(r: float) -> float:
        """Points of the evenly resampled profile at resolution ``r``."""
        with np.errstate(over="ignore"):
            return max(8.0, float(np.ceil(line.length / (0.85 * r))))

    _fits("chess_head", lambda r: _revolved_faces(walk, False, r, line.length / stations(r)), h)
    n = int(stations(h))
    prof = np.array([line.interpolate(d).coords[0] for d in np.linspace(0, line.length, n + 1)])
    prof[0, 0] = prof[-1, 0] = 0.0
    vertices, faces = _revolve(prof, closed=False, spacing=h)
    params = {"height": H, "resolution": h}
    return _mesh(_centred(vertices), faces, "chess_head", params)


#: The samples by name, in display order.
SAMPLES: dict[str, Callable[..., trimesh.Trimesh]] = {
    "plate": plate,
    "cylinder_grip": cylinder_grip,
    "sphere": sphere,
    "cone": cone,
    "lampshade": lampshade,
    "phone_case": phone_case,
    "blob": blob,
    "animal": animal,
    "torus_knot": torus_knot,
    "chess_head": chess_head,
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


# ---------------------------------------------------------------------- size checks
def _fits(
    sample: str,
    estimate: Callable[[float], float],
    h: float,
    *,
    limit: str = "max_faces",
    counted: str = "triangles",
) -> None:
    """Refuse a sample before building it if it would be over ``limit``.

    ``estimate(resolution)`` counts what the sample would make from its parameters,
    without making it (``inf`` or ``nan`` when the count overflows); it falls as the
    resolution grows, which gives the finest resolution that fits (the message says it).
    """
    cap = getattr(limits, limit)
    count = estimate(h)
    if count <= cap:
        return
    start = f"the {sample} sample at resolution {h:g} mm would have"
    if math.isfinite(count):
        what = f"{start} about {count:,.0f} {counted}"
        hint = f"; make it smaller, or its resolution {_coarse_enough(estimate, h, cap)} or coarser"
    else:
        what = f"{start} more {counted} than can be counted"
        hint = "; make it smaller or its resolution coarser"
    try:
        limits.check(limit, math.ceil(count) if math.isfinite(count) else 2**62, MeshError, what)
    except MeshError as exc:
        raise MeshError(f"{exc}{hint}") from None


def _coarse_enough(estimate: Callable[[float], float], h: float, cap: float) -> str:
    """The finest resolution (mm, three digits, rounded up) at which ``estimate <= cap``."""
    lo, hi = h, 2.0 * h
    for _ in range(200):  # bracket: estimates fall at least as fast as 1 / resolution
        if estimate(hi) <= cap:
            break
        lo, hi = hi, 2.0 * hi
    else:
        return "much coarser"
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if estimate(mid) <= cap else (mid, hi)
    digits = 10.0 ** (math.floor(math.log10(hi)) - 2)
    shown = math.ceil(hi / digits) * digits
    return f"{float(f'{shown:.3g}'):g} mm"


def _cells(length: float, h: float) -> float:
    """Grid cells :func:`_even` makes over ``length`` (a float: ``inf`` if it overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return max(1.0, float(np.ceil(length / h - 1e-9)))


def _box_faces(cells: list[float]) -> float:
    """Triangles of :func:`_box_surface` on axes of ``cells`` cells each (two per cell)."""
    nx, ny, nz = cells
    with np.errstate(over="ignore", invalid="ignore"):
        return float(4.0 * (np.float64(nx) * ny + np.float64(ny) * nz + np.float64(nz) * nx))


def _banded_cells(half: float, corner: float, fillet: float, h: float) -> float:
    """Cells of :func:`_banded`'s axis, without making it."""
    corner = max(corner, fillet)
    flat, span = half - corner, corner - fillet
    positive = _cells(flat, h) if flat > 0 else 0.0
    if span > 0:
        positive += _cells(corner * math.atan(span / corner), h)
    positive += _cells(fillet * math.pi / 4.0, h)
    return 2.0 * positive


def _revolved_faces(
    profile: np.ndarray, closed: bool, spacing: float, step: float | None = None
) -> float:
    """About how many triangles :func:`_revolve` makes of ``profile (k, 2)``.

    Each profile edge of length ``L`` at mean radius ``r`` becomes ``L / (0.866 s)``
    bands (at least one) of ``2 * max(3, 2 pi r / s)`` triangles; with ``step``, the
    profile is taken as resampled evenly at that step first (``L / step`` bands).
    """
    p = np.asarray(profile, dtype=np.float64)
    q = np.roll(p, -1, axis=0) if closed else p[1:]
    p = p if closed else p[:-1]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        length = np.linalg.norm(q - p, axis=1)
        if step is None:
            bands = np.maximum(1.0, np.ceil(length / (0.866 * spacing)))
        else:
            bands = length / step
        ring = np.maximum(3.0, 2.0 * math.pi * 0.5 * (p[:, 0] + q[:, 0]) / spacing)
        return float((bands * 2.0 * ring).sum())


def _ico_level(radius: float, h: float) -> int:
    """Icosphere subdivision level whose edges are at most ``h`` (at most 7)."""
    level = 0
    # the longest icosphere edge is about 1.14 R / 2**level (1.05 R at level 0)
    while level < 7 and 1.15 * radius / 2**level > h:
        level += 1
    return level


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
    gi, gj = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = gi.reshape(-1), gj.reshape(-1)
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


def _seed(value: object) -> int:
    """A noise seed: a whole number (floats like ``3.0`` from a saved recipe accepted)."""
    v = number(value, "seed", MeshError, positive=False)
    if v != int(v) or v < 0:
        raise MeshError(f"seed must be a whole number >= 0, got {value!r}")
    return int(v)


def _centred(vertices: np.ndarray) -> np.ndarray:
    """``vertices (n, 3)`` moved so their bounding box is centred on the origin."""
    v = np.asarray(vertices, dtype=np.float64)
    return v - 0.5 * (v.min(axis=0) + v.max(axis=0))


def _rotation_minimising(points: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """(n, 3) unit normals of a rotation-minimising frame along a closed polyline.

    The double-reflection method (Wang et al. 2008): each normal is the previous one
    reflected across the bisector plane of the step and then across that of the
    tangents. The frame does not close in general (``n[-1]`` is not ``n[0]`` carried one
    more step); the caller spreads the remaining twist.
    """
    n = len(points)
    t0 = tangents[0]
    seed = np.eye(3)[int(np.argmin(np.abs(t0)))]
    r = np.empty((n, 3))
    r[0] = seed - (seed @ t0) * t0
    r[0] /= np.linalg.norm(r[0])
    for i in range(n - 1):
        v1 = points[i + 1] - points[i]
        c1 = v1 @ v1
        rl = r[i] - (2.0 / c1) * (v1 @ r[i]) * v1
        tl = tangents[i] - (2.0 / c1) * (v1 @ tangents[i]) * v1
        v2 = tangents[i + 1] - tl
        c2 = v2 @ v2
        r[i + 1] = rl - (2.0 / c2) * (v2 @ rl) * v2 if c2 > 1e-300 else rl
    return r
