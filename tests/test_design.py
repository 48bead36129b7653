"""Design operations: atomic, undoable, logged; replay and generated code are exact."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tabby_widget as tw
from tests.conftest import place_grid


def _grip_design(grip: tw.Surface) -> tw.Design:
    d = tw.Design(grip)
    place_grid(d, tw.Element.polygon(n=6, radius=1.2), "side", 4.0)
    d.texture(kind="bump", height=0.5)
    return d


def test_ops_are_logged_with_versioned_records(grip: tw.Surface) -> None:
    d = _grip_design(grip)
    ops = [r["op"] for r in d.log]
    assert ops == ["place"] + ["paste"] * 8 + ["texture"]
    assert all(r["v"] == 1 for r in d.log)
    json.dumps(d.log)  # JSON-able
    assert d.log[0]["element"] == tw.Element.polygon(n=6, radius=1.2).to_dict()


def test_undo_redo_round_trip(grip: tw.Surface) -> None:
    d = tw.Design(grip)
    s0 = d.state
    p = d.place(tw.Element.circle(), at=(20.0, 0.0, 0.0))
    s1 = d.state
    d.move(p, to=(0.0, 20.0, 3.0), rotation=30.0)
    s2 = d.state
    d.remove(p.id)
    assert d.placements == []
    d.undo()
    assert d.state == s2
    d.undo()
    assert d.state == s1
    d.undo()
    assert d.state == s0
    with pytest.raises(tw.TabbyError, match="nothing to undo"):
        d.undo()
    d.redo()
    d.redo()
    assert d.state == s2
    d.place(tw.Element.star(), at=(20.0, 0.0, 10.0))  # a new op clears the redo stack
    with pytest.raises(tw.TabbyError, match="nothing to redo"):
        d.redo()


def test_paste_copies_the_selection(grip: tw.Surface) -> None:
    d = tw.Design(grip)
    with pytest.raises(tw.PlacementError, match="nothing is selected"):
        d.paste(at=(20.0, 0.0, 0.0))
    star = tw.Element.star(points=6)
    a = d.place(star, at=(20.0, 0.0, 0.0), rotation=15.0, scale=1.5)
    b = d.paste(at=(0.0, 20.0, 0.0))
    assert (b.element, b.rotation, b.scale) == (star, 15.0, 1.5)
    assert d.selected == b and b.id != a.id
    d.select(None)
    assert d.selected is None


def test_unknown_placement_and_texture_are_refused(grip: tw.Surface) -> None:
    d = tw.Design(grip)
    before = (d.state, d.log)
    with pytest.raises(tw.PlacementError, match="no placement #7"):
        d.remove(7)
    with pytest.raises(tw.BuildError, match="unknown texture kind 'bumpy'"):
        d.texture(kind="bumpy")
    with pytest.raises(tw.BuildError, match="height does not apply to a 'hole'"):
        d.texture(kind="hole", height=1.0)
    with pytest.raises(tw.BuildError, match="positive finite"):
        d.texture(kind="bump", height=float("nan"))
    assert (d.state, d.log) == before


def test_save_load_replays_to_identical_bytes(grip: tw.Surface, tmp_path: Path) -> None:
    d = _grip_design(grip)
    d.undo()
    d.redo()
    d.texture(kind="deboss", depth=0.7)
    d.save(tmp_path / "grip.tabby.json")
    again = tw.Design.load(tmp_path / "grip.tabby.json")
    assert again.state == d.state
    assert again.log == d.log
    for suffix in (".stl", ".3mf", ".obj"):
        a = d.export(tmp_path / f"a{suffix}").read_bytes()
        b = again.export(tmp_path / f"b{suffix}").read_bytes()
        assert a == b


def test_inline_meshes_are_embedded_in_saved_designs(tmp_path: Path) -> None:
    import trimesh

    box = tw.Surface(trimesh.creation.box((20.0, 20.0, 4.0)))
    d = tw.Design(box)
    d.place(tw.Element.circle(), at=(0.0, 0.0, 2.0))
    d.save(tmp_path / "box.tabby.json")
    again = tw.Design.load(tmp_path / "box.tabby.json")
    assert np.array_equal(again.surface.vertices, box.vertices)
    assert again.state == d.state


def test_to_code_replays_the_design(grip: tw.Surface) -> None:
    d = _grip_design(grip)
    d.remove(3)
    d.undo()
    code = d.to_code()
    ns: dict = {}
    exec(compile(code, "<to_code>", "exec"), ns)
    assert ns["design"].state == d.state
    assert ns["design"].log == d.log


def test_cli_builds_a_saved_design(grip: tw.Surface, tmp_path: Path) -> None:
    d = _grip_design(grip)
    d.save(tmp_path / "g.tabby.json")
    out = tmp_path / "g.3mf"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "tabby_widget.cli",
            "build",
            str(tmp_path / "g.tabby.json"),
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "watertight" in res.stdout
    assert out.read_bytes() == d.export(tmp_path / "direct.3mf").read_bytes()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("not json", "not JSON"),
        ('{"format": "other"}', "not a tabby design"),
        ('{"format": "tabby-design", "version": 99, "log": []}', "schema version 99"),
        (
            '{"format": "tabby-design", "version": 1, "surface": {"sample": "nope"}, "log": []}',
            "unknown sample",
        ),
        (
            '{"format": "tabby-design", "version": 1, "surface": {"sample": "plate"}, '
            '"log": [{"v": 1, "op": "explode"}]}',
            "unknown operation 'explode'",
        ),
        (
            '{"format": "tabby-design", "version": 1, "surface": {"sample": "plate"}, '
            '"log": [{"v": 1, "op": "remove", "id": 4}]}',
            "operation 1 .'remove'. could not be replayed: there is no placement #4",
        ),
    ],
)
def test_bad_design_files_raise_log_errors(tmp_path: Path, content: str, message: str) -> None:
    p = tmp_path / "bad.tabby.json"
    p.write_text(content)
    with pytest.raises(tw.LogError, match=message):
        tw.Design.load(p)


# ---------------------------------------------------------------- property test
OPS = st.lists(
    st.one_of(
        st.tuples(st.just("place"), st.floats(-40, 40), st.floats(-40, 40), st.floats(-40, 40)),
        st.tuples(st.just("paste"), st.floats(-40, 40), st.floats(-40, 40), st.floats(-40, 40)),
        st.tuples(st.just("move"), st.integers(0, 6), st.floats(-40, 40), st.floats(-40, 40)),
        st.tuples(st.just("remove"), st.integers(0, 6)),
        st.tuples(st.just("select"), st.integers(0, 6)),
        st.tuples(
            st.just("texture"), st.sampled_from(["bump", "deboss", "hole", "x"]), st.floats(-1, 2)
        ),
        st.tuples(st.just("undo")),
        st.tuples(st.just("redo")),
        st.tuples(st.just("place"), st.just(float("nan")), st.just(0.0), st.just(0.0)),
        st.tuples(
            st.just("texture_on"),
            st.sampled_from(["bump", "deboss"]),
            st.floats(-1, 2),
            st.lists(st.integers(0, 6), max_size=3),
        ),
        st.tuples(st.just("swap"), st.integers(0, 6), st.floats(-1, 100)),
        st.tuples(st.just("stroke"), st.floats(-40, 40), st.floats(-40, 40)),
    ),
    max_size=12,
)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(ops=OPS)
def test_every_op_applies_or_changes_nothing_and_replay_matches(
    grip: tw.Surface, ops: list
) -> None:
    d = tw.Design(grip)
    element = tw.Element.circle(radius=1.0)
    for op in ops:
        before = (d.state, d.log)
        try:
            if op[0] == "place":
                d.place(element, at=op[1:])
            elif op[0] == "paste":
                d.paste(at=op[1:])
            elif op[0] == "move":
                d.move(op[1], to=(op[2], op[3], 0.0))
            elif op[0] in ("remove", "select"):
                getattr(d, op[0])(op[1])
            elif op[0] == "texture":
                key = "height" if op[1] == "bump" else "depth"
                d.texture(kind=op[1], **{key: op[2]})
            elif op[0] == "texture_on":
                key = "height" if op[1] == "bump" else "depth"
                d.texture(kind=op[1], target=op[3], **{key: op[2]})
            elif op[0] == "swap":
                d.move(op[1], element=tw.Element.circle(radius=op[2]))
            elif op[0] == "stroke":
                d.suggest_stroke([(15.0, 0.0, op[1]), (0.0, 15.0, op[2])])
            else:
                getattr(d, op[0])()
        except tw.TabbyError:
            assert (d.state, d.log) == before
        else:
            assert len(d.log) == len(before[1]) + 1
    replay = tw.Design.from_document(
        json.loads(
            json.dumps(
                {
                    "format": "tabby-design",
                    "version": 1,
                    "surface": {"sample": "cylinder_grip"},
                    "log": d.log,
                }
            )
        )
    )
    assert replay.state == d.state
