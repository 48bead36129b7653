"""Regressions of pattern defects found in use (each failed before its fix).

Spacings here are measured along the surface: the length of the log map
(:func:`tabby_widget.geodesic.log_coords`) from one element's centre to its neighbour's.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.spatial import cKDTree

import tabby_widget as tw
from tabby_widget.geodesic import log_coords

DOT = tw.Element.circle(radius=1.2)


def along(surface: tw.Surface, a: tw.Placement, b: np.ndarray) -> float:
    """Geodesic distance (mm) from placement ``a`` to the surface point ``b (3,)``."""
    x, y, _ = surface.tangent_frame(a.at)
    uv, _ = log_coords(surface, a.at, x, y, b)
    back = surface.exp_map(a.at, x, y, uv[None])[0][0]
    assert np.linalg.norm(back - b) < 1e-6  # the log map converged
    return float(np.hypot(*uv))


def neighbour_spacings(design: tw.Design, spacing: float) -> np.ndarray:
    """Along-surface distances of every pair of placements closer than 1.25 spacings."""
    ps = design.placements
    c = np.array([p.point for p in ps])
    pairs = cKDTree(c).query_pairs(1.25 * spacing, output_type="ndarray")
    return np.array([along(design.surface, ps[i], c[j]) for i, j in pairs])


@cache
def haunch() -> tw.Design:
    """The animal's haunch, a 4 mm grid demonstrated by place + two pastes and accepted."""
    s = tw.Surface(tw.samples.animal())
    d = tw.Design(s)
    a = d.place(DOT, at=(-11, 30, -5))
    x, y, _ = s.tangent_frame(a.at)
    right, below = s.exp_map(a.at, x, y, np.array([[4.0, 0], [0, -4.0]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    d.accept()
    return d


def test_a_grid_on_the_haunch_keeps_its_spacing_along_the_surface() -> None:
    """Geodesic columns converge on the haunch (curved at ~15 mm): one row off the
    anchor's, row neighbours were 7.9% short of the 4 mm asked for. Every lattice
    neighbour is now within 0.5%."""
    d = haunch()
    d.pattern.update(count=3, count_v=3, fill="clip")
    assert len(d.placements) == 9
    g = neighbour_spacings(d, 4.0)
    assert len(g) == 12  # the 3 x 3 lattice's 6 row and 6 column neighbours
    assert np.abs(g / 4.0 - 1).max() < 0.005
    d.undo()
