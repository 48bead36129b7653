"""Progress reports of build and export, and interrupting them (issue 9, issue 10)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget import progress
from tabby_widget.widget import TabbyWidget, parse_intent


@pytest.fixture(scope="module")
def grid() -> tw.Surface:
    """A coarse grip; :func:`fresh` makes the design on it."""
    return tw.Surface(tw.samples.get("cylinder_grip", resolution=2.0))


def fresh(surface: tw.Surface) -> tw.Design:
    """A grid of dots (a couple of hundred), accepted and textured, nothing built yet."""
    d = tw.Design(surface)
    first = d.place(tw.Element.circle(radius=1.5), at=(15.0, 0.0, 0.0))
    x, y, _ = surface.tangent_frame(first.at)
    right, below = surface.exp_map(first.at, x, y, np.array([[5.0, 0.0], [0.0, -5.0]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    assert d.suggestions
    d.accept()
    d.texture(kind="bump", height=0.6)
    assert len(d.placements) > 40
    return d


class StopError(Exception):
    pass


def stop_at(n: int, exc: BaseException) -> tuple[list[tuple[str, int, int]], progress.Callback]:
    seen: list[tuple[str, int, int]] = []

    def callback(stage: str, done: int, total: int) -> None:
        seen.append((stage, done, total))
        if len(seen) == n:
            raise exc

    return seen, callback


def reports_of(fn: Any) -> tuple[Any, list[tuple[str, int, int]]]:
    seen: list[tuple[str, int, int]] = []
    with progress.report(lambda *r: seen.append(r)):
        value = fn()
    return value, seen


def test_build_reports_each_stage_in_order_and_at_coarse_steps(grid: tw.Surface) -> None:
    d = fresh(grid)
    _, seen = reports_of(d.build)
    stages = list(dict.fromkeys(s for s, _, _ in seen))
    assert stages == ["footprints", "prisms", "boolean", "float32 snap"]
    assert len(seen) <= 100
    for stage in stages:
        mine = [(done, total) for s, done, total in seen if s == stage]
        assert all(0 <= done <= total for done, total in mine)
        dones = [done for done, _ in mine]
        assert dones == sorted(dones) and dones[0] == 0 and dones[-1] == mine[-1][1]
    prisms = [t for s, _, t in seen if s == "prisms"]
    assert set(prisms) == {len(d.placements)}  # no footprints merge in this grid


def test_export_reports_encode_check_write(grid: tw.Surface, tmp_path: Path) -> None:
    d = fresh(grid)
    d.build()  # only the export's reports below
    _, seen = reports_of(lambda: d.export(tmp_path / "a.stl"))
    assert [s for s, _, _ in seen] == ["encode", "check", "check", "write", "write"]
    _, seen = reports_of(lambda: d.export(tmp_path / "a.3mf"))
    assert [s for s, _, _ in seen] == ["encode and check", "check", "write", "write"]


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), StopError("cancelled")])
def test_an_interrupted_build_leaves_the_design_unchanged(
    grid: tw.Surface, exc: BaseException
) -> None:
    whole = fresh(grid).build()
    _, all_reports = reports_of(fresh(grid).build)
    d = fresh(grid)
    state, log = d.state, list(d.log)
    for n in (1, len(all_reports) // 2, len(all_reports) - 1):  # prisms, mid-way, after snap
        seen, callback = stop_at(n, exc)
        with pytest.raises(type(exc)), progress.report(callback):
            d.build()
        assert len(seen) == n
        assert d.state == state and d.state is state and list(d.log) == log
    again = d.build()
    assert np.array_equal(again.vertices, whole.vertices)
    assert np.array_equal(again.faces, whole.faces)


def test_a_build_error_from_the_callback_comes_out_as_it_is(grid: tw.Surface) -> None:
    _, callback = stop_at(3, tw.BuildError("cancelled"))
    with pytest.raises(tw.BuildError, match=r"^cancelled$"), progress.report(callback):
        fresh(grid).build()


@pytest.mark.parametrize("suffix", [".stl", ".3mf"])
@pytest.mark.parametrize("stage", ["check", "write"])
def test_an_interrupted_export_writes_nothing(
    grid: tw.Surface, tmp_path: Path, suffix: str, stage: str
) -> None:
    d = fresh(grid)
    d.build()
    target = tmp_path / f"out{suffix}"

    def callback(s: str, done: int, total: int) -> None:
        if s == stage and done == total:  # "write" 1/1: the .tmp is written, not renamed
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), progress.report(callback):
        d.export(target)
    assert list(tmp_path.iterdir()) == []
    # over an existing file: it stays as it was
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt), progress.report(callback):
        d.export(target)
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
    assert target.read_bytes() == b"old"
    assert d.export(target).read_bytes()[:3] != b"old"


def test_the_headless_bar_shows_on_long_work_and_can_be_silenced(
    grid: tw.Surface, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(progress, "DELAY", 0.0)
    fresh(grid).build()
    err = capsys.readouterr().err
    assert "build: prisms" in err and "build: float32 snap" in err
    monkeypatch.setattr(progress, "DELAY", 3600.0)  # quick work: silent
    fresh(grid).build()
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(progress, "DELAY", 0.0)
    progress.disable()
    try:
        fresh(grid).build()
        assert capsys.readouterr().err == ""
        assert not progress.enabled()
    finally:
        progress.enable()


def test_the_environment_variable_silences_the_bar() -> None:
    for value, shown in (("0", False), ("off", False), (" NO ", False), ("1", True), (None, True)):
        assert progress._from_env(value) is shown


def test_batches_give_about_the_count_asked() -> None:
    assert progress.batches(0) == 1 and progress.batches(1) == 1
    assert progress.batches(874) == 44 and -(-874 // 44) == 20
    assert progress.batches(10, count=20) == 1


# ---------------------------------------------------------------------- the view
def test_the_widget_publishes_build_progress_and_clears_it(grid: tw.Surface) -> None:
    d = fresh(grid)
    w = TabbyWidget(d)
    w._spawn = lambda job: job()
    values: list[dict[str, Any]] = []
    busy: list[str] = []
    w.observe(lambda c: values.append(c["new"]), names="build_progress")
    w.observe(lambda c: busy.append(c["new"]), names="busy")
    w._start_build()
    assert w.build_progress == {} and w.busy == "" and w.solid_info.startswith("solid: ")
    shown = [v for v in values if v]
    assert shown[0]["stage"] == "footprints" and shown[-1]["stage"] == "float32 snap"
    assert {"stage": "prisms", "done": 0, "total": len(d.placements)} in shown
    assert all(set(v) == {"stage", "done", "total"} for v in shown)
    assert values[-1] == {}
    assert "building: prisms 0%" in busy and "building: float32 snap 100%" in busy
    assert len(shown) == len(set(map(str, shown)))  # no repeated message


def test_a_failed_build_clears_the_progress(
    grid: tw.Surface, monkeypatch: pytest.MonkeyPatch
) -> None:
    d = fresh(grid)
    w = TabbyWidget(d)
    w._spawn = lambda job: job()
    real = d.build

    def failing() -> Any:
        _, callback = stop_at(4, tw.BuildError("cancelled"))
        outer = progress._callback.get()
        assert outer is not None  # the widget's receiver is installed in the job

        def both(*r: Any) -> None:
            outer(*r)
            callback(*r)

        with progress.report(both):
            return real()

    monkeypatch.setattr(d, "build", failing)
    w._start_build()
    assert w.build_progress == {} and w.busy == ""
    assert w.error == "the build failed: cancelled"


def test_a_cancel_intent_stops_the_running_build_at_its_next_report(grid: tw.Surface) -> None:
    d = fresh(grid)
    w = TabbyWidget(d)
    jobs: list[Any] = []
    w._spawn = jobs.append
    assert w._start_build() == "building the solid"
    state, log = d.state, list(d.log)
    stopped: list[tuple[str, int, int]] = []
    real = w._build_step

    def cancel_mid_way(stage: str, done: int, total: int) -> None:
        stopped.append((stage, done, total))
        if stage == "prisms" and done > 0:  # the view's Cancel, while the prisms are made
            assert (
                w._apply(parse_intent({"type": "cancel"}, face_count=1)) == "cancelling the build"
            )
        real(stage, done, total)

    w._build_step = cancel_mid_way  # type: ignore[method-assign]
    jobs.pop()()
    assert stopped[-1][0] == "prisms" and stopped[-1][1] < stopped[-1][2]
    assert w.error == "the build failed: cancelled (the design is unchanged)"
    assert w.busy == "" and w.build_progress == {} and w.solid == {}
    assert d.state is state and list(d.log) == log
    with pytest.raises(tw.ProtocolError, match="no build running"):
        w._cancel_build()
    # the next build runs to its end (the flag is cleared when a build starts)
    w._build_step = real  # type: ignore[method-assign]
    w._start_build()
    jobs.pop()()
    assert w.solid != {} and w.solid_info.startswith("solid: ")


def test_the_cli_draws_the_bar_on_long_builds_and_quiet_silences_it(
    grid: tw.Surface,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from tabby_widget import cli

    saved = fresh(grid).save(tmp_path / "grid.tabby.json")
    monkeypatch.setattr(progress, "DELAY", 0.0)  # every build counts as long here
    assert cli.main(["build", str(saved), "-o", str(tmp_path / "a.stl")]) == 0
    err = capsys.readouterr().err
    assert "building the solid" in err  # the CLI's own stage line
    assert "build: prisms" in err and "export: write" in err  # and the bars
    assert cli.main(["-q", "build", str(saved), "-o", str(tmp_path / "b.stl")]) == 0
    assert capsys.readouterr().err == ""
    assert (tmp_path / "a.stl").read_bytes() == (tmp_path / "b.stl").read_bytes()
