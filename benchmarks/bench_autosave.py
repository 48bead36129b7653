"""Autosave benchmark: what one write costs per operation on a large design.

Two designs of N elements on the cylinder grip, in the same process:

- ``pattern``: three demonstrated dots and an accepted grid (N placements, 4 log records);
- ``placed``: N separate ``place`` operations (N log records, the JSON's worst case).

For each it times one write of :class:`tabby_widget.app.Autosave` (compact, records
encoded once) against ``Design.save`` (pretty-printed, the whole log encoded each time),
and, for ``placed``, the whole sequence of N place operations with and without the
autosave after each one. ``--smoke`` (seconds) uses a coarse grid.

    python benchmarks/bench_autosave.py [--smoke]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import tabby_widget as tw
from tabby_widget.app import Autosave


def median_ms(job: Callable[[], object], repeat: int = 9) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        job()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def pattern_design(surface: tw.Surface, spacing: float) -> tw.Design:
    design = tw.Design(surface)
    first = design.place(tw.Element.circle(radius=1.0), at=(15.0, 0.0, 0.0))
    x, y, _ = surface.tangent_frame(first.at)
    steps = np.array([[spacing, 0.0], [0.0, -spacing]])
    right, below = surface.exp_map(first.at, x, y, steps)[0]
    design.paste(at=right)
    design.paste(at=below)
    design.accept()
    return design


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="a coarse grid: seconds")
    args = parser.parse_args()
    surface = tw.Surface(tw.samples.cylinder_grip())
    pattern = pattern_design(surface, 8.0 if args.smoke else 2.5)  # 2.5 mm: 874 dots
    n = len(pattern.placements)
    folder = Path(tempfile.mkdtemp(prefix="bench_autosave_"))

    placed = tw.Design(surface)
    dot = tw.Element.circle(radius=1.0)
    points = [p.at for p in pattern.placements]
    start = time.perf_counter()
    for at in points:
        placed.place(dot, at=at)
    bare = time.perf_counter() - start
    saving = tw.Design(surface)
    writer = Autosave(saving, folder / "saving.tabby.json")

    def autosave(_record: dict[str, object]) -> None:
        writer.write()

    saving.subscribe(autosave)
    start = time.perf_counter()
    for at in points:
        saving.place(dot, at=at)
    with_autosave = time.perf_counter() - start

    print(f"{n} elements on the cylinder grip ({len(surface.faces)} faces)")
    print(
        f"{'design':8} {'records':>7} {'bytes':>9} {'autosave ms':>11} {'save ms':>8} {'ratio':>6}"
    )
    for name, design in (("pattern", pattern), ("placed", placed)):
        auto = Autosave(design, folder / f"{name}.tabby.json")
        auto_ms = median_ms(auto.write)
        target = folder / f"{name}-save.tabby.json"
        save_ms = median_ms(lambda: design.save(target))  # noqa: B023 - called in this iteration
        size = (folder / f"{name}.tabby.json").stat().st_size
        print(
            f"{name:8} {len(design.log):7d} {size:9,d} {auto_ms:11.2f} {save_ms:8.2f} "
            f"{save_ms / auto_ms:6.1f}"
        )
    print(
        f"{n} place ops: {bare:.2f} s bare, {with_autosave:.2f} s with an autosave after each "
        f"({1e3 * (with_autosave - bare) / n:.2f} ms per op more)"
    )


if __name__ == "__main__":
    main()
