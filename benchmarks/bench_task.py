"""Benchmark: the paper's task end to end, step by step, as a designer runs it.

On each part: load it, ``place`` one dot, ``paste`` one spacing right and one below, read
the suggestions, ``accept`` the grid, set the texture, ``build`` and ``export`` to .stl
and .3mf. Every step is timed once, in order, in the same process (a designer feels each
one), with the totals and, as a baseline of this machine's speed measured in the same
run, a bare ``Manifold.batch_boolean`` of the very prisms the build made ("floor").

Cases: the grip at 5 mm and at 2.5 mm spacing (0.8 mm dots: ~870 elements), the sphere,
and a ~100k-face grip.

    python benchmarks/bench_task.py [--smoke]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import manifold3d as m3d
import numpy as np

import tabby_widget as tw
from tabby_widget.build import footprints, solids, surface_manifold

STEPS = ("load", "place", "paste", "paste2", "suggest", "accept", "build", "stl", "3mf")


@dataclass(frozen=True)
class Case:
    name: str
    sample: str
    params: dict[str, float]
    at: tuple[float, float, float]
    spacing: float
    radius: float


CASES = [
    Case("grip 5 mm", "cylinder_grip", {}, (15.0, 0.0, 0.0), 5.0, 1.5),
    Case("grip 2.5 mm", "cylinder_grip", {}, (15.0, 0.0, 0.0), 2.5, 0.8),
    Case("sphere 5 mm", "sphere", {}, (20.0, 0.0, 0.0), 5.0, 1.5),
    Case("grip 100k, 2.5 mm", "cylinder_grip", {"resolution": 0.5}, (15.0, 0.0, 0.0), 2.5, 0.8),
]
SMOKE = [Case("grip 5 mm", "cylinder_grip", {"resolution": 2.0}, (15.0, 0.0, 0.0), 5.0, 1.5)]


def floor_seconds(design: tw.Design) -> float:
    """A bare batch boolean of the prisms ``design`` builds (this machine's speed)."""
    surface = design.surface
    patches = [design.patch(p) for p in design.placements]
    prints = footprints(surface, design.placements, patches, design.texture_settings.min_gap)
    parts = [
        m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
        for v, f in solids(surface, design.texture_settings, prints)
    ]
    body = surface_manifold(surface)
    t = time.perf_counter()
    m3d.Manifold.batch_boolean([body, *parts], m3d.OpType.Add).num_tri()
    return time.perf_counter() - t


def run(case: Case, out: Path) -> dict[str, float]:
    """Seconds per step of ``case``, plus ``n`` (elements) and ``floor``."""
    times: dict[str, float] = {}

    def step(name: str, fn):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        value = fn()
        times[name] = time.perf_counter() - t
        return value

    surface = step("load", lambda: tw.Surface(tw.samples.get(case.sample, **case.params)))
    design = tw.Design(surface)
    dot = tw.Element.circle(radius=case.radius)
    first = step("place", lambda: design.place(dot, at=case.at))
    x, y, _ = surface.tangent_frame(first.at)
    s = case.spacing
    right, below = surface.exp_map(first.at, x, y, np.array([[s, 0.0], [0.0, -s]]))[0]
    step("paste", lambda: design.paste(at=right))
    step("paste2", lambda: design.paste(at=below))
    found = step("suggest", lambda: design.suggestions)
    assert found, f"{case.name}: no suggestion"
    step("accept", design.accept)
    design.texture(kind="bump", height=0.6)
    solid = step("build", design.build)
    assert solid.is_watertight
    step("stl", lambda: design.export(out / "task.stl"))
    step("3mf", lambda: design.export(out / "task.3mf"))
    times["n"] = len(design.placements)
    times["faces"] = len(surface.faces)
    times["floor"] = floor_seconds(design)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="one coarse case (what CI runs)")
    args = ap.parse_args()
    tw.progress.disable()  # the table is the output; no progress bars between its rows
    cases = SMOKE if args.smoke else CASES
    cols = " ".join(f"{c:>8}" for c in STEPS)
    header = f"{'case':<20} {'faces':>7} {'elems':>6} {cols} {'total':>8} {'floor':>7} {'build/fl':>8} {'tot/fl':>7}"
    print("seconds per step of the paper's task (one run each, in order)")
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            r = run(case, Path(tmp))
            total = sum(r[k] for k in STEPS)
            steps = " ".join(f"{r[k]:>8.3f}" for k in STEPS)
            print(
                f"{case.name:<20} {int(r['faces']):>7} {int(r['n']):>6} {steps} {total:>8.3f} "
                f"{r['floor']:>7.3f} {r['build'] / r['floor']:>8.2f} {total / r['floor']:>7.1f}"
            )


if __name__ == "__main__":
    main()
