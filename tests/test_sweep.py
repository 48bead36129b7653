"""Design sweeps: every combination, each an exact replay of the log with one change."""

from __future__ import annotations

import importlib
import json
import os
import signal
import time
from pathlib import Path
from typing import Any

import pytest

import tabby_widget as tw
from tabby_widget.sweep import SweepTable, sweep, variant_documents

# The module (``tw.sweep`` and ``tabby_widget.sweep`` are the function).
sweep_module = importlib.import_module("tabby_widget.sweep")
RESULTS = ("volume", "elements", "faces", "watertight", "error")


@pytest.fixture(scope="module")
def design() -> tw.Design:
    """Three dots on a coarse plate (bump 0.6 by default)."""
    d = tw.Design(tw.Surface(tw.samples.plate(width=24.0, depth=16.0, resolution=2.0)))
    for x in (-4.0, 0.0, 4.0):
        d.place(tw.Element.circle(radius=1.0, segments=16), at=(x, 0.0, 1.5))
    return d


@pytest.fixture(scope="module")
def patterned() -> tw.Design:
    """A row of dots accepted as a pattern on a coarse plate."""
    d = tw.Design(tw.Surface(tw.samples.plate(width=30.0, depth=20.0, resolution=2.0)))
    for x in (-6.0, -3.0, 0.0):
        d.place(tw.Element.circle(radius=1.0, segments=16), at=(x, 0.0, 1.5))
    d.accept()
    return d


def _facts(row: dict) -> tuple:
    return tuple(row[k] for k in RESULTS)


def test_kind_by_height_gives_four_rows(design: tw.Design, tmp_path: Path) -> None:
    log_before = design.log
    table = sweep(design, kind=["bump", "deboss"], height=[0.4, 0.8], out_dir=tmp_path, processes=0)
    assert isinstance(table, SweepTable) and len(table) == 4
    assert [(r["kind"], r["height"]) for r in table] == [
        ("bump", 0.4),
        ("bump", 0.8),
        ("deboss", 0.4),
        ("deboss", 0.8),
    ]
    low, high = table[0], table[1]
    for row in (low, high):
        assert row["error"] is None and row["watertight"] is True and row["elements"] == 3
        assert Path(row["file"]).is_file() and Path(row["file"]).parent == tmp_path
    # three bumps of area A: the volume grows by about 3 * A * (0.8 - 0.4)
    area = tw.Element.circle(radius=1.0, segments=16).area
    assert high["volume"] - low["volume"] == pytest.approx(3 * area * 0.4, rel=0.05)
    assert low["volume"] > 24.0 * 16.0 * 3.0  # the plate plus its bumps
    for row in table[2:]:  # a failed variant is a row with the designer's message
        assert row["file"] is None and row["volume"] is None
        assert "height' does not apply to a 'deboss' texture" in row["error"]
    assert design.log == log_before  # the design itself is unchanged
    assert "bump" in repr(table) and "<table>" in table._repr_html_()


def test_same_variant_twice_gives_identical_files(design: tw.Design, tmp_path: Path) -> None:
    table = sweep(design, depth=[0.5, 0.5], kind=["deboss"], out_dir=tmp_path, processes=0)
    a, b = (Path(r["file"]).read_bytes() for r in table)
    assert a == b and table[0]["volume"] == table[1]["volume"]
    assert table[0]["volume"] < sweep(design, height=[0.5], processes=0)[0]["volume"]


def test_variant_matches_doing_the_change_by_hand(design: tw.Design, tmp_path: Path) -> None:
    (row,) = sweep(design, height=[0.9], out_dir=tmp_path, processes=0)
    copy = tw.Design(design.surface)
    for rec in design.log:
        copy.apply(rec)
    copy.texture(kind="bump", height=0.9)
    out = copy.export(tmp_path / "hand.3mf")
    assert out.read_bytes() == Path(row["file"]).read_bytes()


def test_pattern_axes_append_an_update(patterned: tw.Design, tmp_path: Path) -> None:
    changes, docs = variant_documents(patterned, spacing=[3.0, 4.5])
    assert [c["spacing"] for c in changes] == [3.0, 4.5]
    for doc, spacing in zip(docs, (3.0, 4.5), strict=True):
        log = json.loads(doc)["log"]
        assert log[:-1] == patterned.log  # the design's own log, then ONE change
        assert log[-1]["op"] == "update_pattern" and log[-1]["changes"] == {"spacing": spacing}
    table = sweep(patterned, spacing=[3.0, 4.5], out_dir=tmp_path, processes=0)
    assert all(r["error"] is None and r["watertight"] for r in table)
    assert table[0]["elements"] > table[1]["elements"]  # wider spacing, fewer dots in the row
    star = tw.Element.star(points=5, outer=1.2, inner=0.5)
    (row,) = sweep(patterned, element=[star], processes=0)
    assert row["element"] is star and row["error"] is None
    bad = sweep(patterned, spacing=[-1.0], processes=0)
    assert "spacing" in bad[0]["error"] and bad[0]["file"] is None


def test_bad_axes_are_refused(design: tw.Design) -> None:
    with pytest.raises(tw.TabbyError, match="cannot sweep colour"):
        sweep(design, colour=["red"])
    with pytest.raises(tw.TabbyError, match="no values"):
        sweep(design, height=[])
    with pytest.raises(tw.TabbyError, match="needs an accepted pattern"):
        sweep(design, spacing=[2.0])
    with pytest.raises(tw.TabbyError, match="at least one axis"):
        sweep(design)


@pytest.mark.slow
def test_process_pool_and_dask_give_equal_rows(design: tw.Design, tmp_path: Path) -> None:
    from dask.distributed import Client

    axes: dict[str, Any] = {"kind": ["bump"], "height": [0.3, 0.7]}
    pool = sweep(design, out_dir=tmp_path / "pool", processes=2, thumbnails=True, **axes)
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as c:
        dask = sweep(design, client=c, out_dir=tmp_path / "dask", thumbnails=True, **axes)
    serial = sweep(design, out_dir=tmp_path / "serial", processes=0, **axes)
    assert [_facts(r) for r in pool] == [_facts(r) for r in dask] == [_facts(r) for r in serial]
    for a, b in zip(pool, dask, strict=True):
        assert Path(a["file"]).read_bytes() == Path(b["file"]).read_bytes()
        assert a["thumbnail"][:8] == b"\x89PNG\r\n\x1a\n" and a["thumbnail"] == b["thumbnail"]


def _worker_pids() -> set[int]:
    executor = sweep_module._Pool.executor
    assert executor is not None, "no shared pool after a pooled sweep"
    return {p.pid for p in executor._processes.values()}


@pytest.mark.slow
def test_sweeps_in_a_row_share_one_pool_and_match_serial(design: tw.Design, tmp_path: Path) -> None:
    """The second sweep runs on the first one's workers (no new spawn), with serial's rows;
    a pool a dead worker broke is replaced on the next sweep, which still gives them."""
    axes: dict[str, Any] = {"kind": ["bump"], "height": [0.3, 0.7]}
    serial = sweep(design, out_dir=tmp_path / "serial", processes=0, **axes)
    first = sweep(design, out_dir=tmp_path / "a", processes=2, **axes)
    pids = _worker_pids()
    second = sweep(design, out_dir=tmp_path / "b", processes=2, **axes)
    assert _worker_pids() == pids and len(pids) == 2
    assert [_facts(r) for r in first] == [_facts(r) for r in second] == [_facts(r) for r in serial]
    for a, b in zip(second, serial, strict=True):
        assert Path(a["file"]).read_bytes() == Path(b["file"]).read_bytes()

    victim = min(pids)
    os.kill(victim, signal.SIGKILL)
    executor = sweep_module._Pool.executor
    deadline = time.monotonic() + 10.0
    while not executor._broken and time.monotonic() < deadline:  # the pool notices the death
        time.sleep(0.02)
    assert executor._broken, "the pool did not notice its worker was killed"
    third = sweep(design, out_dir=tmp_path / "c", processes=2, **axes)
    assert [_facts(r) for r in third] == [_facts(r) for r in serial]
    survivors = _worker_pids()
    assert victim not in survivors and survivors

    sweep_module.shutdown_pool()  # what atexit runs: the workers are stopped and reaped
    assert sweep_module._Pool.executor is None
    for pid in survivors:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_a_forked_child_does_not_use_its_parents_pool(design: tw.Design, tmp_path: Path) -> None:
    sweep_module._pool(2)  # the shared pool (its workers spawn only when given work)
    parent = sweep_module._Pool.executor
    assert parent is not None and sweep_module._Pool.owner == os.getpid()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report what it sees, and leave without running pytest's exit
        seen = sweep_module._Pool.executor is None and sweep_module._Pool.workers == 0
        os.write(write, b"1" if seen else b"0")
        os._exit(0)
    os.close(write)
    assert os.read(read, 1) == b"1"
    os.waitpid(pid, 0)
    assert sweep_module._Pool.executor is parent  # the parent's own pool is untouched


ORPHAN_SCRIPT = """
import os, signal, sys
import tabby_widget as tw
from tabby_widget.sweep import sweep, _Pool

if __name__ == "__main__":
    d = tw.Design(tw.Surface(tw.samples.plate(width=24.0, depth=16.0, resolution=2.0)))
    d.place(tw.Element.circle(radius=1.0, segments=16), at=(0.0, 0.0, 1.5))
    sweep(d, height=[0.3, 0.7], processes=2)
    pids = [p.pid for p in _Pool.executor._processes.values()]
    with open(sys.argv[1], "w") as f:
        f.write(" ".join(map(str, pids)))
    os.kill(os.getpid(), signal.SIGKILL)  # a kernel killed: no atexit, no shutdown
"""


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for an init that does not reap is not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


@pytest.mark.slow
def test_workers_exit_when_their_process_is_killed(tmp_path: Path) -> None:
    """A killed kernel leaves no workers behind (they would hold the pool's queues forever)."""
    import subprocess
    import sys

    script, out = tmp_path / "orphan.py", tmp_path / "pids.txt"
    script.write_text(ORPHAN_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(Path(tw.__file__).parent.parent)}
    # No pipes: a surviving worker would keep them open, and the test would hang on them.
    done = subprocess.run(
        [sys.executable, str(script), str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        timeout=120,
    )
    assert done.returncode == -signal.SIGKILL and out.is_file()
    pids = [int(p) for p in out.read_text().split()]
    assert len(pids) == 2
    deadline = time.monotonic() + 10.0
    try:
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(p) for p in pids), "workers outlived the killed process"
    finally:
        for p in pids:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
