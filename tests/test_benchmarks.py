"""Smoke runs of the benchmarks: they run and print their tables (timings are not judged)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def smoke(script: str) -> list[str]:
    """Run ``benchmarks/<script> --smoke``; returns its output lines."""
    res = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), "--smoke"],
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    return res.stdout.splitlines()


def test_bench_build_smoke() -> None:
    rows = [line.split() for line in smoke("bench_build.py") if line.strip()[:1].isdigit()]
    assert [r[0] for r in rows] == ["9", "30"]
    assert all(len(r) == 9 and float(r[5]) > 0 for r in rows)  # build/floor ratio printed


def test_bench_suggest_smoke() -> None:
    cases = [line for line in smoke("bench_suggest.py") if line.startswith(("infer", "fill"))]
    assert len(cases) >= 6
    assert all(float(line.split()[-2]) >= 0 for line in cases)  # ms column printed


def test_bench_regions_smoke() -> None:
    rows = [line.split() for line in smoke("bench_regions.py") if line.strip().startswith("20k")]
    assert len(rows) >= 2
    assert all(float(r[4]) > 0 for r in rows)  # precompute seconds printed


def test_bench_task_smoke() -> None:
    rows = [line.split() for line in smoke("bench_task.py") if line.startswith("grip")]
    assert len(rows) == 1
    assert int(rows[0][4]) > 9  # the accepted grid has more elements than the demonstration
    assert float(rows[0][-1]) > 0  # total / floor printed


def test_bench_export_smoke() -> None:
    rows = [line.split() for line in smoke("bench_export.py") if line.split()[:1]]
    table = {r[0]: r for r in rows if r[0] in ("stl", "3mf", "obj")}
    assert sorted(table) == ["3mf", "obj", "stl"]
    assert all(len(r) == 4 and float(r[3]) > 0 for r in table.values())  # export/build ratio


def test_bench_layers_smoke() -> None:
    out = smoke("bench_layers.py")
    mixed = [line for line in out if line.strip().startswith("mixed")]
    assert len(mixed) == 2 and all("watertight True" in line for line in mixed)


def test_bench_autosave_smoke() -> None:
    rows = [
        line.split()
        for line in smoke("bench_autosave.py")
        if line.startswith(("pattern", "placed"))
    ]
    assert [r[0] for r in rows] == ["pattern", "placed"]
    assert all(float(r[3]) > 0 and float(r[4]) > 0 for r in rows)  # both write times printed


def test_bench_large_smoke() -> None:
    rows = [line.split() for line in smoke("bench_large.py") if line.startswith("  20k")]
    assert [r[2] for r in rows] == ["headless", "view", "eager"]
    for r in rows:
        faces = int(r[1].replace(",", ""))
        assert 15_000 < faces < 30_000  # the grip at the resolution for about 20k faces
        surface, total, rss = float(r[4]), float(r[7]), float(r[9])
        assert 0 < surface < total and rss > 0


def test_bench_accept_smoke() -> None:
    rows = [line.split() for line in smoke("bench_accept.py") if line.startswith("grip")]
    assert [r[3] for r in rows] == ["shadow", "accept", "update"]
    assert all(int(r[2]) > 100 and float(r[4]) > 0 for r in rows)  # a real pattern, timed
