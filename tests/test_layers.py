"""Textures per layer: ``Design.texture(..., target=)``, ``texture_of`` and the mixed build."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import tabby_widget as tw

DOT = tw.Element.circle(radius=1.5)
HEIGHT, DEPTH = 0.6, 0.5


def mixed_plate() -> tuple[tw.Design, list[int]]:
    """9 bumps and 3 debossed dots, apart, on the plate's top (z = 1.5)."""
    d = tw.Design(tw.samples.plate())
    pts = [(x, y, 1.5) for x in (-15.0, -5.0, 5.0) for y in (-10.0, 0.0, 10.0)]
    d.place(DOT, at=pts[0])
    for p in pts[1:]:
        d.paste(at=p)
    cut = [d.paste(at=(18.0, y, 1.5)).id for y in (-10.0, 0.0, 10.0)]
    d.texture("bump", height=HEIGHT)
    d.texture("deboss", depth=DEPTH, target=cut)
    return d, cut


def test_a_mixed_plate_adds_the_bumps_and_cuts_the_marks() -> None:
    d, _ = mixed_plate()
    assert [d.texture_of(p).kind for p in d.placements] == ["bump"] * 9 + ["deboss"] * 3
    assert d.texture_settings.kind == "bump"
    solid = d.build()
    body = d.surface.mesh.volume
    area = DOT.geometry.area
    expected = body + 9 * area * HEIGHT - 3 * area * DEPTH
    assert solid.is_watertight and solid.is_volume
    assert solid.volume == pytest.approx(expected, rel=0.05)
    assert solid.euler_number == d.surface.mesh.euler_number == 2
    # the cut is really there: the debossed dots lower the volume below the bumps alone
    assert solid.volume < body + 9 * area * HEIGHT - 2 * area * DEPTH


def test_an_untargeted_texture_replaces_the_layers() -> None:
    d, _ = mixed_plate()
    d.texture("deboss", depth=DEPTH)
    assert d.texture_layers == []
    assert {d.texture_of(p).kind for p in d.placements} == {"deboss"}


def test_a_later_layer_wins_for_the_placements_it_covers() -> None:
    d, cut = mixed_plate()
    d.select(cut[0])
    d.texture("bump", height=1.0, target="selection")
    assert d.log[-1]["target"] == [cut[0]]
    assert d.texture_of(cut[0]).params["height"] == 1.0
    assert [d.texture_of(i).kind for i in cut[1:]] == ["deboss", "deboss"]


def test_undo_and_redo_of_a_targeted_texture() -> None:
    d, cut = mixed_plate()
    d.undo()
    assert {d.texture_of(p).kind for p in d.placements} == {"bump"}
    d.redo()
    assert [d.texture_of(i).kind for i in cut] == ["deboss"] * 3


@pytest.mark.parametrize(
    ("target", "error", "message"),
    [
        ([99], tw.PlacementError, "no placement #99"),
        ([], tw.PlacementError, "lists no placements"),
        ("everything", tw.TabbyError, "'selection'"),
        (0, tw.TabbyError, "there is no pattern 0"),
        (2.5, tw.TabbyError, "got float"),
    ],
)
def test_bad_targets_change_nothing(target: object, error: type, message: str) -> None:
    d, _ = mixed_plate()
    state, n = d.state, len(d.log)
    with pytest.raises(error, match=message):
        d.texture("deboss", depth=DEPTH, target=target)
    assert d.state == state and len(d.log) == n


def test_a_bump_over_a_cut_is_refused_by_the_build() -> None:
    d, _ = mixed_plate()
    d.paste(at=(18.0, 1.0, 1.5))  # a bump overlapping the debossed dot at y = 0
    with pytest.raises(tw.BuildError, match=r"element #\d+ \(deboss\) overlaps element #13"):
        d.build()


def test_replay_of_a_layered_design_exports_the_same_bytes(tmp_path: Path) -> None:
    d, _ = mixed_plate()
    d.export(tmp_path / "a.stl")
    d.save(tmp_path / "d.tabby.json")
    tw.Design.load(tmp_path / "d.tabby.json").export(tmp_path / "b.stl")
    code = d.to_code()
    assert "target=[10, 11, 12]" in code
    env: dict[str, object] = {}
    exec(compile(code, "<to_code>", "exec"), env)
    env["design"].export(tmp_path / "c.stl")  # type: ignore[attr-defined]
    a = (tmp_path / "a.stl").read_bytes()
    assert a == (tmp_path / "b.stl").read_bytes() == (tmp_path / "c.stl").read_bytes()


def test_old_texture_records_without_a_target_still_replay() -> None:
    d = tw.Design(tw.samples.plate())
    at = d.surface.snap((0.0, 0.0, 1.5)).to_dict()
    d.apply({"v": 1, "op": "place", "element": DOT.to_dict(), "at": at, "rotation": 0, "scale": 1})
    d.apply({"v": 1, "op": "texture", "kind": "deboss", "depth": 0.5, "min_gap": 0.3})
    assert d.texture_settings.kind == "deboss" and d.texture_layers == []
    assert "target" not in d.to_code()
    # and an untargeted texture is still recorded as older versions wrote (and read) it
    d.texture("bump", height=0.6)
    assert set(d.log[-1]) == {"v", "op", "kind", "height", "min_gap"}


def _on_shade(z: float, a: float) -> tuple[float, float, float]:
    r = 40.0 - 15.0 * (z + 25.0) / 50.0  # the default shade's outer radius at height z
    return (r * math.cos(a), r * math.sin(a), z)


def test_holes_on_one_pattern_and_bumps_on_another_of_a_lampshade(tmp_path: Path) -> None:
    d = tw.Design(tw.samples.lampshade())
    for z, el in ((-10.0, tw.Element.circle(radius=1.5)), (10.0, tw.Element.polygon(n=6))):
        d.place(el, at=_on_shade(z, 0.0))
        d.paste(at=_on_shade(z, 0.25))
        d.paste(at=_on_shade(z, 0.5))
        d.accept(0)
    holes, bumps = d.patterns
    bumps.update(fill="clip")  # its placements are clipped to its region by the build
    d.texture("bump", height=HEIGHT)
    d.texture("hole", depth=3.0, target=holes)
    assert d.log[-1]["target"] == {"pattern": 0}
    n = len(holes.placements)
    assert n >= 10 and len(bumps.placements) >= 10
    solid = d.build()
    assert solid.is_watertight and solid.is_volume
    assert solid.euler_number == d.surface.mesh.euler_number - 2 * n
    # the layer follows the pattern when it is regenerated
    holes.update(spacing=12.0)
    m = len(holes.placements)
    assert m != n and {d.texture_of(p).kind for p in holes.placements} == {"hole"}
    assert d.build().euler_number == d.surface.mesh.euler_number - 2 * m
    d.save(tmp_path / "d.tabby.json")
    again = tw.Design.load(tmp_path / "d.tabby.json")
    assert again.build().euler_number == d.surface.mesh.euler_number - 2 * m
    assert "target=design.patterns[0]" in d.to_code()
