"""Grids on free-form closed bodies stay grids (issue 8, part 4).

The paper's four-call task (place, paste one spacing right, paste one spacing below,
accept) on bodies with no symmetry axis. Spacings are centre to nearest other centre in
3D (chords; a 5 mm chord across the torus knot's 4 mm tube is 6.4% shorter than the
geodesic step, elsewhere they differ by under 1%). Coverage is in lattice cells: elements x the demonstrated cell
(5 x 5 mm) over the area of the region the first placement inferred.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.spatial import cKDTree

import tabby_widget as tw
from tabby_widget.geodesic import log_coords
from tabby_widget.patterns import SEAM

S, R = 5.0, 1.2


def haunch(v: np.ndarray) -> np.ndarray:
    """The animal's +y haunch: the outermost vertex in +y over the hind leg."""
    sel = (v[:, 0] < -6) & (v[:, 0] > -16) & (v[:, 2] > -8) & (v[:, 2] < 2)
    return v[np.flatnonzero(sel)[np.argmax(v[sel, 1])]]


SEEDS = {
    "blob": lambda v: v[np.argmax(v[:, 0])],
    "animal": haunch,
    "torus_knot": lambda v: v[np.argmax(v[:, 0])],
    "chess_head": lambda v: v[np.argmax(v[:, 0] - 100.0 * (v[:, 2] < 10))],  # the ball
}


@cache
def task(name: str) -> tuple[tw.Design, tw.Placement]:
    """The four calls on sample ``name``; the design after accept and the first placement."""
    surface = tw.Surface(tw.samples.get(name))
    design = tw.Design(surface)
    first = design.place(tw.Element.circle(radius=R), at=SEEDS[name](surface.vertices))
    x, y, _ = surface.tangent_frame(first.at, first.rotation)
    right, below = surface.exp_map(first.at, x, y, np.array([[S, 0.0], [0.0, -S]]))[0]
    design.paste(at=right)
    design.paste(at=below)
    assert design.suggestion is not None and design.suggestion.kind == "grid"
    design.accept()
    return design, first


@pytest.mark.parametrize("name", ["blob", "animal", "torus_knot", "chess_head"])
def test_the_papers_task_gives_a_grid_with_the_demonstrated_spacing(name: str) -> None:
    design, first = task(name)
    centres = np.array([p.point for p in design.placements])
    tree = cKDTree(centres)
    nearest = tree.query(centres, k=2)[0][:, 1]
    error = np.abs(nearest / S - 1)
    assert np.mean(error <= 0.10) >= 0.90
    assert np.median(error) <= 0.05
    # no two footprints overlap (nor come within the pattern's min_gap)
    assert nearest.min() >= 2 * R + design.pattern.pattern.min_gap
    # coverage in lattice cells of the region the first placement inferred
    region = design.region
    area = float(design.surface.face_areas[region.mask].sum())
    assert len(centres) * S * S / area >= 0.60
    assert all(region.mask[p.at.face] for p in design.placements)
    # around the demonstration (its 5 x 5 neighbourhood) no exception at all: every
    # nearest neighbour within 10% (chords across the torus knot's tube are 6% short of
    # the steps along it)
    near = np.linalg.norm(centres - first.point, axis=1) < 2.9 * S
    assert near.sum() >= 9
    assert error[near].max() < 0.10


@pytest.mark.parametrize("name", ["blob", "animal", "torus_knot"])
def test_the_grid_ends_in_a_seam_instead_of_wrapping(name: str) -> None:
    """Where the lattice meets itself it stops: nothing lands between laid elements."""
    design, _ = task(name)
    centres = np.array([p.point for p in design.placements])
    nearest = cKDTree(centres).query(centres, k=2)[0][:, 1]
    assert nearest.min() >= SEAM * S - 1e-6
    # each element was laid one step from another: nobody is left alone
    assert nearest.max() <= S * (1 + 1e-6)


@pytest.mark.parametrize("name", ["blob", "animal"])
def test_around_the_demonstration_the_spacing_is_exact_along_the_surface(name: str) -> None:
    """Every two elements near the demonstration closer than 1.1 spacings (its lattice
    neighbours) are one spacing apart along the surface, to 0.5%. Plain geodesic
    columns converged (by cos(d / r) on a body curved at radius r): 3.6% short on the
    blob, 6.9% on the animal's haunch."""
    design, first = task(name)
    ps = design.placements
    c = np.array([p.point for p in ps])
    near = np.flatnonzero(np.linalg.norm(c - first.point, axis=1) < 2.9 * S)
    pairs = cKDTree(c[near]).query_pairs(1.1 * S, output_type="ndarray")
    assert len(pairs) >= 20
    for i, j in near[pairs]:
        x, y, _ = design.surface.tangent_frame(ps[i].at)
        uv, _ = log_coords(design.surface, ps[i].at, x, y, c[j])
        assert np.linalg.norm(design.surface.exp_map(ps[i].at, x, y, uv[None])[0][0] - c[j]) < 1e-6
        assert abs(np.hypot(*uv) / S - 1) < 0.005
