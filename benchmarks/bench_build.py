"""Build-time benchmark: N bumps on a ~100k-face sphere.

For each N it times, in the same process:

- ``map``: bending every element onto the surface (exp-map patches, fresh caches) as
  ``place``/``paste`` do (in the view this happens while placing, for the shadows);
- ``build``: footprints + prisms + the one batch boolean (``Design.build``);
- ``floor``: a bare ``Manifold.batch_boolean`` of the very same prebuilt prisms;
- ``naive``: what a user would write, one ``body = body + prism`` union at a time.

and prints the table with ratios. ``--quick`` stops at 100 elements;
``--smoke`` (what the test suite runs, never as a pass/fail timing) takes seconds.

    python benchmarks/bench_build.py [--quick | --smoke]
"""

from __future__ import annotations

import argparse
import time

import manifold3d as m3d
import numpy as np
import trimesh

import tabby_widget as tw
from tabby_widget.build import footprints, solids, surface_manifold


def fibonacci_points(n: int, radius: float) -> np.ndarray:
    """(n, 3) evenly spread points on a sphere."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    return radius * np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]


def sphere_surface(target_faces: int = 100_000, radius: float = 50.0) -> tw.Surface:
    segments = round(np.sqrt(2 * target_faces))  # manifold: ~segments^2 / 2 triangles
    mesh = m3d.Manifold.sphere(radius, segments).to_mesh()
    return tw.Surface(trimesh.Trimesh(mesh.vert_properties[:, :3], mesh.tri_verts, process=False))


def run(surface: tw.Surface, n: int, naive_limit: int) -> dict[str, float]:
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

    # the same prisms, prebuilt, for the floor and the naive loop
    patches = [design.patch(p) for p in design.placements]
    prints = footprints(surface, design.placements, patches, design.texture_settings.min_gap)
    parts = [
        m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
        for v, f in solids(surface, design.texture_settings, prints)
    ]
    body = surface_manifold(surface)
    t0 = time.perf_counter()
    floor = m3d.Manifold.batch_boolean([body, *parts], m3d.OpType.Add)
    floor.num_tri()  # force evaluation
    t_floor = time.perf_counter() - t0
    t_naive = float("nan")
    if n <= naive_limit:
        t0 = time.perf_counter()
        acc = body
        for part in parts:
            acc = acc + part
            acc.num_tri()
        t_naive = time.perf_counter() - t0
    return {"n": n, "map": t_map, "build": t_build, "floor": t_floor, "naive": t_naive}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="9 and 100 elements only")
    ap.add_argument("--smoke", action="store_true", help="seconds-long run for CI (20k faces)")
    ap.add_argument("--faces", type=int, default=100_000)
    args = ap.parse_args()
    if args.smoke:
        args.quick, args.faces = True, 20_000
    t0 = time.perf_counter()
    surface = sphere_surface(args.faces)
    # per-mesh operators are built once when a part is loaded, outside the timings
    surface.tracer  # noqa: B018
    surface.corner_normals  # noqa: B018
    surface.closest(surface.vertices[:1])
    surface_manifold(surface)
    t_setup = time.perf_counter() - t0
    counts = [9, 30] if args.smoke else [9, 100] if args.quick else [9, 100, 1000]
    print(f"sphere r=50, {len(surface.faces)} faces (surface setup {t_setup:.2f} s)")
    header = f"{'bumps':>6} {'map s':>7} {'build s':>8} {'total s':>8} {'floor s':>8} {'build/floor':>11} {'total/floor':>11} {'naive s':>8} {'naive/total':>11}"
    print(header)
    print("-" * len(header))
    for n in counts:
        r = run(surface, n, naive_limit=100 if args.quick else 1000)
        total = r["map"] + r["build"]
        print(
            f"{n:>6} {r['map']:>7.3f} {r['build']:>8.3f} {total:>8.3f} {r['floor']:>8.3f} "
            f"{r['build'] / r['floor']:>11.2f} {total / r['floor']:>11.2f} {r['naive']:>8.2f} "
            f"{r['naive'] / total:>11.1f}"
        )


if __name__ == "__main__":
    main()
