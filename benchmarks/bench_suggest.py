"""Benchmark: inference after each demonstration, and filling ~1,000 elements.

On a ~100k-face ``cylinder_grip`` (side faces as the region). Times are the median of
repeats, warm (the tracer, the region's boundary and axis fit are built once first; the
cold cost of the first inference on a (surface, mask) is printed too), with ratios
against a baseline measured in the same run: one 3 mm geodesic trace (potpourri3d) from
the anchor.

Run::

    PYTHONPATH=. python benchmarks/bench_suggest.py [--smoke]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import tabby_widget as tw
from tabby_widget.patterns import Pattern
from tabby_widget.suggest import infer


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def placement(surface: tw.Surface, pid: int, at, element: tw.Element) -> tw.Placement:
    sp = surface.snap(at)
    n = surface.normal(sp)
    return tw.Placement(pid, element, sp, 0.0, 1.0, tuple(surface.point(sp)), tuple(n))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="small mesh, few repeats (CI)")
    args = ap.parse_args()
    res, repeat = (1.0, 3) if args.smoke else (0.5, 15)
    t = time.perf_counter()
    s = tw.Surface(tw.samples.cylinder_grip(resolution=res))
    load = time.perf_counter() - t
    mask = np.abs(s.face_normals[:, 2]) < 0.01
    el = tw.Element.circle(radius=1.0)
    p0 = placement(s, 1, (15.0, 0.0, 0.0), el)
    x, y, _ = s.tangent_frame(p0.at)
    right, below = s.exp_map(p0.at, x, y, np.array([[3.0, 0.0], [0.0, -3.0]]))[0]
    demos = [p0, placement(s, 2, right, el), placement(s, 3, below, el)]
    # three along a gently bending line (15 degrees per step) in the anchor's chart
    turn = np.radians([0.0, 15.0, 30.0])
    uv = np.cumsum(np.c_[3.0 * np.cos(turn), 3.0 * np.sin(turn)], axis=0) - [3.0, 0.0]
    bent = [placement(s, k + 1, q, el) for k, q in enumerate(s.exp_map(p0.at, x, y, uv)[0])]

    t = time.perf_counter()
    cold = infer(s, demos, mask)
    cold_ms = 1e3 * (time.perf_counter() - t)
    upper = mask & (s.vertices[s.faces[:, 0], 2] > -20.0)  # another region, same surface
    t = time.perf_counter()
    infer(s, demos, upper)
    cold2_ms = 1e3 * (time.perf_counter() - t)
    bary = np.asarray(p0.at.bary)
    trace = s.tracer.trace_geodesic_from_face
    base = median_ms(lambda: trace(p0.at.face, bary, 3.0 * x), max(repeat, 50))

    rows: list[tuple[str, float]] = []
    for k in (1, 2, 3):
        rows.append(
            (
                f"infer, {k} placement(s), no fill",
                median_ms(lambda k=k: infer(s, demos[:k], mask, fill=False), repeat),
            )
        )
    for k in (2, 3):
        rows.append(
            (
                f"infer, {k} placements, with fill",
                median_ms(lambda k=k: infer(s, demos[:k], mask), repeat),
            )
        )
    curve = infer(s, bent, mask)
    rows.append(
        (
            f"infer, 3 bent placements ({curve[0].label if curve else 'nothing'})",
            median_ms(lambda: infer(s, bent, mask), repeat),
        )
    )
    walk = Pattern("grid", el, p0.at, step_u=(3.0, 0.0), step_v=(0.0, -3.0))
    loop = walk.update(loop=True)
    n_walk, n_loop = len(walk.generate(s, mask)), len(loop.generate(s, mask))
    rows.append(
        (
            f"fill grid, geodesic walk ({n_walk} elements)",
            median_ms(lambda: walk.generate(s, mask), repeat),
        )
    )
    rows.append(
        (f"fill grid, loop ({n_loop} elements)", median_ms(lambda: loop.generate(s, mask), repeat))
    )

    print(f"mesh: cylinder_grip(resolution={res}), {len(s.faces)} faces (load {load:.1f} s)")
    print(f"cold first inference (boundary, axis fit): {cold_ms:.0f} ms ({cold[0].label})")
    print(f"first inference on another region of the same surface: {cold2_ms:.0f} ms")
    print(f"baseline: one 3 mm geodesic trace = {base * 1e3:.1f} us\n")
    print(f"{'case':52s} {'ms':>8s} {'x baseline':>11s}")
    for name, ms in rows:
        print(f"{name:52s} {ms:8.2f} {ms / base:11.0f}")


if __name__ == "__main__":
    main()
