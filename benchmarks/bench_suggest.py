"""Benchmark: inference after each demonstration, and filling ~1,000 elements; then the
paper's task on the free-form closed bodies.

On a ~100k-face ``cylinder_grip`` (side faces as the region); then on the ``blob``,
``animal`` and ``torus_knot`` samples (the region the first placement infers), infer
with and without fill and the fill alone for three demonstrations 5 mm apart, with the
figures the issue asks of the result (count, nearest-neighbour spacing, coverage, and the
spacing along the surface of neighbours closer than 1.1 spacings). Times are the median of
repeats, warm (the tracer, the region's boundary and axis fit are built once first; the
cold cost of the first inference on a (surface, mask) is printed too), with ratios
against a baseline measured in the same run: one 3 mm geodesic trace (potpourri3d) from
the anchor.

Run::

    PYTHONPATH=. python benchmarks/bench_suggest.py [--smoke]

To time older code on the same bodies: ``--export DIR`` with this code, then run this
script with the older package first on ``PYTHONPATH`` and ``--meshes DIR``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

import tabby_widget as tw
from tabby_widget.geodesic import log_coords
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
    ap.add_argument(
        "--meshes",
        metavar="DIR",
        help="read the free-form bodies from DIR/<name>.npz (to time older code on them)",
    )
    ap.add_argument(
        "--export", metavar="DIR", help="write the free-form bodies to DIR/<name>.npz and stop"
    )
    args = ap.parse_args()
    if args.export:
        Path(args.export).mkdir(parents=True, exist_ok=True)
        for name in FREEFORM:
            mesh = tw.samples.get(name)
            np.savez(Path(args.export) / f"{name}.npz", v=mesh.vertices, f=mesh.faces)
        return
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
    print("\nfree-form bodies, the paper's task (5 mm, r = 1.2 mm):")
    notes = []
    for name, ms, figures in freeform(repeat if not args.smoke else 1, args.meshes):
        print(f"{name:52s} {ms:8.2f} {ms / base:11.0f}")
        if figures:
            notes.append(f"  {name.split(':')[0]}: {figures}")
    print("\n".join(notes))


#: Where each free-form body gets its demonstration (a point near it, snapped).
FREEFORM = {
    "blob": lambda v: v[np.argmax(v[:, 0])],
    "animal": lambda v: haunch(v),
    "torus_knot": lambda v: v[np.argmax(v[:, 0])],
}


def haunch(v: np.ndarray) -> np.ndarray:
    """The animal's +y haunch: the outermost vertex in +y over the hind leg."""
    sel = (v[:, 0] < -6) & (v[:, 0] > -16) & (v[:, 2] > -8) & (v[:, 2] < 2)
    return v[np.flatnonzero(sel)[np.argmax(v[sel, 1])]]


def along_surface(s: tw.Surface, specs: list, centres: np.ndarray, reach: float) -> np.ndarray:
    """Geodesic distances (mm) of every two elements closer than ``reach`` (3D): the
    length of the log map (:func:`tabby_widget.geodesic.log_coords`) from one centre to
    the other, where it converges (it checks its own exp map)."""
    out = []
    for i, j in cKDTree(centres).query_pairs(reach, output_type="ndarray"):
        at = specs[i].at
        x, y, _ = s.tangent_frame(at)
        uv, _ = log_coords(s, at, x, y, centres[j])
        if np.linalg.norm(s.exp_map(at, x, y, uv[None])[0][0] - centres[j]) < 1e-6:
            out.append(float(np.hypot(*uv)))
    return np.array(out)


def freeform(repeat: int, meshes: str | None = None) -> list[tuple[str, float, str]]:
    """Rows (case, ms, figures) for the paper's task on the free-form bodies."""
    return [row for name in FREEFORM for row in body_rows(name, repeat, meshes)]


def body_rows(name: str, repeat: int, meshes: str | None) -> list[tuple[str, float, str]]:
    """Infer (no fill, with fill) and fill times on one free-form body, warm; and the
    result's figures: count, nearest-neighbour spacing (3D), overlapping footprints,
    coverage in lattice cells (elements x 25 mm2 over the region's area)."""
    el = tw.Element.circle(radius=1.2)
    if meshes:
        data = np.load(Path(meshes) / f"{name}.npz")
        s = tw.Surface(trimesh.Trimesh(data["v"], data["f"], process=False))
    else:
        s = tw.Surface(tw.samples.get(name))
    design = tw.Design(s)
    first = design.place(el, at=FREEFORM[name](s.vertices))
    assert design.region is not None
    mask = design.region.mask
    x, y, _ = s.tangent_frame(first.at)
    right, below = s.exp_map(first.at, x, y, np.array([[5.0, 0.0], [0.0, -5.0]]))[0]
    demos = [
        placement(s, 1, s.point(first.at), el),
        placement(s, 2, right, el),
        placement(s, 3, below, el),
    ]
    best = infer(s, demos, mask)[0]
    pat = best.pattern
    specs = pat.generate(s, mask)
    c = s.points(np.array([q.at.face for q in specs]), np.array([q.at.bary for q in specs]))
    nn = cKDTree(c).query(c, k=2)[0][:, 1] / 5.0 - 1.0
    overlaps = len(cKDTree(c).query_pairs(2 * 1.2))
    cover = len(c) * 25.0 / float(s.face_areas[mask].sum())
    g = along_surface(s, specs, c, 1.1 * 5.0) / 5.0 - 1.0
    figures = (
        f"{best.label}: {len(c)} elements, median |nn - s| {100 * np.median(np.abs(nn)):.1f}%,"
        f" {100 * np.mean(np.abs(nn) <= 0.1):.0f}% within 10%, {overlaps} overlaps,"
        f" cells cover {100 * cover:.0f}%; along the surface, pairs < 1.1 s: {len(g)},"
        f" {100 * np.mean(np.abs(g) <= 0.01):.0f}% within 1%, shortest {100 * g.min():+.1f}%"
    )
    return [
        (
            f"{name}: infer, 3 placements, no fill",
            median_ms(lambda: infer(s, demos, mask, fill=False), repeat),
            "",
        ),
        (
            f"{name}: infer, 3 placements, with fill",
            median_ms(lambda: infer(s, demos, mask), repeat),
            figures,
        ),
        (
            f"{name}: fill the grid ({len(specs)} elements)",
            median_ms(lambda: pat.generate(s, mask), repeat),
            "",
        ),
    ]


if __name__ == "__main__":
    main()
