"""Triangulation of element polygons: area, orientation, boundary, edge length, determinism."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from tabby_widget.errors import ElementError
from tabby_widget.triangulate import MIN_FEATURE, boundary_edges, triangulate


def signed_areas(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def longest_edges(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = uv[faces]
    return np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).max(axis=1)


def min_angles(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Smallest angle of every triangle, degrees."""
    tri = uv[faces]
    out = []
    for k in range(3):
        u = tri[:, (k + 1) % 3] - tri[:, k]
        v = tri[:, (k + 2) % 3] - tri[:, k]
        cos = (u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
        out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return np.min(out, axis=0)


def annulus() -> Polygon:
    return Point(0, 0).buffer(10, 32).difference(Point(2, 0).buffer(3, 16))


def island_in_hole() -> MultiPolygon:
    return MultiPolygon([annulus(), Point(2, 0).buffer(1.5, 8)])


SHAPES = {
    "square": box(0, 0, 1, 1),
    "annulus": annulus(),
    "island": island_in_hole(),
    "touching": MultiPolygon([box(0, 0, 1, 1), box(1, 1, 2, 2)]),
    "comb": Polygon([(0, 0), (5, 0), (5, 3), (4, 3), (4, 1), (3, 1), (3, 3), (0, 3)]),
}


def check_mesh(geom, uv: np.ndarray, faces: np.ndarray) -> None:
    """Facts every triangulation of ``geom`` must satisfy."""
    assert uv.dtype == np.float64 and uv.ndim == 2 and uv.shape[1] == 2
    assert faces.dtype == np.int64 and faces.ndim == 2 and faces.shape[1] == 3
    area = signed_areas(uv, faces)
    assert np.all(area > 0), "every triangle is counter-clockwise"
    assert area.sum() == pytest.approx(geom.area, rel=1e-9)
    # every vertex is used
    assert np.array_equal(np.unique(faces), np.arange(len(uv)))
    # every boundary edge lies on the polygon boundary, and together they are all of it
    edges = boundary_edges(faces)
    boundary = geom.boundary
    for t in (0.0, 0.5, 1.0):
        p = uv[edges[:, 0]] * (1 - t) + uv[edges[:, 1]] * t
        assert shapely.distance(boundary, shapely.points(p)).max() < 1e-9
    length = np.linalg.norm(uv[edges[:, 1]] - uv[edges[:, 0]], axis=1).sum()
    assert length == pytest.approx(geom.length, rel=1e-9)
    # every ring vertex is a mesh vertex, bit for bit
    ring_xy = {tuple(p) for p in shapely.get_coordinates(boundary)}
    assert ring_xy <= {tuple(p) for p in uv}
    # the region is to the left of every boundary edge (edges keep their triangle's order)
    mid = (uv[edges[:, 0]] + uv[edges[:, 1]]) / 2
    d = uv[edges[:, 1]] - uv[edges[:, 0]]
    left = mid + 1e-6 * np.column_stack([-d[:, 1], d[:, 0]])
    assert shapely.contains_xy(geom, left[:, 0], left[:, 1]).all()


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("max_edge", [None, 0.4])
def test_triangulation_covers_polygon(name: str, max_edge: float | None) -> None:
    geom = SHAPES[name]
    uv, faces = triangulate(geom, max_edge)
    check_mesh(geom, uv, faces)


@pytest.mark.parametrize("name", ["square", "annulus", "island", "comb"])
def test_max_edge_is_respected(name: str) -> None:
    geom = SHAPES[name]
    for h in (1.0, 0.3):
        uv, faces = triangulate(geom, h)
        assert longest_edges(uv, faces).max() <= h * (1 + 1e-9)
        # and the mesh is not absurdly finer than asked: mean triangle area ~ equilateral
        mean_area = geom.area / len(faces)
        assert mean_area > 0.15 * h * h


def test_quality_angles() -> None:
    for geom in (annulus(), island_in_hole()):
        for h in (None, 0.5):
            uv, faces = triangulate(geom, h)
            # Triangle's q30 bound (the input angles here are all >= 30 degrees)
            assert min_angles(uv, faces).min() > 29.0


def test_euler_characteristic_counts_holes() -> None:
    for geom, chi in ((box(0, 0, 2, 1), 1), (annulus(), 0), (island_in_hole(), 1)):
        uv, faces = triangulate(geom, 0.7)
        edges = np.unique(
            np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1),
            axis=0,
        )
        assert len(uv) - len(edges) + len(faces) == chi


def test_no_max_edge_keeps_boundary_vertices() -> None:
    # a square needs no Steiner point for the 30 degree bound
    uv, faces = triangulate(box(0, 0, 1, 1))
    assert len(uv) == 4 and len(faces) == 2
    # a 3 x 1 rectangle does (its diagonal makes 18 degree angles), on its long sides
    uv, faces = triangulate(box(0, 0, 3, 1))
    assert len(uv) > 4
    assert min_angles(uv, faces).min() > 29.0


def test_deterministic() -> None:
    geom = island_in_hole()
    a = triangulate(geom, 0.5)
    b = triangulate(geom, 0.5)
    assert a[0].tobytes() == b[0].tobytes()
    assert a[1].tobytes() == b[1].tobytes()


def test_orientation_of_input_does_not_matter() -> None:
    geom = SHAPES["comb"]
    reverse = Polygon(list(geom.exterior.coords)[::-1])
    uv, faces = triangulate(reverse, 0.5)
    check_mesh(geom, uv, faces)


BOWTIE = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])


@pytest.mark.parametrize(
    "geom", [Polygon(), MultiPolygon(), LineString([(0, 0), (1, 1)]), Point(0, 0), None, BOWTIE]
)
def test_bad_geometry_raises(geom) -> None:
    with pytest.raises(ElementError):
        triangulate(geom)


@pytest.mark.parametrize("max_edge", [0.0, -1.0, float("nan"), float("inf"), "a"])
def test_bad_max_edge_raises(max_edge) -> None:
    with pytest.raises(ElementError, match="max_edge must be a positive finite number"):
        triangulate(box(0, 0, 1, 1), max_edge)


def test_boundary_edges_of_two_triangles() -> None:
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    edges = boundary_edges(faces)
    assert edges.dtype == np.int64
    assert {tuple(e) for e in edges} == {(0, 1), (1, 2), (2, 3), (3, 0)}
    assert boundary_edges(np.zeros((0, 3), dtype=int)).shape == (0, 2)


@st.composite
def star_shaped(draw) -> Polygon:
    """Random star-shaped polygons (valid by construction), sometimes with a hole."""
    # gaps keep every angular step under 105 degrees, so edges stay > 0.6 from the centre
    n = draw(st.integers(6, 24))
    gaps = draw(st.lists(st.floats(0.5, 1.0), min_size=n, max_size=n))
    radii = draw(st.lists(st.floats(1.0, 5.0), min_size=n, max_size=n))
    angle = np.cumsum(gaps) / np.sum(gaps) * 2 * np.pi
    shell = np.column_stack([np.cos(angle), np.sin(angle)]) * np.array(radii)[:, None]
    if draw(st.booleans()):
        hole = Point(0, 0).buffer(0.5, 4)
        return Polygon(shell, [hole.exterior.coords])
    return Polygon(shell)


@settings(max_examples=30, deadline=None)
@given(geom=star_shaped(), max_edge=st.one_of(st.none(), st.floats(0.3, 3.0)))
def test_random_polygons(geom: Polygon, max_edge: float | None) -> None:
    uv, faces = triangulate(geom, max_edge)
    check_mesh(geom, uv, faces)
    if max_edge is not None:
        assert longest_edges(uv, faces).max() <= 1.5 * max_edge


# A merged footprint of issue 9's lampshade design: a rectangle whose first corner comes
# back one float step away (a ring edge of 1e-16). Triangle's refinement crashed on it.
NEAR_DUPLICATE = [
    (3.5172083455628433, -0.3775431014251113),
    (3.4639618710546562, 0.6731176041347972),
    (6.460116728829646, 0.8249598519821452),
    (6.53603785275332, -0.6731175769053493),
    (3.5398829949783304, -0.8249598247526974),
    (3.5172083455628433, -0.3775431014251112),
]


def test_near_duplicate_vertices_do_not_crash_triangle() -> None:
    # in a subprocess: before the fix this killed the interpreter (SIGSEGV)
    code = (
        "from shapely.geometry import Polygon\n"
        "from tabby_widget.triangulate import triangulate\n"
        f"uv, faces = triangulate(Polygon({NEAR_DUPLICATE!r}), 1.0, 20.0)\n"
        "print(len(uv), len(faces))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert res.returncode == 0, res.stderr
    uv, faces = triangulate(Polygon(NEAR_DUPLICATE), 1.0, 20.0)
    assert signed_areas(uv, faces).sum() == pytest.approx(Polygon(NEAR_DUPLICATE).area, rel=1e-6)
    edges = boundary_edges(faces)
    shortest = np.linalg.norm(uv[edges[:, 0]] - uv[edges[:, 1]], axis=1).min()
    assert shortest > MIN_FEATURE * 3.0  # the 1e-16 edge is gone; the others are > 0.4


def test_geometry_without_fine_features_is_kept_bit_for_bit() -> None:
    ring = NEAR_DUPLICATE[:-1]
    uv, _ = triangulate(Polygon(ring), 1.0, 20.0)
    assert set(ring) <= {tuple(p) for p in uv}


def test_a_hole_point_that_eats_the_region_falls_back_to_the_hull(monkeypatch) -> None:
    # Triangle once returned no triangles at all (KeyError 'triangles') for a merged
    # footprint with a hair-thin gap: a hole point it saw on a segment ate the region
    import tabby_widget.triangulate as tri

    comb = SHAPES["comb"]
    inside = np.array([[1.0, 1.5]])  # a "hole" point in the region: Triangle eats it all
    monkeypatch.setattr(tri, "_hole_points", lambda region: inside)
    uv, faces = triangulate(comb, 0.4)
    check_mesh(comb, uv, faces)
