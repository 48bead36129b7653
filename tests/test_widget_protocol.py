"""The widget's kernel side: traits it publishes and every message the view can send.

The message handler is called directly (as the comm would call it), with good and
malformed messages. A refused message must leave the design and the traits as they were,
say why in ``error`` and answer ``{"type": "error", "id": ...}``; nothing may raise.
"""

from __future__ import annotations

import math
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tabby_widget as tw
from tabby_widget import widget as widget_module
from tabby_widget.widget import TabbyWidget, parse_intent


class Harness:
    """A widget on a fresh design, with the replies it sends collected."""

    def __init__(self, surface: tw.Surface, **kwargs: Any) -> None:
        self.design = tw.Design(surface)
        self.widget = TabbyWidget(self.design, **kwargs)
        self.capture()

    def capture(self) -> None:
        """Collect what the widget sends (replies and their buffers) instead of sending it."""
        self.replies: list[dict[str, Any]] = []
        self.buffers: list[list[Any]] = []
        self.widget._spawn = lambda job: job()  # builds run inline, so tests see their end

        def send(content: Any, buffers: Any = None) -> None:
            self.replies.append(content)
            self.buffers.append(list(buffers or []))

        self.widget.send = send  # type: ignore[method-assign]

    def send(self, content: Any, buffers: list[Any] | None = None) -> dict[str, Any]:
        """Deliver one intent as the comm would (an anywidget command); returns the reply."""
        before = len(self.replies)
        envelope = {"id": "cmd-1", "kind": "anywidget-command", "name": "intent", "msg": content}
        self.widget._handle_custom_msg(envelope, buffers or [])
        assert len(self.replies) == before + 1, "every message gets exactly one reply"
        response = self.replies[-1]
        assert response["kind"] == "anywidget-command-response" and response["id"] == "cmd-1"
        return response["response"]

    def snapshot(self) -> tuple[Any, ...]:
        w = self.widget
        return (
            self.design.state,
            len(self.design.log),
            w.shadows_vertices,
            w.shadows_faces,
            w.placements,
            w.selected,
            w.log_length,
            w.region_mask,
            w.suggestions,
            w.suggestion_index,
            w.suggestion_vertices,
            w.suggestion_faces,
        )


def wait_for_labels(w: TabbyWidget) -> None:
    """Wait for the widget's warm-up, which publishes the segment labels when it has them."""
    assert w._warm is not None
    w._warm.join(timeout=120)
    assert not w._warm.is_alive()


def surface_point(surface: tw.Surface, xyz: tuple[float, float, float]) -> tuple[list[float], int]:
    """A point exactly on the surface near ``xyz``, and its face: what a ray hit gives."""
    sp = surface.snap(xyz)
    return surface.point(sp).tolist(), sp.face


@pytest.fixture
def h(grip: tw.Surface) -> Harness:
    return Harness(grip)


def pick(h: Harness, xyz: tuple[float, float, float], rid: str = "r1") -> dict[str, Any]:
    point, face = surface_point(h.design.surface, xyz)
    return h.send({"type": "pick", "id": rid, "point": point, "face": face})


# ---------------------------------------------------------------------- traits


def test_mesh_traits_are_little_endian_float32_and_uint32(h: Harness) -> None:
    s = h.design.surface
    w = h.widget
    assert isinstance(w.mesh_vertices, bytes) and isinstance(w.mesh_faces, bytes)
    assert len(w.mesh_vertices) == s.vertices.shape[0] * 3 * 4
    assert len(w.mesh_faces) == s.faces.shape[0] * 3 * 4
    v = np.frombuffer(w.mesh_vertices, dtype="<f4").reshape(-1, 3)
    f = np.frombuffer(w.mesh_faces, dtype="<u4").reshape(-1, 3)
    np.testing.assert_allclose(v, s.vertices, rtol=1e-6, atol=1e-5)
    np.testing.assert_array_equal(f, s.faces)


def test_initial_state_is_empty(h: Harness) -> None:
    w = h.widget
    assert (w.shadows_vertices, w.shadows_faces, w.placements) == (b"", b"", [])
    assert (w.selected, w.error, w.log_length, w.can_undo, w.can_redo) == (-1, "", 0, False, False)


def test_default_element_is_a_circle_two_percent_of_the_part(h: Harness) -> None:
    el = h.widget.element
    assert el.name == "circle"
    assert el.radius == pytest.approx(0.02 * h.design.surface.scale, rel=0.1)


def shadow_arrays(w: TabbyWidget) -> tuple[np.ndarray, np.ndarray]:
    assert len(w.shadows_vertices) % 12 == 0 and len(w.shadows_faces) % 12 == 0
    v = np.frombuffer(w.shadows_vertices, dtype="<f4").reshape(-1, 3)
    f = np.frombuffer(w.shadows_faces, dtype="<u4").reshape(-1, 3)
    return v, f


def test_shadows_are_merged_with_per_placement_face_ranges(h: Harness) -> None:
    for i, z in enumerate((-15.0, 0.0, 15.0)):
        assert pick(h, (15.0, 0.0, z), rid=f"p{i}")["type"] == "ack"
    w = h.widget
    v, f = shadow_arrays(w)
    assert len(w.placements) == 3 and f.max() < len(v)
    first = 0
    for summary, p in zip(w.placements, h.design.placements, strict=True):
        sv, sf = h.design.shadow(p)
        assert summary["id"] == p.id and summary["element"] == p.element.name
        assert summary["shadow"] == [first, len(sf)]
        np.testing.assert_allclose(summary["point"], p.point)
        ranged = f[first : first + len(sf)]
        np.testing.assert_allclose(v[ranged], sv[sf], rtol=1e-5, atol=1e-4)
        first += len(sf)
    assert first == len(f)


# ---------------------------------------------------------------------- good messages


def test_first_click_places_the_element_then_clicks_paste_copies(h: Harness) -> None:
    r = pick(h, (15.0, 0.0, 0.0), rid="a")
    assert r == {"type": "ack", "id": "a", "message": "placed #1"}
    first = h.design.placements[0]
    np.testing.assert_allclose(
        first.point, surface_point(h.design.surface, (15, 0, 0))[0], atol=1e-9
    )
    assert h.widget.selected == first.id and h.widget.log_length == 1
    r = pick(h, (0.0, 15.0, 10.0), rid="b")
    assert r["type"] == "ack" and r["message"] == "pasted a copy of #1 as #2"
    second = h.design.placements[1]
    assert second.element == first.element and h.widget.selected == second.id
    assert [d["op"] for d in h.design.log] == ["place", "paste"]


def test_click_on_a_placement_selects_it(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    pick(h, (0.0, 15.0, 0.0))
    assert h.widget.selected == 2
    # Slightly off the first one's centre, but on its footprint.
    r = pick(h, (15.0, 0.3, 0.3), rid="s")
    assert r["message"] == "selected #1" and h.widget.selected == 1
    assert len(h.design.placements) == 2
    r = pick(h, (15.0, 0.0, 0.0), rid="s2")
    assert r["message"] == "#1 is already selected"
    assert [d["op"] for d in h.design.log] == ["place", "paste", "select"]


def test_click_on_the_far_side_of_a_thin_wall_does_not_select() -> None:
    thin = tw.Surface(tw.samples.get("plate", thickness=1.0))
    h = Harness(thin)
    pick(h, (0.0, 0.0, 0.5))
    assert h.widget.element.radius > 1.0  # so the bottom is within reach in 3D
    r = pick(h, (0.0, 0.0, -0.5), rid="under")
    assert r["message"] == "pasted a copy of #1 as #2", r


def test_setting_the_element_makes_the_next_click_place_it(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    star = tw.Element.star(points=5, outer=2.0)
    h.widget.element = star
    assert pick(h, (0.0, 15.0, 0.0))["message"] == "placed #2"
    assert h.design.placements[1].element == star
    assert pick(h, (-15.0, 0.0, 0.0))["message"] == "pasted a copy of #2 as #3"


def test_undo_redo_remove_and_select(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    pick(h, (0.0, 15.0, 0.0))
    assert h.send({"type": "undo", "id": "u"}) == {"type": "ack", "id": "u", "message": "undone"}
    assert len(h.widget.placements) == 1 and h.widget.can_redo
    assert h.send({"type": "redo", "id": "r"})["message"] == "redone"
    assert len(h.widget.placements) == 2 and not h.widget.can_redo
    assert h.send({"type": "remove", "id": "d", "target": 2})["message"] == "removed #2"
    assert [p["id"] for p in h.widget.placements] == [1] and h.widget.selected == -1
    assert h.send({"type": "select", "id": "s", "target": 1})["message"] == "selected #1"
    assert h.widget.selected == 1
    assert h.send({"type": "select", "id": "c", "target": None})["message"] == "selection cleared"
    assert h.widget.selected == -1
    assert h.send({"type": "select", "target": None}) == {
        "type": "ack",
        "id": None,
        "message": "selection unchanged",
    }


def test_python_api_calls_refresh_the_view(h: Harness) -> None:
    h.design.place(tw.Element.circle(radius=1.0), at=(15.0, 0.0, 0.0))
    assert len(h.widget.placements) == 1 and h.widget.selected == 1
    assert len(h.widget.shadows_faces) > 0
    h.design.undo()
    assert h.widget.placements == [] and h.widget.shadows_faces == b""


def test_a_success_clears_the_last_error(h: Harness) -> None:
    h.send({"type": "undo", "id": "u"})
    assert h.widget.error == "nothing to undo"
    pick(h, (15.0, 0.0, 0.0))
    assert h.widget.error == ""


# ---------------------------------------------------------------------- refused messages

N = 10**6
BAD_MESSAGES: list[tuple[Any, str]] = [
    (None, "must be a JSON object"),
    ([1, 2, 3], "must be a JSON object"),
    ("pick", "must be a JSON object"),
    ({}, "unknown view message type None"),
    ({"type": "explode"}, "unknown view message type 'explode'"),
    ({"type": 3}, "unknown view message type 3"),
    ({"type": "undo", "extra": 1}, "unexpected field(s) 'extra'"),
    ({"type": "undo", **{f"k{i}": i for i in range(10**5)}}, "unexpected field(s)"),
    ({"type": "pick", "point": [15, 0, 0]}, "needs face"),
    ({"type": "pick", "face": 0}, "needs point"),
    ({"type": "pick", "point": [math.nan, 0.0, 0.0], "face": 0}, "must be finite"),
    ({"type": "pick", "point": [0.0, math.inf, 0.0], "face": 0}, "must be finite"),
    ({"type": "pick", "point": [0, 10**400, 0], "face": 0}, "must be finite"),
    ({"type": "pick", "point": [0.0, 0.0], "face": 0}, "got 2 values"),
    ({"type": "pick", "point": [0.0] * 4, "face": 0}, "got 4 values"),
    ({"type": "pick", "point": [0.0] * N, "face": 0}, f"got {N} values"),
    ({"type": "pick", "point": "15,0,0", "face": 0}, "three numbers"),
    ({"type": "pick", "point": {"x": 1}, "face": 0}, "three numbers"),
    ({"type": "pick", "point": ["1", 0, 0], "face": 0}, "three numbers"),
    ({"type": "pick", "point": [True, 0, 0], "face": 0}, "three numbers"),
    ({"type": "pick", "point": [15, 0, 0], "face": -1}, "face -1 is not on this surface"),
    ({"type": "pick", "point": [15, 0, 0], "face": 10**30}, "is not on this surface"),
    ({"type": "pick", "point": [15, 0, 0], "face": 1.0}, "face must be an integer"),
    ({"type": "pick", "point": [15, 0, 0], "face": True}, "face must be an integer"),
    ({"type": "pick", "point": [15, 0, 0], "face": "7"}, "face must be an integer"),
    ({"type": "pick", "point": [15, 0, 0], "face": [0] * N}, "face must be an integer"),
    ({"type": "undo", "id": 5}, "id must be a short string"),
    ({"type": "undo", "id": "x" * 1000}, "id must be a short string"),
    ({"type": "remove", "target": "1"}, "remove target must be an integer"),
    ({"type": "remove", "target": None}, "remove target must be an integer"),
    ({"type": "remove", "target": -3}, "must be a placement id"),
    ({"type": "remove", "target": 99}, "no placement #99"),
    ({"type": "select", "target": 1.5}, "select target must be an integer"),
    ({"type": "select", "target": 42}, "no placement #42"),
    ({"type": "select"}, "needs target"),
    ({"type": "redo"}, "nothing to redo"),
    ({"type": "accept"}, "needs index"),
    ({"type": "accept", "index": "0"}, "accept index must be an integer"),
    ({"type": "accept", "index": True}, "accept index must be an integer"),
    ({"type": "accept", "index": 0.0}, "accept index must be an integer"),
    ({"type": "accept", "index": 0}, "no suggested pattern to accept"),
    ({"type": "accept", "index": 0, "step": 1}, "unexpected field(s) 'step'"),
    ({"type": "reject"}, "no suggested pattern to reject"),
    ({"type": "reject", "index": 0}, "unexpected field(s) 'index'"),
    ({"type": "cycle"}, "needs step"),
    ({"type": "cycle", "step": 0}, "cycle step must be -1 or 1, got 0"),
    ({"type": "cycle", "step": 2}, "cycle step must be -1 or 1"),
    ({"type": "cycle", "step": "1"}, "cycle step must be an integer"),
    ({"type": "cycle", "step": 1.0}, "cycle step must be an integer"),
    ({"type": "cycle", "step": 1}, "no suggested patterns to cycle through"),
    ({"type": "region", "point": [15, 0, 0]}, "needs face"),
    ({"type": "region", "face": 0}, "needs point"),
    ({"type": "region", "point": [math.nan, 0.0, 0.0], "face": 0}, "region point must be finite"),
    ({"type": "region", "point": [0.0, 0.0], "face": 0}, "region point must be three numbers"),
    ({"type": "region", "point": [15, 0, 0], "face": -1}, "region face -1 is not on this surface"),
    ({"type": "region", "point": [15, 0, 0], "face": "3"}, "region face must be an integer"),
]


@pytest.mark.parametrize(("content", "expected"), BAD_MESSAGES, ids=[e for _, e in BAD_MESSAGES])
def test_bad_message_changes_nothing_and_says_why(h: Harness, content: Any, expected: str) -> None:
    pick(h, (15.0, 0.0, 0.0))  # some state to keep
    before = h.snapshot()
    reply = h.send(content)
    assert reply["type"] == "error"
    assert expected in reply["message"], reply["message"]
    assert h.widget.error == reply["message"]
    assert h.snapshot() == before


def test_undo_with_nothing_to_undo_is_refused(h: Harness) -> None:
    before = h.snapshot()
    assert h.send({"type": "undo", "id": "u"}) == {
        "type": "error",
        "id": "u",
        "message": "nothing to undo",
    }
    assert h.widget.error == "nothing to undo" and h.snapshot() == before


def test_error_reply_carries_the_request_id(h: Harness) -> None:
    reply = h.send({"type": "explode", "id": "abc"})
    assert reply["id"] == "abc" and reply["type"] == "error"
    assert h.send({"type": "explode", "id": 12})["id"] is None


def test_binary_buffers_are_refused(h: Harness) -> None:
    reply = h.send({"type": "undo", "id": "b"}, buffers=[memoryview(b"1234")])
    assert reply["type"] == "error" and "no binary buffers" in reply["message"]


def test_a_point_that_is_not_on_its_face_is_refused(h: Harness) -> None:
    point, face = surface_point(h.design.surface, (15.0, 0.0, 0.0))
    before = h.snapshot()
    far = [point[0], point[1] + 10.0, point[2]]
    reply = h.send({"type": "pick", "id": "f", "point": far, "face": face})
    assert reply["type"] == "error" and f"is not on face {face}" in reply["message"]
    assert h.snapshot() == before


def test_a_design_refusal_is_reported(grip: tw.Surface) -> None:
    # An element far larger than the part cannot be placed: PlacementError, kept readable.
    h = Harness(grip, element=tw.Element.circle(radius=500.0))
    reply = pick(h, (15.0, 0.0, 0.0))
    assert reply["type"] == "error" and reply["message"] == h.widget.error != ""
    assert h.design.placements == [] and h.widget.placements == []


def test_an_internal_failure_is_reported_not_raised(
    h: Harness, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*_args: Any, **_kwargs: Any) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(h.design, "undo", broken)
    reply = h.send({"type": "undo", "id": "x"})
    assert reply == {"type": "error", "id": "x", "message": "internal error (RuntimeError: boom)"}


def test_the_browser_cannot_write_design_state(h: Harness) -> None:
    h.widget.set_state({"placements": [{"id": 7}], "selected": 7, "error": "hi", "height": 300})
    assert h.widget.placements == [] and h.widget.selected == -1 and h.widget.error == ""
    h.widget.set_state(
        {"suggestion_index": 3, "suggestions": [{"index": 0}], "region_mask": b"\x01"}
    )
    assert (h.widget.suggestion_index, h.widget.suggestions, h.widget.region_mask) == (-1, [], b"")
    assert h.widget.height == 300  # view settings are the view's


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4)
    ),
    max_leaves=12,
)
messages = st.one_of(
    json_values,
    st.fixed_dictionaries(
        {
            "type": st.sampled_from(
                [*sorted(set(widget_module.INTENT_FIELDS) - {"build", "download"}), "nope"]
            )
        },
        optional={
            name: json_values
            for name in sorted(set().union(*widget_module.INTENT_FIELDS.values()) | {"id"})
        },
    ),
)


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(content=messages)
def test_any_message_gets_one_reply_and_errors_change_nothing(h: Harness, content: Any) -> None:
    before = h.snapshot()
    reply = h.send(content)
    assert reply["type"] in ("ack", "error")
    if reply["type"] == "error":
        assert reply["message"] and h.snapshot() == before


# ---------------------------------------------------------------------- construction


def test_unknown_keywords_are_a_type_error_with_a_suggestion(grip: tw.Surface) -> None:
    design = tw.Design(grip)
    with pytest.raises(
        TypeError, match=r"unexpected keyword argument 'heigth'; did you mean 'height'"
    ):
        TabbyWidget(design, heigth=300)
    with pytest.raises(TypeError, match=r"needs a tw\.Design"):
        TabbyWidget(grip)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"element must be a tw\.Element"):
        TabbyWidget(design, element="circle")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="height must be an integer"):
        TabbyWidget(design, height=300.0)  # type: ignore[arg-type]


def test_a_missing_bundle_says_how_to_build_it(
    grip: tw.Surface, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(widget_module, "_BUNDLE", tmp_path / "widget.js")
    with pytest.raises(
        FileNotFoundError, match=r"bundle .* is missing\. Build it .* npm run build"
    ):
        TabbyWidget(tw.Design(grip))


def test_from_sample_and_from_file(tmp_path: Path) -> None:
    w = TabbyWidget.from_sample("plate", height=300)
    assert w.height == 300 and w.design.surface.source["sample"] == "plate"
    with pytest.raises(tw.MeshError, match="unknown sample 'plat'"):
        TabbyWidget.from_sample("plat")
    path = tmp_path / "plate.stl"
    w.design.surface.mesh.export(path)
    w2 = TabbyWidget.from_file(path)
    assert len(w2.mesh_faces) == len(w.mesh_faces)


def test_close_stops_following_the_design(h: Harness) -> None:
    h.widget.close()
    h.design.place(tw.Element.circle(radius=1.0), at=(15.0, 0.0, 0.0))
    assert h.widget.placements == []


def test_parse_intent_returns_plain_values() -> None:
    intent = parse_intent({"type": "pick", "id": "i", "point": [1, 2, 3], "face": 4}, face_count=5)
    assert intent.point == (1.0, 2.0, 3.0) and intent.face == 4 and intent.id == "i"
    assert all(isinstance(x, float) for x in intent.point)


def test_the_view_reads_only_traits_the_widget_syncs() -> None:
    """js/src/model.ts names the traits the view reads; each must be synced by the widget."""
    source = (Path(__file__).parent.parent / "js" / "src" / "model.ts").read_text()
    block = source[source.index("export const TRAITS") :]
    block = block[: block.index("} as const")]
    names = set(re.findall(r':\s*"(\w+)"', block))
    synced = set(TabbyWidget.class_trait_names(sync=True))
    assert names and names <= synced, sorted(names - synced)


def test_the_view_sends_only_intents_the_widget_knows() -> None:
    source = (Path(__file__).parent.parent / "js" / "src" / "protocol.ts").read_text()
    sent = set(re.findall(r'type: "(\w+)"', source))
    assert sent - {"ack", "error"} == set(widget_module.INTENT_FIELDS)


# ---------------------------------------------------------------------- regions and patterns


@dataclass(frozen=True)
class FakeRegion:
    faces: np.ndarray
    mask: np.ndarray


@dataclass(frozen=True)
class FakeSpec:
    at: tw.SurfacePoint
    rotation: float = 0.0
    scale: float = 1.0


@dataclass(frozen=True)
class FakeSuggestion:
    label: str
    kind: str
    specs: tuple[FakeSpec, ...]


def _ring(surface: tw.Surface, degrees: list[float], z: float) -> tuple[FakeSpec, ...]:
    return tuple(
        FakeSpec(surface.snap((15 * math.cos(math.radians(a)), 15 * math.sin(math.radians(a)), z)))
        for a in degrees
    )


class FakePatternDesign(tw.Design):
    """The region / suggestion contract of the core, reduced to something predictable.

    Candidate regions are by face normal (0 top cap, 1 outer wall, 2 bottom cap, 3 inner
    wall of the grip). Once two elements are placed it suggests a row of 3 and a grid of
    2 x 2; accepting pastes the suggestion's specs, rejecting drops the suggestions.
    ``select_region`` and ``reject`` do not notify listeners (the widget must publish
    anyway).
    """

    def __init__(self, surface: tw.Surface) -> None:
        super().__init__(surface)
        n = surface.face_normals
        centres = surface.vertices[surface.faces].mean(axis=1)
        radial = np.einsum("ij,ij->i", n[:, :2], centres[:, :2]) / np.maximum(
            np.linalg.norm(centres[:, :2], axis=1), 1e-9
        )
        labels = np.where(n[:, 2] > 0.5, 0, np.where(n[:, 2] < -0.5, 2, 1))
        self._labels = np.where((labels == 1) & (radial < 0), 3, labels).astype(np.int64)
        self._region: FakeRegion | None = None
        self._rejected = False
        self._offers = (
            FakeSuggestion("row of 3, 5.0 mm", "row", _ring(surface, [-20, 0, 20], 0.0)),
            FakeSuggestion("grid 2 x 2, 5.0 mm", "grid", _ring(surface, [-10, 10], 10.0) * 2),
        )

    @property
    def segment_labels(self) -> np.ndarray:
        return self._labels

    @property
    def region(self) -> FakeRegion | None:  # type: ignore[override]
        return self._region

    @property
    def suggestions(self) -> list[FakeSuggestion]:  # type: ignore[override]
        if self._rejected or len(self.placements) < 2:
            return []
        return list(self._offers)

    def suggestion_shadow(self, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
        pts = [self.surface.point(spec.at) for spec in self.suggestions[index].specs]
        tri = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        vertices = np.concatenate([p + tri for p in pts])
        faces = np.arange(len(vertices)).reshape(-1, 3)
        return vertices, faces

    def accept(self, index: int = 0) -> list[tw.Placement]:  # type: ignore[override]
        found = self.suggestions
        if not 0 <= index < len(found):
            raise tw.TabbyError(f"there is no suggestion {index}")
        return [self.paste(at=spec.at) for spec in found[index].specs]

    def reject(self, index: int = 0) -> None:  # type: ignore[override]
        if not self.suggestions:
            raise tw.TabbyError("there is no suggestion to reject")
        self._rejected = True

    def select_region(self, at: Any, **_kw: Any) -> FakeRegion:  # type: ignore[override]
        sp = self.surface.snap(at)
        mask = self._labels == self._labels[sp.face]
        self._region = FakeRegion(np.flatnonzero(mask), mask)
        return self._region


class FakeHarness(Harness):
    def __init__(self, surface: tw.Surface) -> None:
        self.design = FakePatternDesign(surface)
        self.widget = TabbyWidget(self.design)
        self.capture()


@pytest.fixture
def fh(grip: tw.Surface) -> FakeHarness:
    return FakeHarness(grip)


def demonstrate(h: Harness) -> None:
    """Two elements on the grip's outer wall: enough for the fake to suggest patterns."""
    assert pick(h, (15.0, 0.0, 0.0), rid="d1")["type"] == "ack"
    assert pick(h, (15 * math.cos(0.35), 15 * math.sin(0.35), 0.0), rid="d2")["type"] == "ack"


def suggestion_arrays(w: TabbyWidget) -> tuple[np.ndarray, np.ndarray]:
    assert len(w.suggestion_vertices) % 12 == 0 and len(w.suggestion_faces) % 12 == 0
    v = np.frombuffer(w.suggestion_vertices, dtype="<f4").reshape(-1, 3)
    f = np.frombuffer(w.suggestion_faces, dtype="<u4").reshape(-1, 3)
    return v, f


def test_segment_labels_are_int32_per_face(fh: FakeHarness) -> None:
    w, m = fh.widget, len(fh.design.surface.faces)
    wait_for_labels(w)
    assert isinstance(w.segment_labels, bytes) and len(w.segment_labels) == 4 * m
    labels = np.frombuffer(w.segment_labels, dtype="<i4")
    np.testing.assert_array_equal(labels, fh.design.segment_labels)
    assert set(np.unique(labels)) == {0, 1, 2, 3}


def test_region_message_selects_the_segment_there(fh: FakeHarness) -> None:
    w, m = fh.widget, len(fh.design.surface.faces)
    assert w.region_mask == b""
    point, face = surface_point(fh.design.surface, (13.5, 0.0, 30.0))  # on the top cap
    r = fh.send({"type": "region", "id": "g", "point": point, "face": face})
    assert r["type"] == "ack" and r["id"] == "g", r
    assert isinstance(w.region_mask, bytes) and len(w.region_mask) == m
    mask = np.frombuffer(w.region_mask, dtype=np.uint8)
    assert set(np.unique(mask)) == {0, 1}
    np.testing.assert_array_equal(mask.astype(bool), fh.design.segment_labels == 0)
    assert r["message"] == f"region of {int(mask.sum())} faces"


def test_region_message_must_be_on_its_face(fh: FakeHarness) -> None:
    point, face = surface_point(fh.design.surface, (13.5, 0.0, 30.0))
    before = fh.snapshot()
    far = [point[0] + 10.0, point[1], point[2]]
    r = fh.send({"type": "region", "point": far, "face": face})
    assert r["type"] == "error" and f"is not on face {face}" in r["message"]
    assert fh.snapshot() == before and fh.design.region is None


def test_suggestion_traits_follow_the_design(fh: FakeHarness) -> None:
    w = fh.widget
    assert (w.suggestions, w.suggestion_index, w.suggestion_faces) == ([], -1, b"")
    demonstrate(fh)
    assert w.suggestions == [
        {"index": 0, "label": "row of 3, 5.0 mm", "kind": "row", "count": 3},
        {"index": 1, "label": "grid 2 x 2, 5.0 mm", "kind": "grid", "count": 4},
    ]
    assert w.suggestion_index == 0
    v, f = suggestion_arrays(w)
    sv, sf = fh.design.suggestion_shadow(0)
    assert len(v) == len(sv) and f.max() < len(v)
    np.testing.assert_allclose(v[f], sv[sf], rtol=1e-5, atol=1e-4)


def test_cycle_changes_the_suggestion_shown_not_the_design(fh: FakeHarness) -> None:
    demonstrate(fh)
    w = fh.widget
    log = len(fh.design.log)
    r = fh.send({"type": "cycle", "id": "c", "step": 1})
    assert r == {"type": "ack", "id": "c", "message": "showing suggestion 2 of 2"}
    assert w.suggestion_index == 1
    assert len(suggestion_arrays(w)[1]) == 4  # the grid's four footprints
    assert fh.send({"type": "cycle", "step": 1})["message"] == "showing suggestion 1 of 2"
    assert fh.send({"type": "cycle", "step": -1})["message"] == "showing suggestion 2 of 2"
    assert len(fh.design.log) == log and w.suggestion_index == 1
    # A design change that leaves the suggestions as they were keeps the one shown.
    fh.send({"type": "select", "target": None})
    assert w.suggestion_index == 1


def test_accept_adds_the_pattern_shown(fh: FakeHarness) -> None:
    demonstrate(fh)
    fh.send({"type": "cycle", "step": 1})
    r = fh.send({"type": "accept", "id": "a", "index": 1})
    assert r == {"type": "ack", "id": "a", "message": "accepted grid 2 x 2, 5.0 mm"}
    assert len(fh.design.placements) == 2 + 4 and len(fh.widget.placements) == 6


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ({"type": "accept", "index": 2}, "accept index 2 names no suggestion (there are 2)"),
        ({"type": "accept", "index": -1}, "accept index -1 names no suggestion"),
        ({"type": "accept", "index": 10**30}, "names no suggestion"),
        ({"type": "cycle", "step": -2}, "cycle step must be -1 or 1"),
    ],
)
def test_bad_pattern_messages_change_nothing(
    fh: FakeHarness, content: dict[str, Any], expected: str
) -> None:
    demonstrate(fh)
    before = fh.snapshot()
    reply = fh.send(content)
    assert reply["type"] == "error" and expected in reply["message"], reply
    assert fh.widget.error == reply["message"] and fh.snapshot() == before


def test_reject_drops_the_suggestions_even_without_a_notification(fh: FakeHarness) -> None:
    demonstrate(fh)
    assert fh.send({"type": "reject", "id": "x"}) == {
        "type": "ack",
        "id": "x",
        "message": "rejected the suggestion",
    }
    w = fh.widget
    assert (w.suggestions, w.suggestion_index) == ([], -1)
    assert (w.suggestion_vertices, w.suggestion_faces) == (b"", b"")
    assert len(fh.design.placements) == 2


def test_a_design_refusal_of_a_pattern_op_is_reported(
    fh: FakeHarness, monkeypatch: pytest.MonkeyPatch
) -> None:
    demonstrate(fh)

    def refuse(_index: int = 0) -> None:
        raise tw.TabbyError("the pattern does not fit the region")

    monkeypatch.setattr(fh.design, "accept", refuse)
    before = fh.snapshot()
    reply = fh.send({"type": "accept", "id": "a", "index": 0})
    assert reply == {"type": "error", "id": "a", "message": "the pattern does not fit the region"}
    assert fh.snapshot() == before


class BareDesign(tw.Design):
    """A core without regions or suggestions (an older version of it)."""

    segment_labels = None  # type: ignore[assignment]
    region = None  # type: ignore[assignment]
    suggestions = None  # type: ignore[assignment]
    suggestion_shadow = None  # type: ignore[assignment]
    accept = None  # type: ignore[assignment]
    reject = None  # type: ignore[assignment]
    select_region = None  # type: ignore[assignment]


def test_a_design_without_regions_or_suggestions_still_works(grip: tw.Surface) -> None:
    h = Harness(grip)
    h.design = BareDesign(grip)
    h.widget = TabbyWidget(h.design)
    h.capture()
    w = h.widget
    assert (w.segment_labels, w.region_mask, w.suggestions, w.suggestion_index) == (
        b"",
        b"",
        [],
        -1,
    )
    demonstrate(h)
    assert len(w.placements) == 2 and w.suggestions == []
    point, face = surface_point(grip, (15.0, 0.0, 10.0))
    r = h.send({"type": "region", "point": point, "face": face})
    assert r["type"] == "error" and "has no select_region()" in r["message"]


def test_failing_optional_pieces_are_logged_not_raised(
    grip: tw.Surface, caplog: pytest.LogCaptureFixture
) -> None:
    class Broken(FakePatternDesign):
        @property
        def segment_labels(self) -> np.ndarray:
            return np.zeros(3, dtype=np.int32)  # not one per face

        @property
        def suggestions(self) -> list[FakeSuggestion]:  # type: ignore[override]
            raise RuntimeError("boom")

    design = Broken(grip)
    w = TabbyWidget(design)
    wait_for_labels(w)
    assert w.segment_labels == b"" and "not one integer per face" in caplog.text
    design.place(tw.Element.circle(radius=1.0), at=(15.0, 0.0, 0.0))
    assert len(w.placements) == 1 and w.suggestions == [] and "suggestions failed" in caplog.text


def test_the_real_core_suggests_and_accepts_through_messages(h: Harness) -> None:
    w = h.widget
    m = len(h.design.surface.faces)
    wait_for_labels(w)
    assert len(w.segment_labels) == 4 * m  # int32 per face
    for i, (a, z) in enumerate(((-72.0, 0.0), (-52.0, 0.0), (-72.0, 10.0))):
        xyz = (15 * math.cos(math.radians(a)), 15 * math.sin(math.radians(a)), z)
        assert pick(h, xyz, rid=f"p{i}")["type"] == "ack"
    assert len(w.region_mask) == m  # the first placement gave the design a region
    assert w.suggestions, "the core suggested nothing for a three-element demonstration"
    assert w.suggestion_index == 0
    assert all(set(x) == {"index", "label", "kind", "count"} for x in w.suggestions)
    v, f = suggestion_arrays(w)
    assert len(f) > 0 and f.max() < len(v)
    r = h.send({"type": "accept", "id": "a", "index": 0})
    assert r["type"] == "ack", r
    assert len(h.design.placements) > 3


# ---------------------------------------------------------------------- the paper's workflow


def hit(h: Harness, xyz: tuple[float, float, float]) -> dict[str, Any]:
    point, face = surface_point(h.design.surface, xyz)
    return {"point": point, "face": face}


def ops(h: Harness) -> list[str]:
    return [r["op"] for r in h.design.log]


def test_the_palette_has_the_presets_and_their_shapes(h: Harness) -> None:
    w = h.widget
    names = [e["name"] for e in w.palette]
    assert names == ["circle", "square", "hexagon", "star"] and w.element_name == "circle"
    for entry in w.palette:
        shape = w.shapes[entry["shape"]]
        el = w.elements[entry["name"]]
        uv = np.frombuffer(shape["uv"], dtype="<f4").reshape(-1, 2)
        faces = np.frombuffer(shape["faces"], dtype="<u4").reshape(-1, 3)
        outline = np.frombuffer(shape["outline"], dtype="<f4").reshape(-1, 2)
        assert faces.max() < len(uv) and sum(shape["rings"]) == len(outline)
        # The triangulation covers the element: its area, and no edge over a sixth of it.
        a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
        u, v = b - a, c - a
        area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
        assert area == pytest.approx(el.area, rel=1e-3)
        edges = np.linalg.norm(np.concatenate([b - a, c - b, a - c]), axis=1)
        assert edges.max() <= el.size / 6 * 1.01
        assert shape["size"] == pytest.approx(el.size)


def test_add_element_joins_the_palette_under_a_free_name(h: Harness) -> None:
    w = h.widget
    logo = tw.Element.star(points=7, outer=2.0, inner=1.0)
    assert w.add_element(logo, name="logo") == "logo"
    assert w.add_element(logo, name="logo") == "logo"  # the same element: no copy
    assert w.add_element(tw.Element.circle(radius=3.0), name="logo") == "logo 2"
    assert [e["name"] for e in w.palette][-2:] == ["logo", "logo 2"]
    with pytest.raises(TypeError, match=r"must be a tw\.Element"):
        w.add_element("logo")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="non-empty string"):
        w.add_element(logo, name=" ")
    assert (
        h.send({"type": "drop", "element": "logo 2", **hit(h, (15.0, 0.0, 0.0))})["type"] == "ack"
    )
    assert h.design.placements[0].element == tw.Element.circle(radius=3.0)


def test_a_drop_is_one_place_of_the_palette_element(h: Harness) -> None:
    r = h.send({"type": "drop", "id": "d", "element": "hexagon", **hit(h, (15.0, 0.0, 0.0))})
    assert r == {"type": "ack", "id": "d", "message": "placed hexagon #1"}
    assert ops(h) == ["place"] and h.design.placements[0].element == h.widget.elements["hexagon"]
    summary = h.widget.placements[0]
    assert summary["element"] == "hexagon"
    assert h.widget.shapes[summary["shape"]]["name"] == h.widget.elements["hexagon"].name


def test_paste_copies_the_placement_copied(h: Harness) -> None:
    h.send({"type": "drop", "element": "star", **hit(h, (15.0, 0.0, 0.0))})
    h.send({"type": "move", "target": 1, "rotation": 30.0, "scale": 1.5})
    r = h.send({"type": "paste", "id": "v", "source": 1, **hit(h, (15.0, 0.0, 6.0))})
    assert r["message"] == "pasted a copy of #1 as #2" and ops(h)[-1] == "paste"
    # The copied one is no longer selected: the copy is still of it (one place).
    r = h.send({"type": "paste", "source": 1, **hit(h, (15.0, 0.0, -6.0))})
    assert r["type"] == "ack" and ops(h) == ["place", "move", "paste", "place"]
    a, b, c = h.design.placements
    assert a.element == b.element == c.element
    assert (b.rotation, b.scale) == (c.rotation, c.scale) == (30.0, 1.5)


def test_move_is_one_op_and_changes_only_what_it_names(h: Harness) -> None:
    h.send({"type": "drop", "element": "square", **hit(h, (15.0, 0.0, 0.0))})
    before = h.design.placements[0]
    r = h.send({"type": "move", "id": "m", "target": 1, **hit(h, (0.0, 15.0, 5.0))})
    assert r["message"] == "moved #1" and ops(h) == ["place", "move"]
    moved = h.design.placements[0]
    assert (
        np.linalg.norm(moved.point - np.array(surface_point(h.design.surface, (0.0, 15.0, 5.0))[0]))
        < 1e-9
    )
    assert (moved.rotation, moved.scale) == (before.rotation, before.scale)
    h.send({"type": "move", "target": 1, "rotation": -45.0})
    turned = h.design.placements[0]
    assert turned.rotation == -45.0 and turned.at == moved.at and ops(h)[-1] == "move"


def test_choose_sets_what_a_click_places(h: Harness) -> None:
    r = h.send({"type": "choose", "id": "c", "element": "star"})
    assert r["message"] == "a click places star" and h.widget.element_name == "star"
    assert ops(h) == []  # view state, not a design operation
    pick(h, (15.0, 0.0, 0.0))
    assert h.design.placements[0].element == h.widget.elements["star"]


def test_texture_from_the_panel(h: Harness) -> None:
    r = h.send({"type": "texture", "id": "t", "kind": "deboss", "amount": 0.8})
    assert r["message"] == "texture: deboss, depth 0.8 mm"
    tex = h.design.texture_settings
    assert (tex.kind, tex.params["depth"]) == ("deboss", 0.8) and ops(h) == ["texture"]
    deboss = {"kind": "deboss", "amount_name": "depth", "amount": 0.8}
    targets = {"all": deboss, "selection": None, "pattern": None}
    assert h.widget.texture == {**deboss, "target": "all", "targets": targets}
    assert (
        h.send({"type": "texture", "kind": "deboss", "amount": 0.8})["message"]
        == "texture unchanged"
    )
    h.send({"type": "texture", "kind": "hollow", "amount": 0.5})
    assert h.design.texture_settings.params["thickness"] == 0.5 and ops(h) == ["texture"] * 2


def test_grow_and_shrink_the_region(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    region = h.design.region
    assert region is not None
    n = len(region.faces)
    r = h.send({"type": "grow", "id": "g", "rings": -2})
    assert r["type"] == "ack", r
    assert ops(h)[-1] == "shrink_region" and len(h.design.region.faces) < n  # type: ignore[union-attr]
    h.send({"type": "grow", "rings": 2})
    assert ops(h)[-1] == "grow_region"


def test_build_runs_in_the_background_and_publishes_the_solid(h: Harness) -> None:
    jobs: list[Any] = []
    h.widget._spawn = jobs.append
    pick(h, (15.0, 0.0, 0.0))
    r = h.send({"type": "build", "id": "b"})
    assert r == {"type": "ack", "id": "b", "message": "building the solid"}
    assert h.widget.busy == "building the solid…" and h.widget.solid == {}
    # A second build while one runs is refused, and changes nothing.
    assert "already running" in h.send({"type": "build"})["message"]
    jobs.pop()()  # the background job finishes
    w = h.widget
    assert w.busy == "" and w.solid_info.startswith("solid: ")
    v = np.frombuffer(w.solid["vertices"], dtype="<f4").reshape(-1, 3)
    f = np.frombuffer(w.solid["faces"], dtype="<u4").reshape(-1, 3)
    solid = trimesh.Trimesh(v, f, process=True)
    assert solid.is_watertight and solid.volume > h.design.surface.mesh.volume
    assert h.send({"type": "build"})["type"] == "ack"  # the lock was released
    pick(h, (15.0, 0.0, 8.0))
    assert "out of date" in w.solid_info


def test_a_failed_build_is_reported(h: Harness, monkeypatch: pytest.MonkeyPatch) -> None:
    pick(h, (15.0, 0.0, 0.0))

    def refuse() -> None:
        raise tw.BuildError("the holes cut the part in two")

    monkeypatch.setattr(h.design, "build", refuse)
    assert h.send({"type": "build"})["type"] == "ack"
    assert h.widget.error == "the build failed: the holes cut the part in two"
    assert h.widget.busy == "" and h.widget.solid == {}


@pytest.mark.parametrize("fmt", ["stl", "3mf"])
def test_download_sends_checked_file_bytes(h: Harness, fmt: str) -> None:
    pick(h, (15.0, 0.0, 0.0))
    r = h.send({"type": "download", "id": "x", "format": fmt})
    assert r["type"] == "ack" and r["filename"] == f"{h.design.surface.name}-textured.{fmt}"
    assert r["mime"] == f"model/{fmt}" and r["message"].endswith("watertight")
    (data,) = h.buffers[-1]
    back = trimesh.Trimesh(*tw.io.decode(bytes(data), f".{fmt}"))
    assert back.is_watertight and back.volume == pytest.approx(h.design.build().volume, rel=1e-4)


def test_download_refuses_bytes_that_do_not_read_back(
    h: Harness, monkeypatch: pytest.MonkeyPatch
) -> None:
    pick(h, (15.0, 0.0, 0.0))
    box = trimesh.creation.box()
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-1])  # one triangle missing
    monkeypatch.setattr(h.design, "build", lambda: open_box)
    for fmt in ("stl", "3mf"):
        r = h.send({"type": "download", "format": fmt})
        assert r["type"] == "error" and "would not read back as a watertight solid" in r["message"]
        assert "some edges are open" in r["message"] and h.buffers[-1] == []


WORKFLOW_BAD: list[tuple[dict[str, Any], str]] = [
    ({"type": "drop", "element": "circle", "point": [15, 0, 0]}, "needs face"),
    ({"type": "drop", "element": "nope", "point": [15, 0, 0], "face": 0}, "no element 'nope'"),
    ({"type": "drop", "element": "", "point": [15, 0, 0], "face": 0}, "palette element's name"),
    ({"type": "drop", "element": 3, "point": [15, 0, 0], "face": 0}, "palette element's name"),
    ({"type": "drop", "element": "circle", "point": [math.nan, 0, 0], "face": 0}, "finite"),
    ({"type": "paste", "source": 99, "point": [15, 0, 0], "face": 0}, "no placement #99"),
    ({"type": "paste", "source": -1, "point": [15, 0, 0], "face": 0}, "placement id"),
    ({"type": "move", "target": 99, "rotation": 3.0}, "no placement #99"),
    ({"type": "move", "target": 1}, "needs a new place, rotation, scale or element"),
    ({"type": "move", "target": 1, "rotation": math.nan}, "move rotation must be a finite"),
    ({"type": "move", "target": 1, "rotation": math.inf}, "must be a finite number"),
    ({"type": "move", "target": 1, "scale": 0.0}, "move scale must be greater than 0"),
    ({"type": "move", "target": 1, "scale": "2"}, "move scale must be a number"),
    ({"type": "move", "target": 1, "point": [15, 0, 0]}, "needs both point and face"),
    ({"type": "move", "target": 1, "element": "nope"}, "no element 'nope' in the palette"),
    ({"type": "move", "target": 99, "element": "star"}, "no placement #99"),
    ({"type": "move", "target": 1, "element": 7}, "palette element's name"),
    ({"type": "choose", "element": "nope"}, "no element 'nope' in the palette"),
    ({"type": "pattern", "changes": {"spacing": 3.0}}, "no accepted pattern"),
    ({"type": "pattern", "changes": {}}, "non-empty object"),
    ({"type": "pattern", "changes": {"kind": "row"}}, "cannot change kind"),
    ({"type": "pattern", "changes": {"spacing": -1}}, "greater than 0"),
    ({"type": "pattern", "changes": {"count": 0}}, "at least 1"),
    ({"type": "pattern", "changes": {"fill": "flood"}}, "'drop' or 'clip'"),
    ({"type": "grow", "rings": 0}, "not 0"),
    ({"type": "grow", "rings": 10**6}, "between -100 and 100"),
    ({"type": "grow", "rings": 1.0}, "grow rings must be an integer"),
    ({"type": "texture", "kind": "emboss", "amount": 1.0}, "texture kind must be one of"),
    ({"type": "texture", "kind": "bump", "amount": math.nan}, "finite"),
    ({"type": "texture", "kind": "bump", "amount": -0.5}, "greater than 0"),
    ({"type": "texture", "kind": "bump"}, "needs amount"),
    ({"type": "download", "format": "obj"}, "download format must be one of stl, 3mf"),
    ({"type": "build", "now": True}, "unexpected field(s) 'now'"),
]


@pytest.mark.parametrize(("content", "expected"), WORKFLOW_BAD, ids=[e for _, e in WORKFLOW_BAD])
def test_bad_workflow_intents_change_nothing(h: Harness, content: Any, expected: str) -> None:
    pick(h, (15.0, 0.0, 0.0))  # placement #1, selected, and a region
    before = h.snapshot()
    extra = (h.widget.palette, h.widget.element_name, h.widget.texture, h.widget.busy)
    reply = h.send(content)
    assert reply["type"] == "error", reply
    assert expected in reply["message"], reply["message"]
    assert h.snapshot() == before
    assert (h.widget.palette, h.widget.element_name, h.widget.texture, h.widget.busy) == extra


def test_nothing_to_build_or_download_is_refused(h: Harness) -> None:
    assert "nothing to build" in h.send({"type": "build"})["message"]
    assert "nothing to download" in h.send({"type": "download", "format": "stl"})["message"]
    assert h.widget.busy == ""


def test_the_real_core_accepts_and_the_panel_adjusts_the_pattern(h: Harness) -> None:
    r = 15.0
    for a, z in ((-60.0, 0.0), (-37.3, 0.0), (-60.0, 7.8)):
        point = (r * math.cos(math.radians(a)), r * math.sin(math.radians(a)), z)
        assert h.send({"type": "drop", "element": "circle", **hit(h, point)})["type"] == "ack"
    assert h.widget.suggestions, "no suggestion from a grid demonstration"
    assert h.send({"type": "accept", "index": 0})["type"] == "ack"
    p = h.widget.pattern
    assert p and p["kind"] == "grid" and p["placements"] > 3
    assert p["label"].startswith("grid ") and p["spacing_v"] is not None
    reply = h.send({"type": "pattern", "id": "s", "changes": {"spacing": p["spacing"] * 1.1}})
    assert reply["type"] == "ack" and ops(h)[-1] == "update_pattern"
    assert h.widget.pattern["spacing"] == pytest.approx(p["spacing"] * 1.1, rel=0.05)
    h.send({"type": "pattern", "changes": {"element": "hexagon", "fill": "clip"}})
    handle = h.design.pattern
    assert handle is not None and handle.pattern.element == h.widget.elements["hexagon"]
    assert h.widget.pattern["element"] == "hexagon" and h.widget.pattern["fill"] == "clip"


def stroke_message(h: Harness, n: int = 6) -> dict[str, Any]:
    points, faces = [], []
    for z in np.linspace(-10.0, 10.0, n):
        p, f = surface_point(h.design.surface, (15.0, 0.0, float(z)))
        points.append(p)
        faces.append(f)
    return {"type": "stroke", "id": "l", "points": points, "faces": faces}


def test_a_stroke_offers_a_curve_that_tab_accepts(h: Harness) -> None:
    msg = stroke_message(h)
    before = h.snapshot()
    assert "select the placement" in h.send(msg)["message"]
    assert h.snapshot() == before
    pick(h, (15.0, 0.0, 0.0))
    reply = h.send(msg)
    assert reply["type"] == "ack" and reply["message"].startswith("a curve along the line (6")
    assert ops(h)[-1] == "suggest_stroke"
    (stroke,) = (r["points"] for r in h.design.log if r["op"] == "suggest_stroke")
    assert [sp["face"] for sp in stroke] == msg["faces"]
    back = np.array([h.design.surface.point(tw.SurfacePoint.from_dict(sp)) for sp in stroke])
    np.testing.assert_allclose(back, np.array(msg["points"]), atol=1e-9)
    best = h.design.suggestions[0]
    assert best.pattern.kind == "curve" and h.widget.suggestions[0]["label"] == best.label
    assert h.send({"type": "accept", "index": 0})["type"] == "ack"
    handle = h.design.pattern
    assert handle is not None and handle.kind == "curve"
    assert len(h.design.placements) == len(best.specs) >= 4


def test_a_stroke_of_one_repeated_point_changes_nothing(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    point, face = surface_point(h.design.surface, (15.0, 0.0, 5.0))
    before = h.snapshot()
    reply = h.send({"type": "stroke", "points": [point] * 3, "faces": [face] * 3})
    assert reply["type"] == "error" and "2 distinct points" in reply["message"]
    assert h.snapshot() == before


STROKE_BAD: list[tuple[dict[str, Any], str]] = [
    ({"type": "stroke", "points": [[15, 0, 0]], "faces": [0]}, "2 to 500 points"),
    ({"type": "stroke", "points": [[15, 0, 0]] * 501, "faces": [0] * 501}, "2 to 500 points"),
    ({"type": "stroke", "points": [[15, 0, 0]] * 3, "faces": [0, 0]}, "each with its face"),
    ({"type": "stroke", "points": [[15, 0, math.nan]] * 2, "faces": [0, 0]}, "must be finite"),
    ({"type": "stroke", "points": [[15, 0, 0]] * 2, "faces": [0, -1]}, "face -1 is not on"),
    ({"type": "stroke", "points": "line", "faces": [0]}, "lists of points and faces"),
    ({"type": "stroke", "points": [[15, 0, 0]] * 2}, "needs faces"),
]


@pytest.mark.parametrize(("content", "expected"), STROKE_BAD, ids=[e for _, e in STROKE_BAD])
def test_bad_strokes_change_nothing(h: Harness, content: Any, expected: str) -> None:
    pick(h, (15.0, 0.0, 0.0))
    before = h.snapshot()
    reply = h.send(content)
    assert reply["type"] == "error" and expected in reply["message"], reply
    assert h.snapshot() == before


def test_a_texture_for_the_selection_goes_to_its_layer(h: Harness) -> None:
    msg = {"type": "texture", "kind": "deboss", "amount": 0.4, "target": "selection"}
    before = h.snapshot()
    assert "select a placement" in h.send(msg)["message"]
    assert h.snapshot() == before
    pick(h, (15.0, 0.0, 0.0))
    pick(h, (15.0, 0.0, 10.0))  # a copy, #2, now selected
    reply = h.send(msg)
    assert reply["message"] == "texture of the selection: deboss, depth 0.4 mm"
    assert h.design.log[-1]["target"] == [2]
    assert h.design.texture_of(2).kind == "deboss" and h.design.texture_of(1).kind == "bump"
    assert h.design.texture_settings.kind == "bump"
    before = h.snapshot()
    assert "no accepted pattern" in h.send({**msg, "target": "pattern"})["message"]
    bad = h.send({**msg, "target": "everything"})
    assert "texture target must be one of all, selection, pattern" in bad["message"]
    assert h.snapshot() == before
    # "all" with the texture all already have still clears the selection's own
    same = {**msg, "kind": "bump", "amount": 0.6, "target": "all"}
    assert h.send(same)["message"] == "texture: bump, height 0.6 mm"
    assert h.design.texture_layers == [] and h.design.texture_of(2).kind == "bump"
    assert h.send(same)["message"] == "texture unchanged"


def test_a_texture_for_the_accepted_pattern_covers_its_placements(h: Harness) -> None:
    for z in (0.0, 6.0, 12.0):
        h.send({"type": "drop", "element": "circle", **hit(h, (15.0, 0.0, z))})
    assert h.send({"type": "accept", "index": 0})["type"] == "ack"
    msg = {"type": "texture", "kind": "deboss", "amount": 0.5, "target": "pattern"}
    assert h.send(msg)["message"] == "texture of the pattern: deboss, depth 0.5 mm"
    assert h.design.log[-1]["target"] == {"pattern": 0}
    handle = h.design.pattern
    assert handle is not None
    assert {h.design.texture_of(p).kind for p in handle.placements} == {"deboss"}


BUMP = {"kind": "bump", "amount_name": "height", "amount": 0.6}


def test_the_texture_trait_is_the_selections_own_texture(h: Harness) -> None:
    """The panel shows (and edits) the texture that applies to what is selected."""
    pick(h, (15.0, 0.0, 0.0))
    pick(h, (15.0, 0.0, 10.0))  # a copy, #2, now selected
    both = {"all": BUMP, "selection": BUMP, "pattern": None}
    assert h.widget.texture == {**BUMP, "target": "all", "targets": both}
    h.send({"type": "texture", "kind": "deboss", "amount": 0.4, "target": "selection"})
    own = {"kind": "deboss", "amount_name": "depth", "amount": 0.4}
    assert h.design.texture_of(2).params["depth"] == 0.4  # the layer the trait reports
    assert h.widget.texture == {
        **own,
        "target": "selection",
        "targets": {"all": BUMP, "selection": own, "pattern": None},
    }
    h.send({"type": "select", "target": 1})  # #1 has no layer: the texture of all
    assert h.widget.texture == {**BUMP, "target": "all", "targets": both}
    h.send({"type": "select", "target": 2})
    assert (h.widget.texture["target"], h.widget.texture["kind"]) == ("selection", "deboss")
    h.send({"type": "select", "target": None})
    assert h.widget.texture == {**BUMP, "target": "all", "targets": {**both, "selection": None}}
    # Undo walks back through the selections (#2, #1, #2) and then the layer itself.
    for target in ("selection", "all", "selection"):
        h.send({"type": "undo"})
        assert h.widget.texture["target"] == target
    h.send({"type": "undo"})
    assert h.design.selected is not None and h.design.selected.id == 2
    assert h.widget.texture == {**BUMP, "target": "all", "targets": both}


def test_the_texture_trait_follows_the_accepted_patterns_layer(h: Harness) -> None:
    for z in (0.0, 6.0, 12.0):
        h.send({"type": "drop", "element": "circle", **hit(h, (15.0, 0.0, z))})
    assert h.send({"type": "accept", "index": 0})["type"] == "ack"
    handle = h.design.pattern
    assert handle is not None and len(handle.placements) >= 3
    member = handle.placements[0].id
    h.send({"type": "select", "target": member})
    assert h.widget.texture["target"] == "all" and h.widget.texture["targets"]["pattern"] == BUMP
    h.send({"type": "texture", "kind": "hole", "amount": 2.0, "target": "pattern"})
    hole = {"kind": "hole", "amount_name": "depth", "amount": 2.0}
    assert {h.design.texture_of(p).kind for p in handle.placements} == {"hole"}
    assert h.widget.texture == {
        **hole,
        "target": "pattern",
        "targets": {"all": BUMP, "selection": hole, "pattern": hole},
    }
    h.send({"type": "select", "target": None})  # the pattern's layer is what the panel shows
    assert h.widget.texture["target"] == "pattern" and h.widget.texture["kind"] == "hole"
    # One member of the pattern gets its own: selected, it is "selection"; the pattern's
    # layer is still the pattern's.
    h.send({"type": "select", "target": member})
    h.send({"type": "texture", "kind": "deboss", "amount": 0.3, "target": "selection"})
    own = {"kind": "deboss", "amount_name": "depth", "amount": 0.3}
    assert h.widget.texture == {
        **own,
        "target": "selection",
        "targets": {"all": BUMP, "selection": own, "pattern": hole},
    }
    other = next(p.id for p in handle.placements if p.id != member)
    h.send({"type": "select", "target": other})
    assert (h.widget.texture["target"], h.widget.texture["kind"]) == ("pattern", "hole")
    # "all" replaces every layer: the panel is back to one texture for everything.
    h.send({"type": "texture", "kind": "bump", "amount": 0.6, "target": "all"})
    assert h.design.texture_layers == []
    assert h.widget.texture == {
        **BUMP,
        "target": "all",
        "targets": {"all": BUMP, "selection": BUMP, "pattern": BUMP},
    }


def test_an_element_swap_keeps_the_place_and_is_one_move(h: Harness) -> None:
    pick(h, (15.0, 0.0, 0.0))
    (old,) = h.design.placements
    reply = h.send({"type": "move", "target": 1, "element": "star"})
    assert reply["type"] == "ack" and ops(h)[-1] == "move"
    (new,) = h.design.placements
    assert new.element == h.widget.elements["star"] and new.at == old.at and new.id == 1
    h.widget.add_element(tw.Element.circle(radius=100.0), name="huge")
    before = h.snapshot()
    reply = h.send({"type": "move", "target": 1, "element": "huge"})
    assert reply["type"] == "error" and "does not fit on the surface" in reply["message"]
    assert h.snapshot() == before


def slow_region_build(monkeypatch: pytest.MonkeyPatch, delay: float) -> None:
    """Make every region precompute (``RegionSelector``) take ``delay`` s longer."""
    from tabby_widget import regions

    real_init = regions.RegionSelector.__init__

    def slow_init(self: regions.RegionSelector, surface: tw.Surface) -> None:
        time.sleep(delay)
        real_init(self, surface)

    monkeypatch.setattr(regions.RegionSelector, "__init__", slow_init)


def record_updates(monkeypatch: pytest.MonkeyPatch, w: TabbyWidget) -> list[tuple[str, set[str]]]:
    """(thread name, trait names) of each state update the widget sends from now on."""
    sent: list[tuple[str, set[str]]] = []
    real_send = w.comm.send

    def record(data: Any = None, *args: Any, **kwargs: Any) -> None:
        if isinstance(data, dict) and data.get("method") == "update":
            # binary traits travel as buffers, named by their buffer paths
            keys = set(data["state"]) | {path[0] for path in data.get("buffer_paths", [])}
            sent.append((threading.current_thread().name, keys))
        real_send(data, *args, **kwargs)

    monkeypatch.setattr(w.comm, "send", record)
    return sent


def test_the_view_appears_before_the_region_build_and_gets_the_labels_after(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """On a part whose region build is slow (a large one), the widget is made at once and
    the warm-up thread sends the hover labels, as a state update of that trait alone,
    when they are built; a later publish does not send them again."""
    from tabby_widget import regions

    delay = 1.5
    slow_region_build(monkeypatch, delay)
    surface = tw.Surface(tw.samples.get("cone"))  # a fresh surface: nothing built yet
    start = time.perf_counter()
    h = Harness(surface)
    made = time.perf_counter() - start
    w = h.widget
    assert made < delay / 3, f"the widget took {made:.2f} s: it waited for the region build"
    assert w.segment_labels == b"" and w._warm is not None and w._warm.is_alive()
    sent = record_updates(monkeypatch, w)
    wait_for_labels(w)
    assert time.perf_counter() - start >= delay
    labels = np.frombuffer(w.segment_labels, dtype="<i4")
    np.testing.assert_array_equal(labels, regions.selector(surface).labels)
    assert sent == [("tabby-regions-warm", {"segment_labels"})]
    demonstrate(h)  # two placements: two publishes, without the labels
    assert len(w.placements) == 2 and len(sent) > 1
    assert all("segment_labels" not in keys for _, keys in sent[1:])


def test_a_drop_before_the_region_build_is_done_waits_for_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A drop while the warm-up still builds the regions is placed, in the region it
    needs, once that build is done (the kernel waits; nothing is refused)."""
    from tabby_widget import regions

    delay = 1.0
    slow_region_build(monkeypatch, delay)
    surface = tw.Surface(tw.samples.get("cone"))
    m = len(surface.faces)
    start = time.perf_counter()
    h = Harness(surface)
    w = h.widget
    point, face = surface_point(surface, (0.0, 0.0, 0.0))
    reply = h.send(
        {"type": "drop", "id": "early", "element": "circle", "point": point, "face": face}
    )
    assert reply["type"] == "ack", reply
    assert time.perf_counter() - start >= delay  # it did wait for the region build
    assert len(w.placements) == 1 and w.error == ""
    region = np.frombuffer(w.region_mask, dtype=np.uint8).astype(bool)
    assert len(region) == m and region[face]
    wait_for_labels(w)
    labels = np.frombuffer(w.segment_labels, dtype="<i4")
    np.testing.assert_array_equal(labels, regions.selector(surface).labels)
    np.testing.assert_array_equal(region, h.design.region.mask)


def test_a_closed_widget_is_not_sent_the_labels(monkeypatch: pytest.MonkeyPatch) -> None:
    """A widget closed before its warm-up finishes is left alone (no trait set, no error)."""
    slow_region_build(monkeypatch, 0.5)
    w = TabbyWidget(tw.Design(tw.Surface(tw.samples.get("cone"))))
    w.close()
    wait_for_labels(w)
    assert w.segment_labels == b""
