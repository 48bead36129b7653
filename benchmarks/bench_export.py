"""Export-time benchmark: writing STL / 3MF / OBJ against building the same design.

The design is the quickstart's grip with a fine grid (issue 10): circles of radius 0.4 at
2.5 mm spacing, demonstrated with place / paste / paste and accepted (874 bumps, a solid of
~356k faces). In one process it times ``Design.build`` (fresh, caches cleared) and then
``Design.export`` to each format (encode + check + atomic write), and prints each export
as a ratio of the build time (the target of issue 10: under 0.3 for STL and 3MF).
``--smoke`` (what the test suite runs, never as a pass/fail timing) uses 5 mm spacing.

    python benchmarks/bench_export.py [--smoke]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import tabby_widget as tw


def grip_design(spacing: float, radius: float) -> tw.Design:
    """The quickstart's three demonstrations on the grip at ``spacing``, accepted."""
    surface = tw.Surface(tw.samples.cylinder_grip())
    design = tw.Design(surface)
    first = design.place(tw.Element.circle(radius=radius), at=(15.0, 0.0, 0.0))
    x, y, _ = surface.tangent_frame(first.at)
    steps = np.array([[spacing, 0.0], [0.0, -spacing]])
    right, below = surface.exp_map(first.at, x, y, steps)[0]
    design.paste(at=right)
    design.paste(at=below)
    design.accept()
    design.texture(kind="bump", height=0.6)
    return design


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="seconds-long run for CI (5 mm grid)")
    ap.add_argument("--repeat", type=int, default=3, help="exports per format (best is shown)")
    args = ap.parse_args()
    spacing = 5.0 if args.smoke else 2.5
    repeat = 1 if args.smoke else args.repeat
    design = grip_design(spacing, 0.4)
    t0 = time.perf_counter()
    solid = design.build()
    t_build = time.perf_counter() - t0
    print(
        f"grip, {len(design.placements)} bumps at {spacing:g} mm: solid of {len(solid.faces)} "
        f"faces, build {t_build:.3f} s"
    )
    header = f"{'format':>6} {'export s':>9} {'MB':>7} {'export/build':>13}"
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for suffix in (".stl", ".3mf", ".obj"):
            path = Path(tmp) / f"grip{suffix}"
            best = float("inf")
            for _ in range(repeat):
                t0 = time.perf_counter()
                design.export(path)
                best = min(best, time.perf_counter() - t0)
            size = path.stat().st_size / 1e6
            print(f"{suffix[1:]:>6} {best:>9.3f} {size:>7.2f} {best / t_build:>13.2f}")


if __name__ == "__main__":
    main()
