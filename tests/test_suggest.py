"""Inference from demonstrations: the paper's task, rules, rejection and nonsense input."""

from __future__ import annotations

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget.suggest import Suggestion, demonstration, infer

EL = tw.Element.circle(radius=1.0)


def placement(
    surface: tw.Surface, pid: int, at, element=EL, rotation: float = 0.0, scale: float = 1.0
) -> tw.Placement:
    sp = surface.snap(at)
    return tw.Placement(
        pid,
        element,
        sp,
        rotation,
        scale,
        tuple(surface.point(sp).tolist()),
        tuple(surface.normal(sp).tolist()),
    )


def centres(surface: tw.Surface, s: Suggestion) -> np.ndarray:
    return surface.points(
        np.array([x.at.face for x in s.specs]), np.array([x.at.bary for x in s.specs])
    )


def paper_demo(surface: tw.Surface, at, step: float = 4.0) -> list[tw.Placement]:
    """One element, a copy to its right and one below (geodesic offsets from the first)."""
    p0 = placement(surface, 1, at)
    x, y, _ = surface.tangent_frame(p0.at)
    pts = surface.exp_map(p0.at, x, y, np.array([[step, 0.0], [0.0, -step]]))[0]
    return [p0, placement(surface, 2, pts[0]), placement(surface, 3, pts[1])]


CASES = {
    "plate": (tw.samples.plate, (0.0, 0.0, 1.5), lambda n: n[:, 2] > 0.99, 0.03),
    "cylinder": (
        tw.samples.cylinder_grip,
        (15.0, 0.0, 0.0),
        lambda n: np.abs(n[:, 2]) < 0.01,
        0.03,
    ),
    "sphere": (tw.samples.sphere, (20.0, 0.0, 0.0), lambda n: np.ones(len(n), bool), 0.05),
    "cone": (tw.samples.cone, (10.0, 0.0, 0.0), lambda n: n[:, 2] > -0.99, 0.03),
}


@pytest.mark.parametrize("name", list(CASES))
def test_paper_task(name: str) -> None:
    make, at, region, tol = CASES[name]
    s = tw.Surface(make())
    mask = region(s.face_normals)
    demos = paper_demo(s, at)
    best = infer(s, demonstration(demos), mask)[0]
    assert best.kind == "grid" and best.label.startswith("grid")
    p = centres(s, best)
    assert len(p) >= 9
    assert mask[[x.at.face for x in best.specs]].all()
    for d in demos:  # the demonstrations are part of the completion (loops snap them
        # onto the parallel: a geodesic "to the right" on the cone leaves it by 0.36 mm)
        assert np.linalg.norm(p - d.point, axis=1).min() < 0.5
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    nearest = d.min(axis=1)
    assert nearest.min() >= 2.0 + 0.3 - 1e-6  # no overlaps, min_gap kept
    assert np.all(np.abs(nearest - 4.0) <= tol * 4.0)


def test_two_placements_row_then_twin_grid() -> None:
    s = tw.Surface(tw.samples.plate())
    demos = [placement(s, 1, (0, 0, 1.5)), placement(s, 2, (5, 0, 1.5))]
    out = infer(s, demos)
    assert [x.kind for x in out] == ["row", "grid"]
    assert out[0].score > out[1].score
    assert out[1].pattern.spacings == pytest.approx((5.0, 5.0))


def test_three_collinear_refines_row_and_curve() -> None:
    s = tw.Surface(tw.samples.plate())
    row = [placement(s, i, (4.0 * i, 0, 1.5)) for i in range(3)]
    best = infer(s, row)[0]
    assert best.kind == "row" and best.pattern.spacings[0] == pytest.approx(4.0, rel=1e-6)
    ang = np.radians([0, 15, 30])
    pts = np.cumsum(np.c_[4 * np.cos(ang), 4 * np.sin(ang)], axis=0) - [4, 0]
    bend = [placement(s, i, (x - 10, y - 10, 1.5)) for i, (x, y) in enumerate(pts)]
    out = infer(s, bend)
    assert out[0].kind == "curve" and len(out[0].specs) > 3


def test_progressions_carried() -> None:
    s = tw.Surface(tw.samples.plate())
    demos = [
        placement(s, i, (-20 + 4.0 * i, 0, 1.5), rotation=15.0 * i, scale=1.0 + 0.1 * i)
        for i in range(3)
    ]
    best = infer(s, demos)[0]
    assert best.pattern.rotation_step == pytest.approx(15.0)
    assert best.pattern.scale_step == pytest.approx(0.1)
    assert "turning +15°" in best.label


def test_rejection_is_respected() -> None:
    s = tw.Surface(tw.samples.plate())
    demos = [placement(s, 1, (0, 0, 1.5)), placement(s, 2, (5, 0, 1.5))]
    first = infer(s, demos)
    again = infer(s, demos, rejected=frozenset({first[0].key}))
    assert first[0].key not in {x.key for x in again} and again[0].key == first[1].key
    assert infer(s, demos) == first  # keys and results are stable


def test_demonstration_run() -> None:
    s = tw.Surface(tw.samples.plate())
    star = tw.Element.star()
    ps = [
        placement(s, 1, (0, 0, 1.5), star),
        placement(s, 2, (4, 0, 1.5)),
        placement(s, 3, (8, 0, 1.5), tw.Element.circle(radius=1.1)),
    ]
    assert [p.id for p in demonstration(ps)] == [2, 3]
    assert demonstration([]) == []


def test_nonsense_input() -> None:
    s = tw.Surface(tw.samples.plate())
    top = s.face_normals[:, 2] > 0.99
    on_top = [placement(s, 1, (0, 0, 1.5)), placement(s, 2, (0.1, 0, 1.5))]
    assert infer(s, on_top, top) == []
    assert infer(s, on_top[:1], top) == []
    across = [placement(s, 1, (0, 0, 1.5)), placement(s, 2, (0, 0, -1.5))]
    assert infer(s, across, top) == []
    rng = np.random.default_rng(3)
    for _ in range(10):
        xy = rng.uniform(-25, 25, (3, 2))
        demos = [placement(s, i, (x, y, 1.5)) for i, (x, y) in enumerate(xy)]
        for sug in infer(s, demos, top):  # no error; whatever is offered is clean
            p = centres(s, sug)
            d = np.linalg.norm(p[:, None] - p[None], axis=2)
            np.fill_diagonal(d, np.inf)
            gen = len(sug.specs) - 3
            assert gen <= 0 or np.sort(d.min(axis=1))[3:].min() > 1.0
