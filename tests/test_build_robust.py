"""Robustness of the build: every solid it returns is closed, every failure a BuildError.

Regression tests for footprints that broke the prisms (a floor cap that did not close
the outline), native crashes in Triangle, and degenerate designs (issue 9 items 2 and 5).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import shapely
from shapely import affinity

import tabby_widget as tw
from tabby_widget.geodesic import plane_mesh
from tabby_widget.triangulate import boundary_edges


def merged_stars(seed: int) -> shapely.Geometry:
    """A few overlapping stars united and gap-closed, as ``build.footprints`` does."""
    rng = np.random.default_rng(seed)
    star = tw.Element.star(
        points=int(rng.integers(3, 9)), outer=1.0, inner=float(rng.uniform(0.15, 0.6))
    ).geometry
    parts = [
        affinity.translate(
            affinity.rotate(star, float(rng.uniform(0, 360)), origin=(0, 0)), *rng.normal(0, 0.8, 2)
        )
        for _ in range(int(rng.integers(2, 5)))
    ]
    united = shapely.unary_union(parts).buffer(0.15, join_style="mitre")
    return shapely.make_valid(united.buffer(-0.15, join_style="mitre"))


def _edge_set(edges: np.ndarray) -> set[tuple[int, int]]:
    return {(int(a), int(b)) for a, b in edges}


def test_the_floor_cap_closes_the_same_outline_as_the_top() -> None:
    # seed 1 is a union whose boundary-only cap lost slivers (manifold3d: "Not manifold")
    for seed in range(12):
        geom = merged_stars(seed)
        if geom.geom_type not in ("Polygon", "MultiPolygon"):
            continue
        _, _, boundary, cap = plane_mesh(geom)
        assert _edge_set(boundary_edges(cap)) == _edge_set(boundary), seed
        assert len(boundary_edges(cap)) == len(boundary)


LAMPSHADE_STARS = """
import tabby_widget as tw
d = tw.Design(tw.Surface(tw.samples.get("lampshade")))
s = tw.Element.star(points=5, outer=2.0, inner=0.9)
r = tw.Element.rectangle(width=3.0, height=1.5)
d.place(s, at=(-9.31375, -27.121104, 12.728663))
d.paste(at=(-4.474826, -28.350323, 12.630561))
d.paste(at=(-9.756831, -28.484937, 7.938747))
d.accept(0)
d.place(r, at=(24.411156, 18.15243, 6.925329))
d.paste(at=(25.553115, 19.017598, 2.135079))
d.paste(at=(22.297152, 22.804049, 2.019255))
d.pattern.update(spacing_v=12.0, spacing=12.0)
try:
    m = d.build()
except tw.BuildError as exc:
    print("BuildError", exc)
else:
    print("built", m.is_watertight, m.is_winding_consistent, m.volume > 0)
"""


def test_issue_9_lampshade_design_does_not_kill_the_interpreter() -> None:
    # Triangle segfaulted on a merged footprint of this design (issue 9, item 2)
    res = subprocess.run(
        [sys.executable, "-c", LAMPSHADE_STARS],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    last = res.stdout.strip().splitlines()[-1]
    assert last == "built True True True" or last.startswith("BuildError")
