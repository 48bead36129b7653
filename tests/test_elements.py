"""Texture elements: presets, outlines, SVG import, transforms and exact serialisation."""

from __future__ import annotations

import json
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPolygon, Point, Polygon

import tabby_widget as tw
from tabby_widget.elements import Element
from tabby_widget.errors import ElementError
from tabby_widget.triangulate import triangulate


def shoelace(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def bbox_centre(e: Element) -> np.ndarray:
    x0, y0, x1, y1 = e.geometry.bounds
    return np.array([(x0 + x1) / 2, (y0 + y1) / 2])


def svg(body: str, attrs: str = 'viewBox="0 0 100 100"') -> str:
    return f'<svg xmlns="http://www.w3.org/2000/svg" {attrs}>{body}</svg>'


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------- presets


def test_circle_area_and_size() -> None:
    for r in (0.5, 1.0, 7.25):
        e = Element.circle(radius=r, segments=48)
        assert e.area == pytest.approx(math.pi * r * r, rel=0.005)
        # exactly the inscribed 48-gon
        assert e.area == pytest.approx(24 * r * r * math.sin(2 * math.pi / 48), rel=1e-12)
        assert e.size == pytest.approx(2 * r, rel=1e-12)
        assert e.radius == pytest.approx(r, rel=1e-12)
        assert len(e.outline()[0]) == 48
        assert e.name == "circle"


def test_rectangle_is_exact() -> None:
    e = Element.rectangle(width=3.0, height=1.25)
    assert e.area == 3.75
    assert e.geometry.bounds == (-1.5, -0.625, 1.5, 0.625)
    assert e.size == 3.0
    assert e.radius == pytest.approx(math.hypot(1.5, 0.625))


@pytest.mark.parametrize("n", [3, 4, 5, 6, 11])
def test_regular_polygon(n: int) -> None:
    e = Element.polygon(n=n, radius=2.0)
    assert e.area == pytest.approx(n / 2 * 4.0 * math.sin(2 * math.pi / n), rel=1e-12)
    ring = e.outline()[0]
    assert len(ring) == n
    sides = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1)
    assert np.allclose(sides, 2 * 2.0 * math.sin(math.pi / n))
    # horizontal bottom edge
    assert np.sum(np.isclose(ring[:, 1], ring[:, 1].min())) == 2
    assert np.allclose(bbox_centre(e), 0, atol=1e-12)


def test_square_polygon_is_axis_aligned() -> None:
    e = Element.polygon(n=4, radius=math.sqrt(2))
    assert np.allclose(e.geometry.bounds, (-1, -1, 1, 1))


@pytest.mark.parametrize(
    ("points", "outer", "inner"), [(5, 1.0, 0.45), (6, 2.0, 1.0), (3, 1.0, 0.2)]
)
def test_star_area_formula(points: int, outer: float, inner: float) -> None:
    e = Element.star(points=points, outer=outer, inner=inner)
    assert e.area == pytest.approx(points * outer * inner * math.sin(math.pi / points), rel=1e-12)
    assert len(e.outline()[0]) == 2 * points
    assert np.allclose(bbox_centre(e), 0, atol=1e-12)
    # the tip is on +y: the topmost vertex is a tip
    ring = e.outline()[0]
    assert ring[:, 1].max() > 0


def test_even_star_radius_is_outer() -> None:
    assert Element.star(points=6, outer=2.0, inner=1.0).radius == pytest.approx(2.0)


def test_presets_are_centred_and_ccw() -> None:
    for e in (
        Element.circle(1.0, 7),
        Element.polygon(5),
        Element.star(5),
        Element.rectangle(1, 3),
    ):
        assert np.allclose(bbox_centre(e), 0, atol=1e-12)
        assert shoelace(e.outline()[0]) > 0


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Element.circle(radius=0), "radius must be a positive finite number, got 0"),
        (
            lambda: Element.circle(radius=float("nan")),
            "radius must be a positive finite number, got nan",
        ),
        (lambda: Element.circle(radius=-1.0), "radius must be a positive finite number, got -1.0"),
        (lambda: Element.circle(radius=math.inf), "got inf"),
        (lambda: Element.circle(radius="2"), "radius must be a positive finite number"),  # type: ignore[arg-type]
        (lambda: Element.circle(segments=2), "segments must be a whole number of at least 3"),
        (lambda: Element.circle(segments=4.5), "segments"),  # type: ignore[arg-type]
        (lambda: Element.rectangle(width=0), "width must be a positive finite number"),
        (lambda: Element.rectangle(height=-2), "height must be a positive finite number"),
        (lambda: Element.polygon(n=2), "n must be a whole number of at least 3, got 2"),
        (lambda: Element.polygon(radius=float("nan")), "radius"),
        (lambda: Element.star(points=2), "points must be a whole number of at least 3"),
        (lambda: Element.star(outer=1.0, inner=1.0), "inner radius must be smaller"),
        (lambda: Element.star(outer=1.0, inner=2.0), "inner radius must be smaller"),
        (lambda: Element.star(inner=0), "inner must be a positive finite number"),
        (lambda: Element.from_points([(0, 0), (1, 0)]), "at least 3 distinct points, got 2"),
        (lambda: Element.from_points([(0, 0), (1, 0), (0, 0)]), "at least 3 distinct points"),
        (lambda: Element.from_points([(0, 0), (1, 1), (2, 2)]), "encloses no area"),
        (lambda: Element.from_points([(0, 0), (1, np.nan), (0, 1)]), "not finite"),
        (lambda: Element.from_points(np.zeros((4, 3))), r"\(n, 2\)"),
        (lambda: Element.from_points("abc"), r"\(n, 2\)"),
    ],
)
def test_validation(make, message: str) -> None:
    with pytest.raises(ElementError, match=message):
        make()


def test_integral_float_counts_are_accepted() -> None:
    assert Element.polygon(n=6.0) == Element.polygon(n=6)  # type: ignore[arg-type]


# ---------------------------------------------------------------------- outlines


def test_from_points_square_any_orientation() -> None:
    square = [(10, 10), (12, 10), (12, 12), (10, 12)]
    for pts in (square, square[::-1], [*square, square[0]]):
        e = Element.from_points(pts)
        assert e.area == pytest.approx(4.0)
        assert e.geometry.bounds == (-1.0, -1.0, 1.0, 1.0)  # centred
        assert shoelace(e.outline()[0]) > 0


def test_bowtie_raises_with_location() -> None:
    with pytest.raises(ElementError, match=r"crosses itself at \(1\.00, 1\.00\); draw it without"):
        Element.from_points([(0, 0), (2, 2), (2, 0), (0, 2)])


def test_crossing_tongue_raises() -> None:
    # a thin tongue crossing the bottom edge: make_valid gives several polygons
    pts = [(0, 0), (10, 0), (10, 10), (5, 10), (5, -1), (4, -1), (4, 5), (0, 5)]
    with pytest.raises(ElementError, match="crosses itself"):
        Element.from_points(pts)


def test_zero_width_spike_is_repaired() -> None:
    # a spike out and back along y = 1 adds no area: make_valid keeps the square
    e = Element.from_points([(0, 0), (2, 0), (2, 1), (3, 1), (2, 1), (2, 2), (0, 2)])
    assert isinstance(e.geometry, Polygon)
    assert e.area == pytest.approx(4.0)
    assert e.size == pytest.approx(2.0)


def test_outline_rings_are_open_and_oriented() -> None:
    outer = Point(0, 0).buffer(3, 8)
    geom = MultiPolygon([outer.difference(Point(0, 0).buffer(1, 4)), Point(10, 0).buffer(1, 4)])
    e = Element(geom, name="two")
    rings = e.outline()
    assert len(rings) == 3
    assert shoelace(rings[0]) > 0 and shoelace(rings[1]) < 0 and shoelace(rings[2]) > 0
    assert all(not np.array_equal(r[0], r[-1]) for r in rings)
    assert e.area == pytest.approx(geom.area)
    assert np.allclose(bbox_centre(e), 0)


def test_element_rejects_non_polygons() -> None:
    with pytest.raises(ElementError):
        Element(shapely.LineString([(0, 0), (1, 1)]))
    with pytest.raises(ElementError):
        Element(Polygon())
    with pytest.raises(ElementError):
        Element("square")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- transforms


def test_scaled_preset_stays_preset() -> None:
    e = Element.star(5, 1.0, 0.4).scaled(2.5)
    assert e.to_dict() == {"kind": "star", "points": 5, "outer": 2.5, "inner": 1.0}
    assert e.area == pytest.approx(Element.star(5, 1.0, 0.4).area * 6.25)


def test_scaled_rings() -> None:
    e = Element.from_points([(0, 0), (3, 0), (0, 1)])
    s = e.scaled(2.0)
    assert s.area == pytest.approx(4 * e.area)
    assert s.size == pytest.approx(6.0)
    with pytest.raises(ElementError, match="scale factor"):
        e.scaled(0)


def test_rotated_is_ccw_and_recentred() -> None:
    # a right triangle whose long leg is along +x and right angle at the origin
    e = Element.from_points([(0, 0), (4, 0), (0, 1)])
    r = e.rotated(90)
    x0, y0, x1, y1 = r.geometry.bounds
    assert (x1 - x0, y1 - y0) == pytest.approx((1.0, 4.0))
    assert np.allclose(bbox_centre(r), 0, atol=1e-12)
    assert r.area == pytest.approx(e.area)
    # counter-clockwise: the right-angle corner goes from bottom-left to bottom-right
    expected = shapely.affinity.rotate(e.geometry, 90, origin=(0, 0))
    c = expected.bounds
    expected = shapely.affinity.translate(expected, -(c[0] + c[2]) / 2, -(c[1] + c[3]) / 2)
    assert r.geometry.symmetric_difference(expected).area < 1e-12
    assert r.rotated(-90).geometry.symmetric_difference(e.geometry).area < 1e-12
    with pytest.raises(ElementError, match="finite"):
        e.rotated(float("nan"))


def test_rotated_preset_records_rings() -> None:
    r = Element.rectangle(2, 1).rotated(30)
    assert r.to_dict()["kind"] == "rings"
    assert r.name == "rectangle"
    assert r.area == pytest.approx(2.0)


def test_triangulate_method() -> None:
    e = Element.star()
    a = e.triangulate(max_edge=0.1)
    b = triangulate(e.geometry, 0.1)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_immutable() -> None:
    e = Element.circle()
    with pytest.raises(AttributeError):
        e.name = "x"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        e._geometry = None  # type: ignore[misc]


def test_repr() -> None:
    text = repr(Element.star())
    assert text.startswith("<Element 'star'") and "size=" in text and len(text) < 100


# ---------------------------------------------------------------------- serialisation


def roundtrip(e: Element) -> Element:
    return Element.from_dict(json.loads(json.dumps(e.to_dict())))


def test_preset_dicts() -> None:
    assert Element.circle().to_dict() == {"kind": "circle", "radius": 1.0, "segments": 48}
    assert Element.rectangle(3, 2).to_dict() == {"kind": "rectangle", "width": 3.0, "height": 2.0}
    assert Element.polygon().to_dict() == {"kind": "polygon", "n": 6, "radius": 1.0}


@pytest.mark.parametrize(
    "element",
    [
        Element.circle(0.7, 17),
        Element.rectangle(0.1, 3),
        Element.polygon(7, 1.3),
        Element.star(6, 2.0, 0.3),
        Element.star().rotated(17.3),
        Element.from_points([(0.1, 0.2), (3.3, 0.7), (1.1, 2.9)]),
        Element(Point(0, 0).buffer(2, 6).difference(Point(0.3, 0).buffer(0.5, 4)), "ring"),
    ],
)
def test_round_trip_is_exact(element: Element) -> None:
    back = roundtrip(element)
    assert back == element
    assert hash(back) == hash(element)
    assert back.name == element.name
    assert back.to_dict() == element.to_dict()
    for a, b in zip(back.outline(), element.outline(), strict=True):
        assert a.tobytes() == b.tobytes()
    assert pickle.loads(pickle.dumps(element)) == element


@settings(max_examples=25, deadline=None)
@given(
    angle=st.floats(-720, 720, allow_nan=False),
    scale=st.floats(1e-3, 1e3),
)
def test_round_trip_random_transforms(angle: float, scale: float) -> None:
    e = Element.star(5, 1.0, 0.45).scaled(scale).rotated(angle)
    assert roundtrip(e) == e
    assert e.area == pytest.approx(Element.star().area * scale * scale, rel=1e-9)
    assert np.allclose(bbox_centre(e), 0, atol=1e-9 * scale)


def test_equality() -> None:
    assert Element.circle() == Element.circle(1.0, 48)
    assert Element.circle() != Element.circle(1.0, 47)
    assert len({Element.circle(), Element.circle(), Element.star()}) == 2
    assert Element.circle() != "circle"


@pytest.mark.parametrize(
    "record",
    [
        {"kind": "hexagon"},
        {"kind": "circle", "radius": -1},
        {"kind": "circle", "radius": 1, "colour": "red"},
        {"kind": "rings", "polygons": []},
        {"kind": "rings", "polygons": [[[[0, 0], [1, 1], [1, 0], [0, 1]]]]},
        {"kind": "rings"},
        ["circle"],
    ],
)
def test_bad_records_raise(record) -> None:
    with pytest.raises(ElementError):
        Element.from_dict(record)


# ---------------------------------------------------------------------- SVG


def test_svg_cubic_path_size_and_area(tmp_path: Path) -> None:
    # a closed blob of two cubic Beziers
    d = "M 10 50 C 10 0, 90 0, 90 50 C 90 100, 10 100, 10 50 Z"
    path = write(tmp_path, "blob.svg", svg(f'<path d="{d}"/>'))
    e = Element.from_svg(path, size=20.0)
    assert e.name == "svg:blob"
    assert e.size == pytest.approx(20.0, rel=1e-12)
    assert np.allclose(bbox_centre(e), 0, atol=1e-12)
    assert isinstance(e.geometry, Polygon) and len(e.outline()[0]) > 16

    # the exact area of the curve, from a dense sampling of the two Beziers
    def bezier(p: np.ndarray, t: np.ndarray) -> np.ndarray:
        t = t[:, None]
        return (
            (1 - t) ** 3 * p[0]
            + 3 * (1 - t) ** 2 * t * p[1]
            + 3 * (1 - t) * t * t * p[2]
            + t**3 * p[3]
        )

    t = np.linspace(0, 1, 20001)[:-1]
    c1 = np.array([[10, 50], [10, 0], [90, 0], [90, 50]], dtype=float)
    c2 = np.array([[90, 50], [90, 100], [10, 100], [10, 50]], dtype=float)
    dense = np.vstack([bezier(c1, t), bezier(c2, t)])
    extent = np.ptp(dense, axis=0).max()
    exact = abs(shoelace(dense)) * (20.0 / extent) ** 2
    assert e.area == pytest.approx(exact, rel=2e-3)


def test_svg_circle_area(tmp_path: Path) -> None:
    e = Element.from_svg(svg('<circle cx="50" cy="50" r="40"/>'), size=10.0)
    assert e.area == pytest.approx(math.pi * 25, rel=0.005)
    assert e.radius == pytest.approx(5.0, rel=1e-3)


@pytest.mark.parametrize(
    ("rule", "inner", "hole"),
    [
        ("evenodd", "M 30 30 H 70 V 70 H 30 Z", True),  # same direction, even-odd: hole
        ("nonzero", "M 30 30 H 70 V 70 H 30 Z", False),  # same direction, nonzero: filled
        ("nonzero", "M 30 30 V 70 H 70 V 30 Z", True),  # opposite direction: hole
        ("evenodd", "M 30 30 V 70 H 70 V 30 Z", True),
    ],
)
def test_svg_hole_by_fill_rule(tmp_path: Path, rule: str, inner: str, hole: bool) -> None:
    d = f"M 0 0 H 100 V 100 H 0 Z {inner}"
    path = write(tmp_path, "frame.svg", svg(f'<path fill-rule="{rule}" d="{d}"/>'))
    e = Element.from_svg(path, size=10.0)
    assert e.size == pytest.approx(10.0)
    expected = 100.0 - 16.0 if hole else 100.0
    assert e.area == pytest.approx(expected, rel=1e-9)
    assert len(e.outline()) == (2 if hole else 1)
    assert e.geometry.contains(Point(0, 0)) is not hole


def test_svg_fill_rule_inherited_from_style(tmp_path: Path) -> None:
    d = "M 0 0 H 100 V 100 H 0 Z M 30 30 H 70 V 70 H 30 Z"
    text = svg(f'<g style="fill-rule:evenodd"><path d="{d}"/></g>')
    assert Element.from_svg(text, size=10.0).area == pytest.approx(84.0)


def test_svg_group_transform(tmp_path: Path) -> None:
    body = (
        '<rect x="0" y="0" width="10" height="10"/>'
        '<g transform="scale(2) translate(20, 0)"><rect x="0" y="0" width="10" height="10"/></g>'
    )
    e = Element.from_svg(svg(body), size=60.0)
    # the second square is twice as large, from x = 40 to 60 in SVG units
    assert isinstance(e.geometry, MultiPolygon)
    areas = sorted(p.area for p in e.geometry.geoms)
    assert areas == pytest.approx([100.0, 400.0])
    assert e.size == pytest.approx(60.0)


def test_svg_units(tmp_path: Path) -> None:
    body = (
        '<rect x="0" y="0" width="1cm" height="1cm"/>'
        '<rect x="20mm" y="0" width="10mm" height="10mm"/>'
    )
    e = Element.from_svg(svg(body, 'width="40mm" height="10mm"'), size=30.0)
    parts = list(e.geometry.geoms)
    assert parts[0].area == pytest.approx(parts[1].area)
    # 30 mm from the left of the first to the right of the second
    assert e.size == pytest.approx(30.0)
    assert parts[0].area == pytest.approx(100.0)


def test_svg_y_axis_flipped(tmp_path: Path) -> None:
    # a small square at the top of the drawing, a large one at the bottom
    body = '<rect x="0" y="0" width="10" height="10"/><rect x="0" y="60" width="40" height="40"/>'
    e = Element.from_svg(svg(body), size=10.0)
    small, large = sorted(e.geometry.geoms, key=lambda p: p.area)
    assert small.centroid.y > 0 > large.centroid.y


def test_svg_unfilled_and_text(tmp_path: Path) -> None:
    body = (
        '<rect width="50" height="50"/>'
        '<circle cx="80" cy="80" r="10" fill="none" stroke="black"/>'
        '<text x="0" y="90">hi</text>'
    )
    e = Element.from_svg(svg(body), size=10.0)
    assert e.area == pytest.approx(100.0)  # only the filled square
    assert any("text" in w for w in e.warnings)
    assert any("unfilled" in w for w in e.warnings)


def test_svg_only_unfilled_shapes_are_used(tmp_path: Path) -> None:
    e = Element.from_svg(svg('<rect width="50" height="20" fill="none" stroke="red"/>'), size=5.0)
    assert e.area == pytest.approx(5.0 * 2.0)
    assert any("no filled shapes" in w for w in e.warnings)


def test_svg_tiny_part_dropped_with_warning(tmp_path: Path) -> None:
    body = '<rect width="100" height="100"/><rect x="200" y="0" width="0.5" height="0.5"/>'
    e = Element.from_svg(svg(body, 'viewBox="0 0 300 100"'), size=10.0)
    assert isinstance(e.geometry, Polygon)
    assert e.size == pytest.approx(10.0)
    assert any("tiny part" in w for w in e.warnings)


def test_svg_short_edges_merged() -> None:
    # a square with a vertex 1e-6 of the size from a corner
    d = "M 0 0 H 100 V 100 H 0.000001 H 0 Z"
    e = Element.from_svg(svg(f'<path d="{d}"/>'), size=10.0)
    ring = e.outline()[0]
    edges = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1)
    assert edges.min() >= 10.0 * 1e-4
    assert e.area == pytest.approx(100.0)


def test_svg_accepts_path_and_str(tmp_path: Path) -> None:
    path = write(tmp_path, "logo.svg", svg('<rect width="30" height="10"/>'))
    a = Element.from_svg(path, size=3.0)
    b = Element.from_svg(str(path), size=3.0)
    assert a == b and a.name == "svg:logo"
    assert a.area == pytest.approx(3.0)
    assert roundtrip(a) == a


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("this is not xml", None),
        (
            "<svg xmlns='http://www.w3.org/2000/svg'><path d='M0 0 L1 1'",
            "logo.svg is not valid SVG",
        ),
        ("<html><body/></html>", "logo.svg is not an SVG document"),
        (
            svg('<path d="M0 0 L10 10" stroke="black"/><path d="M0 5 L10 5 L10 0" fill="none"/>'),
            r"logo.svg has no closed shapes to use as an element \(found 2 open paths\)",
        ),
        (svg(""), r"logo.svg has no closed shapes to use as an element \(found 0 open paths\)"),
        (svg('<path d="M0 0 L10 0 L20 0 Z"/>'), "logo.svg's closed shapes enclose no area"),
    ],
)
def test_svg_invalid(tmp_path: Path, text: str, message: str | None) -> None:
    path = write(tmp_path, "logo.svg", text)
    with pytest.raises(ElementError, match=message or "logo.svg is not valid SVG"):
        Element.from_svg(path)


def test_svg_invalid_text_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ElementError, match="the SVG text has no closed shapes"):
        Element.from_svg(svg('<line x1="0" y1="0" x2="5" y2="5" stroke="black"/>'))
    with pytest.raises(ElementError, match=r"nothere\.svg: no such file"):
        Element.from_svg(tmp_path / "nothere.svg")
    with pytest.raises(ElementError, match="size must be a positive finite number, got -1"):
        Element.from_svg(svg('<rect width="1" height="1"/>'), size=-1)


# ---------------------------------------------------------------------- SVG transforms, limits


def _extent(e: Element) -> np.ndarray:
    x0, y0, x1, y1 = e.geometry.bounds
    return np.array([x1 - x0, y1 - y0])


@pytest.mark.parametrize(
    "shape",
    [
        '<rect x="0" y="0" width="4" height="1" transform="rotate(90)"/>',
        '<g transform="rotate(45)"><g transform="rotate(45)">'
        '<rect x="0" y="0" width="4" height="1"/></g></g>',
        '<rect x="0" y="0" width="4" height="1" transform="matrix(0 1 -1 0 7 3)"/>',
        '<ellipse cx="0" cy="0" rx="2" ry="0.5" transform="rotate(90)"/>',
        '<polygon points="0,0 4,0 4,1 0,1" transform="rotate(-90) translate(3 2)"/>',
        '<path d="M0 0 H4 V1 H0 Z" transform="rotate(90)"/>',
    ],
)
def test_svg_transforms_apply_to_every_shape(shape: str) -> None:
    """A 4 x 1 shape turned by 90 degrees is 1 x 4 (2.5 x 10 at size 10), as a path is."""
    e = Element.from_svg(svg(shape, 'viewBox="-10 -10 20 20"'), size=10.0)
    assert _extent(e) == pytest.approx([2.5, 10.0], abs=1e-6)


def test_svg_circle_under_a_skewing_matrix_is_an_ellipse() -> None:
    e = Element.from_svg(svg('<circle r="1" transform="matrix(3 0 0 1 0 0)"/>'), size=6.0)
    assert _extent(e) == pytest.approx([6.0, 2.0], rel=1e-3)
    assert e.area == pytest.approx(np.pi * 3.0 * 1.0, rel=2e-3)


def _squares(n_side: int) -> str:
    d = " ".join(f"M{3 * i} {3 * j} h1 v1 h-1 z" for i in range(n_side) for j in range(n_side))
    return svg(f'<path d="{d}"/>', "")


def test_svg_many_equal_small_parts_are_kept() -> None:
    """10,201 equal squares: each is 1/10,201 of the area, yet every one is a real part."""
    with tw.limits.override(max_element_vertices=50_000):
        e = Element.from_svg(_squares(101), size=10.0)
    assert isinstance(e.geometry, MultiPolygon) and len(e.geometry.geoms) == 101**2
    side = 10.0 / (3 * 100 + 1)
    assert e.area == pytest.approx(101**2 * side**2, rel=1e-6)
    assert not e.warnings


def test_svg_many_small_parts_over_the_vertex_limit_say_so() -> None:
    with (
        pytest.raises(
            ElementError, match=r"outlines have 2,001\+ vertices, over the limit of 2,000 "
        ),
        tw.limits.override(max_element_vertices=2_000),
    ):
        Element.from_svg(_squares(30), size=10.0)


@pytest.mark.slow
def test_svg_twenty_thousand_squares_say_what_is_too_many() -> None:
    """Not "geometry is empty": the squares are kept, and 20,000 of them pass the cap."""
    d = " ".join(f"M{3 * i} {3 * j} h1 v1 h-1 z" for i in range(200) for j in range(100))
    with pytest.raises(ElementError, match=r"outlines have 20,001\+ vertices, over the limit"):
        Element.from_svg(svg(f'<path d="{d}"/>', ""), size=10.0)


def test_svg_specks_beside_a_large_shape_are_dropped_and_named() -> None:
    body = '<rect width="100" height="100"/>' + "".join(
        f'<rect x="{110 + 2 * i}" y="0" width="0.5" height="0.5"/>' for i in range(20)
    )
    e = Element.from_svg(svg(body, 'viewBox="0 0 200 100"'), size=10.0)
    assert isinstance(e.geometry, Polygon)
    assert "dropped 20 tiny parts (each under 0.01% of the largest part's area)" in e.warnings


def test_svg_huge_path_is_refused_before_parsing() -> None:
    steps = " ".join(f"l 1 {1 if i % 2 else -1}" for i in range(3_000))
    with (
        pytest.raises(ElementError, match=r"1,001\+ path segments, over the limit of 1,000"),
        tw.limits.override(max_svg_segments=1_000),
    ):
        Element.from_svg(svg(f'<path d="M0 0 {steps} z"/>'), size=10.0)


@pytest.mark.parametrize(
    "head",
    [
        '<!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>',
        '<!DOCTYPE svg [<!ENTITY x SYSTEM "file:///etc/hostname">]>',
    ],
)
def test_svg_entities_are_refused(head: str) -> None:
    with pytest.raises(ElementError, match=r"declares XML entities .*refused"):
        Element.from_svg(head + svg('<rect width="1" height="1"/><text>&b;</text>'))


def test_svg_with_a_plain_doctype_still_loads() -> None:
    head = (
        '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
        '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">'
    )
    assert Element.from_svg(head + svg('<rect width="4" height="2"/>'), size=4.0).area == (
        pytest.approx(8.0)
    )


def test_svg_invalid_xml_names_the_line() -> None:
    text = '<svg xmlns="http://www.w3.org/2000/svg">\n<g>\n<rect width="1">\n</g></svg>'
    with pytest.raises(ElementError, match=r"not valid SVG .*line 4"):
        Element.from_svg(text)
