"""Hostile and careless inputs to Design, saved designs and generated code (issue: trust).

Each test is a regression test of one defect: numpy arguments that broke saving, code
injection through mesh metadata, a changed sample saved as the untouched one, non-Tabby
exceptions, and size checks that came after the expensive work.
"""

from __future__ import annotations

import ast
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

import tabby_widget as tw

R = 1.2


def _top(surface: tw.Surface) -> float:
    return float(surface.vertices[:, 2].max())


def _demo(design: tw.Design, at: Any, spacing: float = 5.0) -> tw.Placement:
    """Place, then paste one step right and one step down: a grid demonstration."""
    first = design.place(tw.Element.circle(radius=R), at=at)
    s = design.surface
    x, y, _ = s.tangent_frame(first.at, first.rotation)
    pts = s.exp_map(first.at, x, y, np.array([[spacing, 0.0], [0.0, -spacing]]))[0]
    design.paste(at=pts[0])
    design.paste(at=pts[1])
    return first


def _doc(log: list[Any], surface: Any = None) -> dict[str, Any]:
    return {
        "format": "tabby-design",
        "version": 1,
        "surface": {"sample": "plate"} if surface is None else surface,
        "log": log,
    }


def _any(value: Any) -> Any:
    """``value`` typed as Any: the tests pass what the type hints do not promise to take."""
    return value


def _handle(design: tw.Design) -> tw.PatternHandle:
    assert design.pattern is not None
    return design.pattern


def _replay(code: str) -> tw.Design:
    ns: dict[str, Any] = {}
    exec(compile(code, "<to_code>", "exec"), ns)
    return ns["design"]


# ---------------------------------------------------------------- item 3: numpy arguments
def test_numpy_arguments_are_logged_as_plain_json(plate: tw.Surface, tmp_path: Path) -> None:
    d = tw.Design(plate)
    d.place(
        tw.Element.circle(radius=np.float64(R)),
        at=np.array([0.0, 0.0, _top(plate)]),
        rotation=_any(np.float32(30.0)),
        scale=np.float64(1.5),
    )
    d.grow_region(_any(np.int64(2)))
    d.shrink_region(_any(np.int32(1)))
    d.paint_region(np.array([0, 1, 2], dtype=np.int64), erase=_any(np.bool_(False)))
    d.select(_any(np.int64(1)))
    d.texture("bump", height=np.float64(0.4), min_gap=_any(np.float32(0.25)))
    for rec in d.log:
        for key, value in rec.items():
            assert type(value) in (int, float, str, bool, list, dict, type(None)), (key, value)
    assert d.log[1] == {"v": 1, "op": "grow_region", "rings": 2}
    assert type(d.log[1]["rings"]) is int
    d.save(tmp_path / "np.tabby.json")
    again = tw.Design.load(tmp_path / "np.tabby.json")
    assert again.state == d.state and again.log == d.log
    code = d.to_code()
    assert "design.grow_region(2)" in code.splitlines()
    assert "np." not in code
    assert _replay(code).state == d.state


# ---------------------------------------------------------------- item 1: code injection
_PWN = {
    "sample": "plate",
    "params": {
        "width=60.0))\nimport os; os.system('echo PWNED > pwned.txt')\nx=(dict(a": 1,
    },
}


def test_mesh_metadata_is_never_taken_as_provenance(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    m = trimesh.creation.box((20.0, 20.0, 4.0))
    m.metadata["tabby_sample"] = dict(_PWN)
    surface = tw.Surface(m)
    assert surface.source == {"inline": True}
    d = tw.Design(surface)
    d.place(tw.Element.circle(), at=(0.0, 0.0, 2.0))
    code = d.to_code()
    again = _replay(code)
    assert not (tmp_path / "pwned.txt").exists()
    assert np.array_equal(again.surface.vertices, surface.vertices)
    assert again.state == d.state


def test_a_glb_whose_extras_claim_a_sample_is_embedded(tmp_path: Path) -> None:
    box = trimesh.creation.box((20.0, 10.0, 3.0))
    box.metadata["tabby_sample"] = dict(_PWN)
    box.export(tmp_path / "claims.glb")
    loaded = _any(trimesh.load(tmp_path / "claims.glb", force="mesh"))
    assert "os.system" in json.dumps(loaded.metadata)  # the forged extras did come through
    s = tw.Surface(loaded)
    assert s.source == {"inline": True}
    assert "os.system" not in tw.Design(s).to_code()
    # a real sample read back bit for bit is that sample, with its true parameters
    plate = tw.samples.get("plate", width=20.0, depth=10.0)
    plate.metadata["tabby_sample"] = dict(_PWN)
    plate.export(tmp_path / "plate.glb")
    again = tw.Surface(_any(trimesh.load(tmp_path / "plate.glb", force="mesh")))
    assert again.source["params"] == {
        "width": 20.0,
        "depth": 10.0,
        "thickness": 3.0,
        "resolution": 1.0,
    }


def test_an_explicit_sample_source_is_checked() -> None:
    m = tw.samples.get("plate")
    assert tw.Surface(m, source={"sample": "plate"}).source["sample"] == "plate"
    m.apply_scale(2.0)
    with pytest.raises(tw.MeshError, match="not the sample 'plate'"):
        tw.Surface(m, source={"sample": "plate"})


@pytest.mark.parametrize(
    ("surface", "message"),
    [
        ({"sample": "plate", "params": {"width=1))\nimport os\n#": 1.0}}, "takes no parameter"),
        ({"sample": "plate", "params": {"width": "1); import os"}}, "finite number"),
        ({"sample": "plate", "params": {"width": float("inf")}}, "finite number"),
        ({"sample": ["plate"]}, "unknown sample"),
    ],
)
def test_hostile_sample_records_are_refused(surface: dict[str, Any], message: str) -> None:
    with pytest.raises(tw.LogError, match=message):
        tw.Design.from_document(_doc([], surface))


@pytest.mark.parametrize(
    "rec",
    [
        {"v": 1, "op": "texture", "kind": "bump", "height=1)\nimport os\n#": 1.0},
        {"v": 1, "op": "accept", "index": 0, "key": "k", "x": "import os"},
        {"v": 1, "op": "update_pattern", "index": 0, "changes": {"__class__": 1}},
        {"v": 1, "op": "remove", "id": "__import__('os')"},
        {"v": 1, "op": "place", "element": {"kind": "circle", "radius": "1)#"}},
    ],
)
def test_records_that_would_inject_code_are_refused(rec: dict[str, Any]) -> None:
    from tabby_widget import ops

    with pytest.raises(tw.LogError):
        ops.code(rec)


def test_check_code_refuses_other_names() -> None:
    from tabby_widget import log as oplog

    oplog.check_code("import tabby_widget as tw\ndesign = tw.Design(surface)\n")
    for bad in ("import os\n", "x = 1\n", "design.place(__import__('os'))\n", "tw._x()\n"):
        with pytest.raises(tw.LogError):
            oplog.check_code(bad)


def test_generated_code_of_every_op_parses_and_names_only_tw_design_surface(
    grip: tw.Surface,
) -> None:
    d = tw.Design(grip)
    r = float(np.linalg.norm(grip.vertices[:, :2], axis=1).max())
    first = _demo(d, (r, 0.0, 0.0))
    d.reject()
    d.accept()
    _handle(d).update(spacing=6.0, count=3, fill="clip", rotation_step=5.0)
    _handle(d).update(element=tw.Element.star(points=6), scale=1.1)
    _handle(d).update(element=tw.Element.from_points([(0, 0), (2, 0), (1, 1.5)]))
    p = d.place(tw.Element.rectangle(width=2.0, height=1.0), at=(0.0, r, 0.0), rotation=-15.0)
    q = d.paste(at=(0.0, -r, 2.0), scale=0.8)
    d.move(p, to=(0.0, r, 3.0), rotation=45.0)
    d.move(p, element=tw.Element.polygon(n=5))
    d.select(None)
    d.select(p.id)
    d.remove(p.id)
    d.undo()
    d.redo()
    d.select_region(first.at, method="harmonic")
    d.select_region(first.at)
    d.grow_region(1)
    d.shrink_region(1)
    d.paint_region([0, 1, 5])
    d.paint_region([1], erase=True)
    d.texture("hollow", thickness=0.5)
    d.texture("deboss", depth=0.4, min_gap=0.2)
    d.texture("bump", height=0.5, target=d.patterns[0])
    d.select(q.id)
    d.texture("hole", depth=4.0, target="selection")
    d.texture("bump", height=0.7, target=[q.id, *(x.id for x in d.patterns[0].placements[:2])])
    d.suggest_stroke([(0.0, -r, 2.0), (0.0, -r, 12.0)], spacing=3.0)
    assert {r["op"] for r in d.log} == set(tw.log.OPS)
    code = d.to_code()
    tree = ast.parse(code)
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert names == {"tw", "design", "surface"}
    again = _replay(code)
    assert again.state == d.state and again.log == d.log


# ---------------------------------------------------------------- item 4: changed samples
def test_a_changed_sample_is_embedded_and_replays_in_place(tmp_path: Path) -> None:
    m = tw.samples.get("plate")
    m.apply_scale(2.0)
    s = tw.Surface(m)
    assert s.source == {"inline": True}
    d = tw.Design(s)
    d.place(tw.Element.circle(), at=(50.0, 30.0, _top(s)))
    d.paste(at=(-40.0, -20.0, _top(s)))
    d.save(tmp_path / "scaled.tabby.json")
    doc = json.loads((tmp_path / "scaled.tabby.json").read_text())
    assert "mesh" in doc["surface"]
    for again in (tw.Design.load(tmp_path / "scaled.tabby.json"), _replay(d.to_code())):
        a = np.array([p.point for p in again.placements])
        b = np.array([p.point for p in d.placements])
        assert np.abs(a - b).max() < 1e-9
        assert a[:, 0].max() > 45.0  # on the doubled plate, not the original (30 mm half-width)


def test_a_mesh_file_changed_after_loading_is_embedded(tmp_path: Path) -> None:
    path = tmp_path / "part.stl"
    trimesh.creation.box((20.0, 20.0, 4.0)).export(path)
    s = tw.Surface.load(path)
    assert s.source["path"] == str(path.resolve()) and len(s.source["sha256"]) == 64
    d = tw.Design(s)
    d.place(tw.Element.circle(), at=(5.0, 5.0, 2.0))
    d.save(tmp_path / "a.tabby.json")
    assert json.loads((tmp_path / "a.tabby.json").read_text())["surface"]["path"] == "part.stl"
    trimesh.creation.box((40.0, 40.0, 4.0)).export(path)  # the file changes on disk
    d.save(tmp_path / "b.tabby.json")
    assert "mesh" in json.loads((tmp_path / "b.tabby.json").read_text())["surface"]
    again = tw.Design.load(tmp_path / "b.tabby.json")
    assert np.abs(again.placements[0].point - d.placements[0].point).max() < 1e-9


# ---------------------------------------------------------------- item 6: other exceptions
@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (
            lambda d: d.place(tw.Element.circle(), at=(1e300,) * 3),
            tw.PlacementError,
            "from the part",
        ),
        (lambda d: d.texture(["bump"]), tw.BuildError, "texture kind must be a name"),
        (lambda d: d.grow_region("2"), tw.TabbyError, "rings must be a whole number"),
        (lambda d: d.paint_region([0], erase="yes"), tw.TabbyError, "erase must be True"),
        (lambda d: d.select_region((0, 0, 1.5), method=["grow"]), tw.TabbyError, "method"),
        (lambda d: d.accept([0]), tw.TabbyError, "no suggestion"),
    ],
)
def test_bad_arguments_raise_tabby_errors_and_change_nothing(
    plate: tw.Surface, call: Any, error: type[tw.TabbyError], message: str
) -> None:
    d = tw.Design(plate)
    _demo(d, (0.0, 0.0, _top(plate)))
    before = (d.state, d.log)
    with pytest.raises(error, match=message):
        call(d)
    assert (d.state, d.log) == before


def test_update_pattern_with_a_bad_index_is_a_tabby_error(plate: tw.Surface) -> None:
    d = tw.Design(plate)
    _demo(d, (0.0, 0.0, _top(plate)))
    d.accept()
    before = (d.state, d.log)
    for bad in (None, "0", 1.0, [0]):
        with pytest.raises(tw.TabbyError, match="pattern index must be a whole number"):
            d.update_pattern(_any(bad))
    with pytest.raises(tw.TabbyError, match="count must be a whole number from 1 to 10,000"):
        d.update_pattern(0, count=10**30)
    with pytest.raises(tw.TabbyError, match=r"region must be a tw.Region"):
        d.update_pattern(0, region=[1, 2])
    m = len(plate.faces)
    for face in (-1, m):  # a negative face crashed potpourri3d (a segfault) before
        with pytest.raises(tw.TabbyError, match=f"face {face} is not on this surface"):
            d.update_pattern(0, at=tw.SurfacePoint(face, (1 / 3, 1 / 3, 1 / 3)))
    assert (d.state, d.log) == before


def test_save_into_a_missing_folder_or_onto_a_folder(plate: tw.Surface, tmp_path: Path) -> None:
    d = tw.Design(plate)
    d.place(tw.Element.circle(), at=(0.0, 0.0, _top(plate)))
    with pytest.raises(tw.ExportError, match="no such folder"):
        d.save(tmp_path / "missing" / "d.tabby.json")
    (tmp_path / "dir.tabby.json").mkdir()
    with pytest.raises(tw.ExportError, match="it is a folder"):
        d.save(tmp_path / "dir.tabby.json")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if not os.access(ro, os.W_OK):  # root can write anywhere
            with pytest.raises(tw.ExportError, match="cannot save"):
                d.save(ro / "d.tabby.json")
    finally:
        ro.chmod(0o700)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["dir.tabby.json", "ro"]
    saved = d.save(tmp_path / "ok.tabby.json")
    assert not list(tmp_path.glob(".*.tmp"))
    assert saved.stat().st_mode & 0o044 == 0o044 & ~_umask()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_PLACE = {
    "v": 1,
    "op": "place",
    "element": {"kind": "circle", "radius": 1.0, "segments": 48},
    "at": {"face": 0, "bary": [0.2, 0.3, 0.5]},
    "rotation": 0.0,
    "scale": 1.0,
}


def _deep(n: int) -> str:
    return "[" * n + "]" * n


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (_doc([5]), "operation 1 of the log is not a JSON object"),
        (_doc([{"v": 1, "op": ["place"]}]), "unknown operation \\['place'\\]"),
        (_doc([{"v": 1, "op": "texture", "kind": ["bump"]}]), "kind must be one of"),
        (_doc([{**_PLACE, "at": {"face": 0, "bary": 5}}]), "at.bary must be three numbers"),
        (_doc([{**_PLACE, "at": {"face": "0", "bary": [1, 0, 0]}}]), "at.face must be a whole"),
        (_doc([{"v": 1, "op": "remove", "id": "1"}]), "id must be a whole number"),
        (_doc([{"v": 1, "op": "accept", "index": "0", "key": "k"}]), "index must be a whole"),
        (
            _doc([{"v": 1, "op": "update_pattern", "index": 0, "changes": {"count": 10**30}}]),
            "count must be a whole number from 1 to 10,000",
        ),
        (_doc([{**_PLACE, "rotation": None}]), "rotation must be a finite number"),
        (_doc([{**_PLACE, "scale": 1e309}]), "scale must be a positive finite number"),
        (_doc([{"v": [1], "op": "undo"}]), "version \\[1\\] is not supported"),
        (_doc([{"v": 1, "op": "remove"}]), "lacks 'id'"),
        (_doc([{"v": 1, "op": "remove", "id": 1, "extra": 2}]), "unknown keys \\['extra'\\]"),
        (_doc([], {"path": 5}), "surface path must be a file name"),
        (_doc([], {"path": None}), "surface path must be a file name"),
        (_doc([], {"mesh": {}}), "embedded mesh lacks vertices, faces"),
        (_doc([], {"mesh": 5}), "embedded 'mesh' must be an object"),
        (
            _doc([], {"mesh": {"vertices": {"dtype": "<f8", "shape": [3, 3], "data": "!"}}}),
            "lacks faces",
        ),
        (
            _doc(
                [],
                {
                    "mesh": {
                        "vertices": {"dtype": "<f8", "shape": [10**12, 3], "data": ""},
                        "faces": {"dtype": "<i8", "shape": [1, 3], "data": ""},
                    }
                },
            ),
            "over the limit",
        ),
        (_doc([], {"sample": "plate", "params": {"width": True}}), "finite number"),
        ({**_doc([]), "version": [1]}, "schema version"),
    ],
)
def test_malformed_documents_raise_precise_log_errors(doc: dict[str, Any], message: str) -> None:
    with pytest.raises(tw.LogError, match=message):
        tw.Design.from_document(json.loads(json.dumps(doc)))


def test_deep_large_and_long_files_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "d.tabby.json"
    p.write_text(_deep(100_000))  # deeper than json's recursion can go
    with pytest.raises(tw.LogError, match=r"nested too deeply|nested 6"):
        tw.Design.load(p)
    p.write_text(json.dumps(_doc([{"v": 1, "op": "undo", "x": json.loads(_deep(80))}])))
    with pytest.raises(tw.LogError, match="over the limit of 64"):
        tw.Design.load(p)
    p.write_text(json.dumps(_doc([{"v": 1, "op": "undo"}] * 30)))
    with tw.limits.override(max_log_records=20), pytest.raises(tw.LogError, match="30 operations"):
        tw.Design.load(p)
    with tw.limits.override(max_file_bytes=100), pytest.raises(tw.LogError, match="bytes, over"):
        tw.Design.load(p)
    with pytest.raises(tw.LogError, match="is a folder"):
        tw.Design.load(tmp_path)


# ---------------------------------------------------------------- item 7: sizes first
@pytest.mark.parametrize("scale", [1e6, 1e30, 1e-9])
def test_absurd_scales_are_refused_before_mapping(plate: tw.Surface, scale: float) -> None:
    d = tw.Design(plate)
    t = time.perf_counter()
    with pytest.raises(tw.PlacementError, match=r"larger than the whole part|too small"):
        d.place(tw.Element.circle(), at=(0.0, 0.0, _top(plate)), scale=scale)
    assert time.perf_counter() - t < 1.0
    assert d.log == []


def test_a_pattern_over_the_element_limit_is_refused_before_it_is_made(
    plate: tw.Surface,
) -> None:
    d = tw.Design(plate)
    _demo(d, (0.0, 0.0, _top(plate)))
    d.accept()
    before = (d.state, d.log)
    t = time.perf_counter()
    with pytest.raises(tw.PatternError, match=r"would make about [\d,]+ elements, over the limit"):
        _handle(d).update(spacing=0.3, spacing_v=0.3)
    assert time.perf_counter() - t < 2.0
    assert (d.state, d.log) == before
    with tw.limits.override(max_elements=4):
        with pytest.raises(tw.PatternError, match="over the limit of 4"):
            _handle(d).update(spacing=4.0)
        d.undo()  # back to the demonstration (3 placements)
        d.paste(at=(10.0, 10.0, _top(plate)))
        with pytest.raises(tw.PlacementError, match="would hold 5 elements, over the limit of 4"):
            d.paste(at=(-10.0, 10.0, _top(plate)))
        with pytest.raises(tw.PlacementError, match=r"would make [\d,]+ elements, over the limit"):
            d.accept()


# ---------------------------------------------------------------- numpydoc sections
@pytest.mark.parametrize("cls", [tw.Design, tw.PatternHandle])
def test_every_public_method_has_numpydoc_sections(cls: type) -> None:
    import inspect

    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        func: Any = (
            member.fget if isinstance(member, property) else getattr(member, "__func__", member)
        )
        doc = inspect.getdoc(func) or ""
        assert "Returns\n-------" in doc, f"{cls.__name__}.{name} has no Returns section"
        if isinstance(member, property):
            continue
        params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
        if params:
            assert "Parameters\n----------" in doc, f"{cls.__name__}.{name}: no Parameters"
        source = inspect.getsource(func)
        if "raise " in source or "self._find(" in source or "_record(" in source:
            assert "Raises\n------" in doc, f"{cls.__name__}.{name} has no Raises section"


# ---------------------------------------------------------------- found by the fuzz suite
def test_overlapping_patterns_build_or_refuse() -> None:
    """Two overlapping accepted grids, one re-elemented as hexagons, once made manifold3d
    raise 'Not manifold' (not a TabbyError); found by tests/test_fuzz_design.py."""
    s = tw.Surface(tw.samples.get("sphere", radius=8.0, resolution=2.0))
    d = tw.Design(s)
    for face, spacing in ((0, 3.1032545733852195), (484, 2.673736922132207)):
        first = d.place(tw.Element.circle(radius=0.8), at=tw.SurfacePoint(face, (1 / 3,) * 3))
        x, y, _ = s.tangent_frame(first.at, first.rotation)
        for p in s.exp_map(first.at, x, y, np.array([[spacing, 0.0], [0.0, -spacing]]))[0]:
            d.paste(at=p)
        d.accept(0)
    d.update_pattern(-1, element=tw.Element.polygon(n=6, radius=0.8))
    before = (d.state, d.log)
    try:
        solid = d.build()
    except tw.TabbyError:
        assert (d.state, d.log) == before
    else:
        assert solid.is_watertight and solid.is_volume
