"""Smoke run of ``benchmarks/bench_view.py`` (headless Chromium): it runs and prints its table.

Timings are not judged (the machine and software GL decide them); the table's shape is.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from .conftest import REPO

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_bench_view_smoke() -> None:
    res = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "bench_view.py"), "--smoke"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-4000:]
    lines = res.stdout.splitlines()
    assert lines[0].startswith("headless Chromium, software GL")
    header, row = lines[1].split("  "), lines[2].split()
    assert len([h for h in header if h.strip()]) == len(row)
    values = [float(x) for x in row]
    assert values[0] > 10_000 and all(v >= 0 for v in values)  # faces, then times
    assert any(line.split()[1:4] == ["faces", "drop", "->"] for line in lines[3:])
