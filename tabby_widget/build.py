"""Texture elements -> conforming solids -> one manifold3d boolean -> a printable solid.

Every element becomes a prism that follows the surface: its footprint patch (an exp-map
:class:`~tabby_widget.geodesic.Patch`) offset along the surface normals between two
heights. Placements whose footprints overlap, or come closer than ``min_gap``, are first
united in 2D in one shared chart (so no two prisms have coincident tops or floors, the
sliver trap of DESIGN.md section 3) and gaps narrower than ``min_gap`` are closed. Then all
prisms go into ONE ``Manifold.batch_boolean`` with the body: a union for bumps, a
difference for debossed marks, holes and hollows.

The result is made exact in float32 (:func:`printable`), the precision of STL: its
vertices are snapped to float32 and must stay distinct there (manifold3d's output is
closed and consistently wound by index, which the snap keeps); edges the boolean left
shorter than the format can tell apart are collapsed first (``Manifold.simplify``) when
the snap alone is not clean. So a solid that builds also writes to STL, 3MF and OBJ and
reads back the same.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import manifold3d as m3d
import numpy as np
import shapely
import shapely.errors
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from . import progress
from ._checks import number
from .errors import BuildError, TabbyError
from .geodesic import Patch, in_chart, log_coords, map_patch
from .io import to_manifold
from .triangulate import boundary_edges

if TYPE_CHECKING:
    from .design import Placement
    from .surface import Surface

KINDS = ("bump", "deboss", "hole", "hollow")

#: The parameters each kind takes, with their defaults (mm). ``None`` means "work it out".
PARAMETERS: dict[str, dict[str, float | None]] = {
    "bump": {"height": 0.6},
    "deboss": {"depth": 0.6},
    "hole": {"depth": 4.0},
    "hollow": {"thickness": 0.6, "depth": None},
}


@dataclass(frozen=True)
class Texture:
    """How placed elements become geometry.

    Attributes
    ----------
    kind : str
      ``'bump'`` (raised by ``height``), ``'deboss'`` (sunk by ``depth``), ``'hole'``
      (cut through walls up to ``depth`` thick), ``'hollow'`` (a closed cavity under each
      element, ``thickness`` below the outer surface and ``depth`` tall).
    params : dict
      The kind's parameters (see :data:`PARAMETERS`), defaults filled in.
    min_gap : float
      Footprints closer than this are merged and the gap between them closed, so a
      print never gets hair-thin slots or bridges.
    """

    kind: str = "bump"
    params: dict[str, float | None] = field(default_factory=lambda: {"height": 0.6})
    min_gap: float = 0.3

    @classmethod
    def make(cls, kind: str = "bump", *, min_gap: float = 0.3, **params: Any) -> Texture:
        """A validated texture; raises :class:`BuildError` for unknown kinds or bad values."""
        if kind not in PARAMETERS:
            raise BuildError(f"unknown texture kind {kind!r}; use one of {', '.join(KINDS)}")
        allowed = PARAMETERS[kind]
        unknown = sorted(set(params) - set(allowed))
        if unknown:
            raise BuildError(
                f"{', '.join(unknown)} does not apply to a {kind!r} texture; "
                f"it takes {', '.join(allowed)}"
            )
        values: dict[str, float | None] = dict(allowed)
        for key, value in params.items():
            if value is None and allowed[key] is None:
                continue
            values[key] = number(value, key, BuildError)
        return cls(kind, values, number(min_gap, "min_gap", BuildError, allow_zero=True))

    def __hash__(self) -> int:
        return hash((self.kind, tuple(sorted(self.params.items())), self.min_gap))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **self.params, "min_gap": self.min_gap}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Texture:
        d = dict(d)
        return cls.make(d.pop("kind"), **d)


# ------------------------------------------------------------------ footprints
@dataclass(frozen=True, eq=False)
class Footprint:
    """One prism's worth of footprint: a single placement or a merged group."""

    members: tuple[int, ...]  # indices into the placement list
    patch: Patch


def footprints(
    surface: Surface,
    placements: Sequence[Placement],
    patches: Sequence[Patch],
    min_gap: float,
    shapes: Sequence[shapely.Geometry | None] | None = None,
    masks: Sequence[np.ndarray | None] | None = None,
) -> list[Footprint]:
    """Group placements whose footprints overlap or nearly touch, and unite each group.

    Parameters
    ----------
    placements : sequence of Placement
    patches : sequence of Patch
      Each placement's own patch (in the same order).
    shapes : sequence of shapely geometry or None, optional
      Footprints that differ from the scaled element (clipped ones, :func:`clip_shape`),
      in each placement's own chart; None where the element is whole.
    masks : sequence of (face_count,) bool or None, optional
      The region each placement is clipped to (None: built whole). A group whose members
      are all clipped is united whole, bent from its first member and then cut to their
      regions on the surface (:func:`clip_patch`): the clipped outlines bent anew from a
      point on the boundary would drift over it as a single one does.
    """
    shape_of = list(shapes) if shapes is not None else [None] * len(placements)
    mask_of = list(masks) if masks is not None else [None] * len(placements)
    regions: dict[tuple[int, ...], tuple[np.ndarray, RegionBoundary]] = {}  # by ids of masks
    n = len(placements)
    if n == 0:
        return []
    centers = np.array([p.point for p in placements])
    radii = np.array([p.element.radius * p.scale for p in placements])
    tree = cKDTree(centers)
    pairs = tree.query_pairs(2.0 * radii.max() + min_gap, output_type="ndarray")
    rows, cols = [], []
    for i, j in pairs:
        if np.linalg.norm(centers[i] - centers[j]) > radii[i] + radii[j] + min_gap:
            continue
        gi = _geometry_in_chart(surface, placements[i], placements[i], shape_of[i])
        gj = _geometry_in_chart(surface, placements[i], placements[j], shape_of[j])
        if gi.distance(gj) < min_gap:
            rows.append(i)
            cols.append(j)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    groups: list[list[int]] = [[] for _ in range(count)]
    for i, label in enumerate(labels):
        groups[label].append(i)
    groups.sort(key=lambda g: g[0])
    out = []
    for members in groups:
        if len(members) == 1:
            out.append(Footprint((members[0],), patches[members[0]]))
            continue
        anchor = placements[members[0]]
        own = [mask_of[k] for k in members]
        clipped = all(m is not None for m in own) and any(shape_of[k] is not None for k in members)
        parts = [
            _geometry_in_chart(surface, anchor, placements[k], None if clipped else shape_of[k])
            for k in members
        ]
        united = shapely.unary_union(parts)
        if min_gap > 0:  # close slots narrower than the gap
            united = united.buffer(min_gap / 2, join_style="mitre").buffer(
                -min_gap / 2, join_style="mitre"
            )
        united = shapely.make_valid(united)
        x, y, _ = surface.tangent_frame(anchor.at, anchor.rotation)
        try:
            patch = map_patch(surface, anchor.at, x, y, united)
        except TabbyError as exc:
            raise BuildError(
                f"{_label(members)} overlap (or come closer than {min_gap:g} mm) and are "
                f"built as one footprint, which does not fit on the surface there: "
                f"{str(exc).rstrip('.')}. Move them apart."
            ) from exc
        if clipped:
            key = tuple(sorted({id(m) for m in own}))
            if key not in regions:
                region = np.logical_or.reduce([np.asarray(m) for m in own])
                regions[key] = (region, region_boundary(surface, region))
            region, boundary = regions[key]
            cut = _cut_to_region(surface, patch, region, united, boundary)
            if cut is not None:
                if cut[0] is None:  # what is inside is crumbs of the united footprint
                    continue
                patch = cut[0]
        out.append(Footprint(tuple(members), patch))
    return out


def _label(members: Sequence[int], most: int = 8) -> str:
    """'element #3', 'elements #1, #2' or, past ``most``, 'elements #1, #2, ... #8 and
    1,355 more' (1-based placement numbers)."""
    names = ", ".join(f"#{k + 1}" for k in members[:most])
    if len(members) > most:
        names += f" and {len(members) - most:,} more"
    return ("elements " if len(members) > 1 else "element ") + names


def _geometry_in_chart(
    surface: Surface,
    anchor: Placement,
    other: Placement,
    shape: shapely.Geometry | None = None,
) -> shapely.Geometry:
    """``other``'s footprint (``shape``, else its scaled element) in the chart of ``anchor``."""
    own = shape
    if own is None:
        own = shapely.affinity.scale(
            other.element.geometry, other.scale, other.scale, origin=(0.0, 0.0)
        )
    if other is anchor:
        return own
    x, y, _ = surface.tangent_frame(anchor.at, anchor.rotation)
    uv, jac = log_coords(surface, anchor.at, x, y, other.point)
    ox, _, _ = surface.tangent_frame(other.at, other.rotation)
    return in_chart(own, uv, jac, ox, 1.0)


# ---------------------------------------------------------------------- clipping
def clip_patch(
    surface: Surface,
    placement: Placement,
    patch: Patch,
    mask: np.ndarray,
    boundary: RegionBoundary | None = None,
) -> tuple[Patch | None, shapely.Geometry] | None:
    """The part of a placed footprint inside a region: its patch, cut where it lies.

    The signed distance to the region's boundary (its edges between faces in and out of
    ``mask``; positive inside) is evaluated at the patch vertices, and the patch's
    triangles are cut along its zero line, interpolated linearly over each triangle
    (exact where the boundary is a straight crease: distances on both sides are linear in
    the unfolded chart). The cut keeps :data:`CLIP_MARGIN` of the footprint's size inside.

    The mapped patch is cut, not the outline bent again: a cut point goes where its
    triangle edge crosses the boundary (the boundary point nearest the edge's chord at
    the crossing, exact at a straight crease), moved back along the edge by the margin,
    onto a region face. Bending a clipped outline anew from a placement centred on the
    boundary (or microns from it) sent geodesics along the boundary, where they drift
    over it: the piece folded (refused) or reached onto the next face.

    Parameters
    ----------
    mask : (face_count,) bool
      The region's faces.
    boundary : RegionBoundary or None, optional
      :func:`region_boundary` of ``mask`` when already made (once per region for all its
      placements); None makes it here.

    Returns
    -------
    (Patch or None, shapely geometry) or None
      None when the footprint lies wholly inside (nothing to clip); else the cut patch,
      every vertex of it on a face of ``mask``, with its outline in the placement's
      chart; ``(None, empty geometry)`` when nothing of it is inside.
    """
    geom = shapely.affinity.scale(
        placement.element.geometry, placement.scale, placement.scale, origin=(0.0, 0.0)
    )
    return _cut_to_region(surface, patch, mask, geom, boundary)


def _cut_to_region(
    surface: Surface,
    patch: Patch,
    mask: np.ndarray,
    geom: shapely.Geometry,
    boundary: RegionBoundary | None = None,
) -> tuple[Patch | None, shapely.Geometry] | None:
    """:func:`clip_patch` of a patch whose plane footprint is ``geom`` (for its size)."""
    x0, y0, x1, y1 = geom.bounds
    size = max(x1 - x0, y1 - y0)
    if boundary is None:
        boundary = region_boundary(surface, mask)
    dist, near = _boundary_distance(surface, mask, patch, boundary)
    sd = dist - CLIP_MARGIN * size
    if (sd > 0).all():
        return None
    # no vertex closer to the cut than CLIP_SNAP: cut points never crowd a kept vertex
    snap = CLIP_SNAP * size
    sd = np.where(np.abs(sd) < snap, np.where(sd >= 0, snap, -snap), sd)
    sd = np.clip(sd, -1e3 * size, 1e3 * size)  # finite where no boundary edge is in reach
    tri, pairs = _cut_triangles(patch.triangles, sd > 0)
    i, j = pairs[:, 0], pairs[:, 1]
    t = sd[i] / (sd[i] - sd[j])
    uv = np.concatenate([patch.uv, patch.uv[i] + t[:, None] * (patch.uv[j] - patch.uv[i])])
    faces, bary = _cut_points(surface, mask, patch, dist, pairs, t, near)
    tri = _large_components(uv, tri, 1e-4 * geom.area)
    if len(tri) == 0:
        return None, shapely.Polygon()
    used, tri = np.unique(tri, return_inverse=True)
    tri = tri.reshape(-1, 3)
    n = len(patch.points)
    new = used[used >= n] - n
    old = used[used < n]
    cut = Patch(
        uv[used],
        tri,
        np.concatenate([patch.points[old], surface.points(faces[new], bary[new])]),
        np.concatenate([patch.normals[old], surface.normals(faces[new], bary[new])]),
        np.concatenate([patch.faces[old], faces[new]]),
        boundary_edges(tri),
        tri,
    )
    return cut, _outline(cut, geom.area)


def clip_shape(
    surface: Surface,
    placement: Placement,
    patch: Patch,
    mask: np.ndarray,
    boundary: RegionBoundary | None = None,
) -> shapely.Geometry | None:
    """The outline of :func:`clip_patch`'s cut in the placement's chart: None when the
    footprint lies wholly inside ``mask``, an empty geometry when nothing of it does."""
    out = clip_patch(surface, placement, patch, mask, boundary)
    return None if out is None else out[1]


#: How far inside the region a clipped footprint's cut lies, as a fraction of its size.
CLIP_MARGIN = 1e-3
#: A patch vertex this close to the cut line (a fraction of the footprint's size) is
#: moved off it to this distance, so no cut point lands next to a vertex (a sliver the
#: float32 snap cannot keep apart). Under :data:`CLIP_MARGIN`: kept vertices stay inside.
CLIP_SNAP = 5e-4


@dataclass(frozen=True, eq=False)
class RegionBoundary:
    """A region's boundary edges (between faces in and out of its mask), indexed for
    "which edges come near this footprint" (made once per region, :func:`region_boundary`).

    Attributes
    ----------
    a, b : (k, 3) float
      The edges' end points.
    inner : (k,) int
      The region's face on each edge.
    tree : cKDTree or None
      Over the edges' midpoints (None when there are no edges).
    half : float
      The longest half edge length.
    """

    a: np.ndarray
    b: np.ndarray
    inner: np.ndarray
    tree: cKDTree | None
    half: float


def region_boundary(surface: Surface, mask: np.ndarray) -> RegionBoundary:
    """The :class:`RegionBoundary` of the faces ``mask (face_count,) bool``."""
    adj = surface.face_adjacency
    cut = mask[adj[:, 0]] != mask[adj[:, 1]]
    edges = np.asarray(surface.mesh.face_adjacency_edges, dtype=np.int64)[cut]
    inner = np.where(mask[adj[cut, 0]], adj[cut, 0], adj[cut, 1])
    a, b = surface.vertices[edges[:, 0]], surface.vertices[edges[:, 1]]
    if len(edges) == 0:
        return RegionBoundary(a, b, inner, None, 0.0)
    half = 0.5 * float(np.linalg.norm(b - a, axis=1).max())
    return RegionBoundary(a, b, inner, cKDTree(0.5 * (a + b)), half)


def _signed_boundary_distance(
    surface: Surface, mask: np.ndarray, patch: Patch, boundary: RegionBoundary | None = None
) -> np.ndarray:
    """(n,) distance of the patch vertices to the region boundary, negative outside."""
    if boundary is None:
        boundary = region_boundary(surface, mask)
    return _boundary_distance(surface, mask, patch, boundary)[0]


def _boundary_distance(
    surface: Surface, mask: np.ndarray, patch: Patch, boundary: RegionBoundary
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`_signed_boundary_distance`, with the boundary edges within reach of the
    patch (their ``a, b (k, 3)`` and ``inner (k,)``, as :class:`RegionBoundary`'s)."""
    pts = patch.points
    sign = np.where(mask[patch.faces], 1.0, -1.0)
    none = (boundary.a[:0], boundary.b[:0], boundary.inner[:0])
    if boundary.tree is None:
        return sign * np.inf, none
    # only boundary edges within reach of the patch matter: those whose midpoint is
    # within reach plus half an edge are the candidates, then measured exactly
    centre = pts.mean(axis=0)
    reach = float(np.linalg.norm(pts - centre, axis=1).max())
    found = np.sort(
        np.asarray(
            boundary.tree.query_ball_point(centre, 2.0 * reach + boundary.half), dtype=np.int64
        )
    )
    a, b = boundary.a[found], boundary.b[found]
    near = _segment_distance(centre[None, :], a, b)[0] <= 2.0 * reach
    if not near.any():
        return sign * np.inf, none
    a, b, inner = a[near], b[near], boundary.inner[found[near]]
    return sign * _segment_distance(pts, a, b).min(axis=1), (a, b, inner)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, k) distances of points ``p (n, 3)`` to segments ``a, b (k, 3)``."""
    return np.linalg.norm(p[:, None, :] - _segment_points(p, a, b), axis=2)


def _segment_points(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, k, 3) points of segments ``a, b (k, 3)`` nearest to points ``p (n, 3)``."""
    ab = b - a
    t = np.einsum("nkc,kc->nk", p[:, None, :] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-300)
    return a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]


def _nearest_on_segments(
    p: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The points ``(n, 3)`` of segments ``a, b (k, 3)`` nearest to ``p (n, 3)``, and the
    segment ``(n,) int`` each is on."""
    q = _segment_points(p, a, b)
    k = np.argmin(np.linalg.norm(p[:, None, :] - q, axis=2), axis=1)
    return q[np.arange(len(p)), k], k


def _cut_triangles(triangles: np.ndarray, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The triangles ``(m, 3)`` of the part of a triangulation where a linear field is
    positive (``inside (n,) bool`` per vertex), and the edges it cuts.

    Returns
    -------
    triangles : (t, 3) int
      Counter-clockwise as given; indices ``n + c`` are the cut point of edge ``c``.
    edges : (c, 2) int
      The cut edges, ``(inside vertex, outside vertex)`` each, once (shared by the two
      triangles on it, so the cut triangulation is conforming).
    """
    n = len(inside)
    count = inside[triangles].sum(axis=1)
    whole = triangles[count == 3]
    # rotate so the odd vertex comes first: the one inside, or the one outside
    one, two = triangles[count == 1], triangles[count == 2]
    turn = np.arange(3)[None, :]
    one = np.take_along_axis(one, (np.argmax(inside[one], axis=1)[:, None] + turn) % 3, axis=1)
    two = np.take_along_axis(two, (np.argmin(inside[two], axis=1)[:, None] + turn) % 3, axis=1)
    edges = np.concatenate([one[:, [0, 1]], one[:, [0, 2]], two[:, [1, 0]], two[:, [2, 0]]])
    edges, index = np.unique(edges.reshape(-1, 2), axis=0, return_inverse=True)
    index = index.reshape(-1) + n
    m1, m2 = len(one), len(two)
    ab, ca = index[:m1], index[m1 : 2 * m1]  # (a in, b, c out): the triangle a, ab, ca
    ba, ac = index[2 * m1 : 2 * m1 + m2], index[2 * m1 + m2 :]  # (a out, b, c in): ab, b, c, ca
    return (
        np.concatenate(
            [
                whole,
                np.stack([one[:, 0], ab, ca], axis=1),
                np.stack([ba, two[:, 1], two[:, 2]], axis=1),
                np.stack([ba, two[:, 2], ac], axis=1),
            ]
        ).astype(np.int64),
        edges.astype(np.int64),
    )


def _cut_points(
    surface: Surface,
    mask: np.ndarray,
    patch: Patch,
    dist: np.ndarray,
    edges: np.ndarray,
    t: np.ndarray,
    near: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Surface faces ``(c,)`` and barycentric coordinates ``(c, 3)`` of the cut points at
    ``t (c,)`` along the patch edges ``edges (c, 2)`` (inside vertex first).

    An edge that leaves the region crosses its boundary where the edge's chord meets the
    boundary's nearest point (the fraction ``s`` of the distances, ``dist (n,)`` signed);
    the cut point lies back along the bent edge from there, at ``t / s`` of the way from
    the inside vertex. A cut point is put on the region face of the nearest boundary edge
    (``near``: a, b, inner) if the surface's nearest face there is not in ``mask``.
    """
    i, j = edges[:, 0], edges[:, 1]
    pi, pj = patch.points[i], patch.points[j]
    q = pi + t[:, None] * (pj - pi)
    a, b, inner = near
    if len(a) == 0:
        _, faces, bary = surface.closest(q)
        return faces, bary
    cross = (dist[j] < 0) & np.isfinite(dist[i]) & np.isfinite(dist[j])
    if cross.any():
        s = dist[i][cross] / (dist[i][cross] - dist[j][cross])
        chord = pi[cross] + s[:, None] * (pj[cross] - pi[cross])
        at, _ = _nearest_on_segments(chord, a, b)
        q[cross] = pi[cross] + (t[cross] / s)[:, None] * (at - pi[cross])
    _, faces, bary = surface.closest(q)
    off = ~mask[faces]
    if off.any():
        _, k = _nearest_on_segments(q[off], a, b)
        faces[off] = inner[k]
        bary[off] = surface.barycentric(q[off], faces[off])
    return faces, bary


def _large_components(uv: np.ndarray, triangles: np.ndarray, least: float) -> np.ndarray:
    """The triangles ``(m, 3)`` of the edge-connected pieces of a plane triangulation
    ``uv (n, 2)`` whose area is at least ``least`` (a cut's crumbs are dropped)."""
    if len(triangles) == 0:
        return triangles
    ring = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]]])
    n = len(uv)
    graph = coo_matrix((np.ones(len(ring)), (ring[:, 0], ring[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    piece = label[triangles[:, 0]]
    area = np.bincount(piece, weights=_plane_areas(uv, triangles))
    return triangles[area[piece] >= least]


def _plane_areas(uv: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m,) signed areas of plane triangles ``uv (n, 2)``, ``triangles (m, 3)``."""
    t = uv[triangles]
    a, b = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def _outline(patch: Patch, area: float) -> shapely.Geometry:
    """A patch's outline in its plane (the union of its triangles), without parts under
    1e-4 of ``area`` (the whole footprint's)."""
    united = shapely.make_valid(shapely.union_all(shapely.polygons(patch.uv[patch.triangles])))
    parts = [g for g in getattr(united, "geoms", [united]) if isinstance(g, shapely.Polygon)]
    parts = [g for g in parts if g.area > 1e-4 * area]
    if not parts:
        return shapely.Polygon()
    return shapely.MultiPolygon(parts) if len(parts) > 1 else parts[0]


# ---------------------------------------------------------------------- prisms
def prism(
    patch: Patch,
    low: np.ndarray,
    high: np.ndarray,
    hidden: str | None = None,
    axis: np.ndarray | None = None,
    faces: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A closed solid between two offsets of a patch along its normals.

    Parameters
    ----------
    patch : Patch
    low, high : (n,) float
      Signed offsets of the floor and the top per vertex (``low < high``).
    hidden : {'floor', 'top', None}
      A side that ends up inside the body (a bump's floor) or in the air (a deboss
      cutter's top) is never seen, so it uses the patch's coarse cap: fewer triangles
      for the boolean.
    axis : (3,) float or None
      Offset the floor along this one unit direction instead of the vertex normals: a
      straight cutter, for floors deeper than the surface's radius of curvature (where
      the normals cross and a floor along them would turn inside out).
    faces : (f, 3) int or None
      :func:`prism_faces` of the patch and ``hidden`` when already made (patches of
      one element share them); None makes them here.

    Returns
    -------
    vertices : (2n, 3) float
      Floor vertices first, then top vertices.
    faces : (f, 3) int
      Outward-wound triangles.
    """
    floor_dirs = patch.normals if axis is None else np.asarray(axis, dtype=np.float64)
    floor = patch.points + low[:, None] * floor_dirs
    top = patch.points + high[:, None] * patch.normals
    if faces is None:
        faces = prism_faces(patch, hidden)
    return np.concatenate([floor, top]), faces


def prism_faces(patch: Patch, hidden: str | None = None) -> np.ndarray:
    """(f, 3) int outward-wound triangles of :func:`prism`'s solid of ``patch``.

    They depend only on the patch's triangulation (and ``hidden``), which the patches
    of one element share.
    """
    n = len(patch.points)
    floor_tri = patch.cap if hidden == "floor" else patch.triangles
    top_tri = patch.cap if hidden == "top" else patch.triangles
    a, b = patch.boundary[:, 0], patch.boundary[:, 1]
    walls = np.concatenate([np.stack([a, b, b + n], 1), np.stack([a, b + n, a + n], 1)])
    return np.concatenate([top_tri + n, floor_tri[:, ::-1], walls])


def wall_rays(
    kind: str, patch: Patch, axis: np.ndarray | None = None, probe: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The rays whose wall thickness decides a footprint's offsets for a ``kind``.

    A bump's sink into the body is the only thing the wall decides, so a sample is
    enough (every fourth outline vertex and the one nearest the centre); the other
    kinds cut into the wall and need it at every vertex, along ``axis`` if given.
    ``probe`` is the bump's sample (:func:`bump_probe`) when already made.

    Returns
    -------
    points, normals : (k, 3) float
      Ray origins on the surface and outward directions (see :meth:`Surface.thickness`).
    """
    if kind == "bump":
        probe = bump_probe(patch) if probe is None else probe
        return patch.points[probe], patch.normals[probe]
    if axis is not None:  # a straight cut: measure the wall along the cut
        return patch.points, np.broadcast_to(axis, patch.points.shape)
    return patch.points, patch.normals


def bump_probe(patch: Patch) -> np.ndarray:
    """(k,) int vertices whose wall decides a bump's sink: every fourth outline vertex and
    the one nearest the centre (a function of the patch's plane layout alone)."""
    return np.r_[np.unique(patch.boundary)[::4], np.argmin((patch.uv**2).sum(axis=1))]


def offsets(
    surface: Surface,
    texture: Texture,
    patch: Patch,
    label: str,
    axis: np.ndarray | None = None,
    wall: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Floor and top offsets (n,) of a footprint's solid for ``texture``.

    With ``axis`` (holes, :func:`hole_axis`) the wall is measured along it, for a floor
    offset along it (see :func:`prism`). ``wall`` is the thickness along the rays of
    :func:`wall_rays` when it was measured already (:func:`solids` casts the rays of
    all footprints in one batch); None measures it here.

    Raises :class:`BuildError` when the wall under the element cannot take the texture
    (a deboss that would break through, a hole through a wall thicker than its depth, a
    hollow that does not fit).
    """
    n = len(patch.points)
    kind, p = texture.kind, texture.params
    if wall is None:
        wall = surface.thickness(*wall_rays(kind, patch, axis))
    if kind == "bump":
        h = float(p["height"])  # type: ignore[arg-type]
        sink = min(max(0.3 * h, 0.02), 0.45 * float(wall.min()))
        return np.full(n, -sink), np.full(n, h)
    thinnest = float(wall.min())
    thickest = float(wall.max())
    if kind == "deboss":
        d = float(p["depth"])  # type: ignore[arg-type]
        if thinnest < d * 1.25:
            raise BuildError(
                f"the wall under {label} is only {thinnest:.2f} mm thick: a {d:g} mm deboss "
                f"would leave less than {0.25 * d:.2f} mm or break through. Use a smaller "
                f"depth, or kind='hole' to cut through."
            )
        return np.full(n, -d), np.full(n, max(0.3 * d, 0.05))
    if kind == "hole":
        d = float(p["depth"])  # type: ignore[arg-type]
        if not np.isfinite(thickest):
            raise BuildError(
                f"the hole under {label} would not come out of the part: cut straight in, "
                "it runs along the surface instead of through a wall. Move it away from "
                "the edge, or use a smaller element."
            )
        if thickest > d:
            raise BuildError(
                f"the wall under {label} is {thickest:.2f} mm thick, more than the hole depth "
                f"{d:g} mm. Pass depth={math.ceil(thickest * 10) / 10 + 0.1:g} (or more) to "
                f"cut that deep."
            )
        margin = max(0.25 * thinnest, 0.05)
        return -(wall + margin), np.full(n, margin)
    if kind == "hollow":
        t = float(p["thickness"])  # type: ignore[arg-type]
        depth = p["depth"]
        c = float(depth) if depth is not None else min(thinnest - 2 * t, 2 * t)
        if thinnest < 2 * t + c or c <= 0:
            need = 2 * t + (c if c > 0 else 0.1)
            raise BuildError(
                f"the wall under {label} is {thinnest:.2f} mm thick: a hollow with "
                f"{t:g} mm walls needs at least {need:.2f} mm. Use a thinner wall thickness"
                + ("" if depth is None else " or a smaller depth")
                + "."
            )
        return np.full(n, -(t + c)), np.full(n, -t)
    raise BuildError(f"unknown texture kind {kind!r}")  # pragma: no cover - validated earlier


def hole_axis(patch: Patch) -> np.ndarray:
    """(3,) unit direction a hole is cut along: the patch's mean outward normal.

    Cutting along the vertex normals would send a hole through a solid ball through the
    centre, where the normals of a round element cross: the cutter's floor came out
    inside out and the boolean ran for minutes (issue 9, item 7).
    """
    mean = patch.normals.mean(axis=0)
    return mean / max(float(np.linalg.norm(mean)), 1e-300)


def _thickness_batch(
    surface: Surface, rays: Sequence[tuple[np.ndarray, np.ndarray]]
) -> list[np.ndarray]:
    """:meth:`Surface.thickness` of many footprints' rays (``(points, normals)`` each, as
    :func:`wall_rays` gives) in one call: a ray's answer does not depend on the others
    cast with it, and one call of thousands of rays costs a fraction of thousands of calls.
    """
    if not rays:
        return []
    counts = np.cumsum([len(pts) for pts, _ in rays])[:-1]
    wall = surface.thickness(
        np.concatenate([pts for pts, _ in rays]), np.concatenate([d for _, d in rays])
    )
    return np.split(wall, counts)


def _cut_axes(
    surface: Surface, patches: Sequence[Patch]
) -> tuple[list[np.ndarray | None], list[np.ndarray]]:
    """Per patch, the straight axis of its hole, or None (vertex normals) where some of
    the footprint would not meet a wall along it (a footprint bent over an edge of the
    part); and the wall along the axis chosen (its :func:`wall_rays`)."""
    axes: list[np.ndarray | None] = [hole_axis(patch) for patch in patches]
    walls = _thickness_batch(
        surface, [wall_rays("hole", patch, axis) for patch, axis in zip(patches, axes, strict=True)]
    )
    bent = [k for k, wall in enumerate(walls) if not np.isfinite(wall).all()]
    for k in bent:
        axes[k] = None
    for k, wall in zip(
        bent, _thickness_batch(surface, [wall_rays("hole", patches[k]) for k in bent]), strict=True
    ):
        walls[k] = wall
    return axes, walls


#: Which side of each kind's solid nobody sees (see :func:`prism`).
HIDDEN_SIDE = {"bump": "floor", "deboss": "top"}

#: A closed triangle mesh: vertices (n, 3) float, faces (m, 3) int.
Prism = tuple[np.ndarray, np.ndarray]


def solids(surface: Surface, texture: Texture, prints: Sequence[Footprint]) -> list[Prism]:
    """One closed prism per footprint, for ``texture`` (reported as stage ``"prisms"``).

    The walls under all footprints are measured first, in one batch of rays; what
    depends on a patch's triangulation alone (a bump's probe vertices, the prism's
    triangles) is made once per triangulation, which the patches of one element share.
    """
    n = len(prints)
    progress.step("prisms", 0, n)
    patches = [fp.patch for fp in prints]
    hidden = HIDDEN_SIDE.get(texture.kind)
    if texture.kind == "hole":
        axes, walls = _cut_axes(surface, patches)
    else:
        axes = [None] * n
        rays = []
        probes: dict[tuple[int, int], np.ndarray] = {}
        for patch in patches:
            probe = None
            if texture.kind == "bump":  # one probe per plane layout
                layout = (id(patch.boundary), id(patch.uv))
                probe = probes.get(layout)
                if probe is None:
                    probe = probes[layout] = bump_probe(patch)
            rays.append(wall_rays(texture.kind, patch, probe=probe))
        walls = _thickness_batch(surface, rays)
    shared: dict[tuple[int, ...], np.ndarray] = {}
    out = []
    every = progress.batches(n)
    for k, (fp, axis, wall) in enumerate(zip(prints, axes, walls, strict=True)):
        if k % every == 0 and k:
            progress.step("prisms", k, n)
        patch = fp.patch
        topology = (id(patch.triangles), id(patch.cap), id(patch.boundary), len(patch.points))
        faces = shared.get(topology)
        if faces is None:
            faces = shared[topology] = prism_faces(patch, hidden)
        low, high = offsets(surface, texture, patch, _label(fp.members), axis, wall)
        out.append(prism(patch, low, high, hidden, axis, faces.copy()))
    progress.step("prisms", n, n)
    return out


def combine(surface: Surface, texture: Texture, parts: Sequence[Prism]) -> trimesh.Trimesh:
    """The body with all parts added (bump) or cut away (other kinds), in one boolean.

    Parts whose bounding boxes do not touch are packed into one manifold3d mesh (a
    "layer") before the boolean: constructing one Manifold of many disjoint components is
    cheaper than many Manifolds, and the batch boolean then has a handful of operands
    instead of thousands. Parts that might touch go to different layers, so no operand
    intersects itself.
    """
    body = surface_manifold(surface)
    if not parts:
        solid, status = body, body.status()
    else:
        layers = [_pack_layer([parts[i] for i in layer]) for layer in _layers(parts)]
        op = m3d.OpType.Add if texture.kind == "bump" else m3d.OpType.Subtract
        try:
            progress.step("boolean", 0, 1)
            solid = m3d.Manifold.batch_boolean([body, *layers], op)
            status = solid.status()
            progress.step("boolean", 1, 1)
        except m3d.ManifoldError as exc:  # pragma: no cover - layers are checked above
            raise BuildError(f"the texture could not be combined with the part ({exc})") from exc
    if status != m3d.Error.NoError:
        raise BuildError(f"the texture could not be combined with the part ({status.name})")
    if solid.is_empty() or solid.volume() <= 0:
        raise BuildError(
            f"the {texture.kind} texture leaves nothing of the part: "
            "the elements remove all of it. Use fewer or smaller elements."
        )
    return printable(solid)


def _layers(parts: Sequence[Prism]) -> list[list[int]]:
    """Greedy colouring of parts so that no two in one layer have overlapping boxes."""
    lo = np.array([v.min(axis=0) for v, _ in parts])
    hi = np.array([v.max(axis=0) for v, _ in parts])
    centers, half = (lo + hi) / 2, (hi - lo) / 2
    reach = 2.0 * float(np.linalg.norm(half, axis=1).max()) + 1e-9
    pairs = cKDTree(centers).query_pairs(reach, output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        touch = np.all(np.abs(centers[i] - centers[j]) <= half[i] + half[j], axis=1)
        pairs = pairs[touch]
    neighbours: list[list[int]] = [[] for _ in parts]
    for i, j in pairs:
        neighbours[i].append(j)
        neighbours[j].append(i)
    colour = np.full(len(parts), -1)
    for i in range(len(parts)):
        used = {colour[j] for j in neighbours[i]}
        c = 0
        while c in used:
            c += 1
        colour[i] = c
    return [np.flatnonzero(colour == c).tolist() for c in range(colour.max() + 1)]


def _pack_layer(parts: Sequence[Prism]) -> m3d.Manifold:
    """One manifold3d solid of many disjoint closed parts."""
    counts = np.cumsum([0] + [len(v) for v, _ in parts])
    v = np.concatenate([v for v, _ in parts])
    f = np.concatenate([f + off for (_, f), off in zip(parts, counts[:-1], strict=True)])
    if not np.isfinite(v).all():
        raise BuildError("an element solid has non-finite coordinates (the element is too large)")
    try:
        man = m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
        status = man.status()
    except m3d.ManifoldError as exc:
        status = None
        reason = str(exc)
    else:
        reason = status.name
    if status != m3d.Error.NoError:
        raise BuildError(
            f"the solid of an element is not closed ({reason}); "
            "this is a bug worth reporting with the design file"
        )
    return man


#: Relative size (of the solid's largest coordinate) of the float32 step: 2**-24 rounds
#: to the nearest float32 within half of it.
F32_STEP = 2.0**-23
#: Tolerances ``Manifold.simplify`` tries, in float32 steps, when the plain snap is not
#: clean (measured on six random designs that failed export: 2 steps cleaned four of
#: them, 32 all six; 16 steps is 1e-4 mm on a 50 mm part).
SIMPLIFY_STEPS = (16.0, 256.0, 4096.0)


def printable(solid: m3d.Manifold) -> trimesh.Trimesh:
    """The solid with float32 coordinates that every export format keeps exactly.

    Snaps the vertices to float32. manifold3d's output is closed and consistently wound
    by index, and snapping keeps the indices, so what a file reader can still see broken
    is two vertices landing on the same float32 point (an STL reader merges them); if
    the boolean left edges that short, they are collapsed with ``Manifold.simplify`` at
    a few float32 steps (well under a micron for parts up to metres) and the snap is
    checked again. Exports check the written file in full
    (:func:`~tabby_widget.export.solid_problem`).

    Raises
    ------
    BuildError
      If no such tolerance gives a clean solid (features finer than float32 can hold).
    """
    box = solid.bounding_box()
    scale = float(np.abs(np.asarray(box, dtype=np.float64)).max())
    volume = None
    candidate = solid
    problem = "two vertices land on the same point"
    progress.step("float32 snap", 0, 1)
    for steps in (0.0, *SIMPLIFY_STEPS):
        if steps:
            candidate = solid.simplify(steps * F32_STEP * scale)
        out = candidate.to_mesh64()
        v32 = np.ascontiguousarray(out.vert_properties[:, :3], dtype=np.float32) + np.float32(0)
        if _has_duplicate_rows(v32):
            continue
        if candidate is solid:
            break
        volume = solid.volume() if volume is None else volume
        if abs(candidate.volume() - volume) > 1e-6 * max(volume, 1e-300):
            problem = (
                f"cleaning it changed the volume by {abs(candidate.volume() / volume - 1):.1e}"
            )
            continue
        break
    else:
        raise BuildError(
            f"the textured solid has details finer than a file can store ({problem} after "
            f"rounding to float32, {F32_STEP * scale:.1e} mm steps). Make the elements "
            "larger or keep them further apart."
        )
    faces = np.asarray(out.tri_verts, dtype=np.int64)
    mesh = trimesh.Trimesh(v32.astype(np.float64), faces, process=False)
    progress.step("float32 snap", 1, 1)
    return mesh


def _has_duplicate_rows(v: np.ndarray) -> bool:
    """Whether two rows of ``v (n, 3) float32`` have the same bits.

    The rows are hashed to one 64-bit integer each (x and y bits side by side, xor z
    times an odd constant) and the hashes sorted: equal rows have equal hashes, so
    distinct hashes settle it; rows sharing a hash are compared exactly. About a
    twentieth of the time of ``np.unique`` on 12-byte rows, with the same answer.
    """
    bits = np.ascontiguousarray(v, dtype=np.float32).view(np.uint32).astype(np.uint64)
    key = (bits[:, 0] << np.uint64(32)) | bits[:, 1]
    key ^= bits[:, 2] * np.uint64(0x9E3779B97F4A7C15)
    ordered = np.sort(key)
    shared = ordered[1:][ordered[1:] == ordered[:-1]]
    if len(shared) == 0:
        return False
    rows = np.ascontiguousarray(v[np.isin(key, shared)], dtype=np.float32)
    return len(np.unique(rows.view(np.dtype((np.void, 12))).ravel())) < len(rows)


def surface_manifold(surface: Surface) -> m3d.Manifold:
    """The surface's body as a manifold3d solid, cached on the surface."""
    cached = surface.__dict__.get("_manifold")
    if cached is None:
        cached = to_manifold(surface.mesh)
        surface.__dict__["_manifold"] = cached
    return cached


def build_solid(
    surface: Surface,
    placements: Sequence[Placement],
    patches: Sequence[Patch],
    texture: Texture,
    clip: Sequence[np.ndarray | None] | None = None,
) -> trimesh.Trimesh:
    """The textured solid: watertight and a volume, or :class:`BuildError`.

    Parameters
    ----------
    clip : sequence of (face_count,) bool or None, optional
      Per placement, the region mask its footprint is clipped to (a pattern with
      ``fill='clip'``), or None to build it whole. Footprints wholly outside are left out.

    The result is float32-exact and checked as a file reader would see it
    (:func:`printable`), so it writes to every export format. A failure inside a
    geometry library is reported as a :class:`BuildError` too (with its cause chained),
    never as the library's own exception.

    Progress is reported to :mod:`tabby_widget.progress` (stages ``"clipping"``,
    ``"footprints"``, ``"prisms"``, ``"boolean"``, ``"float32 snap"``); an exception
    raised by its callback (or a ``KeyboardInterrupt``) stops the build and propagates.
    """
    try:
        with progress.task("build"):
            return _build(surface, placements, patches, texture, clip)
    except TabbyError:
        raise
    except _LIBRARY_ERRORS as exc:
        raise _library_error(exc) from exc


#: What the geometry libraries raise on input they cannot handle.
_LIBRARY_ERRORS = (
    ValueError,
    KeyError,
    IndexError,
    shapely.errors.GEOSException,
    m3d.ManifoldError,
)


def _library_error(exc: Exception) -> BuildError:
    return BuildError(
        f"the build failed inside a geometry library ({type(exc).__name__}: {exc}). "
        "This is a bug: please report it with the saved design."
    )


def _build(
    surface: Surface,
    placements: Sequence[Placement],
    patches: Sequence[Patch],
    texture: Texture,
    clip: Sequence[np.ndarray | None] | None,
) -> trimesh.Trimesh:
    keep, placements, patches, shapes = _clip_all(surface, placements, patches, clip)
    masks = None if clip is None else [clip[i] for i in keep]
    progress.step("footprints", 0, 1)
    prints = footprints(surface, placements, patches, texture.min_gap, shapes, masks)
    progress.step("footprints", 1, 1)
    return combine(surface, texture, solids(surface, texture, prints))


def _clip_all(
    surface: Surface,
    placements: Sequence[Placement],
    patches: Sequence[Patch],
    clip: Sequence[np.ndarray | None] | None,
) -> tuple[list[int], list[Placement], list[Patch], list[shapely.Geometry | None]]:
    """The placements kept (their positions, themselves, their patches, their clipped
    shapes or None), clipped to their masks; those wholly outside theirs are left out."""
    placements, patches = list(placements), list(patches)
    shapes: list[shapely.Geometry | None] = [None] * len(placements)
    keep = list(range(len(placements)))
    if clip is not None:
        keep = []
        every = progress.batches(len(clip))
        boundaries: dict[int, tuple[np.ndarray, RegionBoundary]] = {}  # by id of the mask
        for i, mask in enumerate(clip):
            if i % every == 0:
                progress.step("clipping", i, len(clip))
            shape = None
            if mask is not None:
                if id(mask) not in boundaries:  # the mask is kept, so its id stays its own
                    boundaries[id(mask)] = (mask, region_boundary(surface, np.asarray(mask)))
                cut = clip_patch(
                    surface, placements[i], patches[i], np.asarray(mask), boundaries[id(mask)][1]
                )
                if cut is not None:
                    piece, shape = cut
                    if piece is None:  # wholly outside its region: left out
                        continue
                    patches[i] = piece
            shapes[i] = shape
            keep.append(i)
        placements = [placements[i] for i in keep]
        patches = [patches[i] for i in keep]
        shapes = [shapes[i] for i in keep]
        progress.step("clipping", len(clip), len(clip))
    return keep, placements, patches, shapes


if TYPE_CHECKING:
    #: One texture's share of a layered design: the texture, the placements' numbers in
    #: the whole design (for messages), the placements, their patches and their clip masks.
    Group = tuple[
        Texture,
        Sequence[int],
        Sequence[Placement],
        Sequence[Patch],
        Sequence[np.ndarray | None] | None,
    ]


def build_layers(surface: Surface, groups: Sequence[Group]) -> trimesh.Trimesh:
    """The solid of a design whose placements have different textures (textures per layer).

    Each group is clipped and its footprints merged as in :func:`build_solid` (with its
    own ``min_gap``); then every bump solid is united with the body in ONE batch boolean
    and every cutter (deboss, hole, hollow) is subtracted from that in ONE more, so a
    mixed design costs two booleans whatever the number of groups. The result is
    float32-exact like :func:`build_solid`'s.

    Parameters
    ----------
    groups : sequence of (Texture, numbers, placements, patches, clip)
      The placements that share one texture (a placement belongs to one group only),
      their 0-based numbers in the whole design, their patches, and per placement the
      region mask its footprint is clipped to (None: whole; the whole list may be None).

    Raises
    ------
    BuildError
      As :func:`build_solid`; or a bump whose footprint meets a cut's (deboss, hole,
      hollow) of another element: cutting after adding would leave the bump hanging
      over the pocket, so the two must be apart (or share a texture).
    """
    try:
        with progress.task("build"):
            return _build_layers(surface, groups)
    except TabbyError:
        raise
    except _LIBRARY_ERRORS as exc:
        raise _library_error(exc) from exc


def _build_layers(surface: Surface, groups: Sequence[Group]) -> trimesh.Trimesh:
    adds: list[Prism] = []
    cuts: list[Prism] = []
    kinds: list[tuple[str, int, Placement]] = []
    for texture, numbers, placements, patches, clip in groups:
        keep, kept, kept_patches, shapes = _clip_all(surface, placements, patches, clip)
        masks = None if clip is None else [clip[i] for i in keep]
        progress.step("footprints", 0, 1)
        prints = footprints(surface, kept, kept_patches, texture.min_gap, shapes, masks)
        progress.step("footprints", 1, 1)
        index = [numbers[i] for i in keep]
        named = [Footprint(tuple(index[k] for k in fp.members), fp.patch) for fp in prints]
        (adds if texture.kind == "bump" else cuts).extend(solids(surface, texture, named))
        kinds += [(texture.kind, i, p) for i, p in zip(index, kept, strict=True)]
    _refuse_bump_on_cut(surface, kinds)
    solid = surface_manifold(surface)
    status = solid.status()
    ops = [(p, op) for p, op in ((adds, m3d.OpType.Add), (cuts, m3d.OpType.Subtract)) if p]
    for k, (parts, op) in enumerate(ops):
        if status == m3d.Error.NoError:
            layers = [_pack_layer([parts[i] for i in layer]) for layer in _layers(parts)]
            progress.step("boolean", k, len(ops))
            solid = m3d.Manifold.batch_boolean([solid, *layers], op)
            status = solid.status()
    progress.step("boolean", len(ops), len(ops))
    if status != m3d.Error.NoError:
        raise BuildError(f"the textures could not be combined with the part ({status.name})")
    if solid.is_empty() or solid.volume() <= 0:
        raise BuildError(
            "the textures leave nothing of the part: the elements remove all of it. "
            "Use fewer or smaller elements."
        )
    return printable(solid)


def _refuse_bump_on_cut(surface: Surface, kinds: Sequence[tuple[str, int, Placement]]) -> None:
    """BuildError if a bump's footprint meets a cut's (``kinds``: (kind, number, placement)).

    The whole elements are compared (a clipped footprint is only smaller).
    """
    bumps = [(i, p) for k, i, p in kinds if k == "bump"]
    cuts = [(k, i, p) for k, i, p in kinds if k != "bump"]
    if not bumps or not cuts:
        return
    radius = max(p.element.radius * p.scale for _, _, p in kinds)
    tree = cKDTree(np.array([p.point for _, p in bumps]))
    near = tree.query_ball_point(np.array([p.point for _, _, p in cuts]), 2.0 * radius)
    for (kind, i, cut), found in zip(cuts, near, strict=True):
        for b in sorted(found):
            j, bump = bumps[b]
            reach = (cut.element.radius * cut.scale) + (bump.element.radius * bump.scale)
            if np.linalg.norm(cut.point - bump.point) > reach:
                continue
            mine = _geometry_in_chart(surface, cut, cut)
            if mine.intersects(_geometry_in_chart(surface, cut, bump)):
                raise BuildError(
                    f"element #{i + 1} ({kind}) overlaps element #{j + 1} (bump): a cut "
                    "under a bump would leave it hanging over the pocket. Move them apart "
                    "or give both the same texture."
                )


def texture_summary(texture: Texture) -> str:
    """'bump 0.6 mm' style label."""
    return texture.kind + " " + ", ".join(f"{k} {v:g} mm" for k, v in texture.params.items() if v)


__all__ = [
    "KINDS",
    "PARAMETERS",
    "Footprint",
    "RegionBoundary",
    "Texture",
    "build_layers",
    "build_solid",
    "clip_patch",
    "clip_shape",
    "footprints",
    "prism",
    "region_boundary",
]
