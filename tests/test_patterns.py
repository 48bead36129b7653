"""Pattern rules: rows, grids, loops, curves, progressions, fill policy, serialisation."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget.patterns import (
    Pattern,
    PatternError,
    Spec,
    _polyline_samples,
    _walks,
    boundary_clearance,
    revolution_axis,
)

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
    w = _walks(cylinder, np.full(4, sp.face), np.tile(sp.bary, (4, 1)), dirs, s, [n] * 4, side)
    for k, d in enumerate(dirs):
        poly = np.asarray(cylinder.tracer.trace_geodesic_from_face(sp.face, sp.bary, d * s * n))
        ref, _, _, _ = _polyline_samples([poly], s, np.array([n]))
        ref, faces, _ = cylinder.closest(ref)
        out = np.flatnonzero(~side[faces])
        ref = ref[: out[0]] if len(out) else ref
        got = w.points[w.walk == k]
        assert np.array_equal(w.step[w.walk == k], np.arange(1, len(ref) + 1))
        assert np.allclose(got, ref, atol=1e-9)


def _regular_loop(pat: Pattern, pts: np.ndarray, ij: np.ndarray, keep: np.ndarray) -> np.ndarray:
    s_u = pat.spacings[0]
    index = {(int(a), int(b)): n for n, (a, b) in enumerate(ij)}
    ok = np.ones(len(pts), dtype=bool)
    for n, (a, b) in enumerate(ij):
        m = index.get((int(a) + 1, int(b)))
        if not keep[n] or m is None or not keep[m]:
            continue
        if abs(np.linalg.norm(pts[n] - pts[m]) - s_u) / s_u > 0.05:
            far = (abs(ij[m, 1]), abs(ij[m, 0])) > (abs(b), abs(a))
            ok[m if far else n] = False
    return ok


def test_regularity_check_matches_pairwise_rule(plate: tw.Surface) -> None:
    pat = Pattern("grid", EL, plate.snap((0, 0, 1.5)), step_u=(3.0, 0.0), step_v=(0.0, 3.0))
    rng = np.random.default_rng(7)
    i, j = np.meshgrid(np.arange(-6, 7), np.arange(-5, 6), indexing="ij")
    ij = np.stack([i.ravel(), j.ravel()], axis=1)
    for _ in range(5):
        sel = rng.permutation(len(ij))[: len(ij) * 3 // 4]
        pts = 3.0 * np.c_[ij[sel], np.zeros(len(sel))] + rng.normal(0, 0.12, (len(sel), 3))
        keep = rng.random(len(sel)) < 0.9
        assert np.array_equal(
            pat._regular(pts, ij[sel], keep), _regular_loop(pat, pts, ij[sel], keep)
        )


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
