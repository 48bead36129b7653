"""Build-time benchmark: about 1,000 bumps on a ~100k-face sphere, end to end, against the floor.

Two tables, every number measured in this one process:

1. **End to end, the designer's path** (rows ``grid <spacing>``): ``place`` one dot,
   ``paste`` one grid step right and one below, read the suggestions, ``accept`` the grid
   (it fills the sphere's region), ``build``. Columns:

   - ``demo``: the place, the two pastes and the suggestions;
   - ``accept``: realising the pattern, which maps every footprint onto the surface;
   - ``build``: ``Design.build`` (footprints, prisms, the one boolean, the float32 snap);
   - ``e2e``: demo + accept + build, what the designer waits for;
   - ``map``: of e2e, the time spent inside the mapping (``geodesic.map_patch`` and
     ``map_patches``, as the design calls them), and ``map%`` its share;
   - ``floor``: a bare ``Manifold.batch_boolean`` of the body and the very same prisms, one
     prebuilt ``Manifold`` each (the issue's floor);
   - ``bool``: the build's own boolean alone (the same prisms packed into disjoint layers,
     as the build packs them): the stricter floor, what the build cannot go below.

   The per-mesh work a part needs once, when it is loaded and shown (geodesic tracer,
   normals, closest-point tree, the region precompute of ``regions.warm``, the body as a
   manifold), is done before the timings and printed in the header. Each row is the run
   fastest end to end of ``--repeat`` (fresh Design each), against the best of its
   floors, as this 2-core machine is shared.

2. **One element at a time** (rows starting with the count, the benchmark's old column):
   ``place``/``paste`` at Fibonacci points, each footprint mapped on its own as placing
   does; ``naive`` is what a user would write, one ``body = body + prism`` union at a time
   (run up to 100 elements: at 1,000 it takes about 90 s).

A third table splits the build of each designer row into its stages, by the wall clock
and by CPU seconds (a second build of the same design after a texture change).

    python benchmarks/bench_build.py [--quick | --smoke] [--repeat K]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import manifold3d as m3d
import numpy as np
import trimesh

import tabby_widget as tw
import tabby_widget.design as design_module
from tabby_widget.build import _layers, _pack_layer, footprints, solids, surface_manifold
from tabby_widget.regions import warm

RADIUS = 50.0  # sphere radius (mm)
DOT = 1.5  # dot radius of the designer's grid (mm)


def fibonacci_points(n: int, radius: float) -> np.ndarray:
    """(n, 3) evenly spread points on a sphere."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    return radius * np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]


def sphere_surface(target_faces: int = 100_000, radius: float = RADIUS) -> tw.Surface:
    segments = round(np.sqrt(2 * target_faces))  # manifold: ~segments^2 / 2 triangles
    mesh = m3d.Manifold.sphere(radius, segments).to_mesh()
    return tw.Surface(trimesh.Trimesh(mesh.vert_properties[:, :3], mesh.tri_verts, process=False))


# ------------------------------------------------------------------ measurements
@contextmanager
def mapping_clock() -> Iterator[list[float]]:
    """Adds up the seconds spent inside the design's footprint mapping (yields a 1-list)."""
    spent = [0.0]
    originals = {n: getattr(design_module, n) for n in ("map_patch", "map_patches")}

    def timed(fn: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[0] += time.perf_counter() - t

        return run

    for name, fn in originals.items():
        setattr(design_module, name, timed(fn))
    try:
        yield spent
    finally:
        for name, fn in originals.items():
            setattr(design_module, name, fn)


def prebuilt_prisms(design: tw.Design) -> list[tuple[np.ndarray, np.ndarray]]:
    """The prisms ``design.build`` makes (its footprints, merged as it merges them)."""
    patches = [design.patch(p) for p in design.placements]
    prints = footprints(design.surface, design.placements, patches, design.texture_settings.min_gap)
    return solids(design.surface, design.texture_settings, prints)


def floors(surface: tw.Surface, prisms: list[tuple[np.ndarray, np.ndarray]]) -> tuple[float, float]:
    """Seconds of the two floors: the bare batch boolean of one Manifold per prism, and the
    build's own boolean of the same prisms packed into disjoint layers (both prebuilt)."""
    body = surface_manifold(surface)
    parts = [
        m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
        for v, f in prisms
    ]
    t = time.perf_counter()
    m3d.Manifold.batch_boolean([body, *parts], m3d.OpType.Add).num_tri()
    floor = time.perf_counter() - t
    layers = [_pack_layer([prisms[i] for i in layer]) for layer in _layers(prisms)]
    t = time.perf_counter()
    m3d.Manifold.batch_boolean([body, *layers], m3d.OpType.Add).status()
    return floor, time.perf_counter() - t


STAGES = ("footprints", "prisms", "pack", "boolean", "float32 snap", "other")


def build_stages(
    design: tw.Design, clock: Callable[[], float] = time.perf_counter
) -> tuple[trimesh.Trimesh, dict[str, float]]:
    """``design.build()`` and its seconds per stage (by ``clock``), from its progress reports.

    ``pack`` is the time between the prisms and the boolean (the layers made into
    manifold3d solids); ``other`` the rest of ``Design.build`` (its caches, the copy).
    """
    seen: list[tuple[float, str]] = []
    with tw.progress.report(lambda s, d, n: seen.append((clock(), s))):
        t0 = clock()
        solid = design.build()
        total = clock() - t0
    start: dict[str, float] = {}
    end: dict[str, float] = {}
    for t, stage in seen:
        start.setdefault(stage, t)
        end[stage] = t
    out = {s: end[s] - start[s] for s in start if s in STAGES}
    if "prisms" in end and "boolean" in start:
        out["pack"] = start["boolean"] - end["prisms"]
    out["other"] = total - sum(out.values())
    out["total"] = total
    return solid, out


# ------------------------------------------------------------------ the two paths
def designer_run(surface: tw.Surface, spacing: float) -> dict[str, Any]:
    """One run of the designer's path with a grid of ``spacing``: seconds per step."""
    design = tw.Design(surface)
    dot = tw.Element.circle(radius=DOT)
    with mapping_clock() as mapped:
        t0 = time.perf_counter()
        first = design.place(dot, at=(RADIUS, 0.0, 0.0))
        x, y, _ = surface.tangent_frame(first.at)
        steps = np.array([[spacing, 0.0], [0.0, -spacing]])
        right, below = surface.exp_map(first.at, x, y, steps)[0]
        design.paste(at=right)
        design.paste(at=below)
        found = design.suggestions
        t1 = time.perf_counter()
        assert found and found[0].kind == "grid", f"no grid suggested at {spacing} mm"
        design.accept()
        t2 = time.perf_counter()
        design.texture(kind="bump", height=0.6)
        solid, stages = build_stages(design)
    assert solid.is_watertight and solid.is_volume
    # the same build again (a texture change defeats the cache) by CPU seconds, which a
    # busy machine inflates less than the wall clock (manifold3d's threads add theirs)
    design.texture(kind="bump", height=0.6000001)
    _, cpu = build_stages(design, time.process_time)
    floor, boolean = floors(surface, prebuilt_prisms(design))
    return {
        "n": len(design.placements),
        "demo": t1 - t0,
        "accept": t2 - t1,
        "build": stages["total"],
        "map": mapped[0],
        "floor": floor,
        "bool": boolean,
        "stages": stages,
        "cpu": cpu,
    }


def one_at_a_time_run(surface: tw.Surface, n: int, naive_limit: int) -> dict[str, float]:
    """``n`` elements placed and pasted one by one at Fibonacci points, then built."""
    radius = float(np.linalg.norm(surface.vertices, axis=1).max())
    element = tw.Element.circle(radius=min(1.5, 1.2 * radius * np.sqrt(4 / n) / 2))
    design = tw.Design(surface)
    t0 = time.perf_counter()
    for k, p in enumerate(fibonacci_points(n, radius)):
        if k == 0:
            design.place(element, at=p)
        else:
            design.paste(at=p)
    t_map = time.perf_counter() - t0
    design.texture(kind="bump", height=0.6)
    t0 = time.perf_counter()
    solid = design.build()
    t_build = time.perf_counter() - t0
    assert solid.is_watertight
    prisms = prebuilt_prisms(design)
    floor, _ = floors(surface, prisms)
    t_naive = float("nan")
    if n <= naive_limit:
        body = surface_manifold(surface)
        parts = [
            m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
            for v, f in prisms
        ]
        t0 = time.perf_counter()
        acc = body
        for part in parts:
            acc = acc + part
            acc.num_tri()
        t_naive = time.perf_counter() - t0
    return {"n": n, "map": t_map, "build": t_build, "floor": floor, "naive": t_naive}


# ------------------------------------------------------------------ tables
def designer_table(surface: tw.Surface, spacings: list[float], repeat: int) -> None:
    print(
        "\nend to end, the designer's path: place, paste, paste, accept the grid that fills "
        f"the sphere, build (best of {repeat})"
    )
    header = (
        f"{'case':<10} {'elems':>6} {'demo s':>7} {'accept s':>8} {'build s':>8} {'e2e s':>7} "
        f"{'map s':>6} {'map%':>5} {'floor s':>8} {'bool s':>7} {'build/fl':>8} "
        f"{'e2e/fl':>7} {'e2e/bool':>8}"
    )
    print(header)
    print("-" * len(header))
    stage_rows = []
    for spacing in spacings:
        runs = [designer_run(surface, spacing) for _ in range(repeat)]
        # the steps of the fastest run end to end; the floors are their own best
        r = min(runs, key=lambda run: run["demo"] + run["accept"] + run["build"])
        e2e = r["demo"] + r["accept"] + r["build"]
        floor = min(run["floor"] for run in runs)
        boolean = min(run["bool"] for run in runs)
        name = f"grid {spacing:g}"
        print(
            f"{name:<10} {r['n']:>6} {r['demo']:>7.3f} {r['accept']:>8.3f} "
            f"{r['build']:>8.3f} {e2e:>7.3f} {r['map']:>6.3f} "
            f"{100 * r['map'] / e2e:>4.0f}% {floor:>8.3f} {boolean:>7.3f} "
            f"{r['build'] / floor:>8.2f} {e2e / floor:>7.2f} {e2e / boolean:>8.2f}"
        )
        fastest = min(runs, key=lambda run: run["build"])
        stage_rows.append((name, "wall", fastest["stages"]))
        least = min(runs, key=lambda run: run["cpu"]["total"])
        stage_rows.append((name, "cpu", least["cpu"]))
    print("\nthe build's stages (s): wall clock in its fastest run, CPU in its least")
    header = f"{'case':<10} {'clock':<5} " + " ".join(f"{s:>12}" for s in (*STAGES, "total"))
    print(header)
    print("-" * len(header))
    for name, clock, stages in stage_rows:
        cells = " ".join(f"{stages.get(s, 0.0):>12.3f}" for s in (*STAGES, "total"))
        print(f"{name:<10} {clock:<5} {cells}")


def one_at_a_time_table(surface: tw.Surface, counts: list[int]) -> None:
    print("\none element at a time: place/paste at Fibonacci points (each mapped on its own)")
    header = (
        f"{'bumps':>6} {'map s':>7} {'build s':>8} {'total s':>8} {'floor s':>8} "
        f"{'build/floor':>11} {'total/floor':>11} {'naive s':>8} {'naive/total':>11}"
    )
    print(header)
    print("-" * len(header))
    for n in counts:
        r = one_at_a_time_run(surface, n, naive_limit=100)
        total = r["map"] + r["build"]
        print(
            f"{n:>6} {r['map']:>7.3f} {r['build']:>8.3f} {total:>8.3f} {r['floor']:>8.3f} "
            f"{r['build'] / r['floor']:>11.2f} {total / r['floor']:>11.2f} {r['naive']:>8.2f} "
            f"{r['naive'] / total:>11.1f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="up to ~100 elements only")
    ap.add_argument("--smoke", action="store_true", help="seconds-long run for CI (20k faces)")
    ap.add_argument("--faces", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=None, help="runs per designer row (best)")
    args = ap.parse_args()
    if args.smoke:
        args.quick, args.faces = True, 20_000
    repeat = args.repeat or (1 if args.quick else 3)
    tw.progress.disable()  # the tables are the output; no progress bars between their rows
    t0 = time.perf_counter()
    surface = sphere_surface(args.faces)
    surface.tracer  # noqa: B018
    warm(surface).join()  # region precompute, normals, closest-point tree, geodesic walk
    surface_manifold(surface)
    t_setup = time.perf_counter() - t0
    print(
        f"sphere r={RADIUS:g}, {len(surface.faces)} faces (load-time setup {t_setup:.2f} s: "
        "tracer, regions.warm, the body as a manifold); load average "
        + " ".join(f"{x:.1f}" for x in os.getloadavg())
        + f" on {os.cpu_count()} cores"
    )
    # grid spacings (mm) of ~80 and ~1,000 dots of radius 1.5 mm on the r=50 sphere
    spacings = [17.7] if args.quick else [17.7, 5.5]
    designer_table(surface, spacings, repeat)
    counts = [9, 30] if args.smoke else [9, 100] if args.quick else [9, 100, 1000]
    one_at_a_time_table(surface, counts)


if __name__ == "__main__":
    main()
