"""Textures per layer: a mixed build against single-kind builds of the same elements.

Two designs, each timed in one process with warm caches (patches, the body's manifold),
best of ``--repeat`` builds:

- the plate: 9 bumps and 3 debossed dots (volume against plate + 9 A h - 3 A d);
- the lampshade: a row of circles and a row of hexagons (accepted patterns), built all
  bump, all hole, and mixed (holes on the first pattern, bumps on the second), with the
  Euler numbers (each hole takes 2 off).

    python benchmarks/bench_layers.py [--repeat N | --smoke]
"""

from __future__ import annotations

import argparse
import math
import time

import trimesh

import tabby_widget as tw


def timed(design: tw.Design, repeat: int) -> tuple[float, trimesh.Trimesh]:
    """Best build time (s) of ``repeat`` builds with the solid's cache cleared, and the solid."""
    best, solid = math.inf, None
    for _ in range(repeat):
        design._built = None  # the solid is cached: time the build, not the cache
        t = time.perf_counter()
        solid = design.build()
        best = min(best, time.perf_counter() - t)
    assert solid is not None
    return best, solid


def plate(repeat: int) -> None:
    d = tw.Design(tw.samples.plate())
    dot = tw.Element.circle(radius=1.5)
    pts = [(x, y, 1.5) for x in (-15.0, -5.0, 5.0) for y in (-10.0, 0.0, 10.0)]
    d.place(dot, at=pts[0])
    for p in pts[1:]:
        d.paste(at=p)
    cut = [d.paste(at=(18.0, y, 1.5)).id for y in (-10.0, 0.0, 10.0)]
    d.texture("bump", height=0.6)
    d.build()
    single, _ = timed(d, repeat)
    d.texture("deboss", depth=0.5, target=cut)
    mixed, solid = timed(d, repeat)
    expected = d.surface.mesh.volume + (9 * 0.6 - 3 * 0.5) * dot.geometry.area
    print(f"plate, {len(d.surface.faces):,} faces, 9 bumps + 3 deboss")
    print(f"  all bump {single * 1e3:8.1f} ms")
    print(
        f"  mixed    {mixed * 1e3:8.1f} ms  volume {solid.volume:.2f} (expected {expected:.2f})"
        f"  euler {solid.euler_number}  watertight {solid.is_watertight}"
    )


def _on_shade(z: float, a: float) -> tuple[float, float, float]:
    r = 40.0 - 15.0 * (z + 25.0) / 50.0  # the default shade's outer radius at height z
    return (r * math.cos(a), r * math.sin(a), z)


def lampshade(repeat: int) -> None:
    d = tw.Design(tw.samples.lampshade())
    for z, el in (
        (-10.0, tw.Element.circle(radius=1.5)),
        (10.0, tw.Element.polygon(n=6, radius=1.5)),
    ):
        d.place(el, at=_on_shade(z, 0.0))
        d.paste(at=_on_shade(z, 0.25))
        d.paste(at=_on_shade(z, 0.5))
        d.accept(0)
    holes, bumps = d.patterns
    d.texture("bump", height=0.6)
    d.build()
    rows = [("all bump", *timed(d, repeat))]
    d.texture("hole", depth=3.0)
    rows.append(("all hole", *timed(d, repeat)))
    d.texture("bump", height=0.6)
    d.texture("hole", depth=3.0, target=holes)
    rows.append(("mixed", *timed(d, repeat)))
    n, m = len(holes.placements), len(bumps.placements)
    print(f"lampshade, {len(d.surface.faces):,} faces, {n} holes + {m} bumps")
    for name, seconds, solid in rows:
        print(
            f"  {name:8s} {seconds * 1e3:8.1f} ms  euler {solid.euler_number}"
            f"  watertight {solid.is_watertight}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--smoke", action="store_true", help="one build each")
    args = ap.parse_args()
    repeat = 1 if args.smoke else args.repeat
    plate(repeat)
    lampshade(repeat)


if __name__ == "__main__":
    main()
