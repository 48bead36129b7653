"""The paper's task through the Design API: place, paste twice, accept; region and pattern ops."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

import tabby_widget as tw

SPACING = 5.0
R = 1.2


def _seed(surface: tw.Surface, name: str) -> np.ndarray:
    v = surface.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    if name == "plate":
        return np.array([0.0, 0.0, hi[2]])
    if name == "sphere":
        return np.array([hi[0], 0.0, 0.0])
    zc = (lo[2] + hi[2]) / 2  # cylinder / cone side, at mid height on +x
    band = np.abs(v[:, 2] - zc) < 1.0
    return np.array([np.linalg.norm(v[band, :2], axis=1).max(), 0.0, zc])


def _demo_points(design: tw.Design, first: tw.Placement) -> tuple[np.ndarray, np.ndarray]:
    """Points one spacing to the right of and below the first placement, on the surface."""
    s = design.surface
    x, y, _ = s.tangent_frame(first.at, first.rotation)
    pts = s.exp_map(first.at, x, y, np.array([[SPACING, 0.0], [0.0, -SPACING]]))[0]
    return pts[0], pts[1]


def _nearest_spacings(points: np.ndarray) -> np.ndarray:
    from scipy.spatial import cKDTree

    d, _ = cKDTree(points).query(points, k=2)
    return d[:, 1]


@pytest.mark.parametrize(
    ("name", "tol"), [("plate", 0.03), ("grip", 0.03), ("cone", 0.03), ("sphere", 0.05)]
)
def test_the_papers_task_in_four_calls(
    request: pytest.FixtureRequest, name: str, tol: float
) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    design = tw.Design(surface)
    first = design.place(tw.Element.circle(radius=R), at=_seed(surface, name))
    right, below = _demo_points(design, first)
    design.paste(at=right)
    design.paste(at=below)
    assert design.suggestion is not None
    assert design.suggestion.kind == "grid"
    made = design.accept()
    assert len(made) >= 9
    assert design.pattern is not None and design.pattern.kind == "grid"
    centres = np.array([p.point for p in design.placements])
    # a regular lattice: around the demonstration (its 5 x 5 neighbourhood, where chords
    # are still close to geodesic lengths) every element's nearest neighbour sits one
    # demonstrated spacing away; tests/test_patterns.py checks the whole fill geodesically
    near = np.linalg.norm(centres - first.point, axis=1) < 2.9 * SPACING
    assert near.sum() >= 9
    if design.pattern.pattern.loop:
        # a row closing around the part snaps its spacing to C / round(C / s) (no seam),
        # which can be up to 1 / (2N) off the demonstration; the other axis is exact
        c = 2 * np.pi * np.linalg.norm(first.point[:2])
        tol += abs(c / round(c / SPACING) / SPACING - 1)
    assert np.abs(_nearest_spacings(centres)[near] / SPACING - 1).max() < tol
    region = design.region
    assert region is not None
    assert all(region.mask[p.at.face] for p in design.placements)
    design.texture(kind="bump", height=0.5)
    solid = design.build()
    assert solid.is_watertight and solid.volume > surface.mesh.volume


def test_accept_is_undoable_and_replays(grip: tw.Surface, tmp_path) -> None:
    design = tw.Design(grip)
    first = design.place(tw.Element.circle(radius=R), at=_seed(grip, "grip"))
    right, below = _demo_points(design, first)
    design.paste(at=right)
    design.paste(at=below)
    before = design.state
    made = design.accept()
    assert len(design.placements) == len(made) > 3
    design.undo()
    assert design.state == before
    design.redo()
    design.pattern.update(spacing=6.0)
    assert design.log[-1]["op"] == "update_pattern"
    design.save(tmp_path / "g.tabby.json")
    again = tw.Design.load(tmp_path / "g.tabby.json")
    assert again.state == design.state
    ns: dict = {}
    exec(compile(design.to_code(), "<to_code>", "exec"), ns)
    assert ns["design"].state == design.state


def test_reject_offers_the_next_and_never_the_same_again(plate: tw.Surface) -> None:
    design = tw.Design(plate)
    first = design.place(tw.Element.star(), at=_seed(plate, "plate"))
    right, _ = _demo_points(design, first)
    design.paste(at=right)
    offered = [s.key for s in design.suggestions]
    assert len(offered) >= 2  # the row and its perpendicular-twin grid
    design.reject()
    assert [s.key for s in design.suggestions] == offered[1:]
    assert design.log[-1] == {"v": 1, "op": "reject", "index": 0, "key": offered[0]}


def test_no_suggestion_is_not_an_error(plate: tw.Surface) -> None:
    design = tw.Design(plate)
    assert design.suggestions == []
    with pytest.raises(tw.TabbyError, match="no suggestion to accept"):
        design.accept()
    with pytest.raises(tw.TabbyError, match="no suggestion to reject"):
        design.reject()
    top = plate.vertices[:, 2].max()
    design.place(tw.Element.circle(radius=R), at=(0.0, 0.0, top))
    design.paste(at=(0.0, 0.0, top))  # on top of each other: nonsense, but never an error
    assert isinstance(design.suggestions, list)


def test_region_is_set_by_the_first_placement_and_adjustable(grip: tw.Surface) -> None:
    design = tw.Design(grip)
    assert design.region is None
    design.place(tw.Element.circle(radius=R), at=_seed(grip, "grip"))
    side = design.region
    assert side is not None
    normals = grip.face_normals[side.faces]
    assert np.abs(normals[:, 2]).max() < 0.5  # the outer side, not the caps
    grown = design.grow_region(2)
    assert set(side.faces) < set(grown.faces)
    design.shrink_region(2)
    design.undo()
    assert design.region == grown
    top = int(np.argmax(grip.face_normals[:, 2]))
    design.paint_region([top])
    assert design.region.mask[top]
    design.paint_region([top], erase=True)
    assert not design.region.mask[top]
    with pytest.raises(tw.TabbyError):
        design.paint_region(["x"])
    with pytest.raises(tw.TabbyError):
        design.grow_region(0)
    records = json.loads(json.dumps(design.log))
    assert [r["op"] for r in records] == [
        "place",
        "grow_region",
        "shrink_region",
        "undo",
        "paint_region",
        "paint_region",
    ]
    again = tw.Design.from_document(
        {
            "format": "tabby-design",
            "version": 1,
            "surface": {"sample": "cylinder_grip"},
            "log": records,
        }
    )
    assert again.region == design.region


def test_elements_of_a_pattern_bump_watertight_after_a_read_back(
    plate: tw.Surface, tmp_path
) -> None:
    design = tw.Design(plate)
    first = design.place(tw.Element.polygon(n=6, radius=R), at=_seed(plate, "plate"))
    right, below = _demo_points(design, first)
    design.paste(at=right)
    design.paste(at=below)
    design.accept()
    design.texture(kind="deboss", depth=0.6)
    out = design.export(tmp_path / "plate.stl")
    back = trimesh.load(out)
    back.merge_vertices()
    assert back.is_watertight and back.volume < plate.mesh.volume
