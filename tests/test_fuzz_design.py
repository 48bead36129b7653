"""Stateful fuzzing of Design: random and hostile operation sequences keep every invariant.

A hypothesis :class:`RuleBasedStateMachine` runs Design operations (place, paste, move,
remove, select, texture, region grow / shrink / paint / select, accept, reject,
update_pattern, undo, redo, save + load, to_code, build) with arguments drawn from
plausible values and from hostile ones (NaN, inf, 1e300, huge and negative integers,
numpy scalars, wrong types, lists). After every step:

- the operation either applied (one more log record) or raised a ``TabbyError`` and
  left the state, the log and the undo / redo stacks exactly as they were;
- the log is plain JSON (``json.dumps`` with ``allow_nan=False``);

and on demand: undo then redo returns the same state; save + load and the generated code
replay to an equal state and log; every successful build is watertight and a volume.

The default run is bounded (about a minute); ``TABBY_FUZZ=long`` runs many more examples.
The counts of what ran are printed at the end of the module.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
from functools import cache, partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

import tabby_widget as tw

LONG = os.environ.get("TABBY_FUZZ") == "long"
EXAMPLES, STEPS = (600, 40) if LONG else (120, 30)

#: what the run did, printed at the end (examples, steps, outcomes per operation)
COUNTS: Counter[str] = Counter()

SURFACES: dict[str, tuple[str, dict[str, float]]] = {
    "plate": ("plate", {"width": 20.0, "depth": 14.0, "thickness": 4.0, "resolution": 1.0}),
    "sphere": ("sphere", {"radius": 8.0, "resolution": 2.0}),
    "grip": ("cylinder_grip", {"radius": 10.0, "height": 20.0, "wall": 3.0, "resolution": 2.0}),
}


@cache
def _surface(key: str) -> tw.Surface:
    name, params = SURFACES[key]
    return tw.Surface(tw.samples.get(name, **params))


# ---------------------------------------------------------------- strategies
HOSTILE_NUMBERS = st.sampled_from(
    [
        math.nan,
        math.inf,
        -math.inf,
        1e300,
        -1e300,
        1e-300,
        0.0,
        -0.0,
        -1.0,
        10**30,
        -(10**30),
        2**63,
        "1.0",
        None,
        [1.0],
        True,
        np.float64(math.nan),
        np.int64(-3),
        np.float32(1e30),
    ]
)
NUMPY_NUMBERS = st.one_of(
    st.floats(-5, 5).map(np.float64),
    st.floats(-5, 5, width=32).map(np.float32),
    st.integers(-3, 3).map(np.int64),
)


def numbers(lo: float, hi: float) -> st.SearchStrategy[Any]:
    """Mostly plausible numbers in ``[lo, hi]``, sometimes numpy scalars or hostile values."""
    return st.one_of(
        st.floats(lo, hi, allow_nan=False),
        st.floats(lo, hi, allow_nan=False).map(np.float64),
        NUMPY_NUMBERS,
        HOSTILE_NUMBERS,
    )


def indices(hi: int) -> st.SearchStrategy[Any]:
    return st.one_of(
        st.integers(-2, hi),
        st.integers(0, hi).map(np.int64),
        st.sampled_from([None, "1", 1.0, [1], 10**30, -(10**30), True, math.nan]),
    )


ELEMENTS = st.sampled_from(
    [
        tw.Element.circle(radius=1.0),
        tw.Element.star(points=5, outer=1.5, inner=0.6),
        tw.Element.rectangle(width=2.0, height=1.0),
        tw.Element.polygon(n=6, radius=0.8),
        tw.Element.from_points([(0.0, 0.0), (2.0, 0.0), (1.0, 1.5)]),
    ]
)
HOSTILE_OBJECTS = st.sampled_from(
    [None, "x", 5, [1, 2, 3, 4], {"face": 0}, (math.nan, 0.0, 0.0), (1e300,) * 3, [[0, 0, 0]]]
)
TEXTURE_KINDS = st.one_of(
    st.sampled_from(["bump", "deboss", "hole", "hollow"]),
    st.sampled_from(["x", ["bump"], None, 5, ""]),
)
TEXTURE_PARAMS = st.dictionaries(
    st.sampled_from(["height", "depth", "thickness", "min_gap", "bogus"]),
    numbers(0.05, 3.0),
    max_size=2,
)
PATTERN_CHANGES = st.dictionaries(
    st.sampled_from(
        [
            "spacing",
            "spacing_v",
            "count",
            "count_v",
            "rotation",
            "scale",
            "fill",
            "min_gap",
            "rotation_step",
            "scale_step",
            "loop",
            "element",
            "bogus",
        ]
    ),
    st.one_of(
        numbers(0.5, 8.0),
        st.integers(1, 6),
        st.sampled_from(["drop", "clip", "x"]),
        st.booleans(),
        ELEMENTS,
    ),
    max_size=3,
)

PLAUSIBLE_CHANGES = st.one_of(
    st.fixed_dictionaries({"spacing": st.floats(1.0, 8.0)}),
    st.fixed_dictionaries({"spacing_v": st.floats(1.0, 8.0)}),
    st.fixed_dictionaries({"count": st.one_of(st.none(), st.integers(1, 8))}),
    st.fixed_dictionaries({"count_v": st.one_of(st.none(), st.integers(1, 8))}),
    st.fixed_dictionaries({"rotation": st.floats(-180, 180)}),
    st.fixed_dictionaries({"scale": st.floats(0.5, 2.0)}),
    st.fixed_dictionaries({"fill": st.sampled_from(["drop", "clip"])}),
    st.fixed_dictionaries({"rotation_step": st.floats(-30, 30)}),
    st.fixed_dictionaries({"scale_step": st.floats(-0.05, 0.05)}),
    st.fixed_dictionaries({"loop": st.booleans()}),
    st.fixed_dictionaries({"element": ELEMENTS}),
)


# ---------------------------------------------------------------- the machine
def _paste(d: tw.Design, at: np.ndarray) -> tw.Placement:
    return d.paste(at=at)


def _snapshot(d: tw.Design) -> tuple[Any, ...]:
    return (d.state, d.log, len(d._undo), len(d._redo))


class DesignMachine(RuleBasedStateMachine):
    """Random operation sequences on one design; see the module docstring."""

    def __init__(self) -> None:
        super().__init__()
        self.tmp = Path(tempfile.mkdtemp(prefix="tabby-fuzz-"))
        self.limits = tw.limits.override(max_elements=200)  # keep each step cheap
        self.limits.__enter__()
        COUNTS["examples"] += 1

    def teardown(self) -> None:
        self.limits.__exit__(None, None, None)
        shutil.rmtree(self.tmp, ignore_errors=True)

    @initialize(key=st.sampled_from(sorted(SURFACES)))
    def start(self, key: str) -> None:
        self.key = key
        self.surface = _surface(key)
        self.design = tw.Design(self.surface)

    # -------------------------------------------------------------- helpers
    def _op(self, name: str, call: Callable[[tw.Design], Any]) -> Any:
        """Run one operation: it applies (one more record) or changes nothing at all."""
        COUNTS["steps"] += 1
        before = _snapshot(self.design)
        try:
            result = call(self.design)
        except tw.TabbyError as exc:
            COUNTS[f"{name} refused"] += 1
            assert _snapshot(self.design) == before, f"{name} raised {exc!r} but changed the design"
            assert str(exc), f"{name} raised {type(exc).__name__} with no message"
            return None
        COUNTS[f"{name} applied"] += 1
        assert len(self.design.log) == len(before[1]) + 1
        assert self.design.log[:-1] == before[1]
        assert self.design.log[-1]["op"] == name
        return result

    def _point(self, data: st.DataObject) -> Any:
        """A point near the surface (3D or SurfacePoint), or a hostile one."""
        s = self.surface
        lo, hi = s.vertices.min(axis=0), s.vertices.max(axis=0)
        pad = 0.2 * (hi - lo)
        kind = data.draw(st.sampled_from(["xyz", "xyz", "vertex", "sp", "hostile", "numpy"]))
        if kind == "xyz":
            return tuple(
                data.draw(st.floats(float(a - p), float(b + p)))
                for a, b, p in zip(lo, hi, pad, strict=True)
            )
        if kind == "vertex":
            i = data.draw(st.integers(0, len(s.vertices) - 1))
            return s.vertices[i].copy()
        if kind == "sp":
            face = data.draw(st.one_of(st.integers(0, len(s.faces) - 1), st.integers(-1, 10**7)))
            b = data.draw(st.lists(st.floats(0, 1), min_size=3, max_size=3))
            total = sum(b) or 1.0
            try:
                return tw.SurfacePoint(face, (b[0] / total, b[1] / total, b[2] / total))
            except tw.TabbyError:
                return (0.0, 0.0, 0.0)
        if kind == "numpy":
            return np.array([data.draw(numbers(-30, 30)) for _ in range(3)], dtype=object)
        return data.draw(HOSTILE_OBJECTS)

    # -------------------------------------------------------------- placement ops
    @rule(data=st.data(), element=ELEMENTS, rotation=numbers(-720, 720), scale=numbers(0.2, 3))
    def place(self, data: st.DataObject, element: tw.Element, rotation: Any, scale: Any) -> None:
        at = self._point(data)
        self._op("place", lambda d: d.place(element, at=at, rotation=rotation, scale=scale))

    @rule(data=st.data(), rotation=st.one_of(st.none(), numbers(-90, 90)))
    def paste(self, data: st.DataObject, rotation: Any) -> None:
        at = self._point(data)
        self._op("paste", lambda d: d.paste(at=at, rotation=rotation))

    @rule(data=st.data(), ref=indices(12), scale=st.one_of(st.none(), numbers(0.5, 2)))
    def move(self, data: st.DataObject, ref: Any, scale: Any) -> None:
        to = self._point(data)
        self._op("move", lambda d: d.move(ref, to=to, scale=scale))

    @rule(ref=indices(12))
    def remove(self, ref: Any) -> None:
        self._op("remove", lambda d: d.remove(ref))

    @rule(ref=indices(12))
    def select(self, ref: Any) -> None:
        self._op("select", lambda d: d.select(ref))

    @rule(data=st.data(), what=st.sampled_from(["remove", "select", "move"]))
    def act_on_an_existing_placement(self, data: st.DataObject, what: str) -> None:
        ids = [p.id for p in self.design.placements]
        if not ids:
            return
        i = data.draw(st.sampled_from(ids))
        pid: Any = data.draw(st.sampled_from([i, np.int64(i)]))
        if what == "move":
            to = self._point(data)
            self._op("move", lambda d: d.move(pid, to=to))
        else:
            self._op(what, lambda d: getattr(d, what)(pid))

    @rule(data=st.data())
    def turn_the_selection(self, data: st.DataObject) -> None:
        """Rotate via move: the selected placement, in place, by a (hostile) angle."""
        sel = self.design.selected
        if sel is not None:
            angle = data.draw(numbers(-360, 360))
            self._op("move", lambda d: d.move(sel.id, to=sel.at, rotation=angle))

    @rule(kind=TEXTURE_KINDS, params=TEXTURE_PARAMS)
    def texture(self, kind: Any, params: dict[str, Any]) -> None:
        self._op("texture", lambda d: d.texture(kind, **params))

    # -------------------------------------------------------------- regions
    @rule(rings=st.one_of(st.integers(-1, 4), indices(3)), grow=st.booleans())
    def grow_or_shrink(self, rings: Any, grow: bool) -> None:
        name = "grow_region" if grow else "shrink_region"
        self._op(name, lambda d: getattr(d, name)(rings))

    @rule(data=st.data(), erase=st.one_of(st.booleans(), st.sampled_from([None, 1, "yes"])))
    def paint(self, data: st.DataObject, erase: Any) -> None:
        m = len(self.surface.faces)
        faces = data.draw(
            st.one_of(
                st.lists(st.integers(0, m - 1), max_size=20),
                st.lists(st.integers(-5, m + 5), max_size=5),
                st.lists(st.integers(0, m - 1), max_size=5).map(np.array),
                st.sampled_from([None, "12", [1.5], [[1, 2]], 7]),
            )
        )
        self._op("paint_region", lambda d: d.paint_region(faces, erase=erase))

    @rule(data=st.data(), method=st.sampled_from([None, "grow", "harmonic", "x", ["grow"]]))
    def select_region(self, data: st.DataObject, method: Any) -> None:
        at = self._point(data)
        self._op("select_region", lambda d: d.select_region(at, method=method))

    # -------------------------------------------------------------- patterns
    @rule(data=st.data())
    def demonstrate(self, data: st.DataObject) -> None:
        """Place and paste one step away (twice): a demonstration that suggests patterns."""
        s = self.surface
        i = data.draw(st.integers(0, len(s.faces) - 1))
        sp = tw.SurfacePoint(i, (1 / 3, 1 / 3, 1 / 3))
        spacing = data.draw(st.floats(2.5, 6.0))
        first = self._op("place", lambda d: d.place(tw.Element.circle(radius=0.8), at=sp))
        if first is None:
            return
        x, y, _ = s.tangent_frame(first.at, first.rotation)
        pts = s.exp_map(first.at, x, y, np.array([[spacing, 0.0], [0.0, -spacing]]))[0]
        for p in pts:
            self._op("paste", partial(_paste, at=p))

    @rule(data=st.data())
    def demonstrate_and_accept(self, data: st.DataObject) -> None:
        """A demonstration, then its best suggestion (so patterns get made and updated)."""
        self.demonstrate(data)
        if self.design.suggestions and data.draw(st.integers(0, 3)) == 0:
            self._op("reject", lambda d: d.reject(0))
        if self.design.suggestions:
            self._op("accept", lambda d: d.accept(0))

    @rule(changes=PLAUSIBLE_CHANGES)
    def update_the_last_pattern(self, changes: dict[str, Any]) -> None:
        self._op("update_pattern", lambda d: d.update_pattern(-1, **changes))

    @rule(index=indices(3))
    def accept(self, index: Any) -> None:
        self._op("accept", lambda d: d.accept(index))

    @rule(index=indices(3))
    def reject(self, index: Any) -> None:
        self._op("reject", lambda d: d.reject(index))

    @rule(index=indices(2), changes=PATTERN_CHANGES)
    def update_pattern(self, index: Any, changes: dict[str, Any]) -> None:
        self._op("update_pattern", lambda d: d.update_pattern(index, **changes))

    # -------------------------------------------------------------- history
    @rule()
    def undo(self) -> None:
        self._op("undo", lambda d: d.undo())

    @rule()
    def redo(self) -> None:
        self._op("redo", lambda d: d.redo())

    @rule()
    def undo_redo_round_trip(self) -> None:
        d = self.design
        if d.can_undo:
            state = d.state
            d.undo()
            d.redo()
            COUNTS["undo/redo round trips"] += 1
            assert d.state == state

    # -------------------------------------------------------------- replay and build
    @rule()
    def save_and_load(self) -> None:
        path = self.design.save(self.tmp / "d.tabby.json")
        again = tw.Design.load(path)
        COUNTS["save/load replays"] += 1
        assert again.state == self.design.state
        assert again.log == self.design.log

    @rule()
    def generated_code_replays(self) -> None:
        ns: dict[str, Any] = {}
        exec(compile(self.design.to_code(), "<to_code>", "exec"), ns)
        COUNTS["to_code replays"] += 1
        assert ns["design"].state == self.design.state

    @rule()
    def build(self) -> None:
        before = _snapshot(self.design)
        try:
            solid = self.design.build()
        except tw.TabbyError:
            COUNTS["build refused"] += 1
            assert _snapshot(self.design) == before
            return
        COUNTS["build ok"] += 1
        assert solid.is_watertight and solid.is_volume, (
            f"build of {len(self.design.placements)} elements "
            f"({self.design.texture_settings.kind}) is not a watertight volume"
        )

    @invariant()
    def log_is_plain_json(self) -> None:
        if hasattr(self, "design"):
            json.dumps(self.design.log, allow_nan=False)


DesignMachine.TestCase.settings = settings(
    max_examples=EXAMPLES,
    stateful_step_count=STEPS,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
TestDesignMachine = DesignMachine.TestCase
TestDesignMachine = pytest.mark.slow(TestDesignMachine)


@pytest.fixture(scope="module", autouse=True)
def _report(request: pytest.FixtureRequest) -> Iterator[None]:
    yield
    if not COUNTS:
        return
    items = ", ".join(f"{k} {v}" for k, v in sorted(COUNTS.items()))
    line = f"\nfuzz ({'long' if LONG else 'default'} profile): {items}"
    capture = request.config.pluginmanager.get_plugin("capturemanager")
    if capture is None:
        print(line)
        return
    with capture.global_and_fixture_disabled():
        print(line)
