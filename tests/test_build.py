"""Geometry facts about built textures: watertight, volume, genus, shells, wall thickness."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.build import build_solid, clip_shape, footprints, solids
from tests.conftest import place_grid

CASES = [("plate", "top"), ("grip", "side"), ("sphere", "ball"), ("cone", "side")]
R = 1.5  # element radius (mm)
SPACING = 5.0


def _solid_ok(mesh: trimesh.Trimesh) -> None:
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.is_volume


def _footprint_area(design: tw.Design) -> float:
    return sum(design.patch(p).area for p in design.placements)


@pytest.mark.parametrize(("name", "where"), CASES)
def test_bumps_add_nine_elements_volume(
    request: pytest.FixtureRequest, name: str, where: str
) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    design = tw.Design(surface)
    place_grid(design, tw.Element.circle(radius=R), where, SPACING)
    design.texture(kind="bump", height=0.6)
    solid = design.build()
    _solid_ok(solid)
    added = solid.volume - surface.mesh.volume
    expected = _footprint_area(design) * 0.6
    assert added == pytest.approx(expected, rel=0.05)
    assert added == pytest.approx(9 * np.pi * R**2 * 0.6, rel=0.05)
    # nine separate bumps: the body is still one piece of genus of the base
    assert len(solid.split(only_watertight=False)) == 1


@pytest.mark.parametrize(("name", "where"), CASES)
def test_deboss_removes_nine_elements_volume(
    request: pytest.FixtureRequest, name: str, where: str
) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    design = tw.Design(surface)
    place_grid(design, tw.Element.circle(radius=R), where, SPACING)
    design.texture(kind="deboss", depth=0.8)
    solid = design.build()
    _solid_ok(solid)
    removed = surface.mesh.volume - solid.volume
    assert removed == pytest.approx(_footprint_area(design) * 0.8, rel=0.05)
    assert solid.euler_number == surface.mesh.euler_number


@pytest.mark.parametrize(
    ("name", "where"),
    [("plate", "top"), ("grip", "side"), ("ball_shell", "ball"), ("lampshade", "side")],
)
def test_holes_change_genus_by_their_number(
    request: pytest.FixtureRequest, name: str, where: str
) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    design = tw.Design(surface)
    place_grid(design, tw.Element.circle(radius=R), where, SPACING)
    design.texture(kind="hole", depth=4.0)
    solid = design.build()
    _solid_ok(solid)
    # every through-hole lowers the Euler characteristic of the boundary by 2 (one handle)
    assert solid.euler_number == surface.mesh.euler_number - 2 * 9
    assert solid.volume < surface.mesh.volume


def test_hole_refused_where_the_wall_is_thicker_than_the_depth(sphere: tw.Surface) -> None:
    design = tw.Design(sphere)
    place_grid(design, tw.Element.circle(radius=R), "ball", SPACING)
    design.texture(kind="hole", depth=4.0)
    with pytest.raises(tw.BuildError, match=r"thick, more than the hole depth 4 mm\. Pass depth="):
        design.build()


@pytest.mark.parametrize(
    ("name", "where"), [("plate", "top"), ("sphere", "ball"), ("lampshade", "side")]
)
def test_hollow_adds_one_inner_shell_per_element(
    request: pytest.FixtureRequest, name: str, where: str
) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    design = tw.Design(surface)
    place_grid(design, tw.Element.circle(radius=R), where, SPACING)
    t = 0.5
    design.texture(kind="hollow", thickness=t)
    solid = design.build()
    _solid_ok(solid)
    shells = solid.split(only_watertight=False)
    assert len(shells) == 1 + 9
    outer = max(shells, key=lambda s: abs(s.volume))
    for cavity in shells:
        if cavity is outer:
            continue
        assert cavity.volume < 0  # an inward-facing void
        # the cavity's roof (its vertices nearest the outside) sits t below the surface
        _, dist, _ = trimesh.proximity.closest_point(surface.mesh, cavity.vertices)
        roof = np.sort(dist)[: len(dist) // 4]
        assert np.median(roof) == pytest.approx(t, rel=0.10)
        assert dist.min() == pytest.approx(t, rel=0.10)


def test_overlapping_elements_give_a_watertight_stl(plate: tw.Surface, tmp_path) -> None:
    design = tw.Design(plate)
    top = plate.vertices[:, 2].max()
    star = tw.Element.star(points=5, outer=2.0, inner=0.9)
    design.place(star, at=(0.0, 0.0, top))
    for k in range(1, 6):  # a chain of stars each overlapping the last, two at coincident tops
        design.paste(at=(1.3 * k, 0.4 * (k % 2), top), rotation=17.0 * k)
    design.paste(at=(0.0, 0.0, top), rotation=36.0)  # exactly on top of the first, turned
    design.texture(kind="bump", height=0.8)
    out = design.export(tmp_path / "stars.stl")
    back = trimesh.load(out, process=False)
    assert isinstance(back, trimesh.Trimesh)
    back.merge_vertices()
    assert back.is_watertight and back.is_winding_consistent and back.volume > 0
    # united first: one raised island, so the plate stays a single genus-0 body
    assert back.euler_number == 2
    assert len(back.split(only_watertight=False)) == 1


def test_nearly_touching_elements_are_merged_and_the_slot_closed(plate: tw.Surface) -> None:
    from tabby_widget.build import footprints

    design = tw.Design(plate)
    top = plate.vertices[:, 2].max()
    disc = tw.Element.circle(radius=2.0)
    design.place(disc, at=(0.0, 0.0, top))
    design.paste(at=(4.1, 0.0, top))  # 0.1 mm apart, under the default 0.3 mm minimum gap
    design.paste(at=(12.0, 0.0, top))  # well apart
    patches = [design.patch(p) for p in design.placements]
    prints = footprints(plate, design.placements, patches, min_gap=0.3)
    assert [fp.members for fp in prints] == [(0, 1), (2,)]
    merged = prints[0].patch
    # one outline: the 0.1 mm slot between the discs was filled, not left as a hair-thin wall
    assert merged.area > patches[0].area + patches[1].area
    edges = merged.boundary
    assert len(np.unique(edges)) == len(edges)  # a single closed loop
    design.texture(kind="deboss", depth=0.5)
    _solid_ok(design.build())


def test_empty_design_builds_the_body(grip: tw.Surface) -> None:
    solid = tw.Design(grip).build()
    _solid_ok(solid)
    # built solids carry float32 coordinates (what STL stores): equal up to that rounding
    assert np.array_equal(solid.vertices, solid.vertices.astype(np.float32))
    assert solid.volume == pytest.approx(grip.mesh.volume, rel=1e-6)


def test_build_is_deterministic(grip: tw.Surface) -> None:
    a, b = tw.Design(grip), tw.Design(grip)
    for d in (a, b):
        place_grid(d, tw.Element.star(), "side", 4.0)
        d.texture(kind="bump", height=0.5)
    sa, sb = a.build(), b.build()
    assert np.array_equal(sa.vertices, sb.vertices) and np.array_equal(sa.faces, sb.faces)


def _four_holes_through_the_ball(sphere: tw.Surface) -> tw.Design:
    design = tw.Design(sphere)
    r = float(np.linalg.norm(sphere.vertices, axis=1).max())
    for k, a in enumerate(np.radians([0.0, 50.0, 100.0, 150.0])):
        at = (r * np.cos(a), r * np.sin(a), 0.3 * r)
        if k == 0:
            design.place(tw.Element.circle(radius=R), at=at)
        else:
            design.paste(at=at)
    design.texture(kind="hole", depth=2.2 * r)
    return design


def test_hole_cutters_through_a_ball_are_straight(sphere: tw.Surface) -> None:
    # along the vertex normals the cutter's floor passed the ball's centre, where the
    # normals cross, and came out inside out (the boolean then ran for minutes)
    design = _four_holes_through_the_ball(sphere)
    patches = [design.patch(p) for p in design.placements]
    prints = footprints(sphere, design.placements, patches, 0.3)
    for fp, (v, f) in zip(prints, solids(sphere, design.texture_settings, prints), strict=True):
        cutter = trimesh.Trimesh(v, f, process=False)
        assert cutter.is_watertight and cutter.is_winding_consistent
        n = len(fp.patch.points)
        floor = trimesh.Trimesh(v[:n], fp.patch.triangles[:, ::-1], process=False)
        axis = fp.patch.normals.mean(axis=0)
        assert (floor.face_normals @ axis < 0).all()  # the floor faces away from the top
        depth = np.linalg.norm(v[:n] - fp.patch.points, axis=1)
        assert depth.min() > 2 * 0.95 * np.linalg.norm(fp.patch.points, axis=1).min()
        # at least the straight tube under the footprint (plus what sticks out on top)
        assert cutter.volume > 0.95 * fp.patch.plane_area * depth.mean()


def test_four_holes_through_a_solid_ball(sphere: tw.Surface) -> None:
    solid = _four_holes_through_the_ball(sphere).build()
    _solid_ok(solid)
    # four straight tunnels meeting at the centre: 8 openings, genus 2 * 4 - 1
    assert solid.euler_number == 2 - 2 * 7


@pytest.fixture(scope="module")
def cube() -> tw.Surface:
    """A 20 x 20 x 10 box, subdivided to 1 mm edges (sharp 90 degree creases)."""
    box = trimesh.creation.box((20.0, 20.0, 10.0))
    v, f = trimesh.remesh.subdivide_to_size(box.vertices, box.faces, max_edge=1.0)
    return tw.Surface(trimesh.Trimesh(v, f))


def test_clipped_footprint_stays_on_its_face(cube: tw.Surface) -> None:
    top = cube.face_normals[:, 2] > 0.99
    design = tw.Design(cube)
    p = design.place(tw.Element.circle(radius=2.0), at=(9.0, 0.0, 5.0))  # 1 mm from the crease
    patch = design.patch(p)
    assert patch.points[:, 0].max() == pytest.approx(10.0)  # whole, it bends over the crease
    shape = clip_shape(cube, p, patch, top)
    assert shape is not None
    # the circle less the segment beyond the crease, 1 mm from the centre
    expected = np.pi * 4.0 - (4.0 * np.arccos(0.5) - np.sqrt(3.0))
    assert shape.area == pytest.approx(expected, rel=0.02)
    texture = tw.build.Texture.make("bump", height=0.6)
    solid = build_solid(cube, [p], [patch], texture, clip=[top])
    _solid_ok(solid)
    assert solid.vertices[:, 0].max() <= 10.0  # nothing on the neighbouring face
    assert solid.volume - cube.mesh.volume == pytest.approx(shape.area * 0.6, rel=0.02)
    whole = build_solid(cube, [p], [patch], texture)
    assert whole.vertices[:, 0].max() > 10.5  # unclipped, the bump wraps over the crease


def test_fill_clip_pattern_builds_within_its_face(cube: tw.Surface) -> None:
    design = tw.Design(cube)
    design.place(tw.Element.circle(radius=1.2), at=(0.0, 0.0, 5.0))
    design.paste(at=(3.0, 0.0, 5.0))
    design.paste(at=(0.0, 3.0, 5.0))
    design.accept()
    kept = len(design.placements)
    assert design.pattern is not None
    design.pattern.update(fill="clip")
    assert len(design.placements) > kept  # elements over the edges are kept, to be clipped
    solid = design.build()
    _solid_ok(solid)
    lo, hi = solid.vertices.min(axis=0), solid.vertices.max(axis=0)
    assert np.all(np.abs(lo[:2]) <= 10.0) and np.all(hi[:2] <= 10.0)  # no bump on a side
    assert hi[2] == pytest.approx(5.6, abs=1e-6)
    assert lo[2] == pytest.approx(-5.0, abs=1e-6)
