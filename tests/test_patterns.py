"""Pattern rules: rows, grids, loops, curves, progressions, fill policy, serialisation."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget.lattice import grow
from tabby_widget.patterns import (
    SEAM,
    Pattern,
    PatternError,
    Spec,
    boundary_clearance,
    revolution_axis,
)
from tabby_widget.walks import polyline_samples, walks

EL = tw.Element.circle(radius=1.0)


@pytest.fixture(scope="module")
def plate() -> tw.Surface:
    return tw.Surface(tw.samples.plate())


@pytest.fixture(scope="module")
def cylinder() -> tw.Surface:
    return tw.Surface(tw.samples.cylinder_grip())


@pytest.fixture(scope="module")
def cone() -> tw.Surface:
    return tw.Surface(tw.samples.cone())


def centres(surface: tw.Surface, specs: list[Spec]) -> np.ndarray:
    return surface.points(
        np.array([s.at.face for s in specs]), np.array([s.at.bary for s in specs])
    )


def min_distance(p: np.ndarray) -> float:
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def test_row_on_plate(plate: tw.Surface) -> None:
    mask = plate.face_normals[:, 2] > 0.99
    sp = plate.snap((0.0, 0.0, 1.5))
    pat = Pattern("row", EL, sp, step_u=(5.0, 0.0))
    specs = pat.generate(plate, mask)
    p = centres(plate, specs)
    assert len(specs) == 11  # x = -25 .. 25; +-30 is within a radius of the edge
    assert np.allclose(p[:, 1], 0.0, atol=1e-6)
    assert np.allclose(np.sort(p[:, 0]), np.arange(-25, 26, 5), atol=1e-6)
    assert pat.label() == "row of 11, 5.0 mm"
    assert all(abs(s.rotation) < 1e-6 for s in specs)


def test_grid_counts_and_clip(plate: tw.Surface) -> None:
    mask = plate.face_normals[:, 2] > 0.99
    sp = plate.snap((0.0, 0.0, 1.5))
    pat = Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(0.0, 4.0), count_u=3, count_v=2)
    assert len(pat.generate(plate, mask)) == 6
    edge = Pattern("row", EL, plate.snap((0, 19.6, 1.5)), step_u=(4.0, 0.0))
    assert len(edge.generate(plate, mask)) == 0  # every footprint crosses the edge
    assert len(edge.update(fill="clip").generate(plate, mask)) == 15


def test_overlap_and_min_gap(plate: tw.Surface) -> None:
    sp = plate.snap((0.0, 0.0, 1.5))
    mask = plate.face_normals[:, 2] > 0.99
    # demonstrated spacing that overlaps is kept (the designer asked for it)
    tight = Pattern("row", EL, sp, step_u=(1.5, 0.0)).generate(plate, mask)
    assert min_distance(centres(plate, tight)) == pytest.approx(1.5)
    # a grid whose diagonal is too short keeps footprints apart
    skew = Pattern("grid", EL, sp, step_u=(2.4, 0.0), step_v=(2.3, 2.4), min_gap=0.3)
    p = centres(plate, skew.generate(plate, mask))
    assert min_distance(p) >= 2.3 - 1e-9


def test_loop_closes_on_cylinder(cylinder: tw.Surface) -> None:
    mask = np.abs(cylinder.face_normals[:, 2]) < 0.01
    sp = cylinder.snap((15.0, 0.0, 0.0))
    # 3° off the parallel and a spacing that does not divide the circumference
    step = (4.1 * np.cos(np.radians(3)), 4.1 * np.sin(np.radians(3)))
    pat = Pattern("row", EL, sp, step_u=step, loop=True)
    specs = pat.generate(cylinder, mask)
    n = round(2 * np.pi * 15 / 4.1)
    assert len(specs) == n and pat.label() == f"row of {n} around, 4.1 mm"
    p = centres(cylinder, specs)
    assert np.ptp(p[:, 2]) < 1e-3  # on the parallel, not the slanted demonstration
    ang = np.sort(np.arctan2(p[:, 1], p[:, 0]))
    gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
    assert np.ptp(gaps) / gaps.mean() < 0.01


def test_loop_closes_on_cone_band(cone: tw.Surface) -> None:
    mask = cone.face_normals[:, 2] > -0.99
    assert revolution_axis(cone, mask) is not None
    sp = cone.snap((12.0, 0.0, -4.0))
    pat = Pattern("grid", EL, sp, step_u=(3.0, 0.0), step_v=(0.0, -3.0), loop=True)
    specs = pat.generate(cone, mask)
    p = centres(cone, specs)
    z0 = cone.point(sp)[2]
    row = p[np.abs(p[:, 2] - z0) < 0.05]
    ang = np.sort(np.arctan2(row[:, 1], row[:, 0]))
    gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
    assert np.ptp(gaps) / gaps.mean() < 0.01
    assert len(row) == round(2 * np.pi * np.hypot(*cone.point(sp)[:2]) / 3.0)
    assert min_distance(p) > 2.0


def test_sphere_grid_stays_regular() -> None:
    s = tw.Surface(tw.samples.sphere())
    sp = s.snap((14.0, 0.0, 14.0))  # 45° north: geodesic walking, not a loop
    pat = Pattern("grid", EL, sp, step_u=(3.0, 3.0), step_v=(3.0, -3.0))
    specs = pat.generate(s)
    p = centres(s, specs)
    assert len(specs) > 20
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 2.0


def test_curve_arc_length(plate: tw.Surface) -> None:
    t = np.linspace(0, np.pi, 40)
    line = np.stack([-20 + 40 * t / np.pi, 10 * np.sin(t), np.full_like(t, 1.5)], axis=1)
    pts = tuple(plate.snap(q) for q in line)
    pat = Pattern("curve", EL, pts[0], points=pts, spacing=3.0)
    specs = pat.generate(plate)
    p = centres(plate, specs)
    gaps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.allclose(gaps, 3.0, rtol=0.03)
    assert pat.label().startswith(f"curve of {len(specs)}, 3.0 mm")
    # oriented by the tangent: the element keeps its angle to the curve
    d = p[2:] - p[:-2]
    rel = np.degrees(np.arctan2(d[:, 1], d[:, 0])) - [s.rotation for s in specs[1:-1]]
    assert np.ptp(rel) < 2.0


def test_progressions(plate: tw.Surface) -> None:
    sp = plate.snap((-20.0, 0.0, 1.5))
    pat = Pattern("row", EL, sp, step_u=(4.0, 0.0), rotation_step=10.0, scale_step=0.05, count_u=5)
    specs = pat.generate(plate)
    assert [round(s.rotation) for s in specs] == [0, 10, 20, 30, 40]
    assert [round(s.scale, 2) for s in specs] == [1.0, 1.05, 1.1, 1.15, 1.2]


def test_update_validates(plate: tw.Surface) -> None:
    pat = Pattern("grid", EL, plate.snap((0, 0, 1.5)), step_u=(4.0, 0.0), step_v=(0.0, 4.0))
    assert pat.update(spacing=5.0).step_u == (5.0, 0.0)
    assert pat.update(spacing_v=6.0).step_v == (0.0, 6.0)
    assert pat.update(element=tw.Element.star()).element == tw.Element.star()
    for bad in ({"spacing": -1}, {"fill": "blur"}, {"count": 0}, {"colour": 1}, {"scale": 0}):
        with pytest.raises(PatternError):
            pat.update(**bad)
    with pytest.raises(PatternError):
        Pattern("grid", EL, pat.at, step_u=(4.0, 0.0), step_v=(8.0, 0.0))
    with pytest.raises(PatternError):
        Pattern("row", EL, pat.at).update(spacing_v=3.0)
    assert isinstance(PatternError("x"), tw.TabbyError)


def test_json_round_trip(plate: tw.Surface) -> None:
    sp = plate.snap((0, 0, 1.5))
    pats = [
        Pattern("grid", EL, sp, 15.0, 1.2, (4.0, 0.5), (0.1, -4.0), rotation_step=3.0, loop=True),
        Pattern("curve", tw.Element.star(), sp, points=(sp, plate.snap((5, 5, 1.5))), spacing=2.5),
    ]
    for pat in pats:
        back = Pattern.from_dict(json.loads(json.dumps(pat.to_dict())))
        assert back == pat and back.to_dict() == pat.to_dict()


def test_boundary_clearance(plate: tw.Surface, cylinder: tw.Surface) -> None:
    top = plate.face_normals[:, 2] > 0.99
    x, y, z = plate.vertices.max(axis=0)
    q = np.array([[0.0, 0.0, z], [x - 0.7, 0.0, z], [3.0, y - 2.5, z], [x - 0.1, y - 0.2, z]])
    expect = np.minimum(x - np.abs(q[:, 0]), y - np.abs(q[:, 1]))
    d = boundary_clearance(plate, top, q)
    assert d[1:] == pytest.approx(expect[1:], abs=1e-9)  # near the boundary: exact
    assert expect[0] - 0.5 < d[0] <= expect[0] + 1e-9  # far: a lower bound
    capped = boundary_clearance(plate, top, q, upto=1.0)
    assert capped == pytest.approx(np.minimum(expect, 1.0), abs=1e-9)
    faces = plate.closest(q)[1]
    for _ in range(2):  # the per-face bounds are cached on the first call
        by_face = boundary_clearance(plate, top, q, 1.0, faces)
        assert by_face == pytest.approx(np.minimum(expect, 1.0), abs=1e-9)
    assert np.all(np.isinf(boundary_clearance(plate, np.ones(len(top), bool), q)))
    # on the cylinder side: the distance along the meridian to the nearer rim (up to the
    # facets' sagitta), which here is also the geodesic distance
    side = np.abs(cylinder.face_normals[:, 2]) < 0.01
    h = cylinder.vertices[:, 2].max()
    p = cylinder.closest(np.array([[15.0, 0.0, z0] for z0 in (20.0, -25.0, h - 1.0)]))[0]
    d = boundary_clearance(cylinder, side, p)
    assert d == pytest.approx(h - np.abs(p[:, 2]), abs=0.01)


def test_walk_equals_one_full_trace(cylinder: tw.Surface) -> None:
    """Walks traced in chunks give the samples of one trace of the full length."""
    side = np.abs(cylinder.face_normals[:, 2]) < 0.01
    sp = cylinder.snap((15.0 * np.cos(0.3), 15.0 * np.sin(0.3), 3.3))
    x, y, _ = cylinder.tangent_frame(sp)
    dirs = np.array([np.cos(a) * x + np.sin(a) * y for a in (0.4, 1.3, 2.0, -1.1)])
    n, s = 60, 2.7
    w = walks(cylinder, np.full(4, sp.face), np.tile(sp.bary, (4, 1)), dirs, s, [n] * 4, side)
    for k, d in enumerate(dirs):
        poly = np.asarray(cylinder.tracer.trace_geodesic_from_face(sp.face, sp.bary, d * s * n))
        ref, _, _, _ = polyline_samples([poly], s, np.array([n]))
        ref, faces, _ = cylinder.closest(ref)
        out = np.flatnonzero(~side[faces])
        ref = ref[: out[0]] if len(out) else ref
        got = w.points[w.walk == k]
        assert np.array_equal(w.step[w.walk == k], np.arange(1, len(ref) + 1))
        assert np.allclose(got, ref, atol=1e-9)


def test_grown_grid_on_plate_is_the_exact_lattice(plate: tw.Surface) -> None:
    mask = plate.face_normals[:, 2] > 0.99
    sp = plate.snap((0.5, 0.25, 1.5))
    pat = Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(1.0, 3.0))
    specs = pat.generate(plate, mask)
    p = centres(plate, specs)
    # every centre is anchor + i u + j v for whole i, j, each (i, j) once
    ij = np.linalg.solve(np.array([[4.0, 1.0], [0.0, 3.0]]), (p[:, :2] - [0.5, 0.25]).T).T
    assert np.abs(ij - np.rint(ij)).max() < 1e-6
    assert len(np.unique(np.rint(ij), axis=0)) == len(p)
    # and the lattice fills the top: every lattice point whose footprint fits is there
    i, j = np.meshgrid(np.arange(-20, 21), np.arange(-20, 21), indexing="ij")
    q = np.c_[0.5 + 4.0 * i.ravel() + 1.0 * j.ravel(), 0.25 + 3.0 * j.ravel()]
    inside = (np.abs(q[:, 0]) <= 30 - 1.0) & (np.abs(q[:, 1]) <= 20 - 1.0)
    assert len(p) == inside.sum()


def test_grown_lattice_follows_one_convention() -> None:
    """On a sphere the anchor's row and column are single geodesics from the anchor, and
    every other node is one geodesic step from its column neighbour and one from its row
    neighbour toward the anchor's column (the compass: a Chebyshev net), so the lattice
    keeps its spacing along the surface where plain columns converge."""
    s = tw.Surface(tw.samples.sphere())
    sp = s.snap((20.0, 0.0, 0.0))
    x, y, _ = s.tangent_frame(sp)
    pat = Pattern("grid", EL, sp, step_u=(3.0, 0.0), step_v=(0.0, 3.0))
    p = centres(s, pat.generate(s))
    for k in (1, 2, 3, -2):
        for uv in ([3.0 * k, 0.0], [0.0, 3.0 * k]):
            want = s.exp_map(sp, x, y, np.array([uv]))[0][0]
            assert np.linalg.norm(p - want, axis=1).min() < 1e-6
    g = grow(
        s,
        np.ones(len(s.faces), bool),
        sp.face,
        np.array(sp.bary),
        x,
        3.0,
        np.pi / 2,
        3.0,
        0.9 * 3.0,
        (-4, 4, -4, 4),
        10_000,
        lambda n: None,
    )
    at = {tuple(ij): q for ij, q in zip(g.ij.tolist(), g.points, strict=True)}
    assert len(at) == 9 * 9  # nothing stops it within 4 steps of the anchor

    def along(a: np.ndarray, b: np.ndarray) -> float:  # great-circle distance, r = 20
        return 20.0 * float(
            np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))
        )

    row = [along(q, at[(i - np.sign(i), j)]) for (i, j), q in at.items() if i and j]
    col = [along(q, at[(i, j - np.sign(j))]) for (i, j), q in at.items() if j]
    assert np.abs(np.array(row) / 3.0 - 1).max() < 3e-3
    assert np.abs(np.array(col) / 3.0 - 1).max() < 3e-3
    # the plain column through (1, 0) -- the meridian at longitude 3 / R, 6 mm up --
    # would put (1, 2) 3 cos(0.3) = 2.87 mm from (0, 2): 4.5% short
    meridian = 20.0 * np.array([np.cos(0.3) * np.cos(0.15), np.cos(0.3) * np.sin(0.15), 0.0])
    meridian[2] = 20.0 * np.sin(0.3)
    assert abs(x @ [0.0, 1.0, 0.0]) > 0.99  # u along the equator, v up the meridian
    assert along(meridian, at[(0, 2)]) == pytest.approx(3 * np.cos(0.3), rel=3e-3)
    assert np.linalg.norm(at[(1, 2)] - meridian) > 0.1


def _nearest(p: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return d.min(axis=1)


def test_lattice_stops_in_seams_on_a_closed_body() -> None:
    s = tw.Surface(tw.samples.sphere())
    sp = s.snap((20.0, 0.0, 0.0))
    pat = Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(0.0, -4.0))
    p = centres(s, pat.generate(s))
    near = _nearest(p)
    # it met itself and stopped: nobody closer than SEAM spacings, nobody alone
    assert near.min() >= SEAM * 4.0 - 1e-9
    assert near.max() <= 4.0 * (1 + 1e-6)  # every node keeps the neighbour it grew from
    # and it still covers the ball (lattice cells of 4 x 4 mm over the sphere's area)
    assert len(p) * 16.0 / s.face_areas.sum() > 0.75
    # a row round the equator ends where it meets itself: 31 spacings of 4 mm fit into
    # the 125.6 mm circumference with 1.6 mm to spare, less than SEAM * 4
    row = Pattern("row", EL, sp, step_u=(4.0, 0.0))
    q = centres(s, row.generate(s))
    assert len(q) == 31 and _nearest(q).min() >= SEAM * 4.0 - 1e-9
    assert np.abs(q[:, 2]).max() < 0.05


def test_max_count_caps_the_work(plate: tw.Surface) -> None:
    mask = plate.face_normals[:, 2] > 0.99
    sp = plate.snap((0.0, 0.0, 1.5))
    small = tw.Element.circle(radius=0.1)
    pat = Pattern("grid", small, sp, step_u=(0.3, 0.0), step_v=(0.0, 0.3))
    t = time.perf_counter()
    with pytest.raises(PatternError, match="26,666 elements, over the limit of 10,000"):
        pat.generate(plate, mask)  # the region's area tells before any work
    assert time.perf_counter() - t < 0.5
    n = len(Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(0.0, 4.0)).generate(plate, mask))
    grid = Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(0.0, 4.0))
    assert len(grid.generate(plate, mask, max_count=n)) == n
    with pytest.raises(PatternError, match=f"would make {n} elements, over the limit of {n - 1}"):
        grid.generate(plate, mask, max_count=n - 1)
    with tw.limits.override(max_elements=n - 1), pytest.raises(PatternError, match="limits"):
        grid.generate(plate, mask)
    # a row has no area to tell: its growth stops once it is well over the limit
    row = Pattern("row", small, sp, step_u=(0.25, 0.0))
    with pytest.raises(PatternError, match="would make more than") as err:
        row.generate(plate, None, max_count=50)
    laid = int(str(err.value).split("more than ")[1].split(" ")[0])
    assert 75 < laid < 300  # stopped at 1.5 times the limit each way, not 500 steps round
    with pytest.raises(PatternError, match="max_count"):
        grid.generate(plate, mask, max_count=0)


def test_numbers_validated_like_everywhere_else(plate: tw.Surface) -> None:
    sp = plate.snap((0, 0, 1.5))
    for bad in ({"scale": True}, {"rotation": "10"}, {"min_gap": -0.1}, {"scale": np.nan}):
        with pytest.raises(PatternError, match="must be a"):
            Pattern("row", EL, sp, step_u=(4.0, 0.0), **bad)
    assert Pattern("row", EL, sp, step_u=(4.0, 0.0), min_gap=0).min_gap == 0.0


def test_generated_specs_are_ordinary_values(plate: tw.Surface) -> None:
    sp = plate.snap((0.0, 0.0, 1.5))
    specs = Pattern("grid", EL, sp, step_u=(4.0, 0.0), step_v=(0.0, 4.0)).generate(plate)
    again = [Spec(tw.SurfacePoint(s.at.face, s.at.bary), s.rotation, s.scale) for s in specs]
    assert again == specs and [hash(s) for s in again] == [hash(s) for s in specs]
    assert all(type(s.at.face) is int and type(s.rotation) is float for s in specs)
