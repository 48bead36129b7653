"""The sketch pad, driven without a pointer: strokes, symmetry, holes, grid, undo, replay."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from shapely import affinity

import tabby_widget as tw
from tabby_widget.sketch import CANVAS_PIXELS, SketchPad, chaikin


def circle(r: float, n: int = 64, centre: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def spike() -> np.ndarray:
    """One tip of a star drawn as a stroke: a thin wedge from near the centre to (0, 6)."""
    return np.array([[-1.2, 0.0], [0.0, 6.0], [1.2, 0.0], [0.0, -0.8]])


def _holes(g) -> int:
    return sum(len(p.interiors) for p in getattr(g, "geoms", [g]))


def test_five_fold_symmetry_gives_a_five_fold_element() -> None:
    pad = SketchPad(symmetry=5, grid=0.05)
    el = pad.add_stroke(spike())
    g = el.geometry
    c = g.centroid
    turned = affinity.rotate(g, 72.0, origin=c)
    assert shapely.symmetric_difference(g, turned).area < 0.01 * g.area
    off = affinity.rotate(g, 36.0, origin=c)  # and it is not rotationally trivial
    assert shapely.symmetric_difference(g, off).area > 0.2 * g.area
    assert isinstance(el, tw.Element) and g.is_valid


def test_mirror_makes_a_mirror_symmetric_element() -> None:
    pad = SketchPad(mirror=True, grid=None)
    el = pad.add_polygon([[1.0, 0.0], [5.0, 1.0], [2.0, 4.0]])
    g = pad.geometry
    flipped = affinity.scale(g, -1.0, 1.0, origin=(0.0, 0.0))
    assert shapely.symmetric_difference(g, flipped).area < 1e-9
    assert el.area == pytest.approx(2 * 0.5 * abs(4 * 4 - 1 * 1), rel=1e-9)


def test_a_shape_inside_a_shape_is_a_hole() -> None:
    pad = SketchPad(grid=0.1)
    outer = pad.add_stroke(circle(6.0))
    inner = pad.add_stroke(circle(2.0, centre=(1.0, 0.5)))
    assert _holes(outer.geometry) == 0 and _holes(inner.geometry) == 1
    assert inner.area == pytest.approx(outer.area - np.pi * 2.0**2, rel=0.03)
    beside = pad.add_polygon([[7.0, -1.0], [9.0, -1.0], [9.0, 1.0], [7.0, 1.0]])  # overlaps: added
    assert beside.area > inner.area


def test_snap_puts_every_vertex_on_the_grid() -> None:
    for grid, symmetry, mirror in ((0.5, 1, False), (0.2, 4, True), (0.25, 2, False)):
        pad = SketchPad(grid=grid, symmetry=symmetry, mirror=mirror)
        pad.add_stroke(circle(4.3, n=37, centre=(2.07, 0.11)))  # off-centre: copies overlap
        pad.add_polygon([[0.33, 0.31], [1.17, 0.4], [0.9, 1.23]])
        xy = shapely.get_coordinates(pad.geometry) / grid
        np.testing.assert_allclose(xy, np.round(xy), atol=1e-9)
        assert pad.element is not None and shapely.is_valid(pad.element.geometry)


def test_undo_and_clear_restore_earlier_results() -> None:
    pad = SketchPad()
    first = pad.add_stroke(circle(5.0))
    pad.add_stroke(circle(1.0))
    assert pad.element != first
    assert pad.undo() == first
    pad.clear()
    assert pad.element is None and pad.strokes == []
    assert pad.undo() == first
    pad.undo()
    with pytest.raises(tw.ElementError, match="nothing to undo"):
        pad.undo()


def test_self_intersecting_stroke_is_repaired_and_reported() -> None:
    pad = SketchPad(grid=0.1)
    t = np.linspace(0.0, 2.0 * np.pi, 80, endpoint=False)
    eight = np.column_stack([6.0 * np.sin(t), 3.0 * np.sin(2 * t)])  # crosses at the centre
    el = pad.add_stroke(eight)
    assert el.geometry.is_valid and el.area > 0
    assert len(getattr(el.geometry, "geoms", [el.geometry])) == 2
    assert any("crossed itself" in note for note in pad.report)


def test_bad_strokes_are_refused_and_leave_the_pad_unchanged() -> None:
    pad = SketchPad()
    before = pad.add_stroke(circle(3.0))
    with pytest.raises(tw.ElementError, match="no area"):
        pad.add_stroke([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    with pytest.raises(tw.ElementError, match="at least 3"):
        pad.add_polygon([[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(tw.ElementError, match="finite"):
        pad.add_stroke([[0.0, 0.0], [np.nan, 1.0], [2.0, 0.0]])
    assert pad.element == before and len(pad.strokes) == 1


def test_tiny_features_are_dropped_and_reported() -> None:
    pad = SketchPad(grid=0.1, min_feature=0.5)
    pad.add_stroke(circle(5.0))
    el = pad.add_polygon([[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2]])  # a 0.04 mm^2 hole
    assert _holes(el.geometry) == 0
    assert any("filled a hole" in note for note in pad.report)


def test_strokes_replay_exactly_and_the_record_reads_back() -> None:
    pad = SketchPad(symmetry=4, grid=0.25)
    pad.add_stroke(spike())
    pad.add_stroke(circle(0.8))
    state = json.loads(json.dumps(pad.to_dict()))
    again = SketchPad.from_dict(state)
    assert again.element == pad.element and again.strokes == pad.strokes
    assert SketchPad.from_strokes(pad.strokes, **pad.settings()).element == pad.element
    assert pad.element is not None
    assert tw.Element.from_dict(pad.element.to_dict()) == pad.element


def test_pointer_events_feed_the_same_path_as_add_stroke() -> None:
    pytest.importorskip("ipycanvas")
    pad = SketchPad(size=20.0)
    assert pad.widget is not None  # builds the canvas
    seen: list = []
    pad.on_change(seen.append)
    px = circle(4.0) * (CANVAS_PIXELS / 20.0) * [1, -1] + CANVAS_PIXELS / 2.0
    pad._on_down(*px[0])
    for p in px[1:]:
        pad._on_move(*p)
    pad._on_up(*px[0])
    scripted = SketchPad(size=20.0)
    scripted.add_stroke(np.vstack([circle(4.0), circle(4.0)[:1]]))
    assert pad.element == scripted.element and seen == [pad.element]
    pad.mode = "polygon"
    for x, y in [(100, 100), (300, 100), (300, 300), (101, 101)]:  # the last closes it
        pad._on_down(x, y)
    assert len(pad.strokes) == 2 and pad.strokes[1]["kind"] == "polygon"
    assert len(pad.strokes[1]["points"]) == 3


def test_chaikin_rounds_a_square_towards_its_inscribed_shape() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    smooth = chaikin(square, passes=3)
    assert len(smooth) == 32
    assert 0.8 < shapely.Polygon(smooth).area < 1.0


def test_a_sketched_star_with_a_hole_builds_as_a_bump() -> None:
    pad = SketchPad(symmetry=5, grid=0.1)
    pad.add_stroke(spike())
    star = pad.add_stroke(circle(0.5))  # inside: a hole at the centre
    assert _holes(star.geometry) == 1
    design = tw.Design(tw.Surface(tw.samples.plate(width=20.0, depth=20.0, resolution=1.0)))
    design.place(star, at=(0.0, 0.0, 1.5))
    design.texture(kind="bump", height=0.5)
    solid = design.build()
    assert solid.is_watertight and solid.is_volume
    assert solid.volume - 20.0 * 20.0 * 3.0 == pytest.approx(star.area * 0.5, rel=0.1)
