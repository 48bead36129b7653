"""Regressions of pattern defects found in use (each failed before its fix).

Spacings here are measured along the surface: the length of the log map
(:func:`tabby_widget.geodesic.log_coords`) from one element's centre to its neighbour's.
"""

from __future__ import annotations

import json
from dataclasses import replace
from functools import cache

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

import tabby_widget as tw
from tabby_widget.geodesic import log_coords
from tabby_widget.log import document
from tabby_widget.patterns import Pattern

DOT = tw.Element.circle(radius=1.2)


def along(surface: tw.Surface, a: tw.Placement, b: np.ndarray) -> float:
    """Geodesic distance (mm) from placement ``a`` to the surface point ``b (3,)``."""
    x, y, _ = surface.tangent_frame(a.at)
    uv, _ = log_coords(surface, a.at, x, y, b)
    back = surface.exp_map(a.at, x, y, uv[None])[0][0]
    assert np.linalg.norm(back - b) < 1e-6  # the log map converged
    return float(np.hypot(*uv))


def neighbour_spacings(design: tw.Design, spacing: float) -> np.ndarray:
    """Along-surface distances of every pair of placements closer than 1.25 spacings."""
    ps = design.placements
    c = np.array([p.point for p in ps])
    pairs = cKDTree(c).query_pairs(1.25 * spacing, output_type="ndarray")
    return np.array([along(design.surface, ps[i], c[j]) for i, j in pairs])


@cache
def haunch() -> tw.Design:
    """The animal's haunch, a 4 mm grid demonstrated by place + two pastes and accepted."""
    s = tw.Surface(tw.samples.animal())
    d = tw.Design(s)
    a = d.place(DOT, at=(-11, 30, -5))
    x, y, _ = s.tangent_frame(a.at)
    right, below = s.exp_map(a.at, x, y, np.array([[4.0, 0], [0, -4.0]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    d.accept()
    return d


def test_a_grid_on_the_haunch_keeps_its_spacing_along_the_surface() -> None:
    """Geodesic columns converge on the haunch (curved at ~15 mm): one row off the
    anchor's, row neighbours were 7.9% short of the 4 mm asked for. Every lattice
    neighbour is now within 0.5%."""
    d = haunch()
    d.pattern.update(count=3, count_v=3, fill="clip")
    assert len(d.placements) == 9
    g = neighbour_spacings(d, 4.0)
    assert len(g) == 12  # the 3 x 3 lattice's 6 row and 6 column neighbours
    assert np.abs(g / 4.0 - 1).max() < 0.005
    d.undo()


def test_a_counted_grid_says_what_it_made_and_why() -> None:
    """``count=3, count_v=3`` where one corner's footprint would cross the region's edge:
    8 placements, and the label says so instead of a bare "grid 3 x 3"."""
    d = haunch()
    made = d.pattern.update(count=3, count_v=3)
    assert len(made) == 8
    assert d.pattern.label() == "grid 3 x 3, 4.0 mm: 8 of 9 (1 crosses the region's edge)"
    d.undo()
    made = d.pattern.update(count=3, count_v=3, fill="clip")
    assert len(made) == 9 and d.pattern.label() == "grid 3 x 3, 4.0 mm"
    d.undo()


def test_counted_rows_and_grids_name_what_is_missing() -> None:
    plate = tw.Surface(tw.samples.plate())
    top = plate.face_normals[:, 2] > 0.99
    sp = plate.snap((25.0, 0.0, 1.5))  # 5 mm from the top's edge at x = 30
    el = tw.Element.circle(radius=1.0)
    row = Pattern("row", el, sp, step_u=(4.0, 0.0), count_u=4)
    assert len(row.generate(plate, top)) == 2
    assert row.label() == "row of 2, 4.0 mm: 2 of 4 (2 outside the region)"
    grid = Pattern("grid", el, sp, step_u=(4.0, 0.0), step_v=(0.0, 4.0), count_u=4, count_v=2)
    assert len(grid.generate(plate, top)) == 4
    assert grid.label() == "grid 2 x 2, 4.0 mm: 4 of 8 (4 outside the region)"
    whole = grid.update(step_u=(-4.0, 0.0))  # the other way there is room for all 8
    assert len(whole.generate(plate, top)) == 8 and whole.label() == "grid 4 x 2, 4.0 mm"


@cache
def grip_grid() -> tw.Design:
    """The grip with "grid 16 x 7 around, 5.9 x 7.8 mm" accepted (place, two pastes)."""
    s = tw.Surface(tw.samples.cylinder_grip())
    d = tw.Design(s)
    a = d.place(tw.Element.circle(radius=2.0), at=(15, 0, 5))
    x, y, _ = s.tangent_frame(a.at)
    right, below = s.exp_map(a.at, x, y, np.array([[5.94, 0.0], [0.3, -7.8]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    d.accept()
    return d


@pytest.mark.parametrize("factor", [1.1, 1.25, 1.5, 2.0])
def test_rows_of_a_loop_grid_stay_when_its_spacing_grows(factor: float) -> None:
    """At 1.25x (7.43 mm) the 13 elements a ring takes are 7.25 mm apart, 3.4% off the
    asked spacing: the anchor's row took that, every other row was dropped for missing
    3% ("grid 13 x 1"). Each row is now as good as the anchor's."""
    d = grip_grid()
    assert d.pattern.label() == "grid 16 x 7 around, 5.9 x 7.8 mm"
    d.update_pattern(spacing=5.94 * factor)
    try:
        n = round(2 * np.pi * 15 / (5.94 * factor))
        row = np.round(np.array([p.point[2] for p in d.placements]) / 7.8).astype(int)
        assert len(np.unique(row)) == 7  # every row is still there, and full
        assert np.array_equal(np.bincount(row - row.min()), [n] * 7)
        assert d.pattern.label().startswith(f"grid {n} x 7 around, ")
    finally:
        d.undo()


def test_a_loop_label_shows_the_spacing_it_closes_with() -> None:
    """A 4.0 mm row round the grip (r = 15) closes with 24 elements 3.927 mm apart along
    the circle; the label said "4.0 mm"."""
    s = grip_grid().surface
    sp = s.snap((15.0, 0.0, 0.0))
    side = np.abs(s.face_normals[:, 2]) < 0.01
    row = Pattern("row", DOT, sp, step_u=(4.0, 0.0), loop=True)
    specs = row.generate(s, side)
    c = s.points(np.array([q.at.face for q in specs]), np.array([q.at.bary for q in specs]))
    angle = np.sort(np.arctan2(c[:, 1], c[:, 0]))
    arcs = np.diff(np.r_[angle, angle[0] + 2 * np.pi]) * np.hypot(c[:, 0], c[:, 1]).mean()
    assert len(specs) == 24 and np.allclose(arcs, 2 * np.pi * 15 / 24, rtol=2e-3)
    assert row.label() == "row of 24 around, 3.9 mm"
    assert row.spacings == (4.0,)  # the asked spacing stays the pattern's parameter


def test_a_closed_curve_label_shows_the_spacing_it_closes_with() -> None:
    plate = tw.Surface(tw.samples.plate())
    t = np.linspace(0, 2 * np.pi, 25)  # the last point is the first: the curve closes
    ring = tuple(plate.snap((10 * np.cos(a), 10 * np.sin(a), 1.5)) for a in t)
    curve = Pattern("curve", DOT, ring[0], points=ring, spacing=3.4)
    specs = curve.generate(plate)
    c = plate.points(np.array([q.at.face for q in specs]), np.array([q.at.bary for q in specs]))
    c = c[np.argsort(np.arctan2(c[:, 1], c[:, 0]))]
    gaps = np.linalg.norm(c - np.roll(c, 1, axis=0), axis=1)
    assert len(c) == 18 and np.ptp(gaps) < 0.01  # 62.8 mm in 18 equal steps of 3.49
    assert curve.label() == f"curve of 18, {gaps.mean():.1f} mm" == "curve of 18, 3.5 mm"


def test_update_pattern_takes_a_region_and_replays_it() -> None:
    """``update_pattern(region=)`` was documented (and had a log field) but every call was
    refused as "cannot change 'region' of a pattern"."""
    d = grip_grid()
    small = round_the_anchor(d)
    try:
        made = d.update_pattern(region=tw.Region.from_mask(small, surface=d.surface))
        faces = np.array([p.at.face for p in made])
        assert 0 < len(made) < 16 * 7 and small[faces].all()
        assert d.state.patterns[0].region.faces.tolist() == np.flatnonzero(small).tolist()
        again = tw.Design.from_document(json.loads(json.dumps(document(d.surface, d.log))))
        assert [p.to_dict() for p in again.placements] == [p.to_dict() for p in d.placements]
        code = d.to_code()
        assert "region=tw.Region.from_dict(" in code
        ns: dict[str, object] = {}
        exec(compile(code, "<to_code>", "exec"), ns)
        replayed = ns["design"]
        assert isinstance(replayed, tw.Design)
        assert [p.to_dict() for p in replayed.placements] == [p.to_dict() for p in d.placements]
    finally:
        d.undo()
    assert d.pattern.label() == "grid 16 x 7 around, 5.9 x 7.8 mm"


def round_the_anchor(d: tw.Design) -> np.ndarray:
    """(m,) bool: the grip's side faces within 12 mm of the grid's anchor."""
    near = np.linalg.norm(d.surface.mesh.triangles_center - (15, 0, 5), axis=1) < 12
    return near & (np.abs(d.surface.face_normals[:, 2]) < 0.01)


def test_a_refused_update_leaves_the_accepted_patterns_label(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A region-only update regenerated the committed pattern object itself, and
    ``generate`` writes the label's facts into the object it runs on: an update refused
    after generating (one element over the limit) left the state's label describing the
    refused result. It now regenerates a copy, and a generation forgets what the last one
    found."""
    import tabby_widget.design as design_module

    d = grip_grid()
    before = d.pattern.label()
    small = round_the_anchor(d)
    probe = replace(d.pattern.pattern, _extra={})
    assert probe.generate(d.surface, d.region.mask) and probe.label() == before
    n_small = len(probe.generate(d.surface, small))
    assert 0 < n_small < 16 * 7 and "16 x 7" not in probe.label(), probe.label()
    d.place(DOT, at=(-15, 0, -20))  # one placement outside the pattern
    try:
        log = list(d.log)
        monkeypatch.setattr(design_module, "_estimate_count", lambda *a: None)  # refuse late
        with tw.limits.override(max_elements=n_small), pytest.raises(tw.TabbyError):
            d.update_pattern(region=tw.Region.from_mask(small, surface=d.surface))
        assert d.pattern.label() == before and d.log == log
    finally:
        d.undo()


def test_a_part_read_from_stl_is_as_developable_as_the_sample() -> None:
    """Developable regions take the plain lattice steps; the test asked for angle deficits
    under 1e-9 rad, which float32 coordinates (every STL and 3MF) break at flat vertices
    (3e-8 to 8e-8 rad), so a grip read from STL took the compass. It now asks whether the
    curvature matters at the lattice's step."""
    from tabby_widget.lattice import developable

    m = tw.samples.cylinder_grip()
    f32 = trimesh.Trimesh(m.vertices.astype(np.float32).astype(np.float64), m.faces)
    for mesh in (m, f32):
        s = tw.Surface(mesh)
        side = np.abs(s.face_normals[:, 2]) < 0.01
        assert developable(s, side, 5.0)
    ball = tw.Surface(tw.samples.sphere())  # r = 20: K s^2 = 0.0625 at 5 mm
    everywhere = np.ones(len(ball.faces), dtype=bool)
    assert not developable(ball, everywhere, 5.0)
    assert developable(ball, everywhere, 0.5)  # 6e-4: columns 0.5 mm apart stay so to 0.03%
