"""Export-time benchmark: writing STL / 3MF / OBJ against building the same design.

The design is the quickstart's grip with a fine grid (issue 10): circles of radius 0.4 at
2.5 mm spacing, demonstrated with place / paste / paste and accepted (874 bumps, a solid of
~356k faces). In one process it times ``Design.build`` (fresh, caches cleared) and then
``Design.export`` to each format (encode + check + atomic write), and prints each export
as a ratio of the build time (the target of issue 10: under 0.3 for STL and 3MF).
``--smoke`` (what the test suite runs, never as a pass/fail timing) uses 5 mm spacing;
``--stages`` adds where a 3MF export's work goes, each stage run alone (CPU seconds).

    python benchmarks/bench_export.py [--smoke] [--stages]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

import tabby_widget as tw
from tabby_widget import export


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
    ap.add_argument("--stages", action="store_true", help="CPU time of each 3MF stage alone")
    args = ap.parse_args()
    tw.progress.disable()  # the table is the output; no progress bars between its rows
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
    if args.stages:
        stages(solid)


def cpu(fn: Callable[[], object], repeat: int = 3) -> float:
    """The least CPU time (all threads of the process) of ``repeat`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def stages(solid: trimesh.Trimesh) -> None:
    """CPU seconds of each stage of a checked 3MF export, one after the other."""
    v = np.asarray(solid.vertices, dtype=np.float32)
    f = np.asarray(solid.faces, dtype=np.int64)
    lay = export._LAYOUTS[".3mf"]
    pieces = list(export._text_pieces(v, f, ".3mf"))
    rows = [
        ("text (numpy, chunks)", lambda: list(export._text_pieces(v, f, ".3mf", True))),
        ("word check", lambda: export._pieces_problem(pieces, v, f, lay)),
        ("solid_problem", lambda: export.solid_problem(v, f)),
        ("deflate (zip)", lambda: export._package(t for t, _, _ in pieces)),
        ("all (text + check, solid, deflate threads)", lambda: export.checked_bytes(solid, ".3mf")),
    ]
    print(f"\n3MF stages, alone ({sum(len(t) for t, _, _ in pieces) / 1e6:.1f} MB of XML)")
    for name, fn in rows:
        print(f"{name:>42} {cpu(fn):>7.3f} s cpu")


if __name__ == "__main__":
    main()
