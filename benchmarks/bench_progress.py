"""Benchmark: the cost of progress reports on the 874-bump grip build (issue 9, issue 10).

One process, rounds interleaved (the order rotated each round): the build with reporting stubbed out (``step`` a no-op,
no task), with the headless default (the delayed tqdm bar, drawn to /dev/null) and with
a callback that records every report. Prints each variant's best and median seconds and
the overhead against the stub.

    python benchmarks/bench_progress.py [--rounds N]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import time
from collections.abc import Callable, Iterator

import numpy as np

import tabby_widget as tw
from tabby_widget import build as build_module
from tabby_widget import export as export_module
from tabby_widget import progress


def grip_design() -> tw.Design:
    """The quickstart's grip at 2.5 mm spacing of 0.8 mm dots (bench_task's case)."""
    surface = tw.Surface(tw.samples.get("cylinder_grip"))
    d = tw.Design(surface)
    first = d.place(tw.Element.circle(radius=0.8), at=(15.0, 0.0, 0.0))
    x, y, _ = surface.tangent_frame(first.at)
    right, below = surface.exp_map(first.at, x, y, np.array([[2.5, 0.0], [0.0, -2.5]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    assert d.suggestions
    d.accept()
    d.texture(kind="bump", height=0.6)
    return d


@contextlib.contextmanager
def stubbed() -> Iterator[None]:
    """No reporting at all: ``step`` and ``task`` replaced by no-ops in build and export."""
    saved = progress.step, progress.task
    progress.step = lambda stage, done, total: None
    progress.task = lambda name: contextlib.nullcontext()  # type: ignore[assignment,return-value]
    try:
        yield
    finally:
        progress.step, progress.task = saved


@contextlib.contextmanager
def headless() -> Iterator[None]:
    """The default: the bar appears after a second, here drawn to /dev/null."""
    with open(os.devnull, "w") as null, contextlib.redirect_stderr(null):
        yield


@contextlib.contextmanager
def recorded(calls: list[int]) -> Iterator[None]:
    seen: list[tuple[str, int, int]] = []
    with progress.report(lambda *r: seen.append(r)):
        yield
    calls.append(len(seen))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5, help="builds per variant (interleaved)")
    args = ap.parse_args()
    assert build_module.progress is progress and export_module.progress is progress
    d = grip_design()
    d.build()  # warm the caches every variant shares (patches, the body's manifold)
    calls: list[int] = []
    variants: dict[str, Callable[[], contextlib.AbstractContextManager[None]]] = {
        "no reporting": stubbed,
        "headless bar": headless,
        "callback": lambda: recorded(calls),
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    order = list(variants)
    for r in range(args.rounds):
        for name in order[r % 3 :] + order[: r % 3]:  # rotated: no variant always first
            ctx = variants[name]
            d._built = None
            with ctx():
                t = time.perf_counter()
                d.build()
                times[name].append(time.perf_counter() - t)
    base = min(times["no reporting"])
    print(f"{len(d.placements)} bumps on {len(d.surface.faces):,} faces, {args.rounds} rounds")
    print(f"{'variant':<14} {'best s':>8} {'median s':>9} {'best vs none':>13}")
    for name, ts in times.items():
        print(
            f"{name:<14} {min(ts):>8.3f} {statistics.median(ts):>9.3f} "
            f"{100 * (min(ts) / base - 1):>+12.2f}%"
        )
    n = 100_000
    per: dict[str, float] = {}
    with progress.report(lambda *r: None):
        t = time.perf_counter()
        for i in range(n):
            progress.step("prisms", i, n)
        per["callback"] = (time.perf_counter() - t) / n
    with headless(), progress.task("bench"):  # within the bar's delay: a clock read
        t = time.perf_counter()
        for i in range(n):
            progress.step("prisms", i, n)
        per["headless"] = (time.perf_counter() - t) / n
    reports = calls[0]
    print(f"reports per build: {reports}")
    for name, cost in per.items():
        print(
            f"one report ({name}): {cost * 1e6:.2f} us; x{reports} per build = "
            f"{100 * reports * cost / base:.4f}% of the best build"
        )


if __name__ == "__main__":
    main()
