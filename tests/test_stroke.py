"""Drawing a line: ``Design.suggest_stroke`` offers a curve pattern along it; element swap."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import tabby_widget as tw

R = 15.0  # the grip's outer radius
DOT = tw.Element.circle(radius=1.0)


@pytest.fixture
def design(grip: tw.Surface) -> tw.Design:
    d = tw.Design(grip)
    d.place(DOT, at=(R, 0.0, 0.0))
    return d


def helix(n: int = 40, turn: float = 0.8, rise: float = 20.0) -> np.ndarray:
    """(n, 3) points of a line drawn diagonally across the grip's side from (R, 0, 0)."""
    a, z = np.linspace(0.0, turn, n), np.linspace(0.0, rise, n)
    return np.stack([R * np.cos(a), R * np.sin(a), z], axis=1)


def unrolled(design: tw.Design, specs: list[tw.Spec] | tuple) -> np.ndarray:
    """(k, 2) centres in the grip's unrolled side (arc length around, height), by height."""
    c = np.array([design.surface.point(s.at) for s in specs])
    c = c[np.argsort(c[:, 2])]
    return np.stack([R * np.unwrap(np.arctan2(c[:, 1], c[:, 0])), c[:, 2]], axis=1)


def test_a_line_across_the_side_offers_a_curve_spaced_along_the_surface(
    design: tw.Design,
) -> None:
    anchor = design.placements[0].point
    sug = design.suggest_stroke(helix())
    assert design.suggestions[0].key == sug.key and sug.pattern.kind == "curve"
    spacing = DOT.size + design.texture_settings.min_gap
    assert sug.pattern.spacing == pytest.approx(spacing)
    # a helix is a geodesic of the cylinder: distances along the surface are unrolled ones
    steps = np.linalg.norm(np.diff(unrolled(design, sug.specs), axis=0), axis=1)
    assert len(steps) >= 5
    np.testing.assert_allclose(steps, spacing, rtol=0.03)
    region = design.region
    assert region is not None and all(region.mask[s.at.face] for s in sug.specs)
    made = design.accept(0)
    assert design.pattern is not None and design.pattern.kind == "curve"
    assert len(made) == len(sug.specs) and len(design.placements) == len(made)
    # the selected placement's spot is one of the curve's (to the curve's sampling)
    assert min(np.linalg.norm(p.point - anchor) for p in made) < 0.01 * spacing


def test_a_given_spacing_and_the_replays(design: tw.Design, tmp_path: Path) -> None:
    design.suggest_stroke(helix(), spacing=4.0)
    design.accept(0)
    steps = np.linalg.norm(np.diff(unrolled(design, design.placements), axis=0), axis=1)
    np.testing.assert_allclose(steps, 4.0, rtol=0.03)
    design.save(tmp_path / "d.tabby.json")
    again = tw.Design.load(tmp_path / "d.tabby.json")
    env: dict[str, object] = {}
    exec(compile(design.to_code(), "<to_code>", "exec"), env)
    for other in (again, env["design"]):
        assert [p.at for p in other.placements] == [p.at for p in design.placements]  # type: ignore[attr-defined]


def test_reject_withdraws_the_curve_and_undo_brings_it_back(design: tw.Design) -> None:
    sug = design.suggest_stroke(helix())
    design.reject()
    assert all(s.key != sug.key for s in design.suggestions)
    design.undo()
    assert design.suggestions[0].key == sug.key
    design.place(DOT, at=(-R, 0.0, 0.0))  # the placements changed: no longer offered
    assert all(s.key != sug.key for s in design.suggestions)


@pytest.mark.parametrize(
    ("points", "error", "message"),
    [
        ([(R, 0.0, 5.0)], tw.PatternError, "2 distinct points"),
        ([(R, 0.0, 5.0)] * 3, tw.PatternError, "2 distinct points"),
        ([(R, 0.0, 5.0)] * 501, tw.PatternError, "max_stroke_points"),
        ([(R, 0.0, 5.0), (math.nan, 0.0, 0.0)], tw.PlacementError, "finite"),
        ([(R, 0.0, 5.0), (math.inf, 0.0, 0.0)], tw.PlacementError, "finite"),
        ("line", tw.PatternError, "a line is a list of points"),
    ],
)
def test_bad_lines_change_nothing(
    design: tw.Design, points: object, error: type, message: str
) -> None:
    state, n = design.state, len(design.log)
    with pytest.raises(error, match=message):
        design.suggest_stroke(points)
    assert design.state == state and len(design.log) == n


def test_a_line_that_would_make_too_many_elements_is_refused_before_generating(
    design: tw.Design,
) -> None:
    state, n = design.state, len(design.log)
    # the helix is ~25 mm long: ~250 elements at 0.1 mm
    with (
        tw.limits.override(max_elements=50),
        pytest.raises(tw.PatternError, match=r"about 2\d\d elements.*max_elements"),
    ):
        design.suggest_stroke(helix(), spacing=0.1)
    assert design.state == state and len(design.log) == n


def test_a_line_needs_a_selection_and_a_positive_spacing(design: tw.Design) -> None:
    with pytest.raises(tw.PatternError, match="spacing"):
        design.suggest_stroke(helix(), spacing=-1.0)
    design.select(None)
    with pytest.raises(tw.PlacementError, match="select the placement"):
        design.suggest_stroke(helix())


def test_an_element_swap_is_one_move_with_the_size_checks(
    design: tw.Design, tmp_path: Path
) -> None:
    (old,) = design.placements
    design.move(old.id, rotation=10.0)  # no swap: the record older versions wrote
    assert set(design.log[-1]) == {"v", "op", "id", "to", "rotation", "scale"}
    design.undo()
    star = tw.Element.star(points=5, outer=1.2, inner=0.5)
    new = design.move(old.id, element=star)
    assert (new.id, new.at, new.element) == (old.id, old.at, star)
    rec = design.log[-1]
    assert rec["op"] == "move" and rec["element"] == star.to_dict()
    shadow, _ = design.shadow(new)
    assert np.linalg.norm(shadow - new.point, axis=1).max() < 1.3 * star.radius
    state, n = design.state, len(design.log)
    for bad in (tw.Element.circle(radius=500.0), tw.Element.circle(radius=1e-6)):
        with pytest.raises(tw.PlacementError, match=r"does not fit|too small"):
            design.move(old.id, element=bad)
    assert design.state == state and len(design.log) == n
    design.save(tmp_path / "d.tabby.json")
    assert tw.Design.load(tmp_path / "d.tabby.json").placements == design.placements
    assert "element=tw.Element.star(" in design.to_code()


def test_a_line_that_runs_onto_another_wall_ends_at_the_region() -> None:
    """A stroke over the rim onto the inner wall (seen through the opening) once put the
    curve's last element 30 mm away, across the jump; the line now ends where it leaves
    the region."""
    d = tw.Design(tw.samples.cylinder_grip())
    a = np.radians(-52.0)
    d.place(tw.Element.circle(radius=1.5), at=(15 * np.cos(a), 15 * np.sin(a), 0.0))
    pts = [(15 * np.cos(a), 15 * np.sin(a), z) for z in np.arange(0.0, 30.1, 3.0)]
    pts += [(-12 * np.cos(a), -12 * np.sin(a), z) for z in (28.0, 24.0, 20.0)]
    d.suggest_stroke(pts)
    d.accept(0)
    centres = np.array([p.point for p in d.patterns[-1].placements])
    gaps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    assert len(centres) >= 5 and gaps.max() < 1.05 * gaps.min()
    assert all(d.region.mask[p.at.face] for p in d.placements)
    with pytest.raises(tw.PatternError, match="leaves the region where it starts"):
        d.select(d.placements[0])
        d.suggest_stroke([(-12 * np.cos(a), -12 * np.sin(a), z) for z in (2.0, 6.0, 10.0)])
