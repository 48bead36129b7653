"""Texture elements -> conforming solids -> one manifold3d boolean -> a printable solid.

Every element becomes a prism that follows the surface: its footprint patch (an exp-map
:class:`~tabby_widget.geodesic.Patch`) offset along the surface normals between two
heights. Placements whose footprints overlap, or come closer than ``min_gap``, are first
united in 2D in one shared chart (so no two prisms have coincident tops or floors, the
sliver trap of DESIGN.md section 3) and gaps narrower than ``min_gap`` are closed. Then all
prisms go into ONE ``Manifold.batch_boolean`` with the body: a union for bumps, a
difference for debossed marks, holes and hollows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import manifold3d as m3d
import numpy as np
import shapely
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ._checks import number
from .errors import BuildError
from .geodesic import Patch, in_chart, log_coords, map_patch
from .io import from_manifold, to_manifold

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
) -> list[Footprint]:
    """Group placements whose footprints overlap or nearly touch, and unite each group.

    Parameters
    ----------
    placements : sequence of Placement
    patches : sequence of Patch
      Each placement's own patch (in the same order).
    """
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
        gi = _geometry_in_chart(surface, placements[i], placements[i])
        gj = _geometry_in_chart(surface, placements[i], placements[j])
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
        parts = [_geometry_in_chart(surface, anchor, placements[k]) for k in members]
        united = shapely.unary_union(parts)
        if min_gap > 0:  # close slots narrower than the gap
            united = united.buffer(min_gap / 2, join_style="mitre").buffer(
                -min_gap / 2, join_style="mitre"
            )
        united = shapely.make_valid(united)
        x, y, _ = surface.tangent_frame(anchor.at, anchor.rotation)
        out.append(Footprint(tuple(members), map_patch(surface, anchor.at, x, y, united)))
    return out


def _geometry_in_chart(surface: Surface, anchor: Placement, other: Placement) -> shapely.Geometry:
    """``other``'s footprint, scaled and turned, in the plane chart of ``anchor``."""
    if other is anchor:
        return shapely.affinity.scale(
            other.element.geometry, anchor.scale, anchor.scale, origin=(0.0, 0.0)
        )
    x, y, _ = surface.tangent_frame(anchor.at, anchor.rotation)
    uv, jac = log_coords(surface, anchor.at, x, y, other.point)
    ox, _, _ = surface.tangent_frame(other.at, other.rotation)
    return in_chart(other.element.geometry, uv, jac, ox, other.scale)


# ---------------------------------------------------------------------- prisms
def prism(
    patch: Patch, low: np.ndarray, high: np.ndarray, hidden: str | None = None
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

    Returns
    -------
    vertices : (2n, 3) float
      Floor vertices first, then top vertices.
    faces : (f, 3) int
      Outward-wound triangles.
    """
    n = len(patch.points)
    floor = patch.points + low[:, None] * patch.normals
    top = patch.points + high[:, None] * patch.normals
    floor_tri = patch.cap if hidden == "floor" else patch.triangles
    top_tri = patch.cap if hidden == "top" else patch.triangles
    a, b = patch.boundary[:, 0], patch.boundary[:, 1]
    walls = np.concatenate([np.stack([a, b, b + n], 1), np.stack([a, b + n, a + n], 1)])
    faces = np.concatenate([top_tri + n, floor_tri[:, ::-1], walls])
    return np.concatenate([floor, top]), faces


def offsets(
    surface: Surface, texture: Texture, patch: Patch, label: str
) -> tuple[np.ndarray, np.ndarray]:
    """Floor and top offsets (n,) of a footprint's solid for ``texture``.

    Raises :class:`BuildError` when the wall under the element cannot take the texture
    (a deboss that would break through, a hole through a wall thicker than its depth, a
    hollow that does not fit).
    """
    n = len(patch.points)
    kind, p = texture.kind, texture.params
    if kind == "bump":
        # only the sink into the body depends on the wall: a sample of rays is enough
        probe = np.r_[np.unique(patch.boundary)[::4], np.argmin((patch.uv**2).sum(axis=1))]
        wall = surface.thickness(patch.points[probe], patch.normals[probe])
        h = float(p["height"])  # type: ignore[arg-type]
        sink = min(max(0.3 * h, 0.02), 0.45 * float(wall.min()))
        return np.full(n, -sink), np.full(n, h)
    wall = surface.thickness(patch.points, patch.normals)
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
        if not np.isfinite(thickest) or thickest > d:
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


#: Which side of each kind's solid nobody sees (see :func:`prism`).
HIDDEN_SIDE = {"bump": "floor", "deboss": "top"}

#: A closed triangle mesh: vertices (n, 3) float, faces (m, 3) int.
Prism = tuple[np.ndarray, np.ndarray]


def solids(surface: Surface, texture: Texture, prints: Sequence[Footprint]) -> list[Prism]:
    """One closed prism per footprint, for ``texture``."""
    out = []
    for fp in prints:
        label = "element #" + ", #".join(str(k + 1) for k in fp.members)
        low, high = offsets(surface, texture, fp.patch, label)
        out.append(prism(fp.patch, low, high, HIDDEN_SIDE.get(texture.kind)))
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
        solid = body
    else:
        layers = [_pack_layer([parts[i] for i in layer]) for layer in _layers(parts)]
        op = m3d.OpType.Add if texture.kind == "bump" else m3d.OpType.Subtract
        solid = m3d.Manifold.batch_boolean([body, *layers], op)
    if solid.status() != m3d.Error.NoError or solid.is_empty() or solid.volume() <= 0:
        raise BuildError(f"the boolean failed ({solid.status().name})")
    return from_manifold(solid)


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
    counts = np.cumsum([0] + [len(v) for v, _ in parts])
    v = np.concatenate([v for v, _ in parts])
    f = np.concatenate([f + off for (_, f), off in zip(parts, counts[:-1], strict=True)])
    man = m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
    if man.status() != m3d.Error.NoError:
        raise BuildError(f"an element solid is not closed ({man.status().name})")
    return man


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
) -> trimesh.Trimesh:
    """The textured solid: watertight and a volume, or :class:`BuildError`.

    manifold3d guarantees a closed, consistently wound result when its status is clean,
    so no second (and as slow as the boolean) check runs here; exports read their file
    back and check it in full (:func:`tabby_widget.io.write_solid`).
    """
    prints = footprints(surface, placements, patches, texture.min_gap)
    return combine(surface, texture, solids(surface, texture, prints))


def build_layers(
    surface: Surface,
    groups: Sequence[tuple[Texture, Sequence[int], Sequence[Placement], Sequence[Patch]]],
) -> trimesh.Trimesh:
    """The solid of a design whose placements have different textures (textures per layer).

    Each group's footprints are merged as in :func:`build_solid` (with its own
    ``min_gap``); then every bump solid is united with the body in ONE batch boolean and
    every cutter (deboss, hole, hollow) is subtracted from that in ONE more, so a mixed
    design costs two booleans whatever the number of groups.

    Parameters
    ----------
    groups : sequence of (Texture, indices, placements, patches)
      The placements that share one texture, with their indices in the whole design
      (for messages) and their patches; a placement belongs to one group only.

    Raises
    ------
    BuildError
      As :func:`build_solid`, or a bump that overlaps a cut (deboss, hole, hollow) of
      another element: the cut would leave an overhang of bump over a pocket, so the
      two must be apart (or share a texture).
    """
    adds: list[Prism] = []
    cuts: list[Prism] = []
    kinds: list[tuple[str, int, Placement]] = []
    for texture, index, placements, patches in groups:
        prints = footprints(surface, placements, patches, texture.min_gap)
        named = [Footprint(tuple(index[k] for k in fp.members), fp.patch) for fp in prints]
        (adds if texture.kind == "bump" else cuts).extend(solids(surface, texture, named))
        kinds += [(texture.kind, i, p) for i, p in zip(index, placements, strict=True)]
    _refuse_bump_on_cut(surface, kinds)
    solid = surface_manifold(surface)
    for parts, op in ((adds, m3d.OpType.Add), (cuts, m3d.OpType.Subtract)):
        if parts:
            layers = [_pack_layer([parts[i] for i in layer]) for layer in _layers(parts)]
            solid = m3d.Manifold.batch_boolean([solid, *layers], op)
    if solid.status() != m3d.Error.NoError or solid.is_empty() or solid.volume() <= 0:
        raise BuildError(f"the boolean failed ({solid.status().name})")
    return from_manifold(solid)


def _refuse_bump_on_cut(surface: Surface, kinds: Sequence[tuple[str, int, Placement]]) -> None:
    """BuildError if a bump's footprint meets a cut's (``kinds``: (kind, index, placement))."""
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
                    "under a bump would leave an overhang. Move them apart or give both "
                    "the same texture."
                )


def texture_summary(texture: Texture) -> str:
    """'bump 0.6 mm' style label."""
    return texture.kind + " " + ", ".join(f"{k} {v:g} mm" for k, v in texture.params.items() if v)


__all__ = [
    "KINDS",
    "PARAMETERS",
    "Footprint",
    "Texture",
    "build_layers",
    "build_solid",
    "footprints",
    "prism",
]
