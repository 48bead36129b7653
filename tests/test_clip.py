"""fill='clip' at a region's boundary: footprints centred on it, or microns from it.

The clipped patch is the placed patch cut on the surface, so a placement anywhere in the
region (on its rim, or a micron on either side of it) builds, and nothing of its piece
lies outside the region: every vertex is on a region face, and no bump rises over the
neighbouring face beyond the lean of the part's own normals.
"""

from __future__ import annotations

import igl
import numpy as np
import pytest
import shapely
import trimesh

import tabby_widget as tw
from tabby_widget.build import (
    CLIP_MARGIN,
    Texture,
    _clip_all,
    build_solid,
    clip_patch,
    footprints,
)
from tabby_widget.geodesic import Patch

HEIGHT = 0.6
BUMP = Texture.make("bump", height=HEIGHT)
RIM = 30.0  # the grip's end caps are the planes z = +-30; its side is r = 15


def _solid_ok(mesh: trimesh.Trimesh) -> None:
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume


@pytest.fixture(scope="module")
def side(grip: tw.Surface) -> np.ndarray:
    """The grip's outer side (r = 15), without the caps and the bore."""
    r = np.linalg.norm(grip.face_centers[:, :2], axis=1)
    return (np.abs(grip.face_normals[:, 2]) < 0.5) & (r > 14.0)


def _lean(surface: tw.Surface, mask: np.ndarray) -> float:
    """The largest upward (+z) component of the region's corner normals: how far a
    bump's top may lean over the cap per mm of height, by the mesh's own faceting."""
    return float(surface.corner_normals[mask][..., 2].max())


def _on_region(surface: tw.Surface, mask: np.ndarray, patch: Patch) -> None:
    """Every vertex of ``patch`` on a face of ``mask`` (by its face, and in space)."""
    assert mask[patch.faces].all()
    d2, _, _ = igl.point_mesh_squared_distance(patch.points, surface.vertices, surface.faces[mask])
    assert np.sqrt(d2.max()) <= 1e-6 * surface.scale


def _above(solid: trimesh.Trimesh, z: float) -> float:
    """Volume of the solid above the plane at height ``z``."""
    if solid.vertices[:, 2].max() <= z:
        return 0.0
    return float(
        trimesh.intersections.slice_mesh_plane(solid, [0, 0, 1], [0, 0, z], cap=True).volume
    )


def _nothing_on_the_cap(
    surface: tw.Surface, mask: np.ndarray, solid: trimesh.Trimesh, pieces: int, size: float
) -> None:
    """Nothing of the bumps over the cap z = 30 but the lean of the normals: the top rises
    at most ``HEIGHT * lean`` above it, over at most ``pieces`` rims of ``size`` mm."""
    rise = HEIGHT * _lean(surface, mask)
    assert solid.vertices[:, 2].max() <= RIM + rise + 1e-9
    assert _above(solid, RIM) <= pieces * size * HEIGHT * rise


def _piece(
    surface: tw.Surface, placement: tw.Placement, patch: Patch, mask: np.ndarray
) -> tuple[Patch, shapely.Geometry]:
    """:func:`clip_patch`'s cut of a footprint that is partly inside ``mask``."""
    cut = clip_patch(surface, placement, patch, mask)
    assert cut is not None  # not wholly inside
    piece, shape = cut
    assert piece is not None  # nor wholly outside
    return piece, shape


@pytest.mark.slow
def test_grip_clip_grid_builds_at_the_rim(grip: tw.Surface) -> None:
    # the grid of bench_task's "grip 2.5 mm" case: place, paste right, paste below, accept
    design = tw.Design(grip)
    first = design.place(tw.Element.circle(radius=0.8), at=(15.0, 0.0, 0.0))
    x, y, _ = grip.tangent_frame(first.at)
    right, below = grip.exp_map(first.at, x, y, np.array([[2.5, 0.0], [0.0, -2.5]]))[0]
    design.paste(at=right)
    design.paste(at=below)
    design.accept()
    assert design.pattern is not None
    design.pattern.update(fill="clip")
    design.texture(kind="bump", height=HEIGHT)
    z = np.array([p.point[2] for p in design.placements])
    assert (np.abs(np.abs(z) - RIM) < 5e-3).sum() >= 6  # centred microns from the rim
    mask = design.pattern.region.mask
    patches = [design.patch(p) for p in design.placements]
    _, _, pieces, shapes = _clip_all(grip, design.placements, patches, [mask] * len(patches))
    clipped = [k for k, s in enumerate(shapes) if s is not None]
    assert len(clipped) >= 6
    for k in clipped:
        _on_region(grip, mask, pieces[k])
    solid = design.build()
    _solid_ok(solid)
    assert solid.vertices[:, 2].min() >= -RIM - HEIGHT * _lean(grip, mask) - 1e-9
    _nothing_on_the_cap(grip, mask, solid, len(clipped), 1.6)


@pytest.mark.parametrize(
    "at",
    [
        (15.0, 0.0, RIM),  # on the rim
        (15.0, 0.0, RIM - 1.5e-3),  # 1.5 um below it, on the side
        (15.0, 0.0, RIM - 1e-9),
        (15.0 - 1.5e-3, 0.0, RIM),  # 1.5 um from it on the cap: centred outside the region
    ],
)
def test_a_dot_centred_at_the_rim_stops_at_the_crease(
    grip: tw.Surface, side: np.ndarray, at: tuple[float, float, float]
) -> None:
    design = tw.Design(grip)
    p = design.place(tw.Element.circle(radius=0.8), at=at)
    patch = design.patch(p)
    assert (~side[patch.faces]).sum() > len(patch.points) // 4  # whole, it bends onto the cap
    piece, shape = _piece(grip, p, patch, side)
    _on_region(grip, side, piece)
    assert piece.points[:, 2].max() < RIM - 0.5 * CLIP_MARGIN * 1.6  # the margin inside
    geom = p.element.geometry
    if side[p.at.face]:  # the chart's v is world z on the side: the circle below the cut
        edge = RIM - CLIP_MARGIN * 1.6 - p.point[2]
        expected = shapely.intersection(geom, shapely.box(-2.0, -2.0, 2.0, edge)).area
        assert piece.area == pytest.approx(expected, rel=1e-3)
    assert shape.area == pytest.approx(piece.plane_area, rel=1e-9)
    solid = build_solid(grip, [p], [patch], BUMP, clip=[side])
    _solid_ok(solid)
    _nothing_on_the_cap(grip, side, solid, 1, 1.6)
    # the bump over its piece of the side: area x height, widened by the radius (15)
    added = solid.volume - grip.mesh.volume
    assert added == pytest.approx(piece.area * HEIGHT * (1 + HEIGHT / 30.0), rel=3e-3)


def test_dots_all_round_the_rim_build(grip: tw.Surface, side: np.ndarray) -> None:
    design = tw.Design(grip)
    rise = HEIGHT * _lean(grip, side)
    for a in np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False):
        p = design.place(tw.Element.circle(radius=0.8), at=(15 * np.cos(a), 15 * np.sin(a), RIM))
        solid = build_solid(grip, [p], [design.patch(p)], BUMP, clip=[side])
        assert solid.is_watertight
        assert solid.vertices[:, 2].max() <= RIM + rise + 1e-9, f"at {a:.3f} rad"


@pytest.mark.parametrize(("dz", "gap"), [(0.0, 1.2), (1.5e-3, 1.2), (-1.5e-3, 1.7)])
def test_merged_clipped_dots_at_the_rim_are_cut_once(
    grip: tw.Surface, side: np.ndarray, dz: float, gap: float
) -> None:
    design = tw.Design(grip)
    dots = [
        design.place(
            tw.Element.circle(radius=0.8),
            at=(15 * np.cos(k * gap / 15), 15 * np.sin(k * gap / 15), RIM + dz),
        )
        for k in range(2)
    ]
    patches = [design.patch(p) for p in dots]
    _, kept, pieces, shapes = _clip_all(grip, dots, patches, [side, side])
    prints = footprints(grip, kept, pieces, BUMP.min_gap, shapes, [side, side])
    assert len(prints) == 1 and prints[0].members == (0, 1)  # overlapping, or under min_gap
    _on_region(grip, side, prints[0].patch)
    solid = build_solid(grip, dots, patches, BUMP, clip=[side, side])
    _solid_ok(solid)
    _nothing_on_the_cap(grip, side, solid, 2, 1.6)


@pytest.fixture(scope="module")
def box() -> tw.Surface:
    """A 20 x 20 x 10 box, subdivided to 1 mm edges (sharp 90 degree creases)."""
    mesh = trimesh.creation.box((20.0, 20.0, 10.0))
    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=1.0)
    return tw.Surface(trimesh.Trimesh(v, f))


@pytest.mark.parametrize(
    ("at", "radius", "rel"),
    [
        ((10.0, 0.3, 5.0), 2.0, 1e-3),  # on the crease x = 10
        ((10.0 - 1e-6, 0.0, 5.0), 2.0, 1e-3),  # a micron inside it
        # over the box's corner: the patch triangle holding the region's corner is cut
        # along one line (the distance is linear in it), which chamfers the corner
        ((9.4, 9.3, 5.0), 1.0, 1e-2),
    ],
)
def test_box_top_pieces_end_at_the_crease(
    box: tw.Surface, at: tuple[float, float, float], radius: float, rel: float
) -> None:
    top = box.face_normals[:, 2] > 0.99
    design = tw.Design(box)
    p = design.place(tw.Element.circle(radius=radius), at=at)
    patch = design.patch(p)
    piece, _ = _piece(box, p, patch, top)
    _on_region(box, top, piece)
    solid = build_solid(box, [p], [patch], BUMP, clip=[top])
    _solid_ok(solid)
    assert np.all(solid.vertices[:, :2] <= 10.0 + 1e-9)  # nothing on a side
    # on the flat top the bump is exactly its piece times the height
    assert solid.volume - box.mesh.volume == pytest.approx(piece.area * HEIGHT, rel=1e-6)
    # the piece is the circle less what lies beyond the cut, the margin inside the crease
    edge = 10.0 - CLIP_MARGIN * 2 * radius
    world = shapely.affinity.translate(p.element.geometry, p.point[0], p.point[1])
    expected = shapely.intersection(world, shapely.box(-20.0, -20.0, edge, edge)).area
    assert piece.area <= expected * (1 + 1e-9)
    assert piece.area == pytest.approx(expected, rel=rel)


def test_a_smooth_region_boundary_cuts_on_its_faces(sphere: tw.Surface) -> None:
    upper = sphere.face_centers[:, 2] > 0.0  # no crease: a line of edges round the equator
    r = float(np.linalg.norm(sphere.vertices, axis=1).max())
    design = tw.Design(sphere)
    p = design.place(tw.Element.circle(radius=1.5), at=(r, 0.0, 0.0))
    patch = design.patch(p)
    piece, _ = _piece(sphere, p, patch, upper)
    _on_region(sphere, upper, piece)
    assert 0.3 * patch.area < piece.area < 0.7 * patch.area
    solid = build_solid(sphere, [p], [patch], BUMP, clip=[upper])
    _solid_ok(solid)


def test_a_region_holding_every_footprint_changes_no_byte(grip: tw.Surface) -> None:
    design = tw.Design(grip)
    dots = [design.place(tw.Element.circle(radius=0.8), at=(15.0, 0.0, z)) for z in (-5, 0, 5)]
    patches = [design.patch(p) for p in dots]
    everything = np.ones(len(grip.faces), dtype=bool)
    plain = build_solid(grip, dots, patches, BUMP)
    clipped = build_solid(grip, dots, patches, BUMP, clip=[everything] * 3)
    assert np.array_equal(plain.vertices, clipped.vertices)
    assert np.array_equal(plain.faces, clipped.faces)


@pytest.mark.parametrize(
    ("kind", "params"), [("deboss", {"depth": 0.5}), ("hollow", {"thickness": 0.6})]
)
def test_cuts_centred_at_the_rim_measure_the_wall_under_their_piece(
    grip: tw.Surface, side: np.ndarray, kind: str, params: dict[str, float]
) -> None:
    # re-bent, a piece put a vertex on the cap's edge, whose ray (down, along the side)
    # measured a 0.11 mm wall: the deboss and the hollow were refused
    design = tw.Design(grip)
    dots = [
        design.place(tw.Element.circle(radius=0.8), at=(15 * np.cos(a), 15 * np.sin(a), RIM - dz))
        for a, dz in [(0.0, 0.0), (0.5, 1.5e-3), (1.0, -1.5e-3)]
    ]
    patches = [design.patch(p) for p in dots]
    texture = Texture.make(kind, **params)
    solid = build_solid(grip, dots, patches, texture, clip=[side] * 3)
    _solid_ok(solid)
    if kind == "deboss":  # each pocket its piece deep, narrowing inwards on the radius 15
        pieces = [_piece(grip, p, patch, side)[0] for p, patch in zip(dots, patches, strict=True)]
        depth = params["depth"]
        removed = sum(piece.area for piece in pieces) * depth * (1 - depth / 30.0)
        assert grip.mesh.volume - solid.volume == pytest.approx(removed, rel=3e-3)
