"""Suggestion shadows and pattern placements are made in batches, equal to one at a time."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import tabby_widget as tw
from tabby_widget.errors import PlacementError
from tabby_widget.geodesic import map_patch


@pytest.fixture
def demo(grip: tw.Surface) -> tw.Design:
    """A 3 mm grid demonstrated on the grip: place, paste right, paste below."""
    d = tw.Design(grip)
    first = d.place(tw.Element.star(points=5, outer=1.2), at=(15.0, 0.0, 0.0))
    x, y, _ = grip.tangent_frame(first.at)
    right, below = grip.exp_map(first.at, x, y, np.array([[3.0, 0.0], [0.0, -3.0]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    assert d.suggestions
    return d


def test_suggestion_shadow_is_the_one_by_one_footprints(demo: tw.Design) -> None:
    sug = demo.suggestions[0]
    vertices, faces = demo.suggestion_shadow(0)
    surface = demo.surface
    lift = 2e-3 * surface.scale
    want_v, want_f, count = [], [], 0
    for spec in sug.specs:
        x, y, _ = surface.tangent_frame(spec.at, spec.rotation)
        geom = shapely.affinity.scale(
            sug.pattern.element.geometry, spec.scale, spec.scale, origin=(0, 0)
        )
        try:
            patch = map_patch(surface, spec.at, x, y, geom)
        except PlacementError:
            continue
        want_v.append(patch.points + lift * patch.normals)
        want_f.append(patch.triangles + count)
        count += len(patch.points)
    assert len(want_v) > 50
    assert np.array_equal(faces, np.concatenate(want_f))
    assert np.abs(vertices - np.concatenate(want_v)).max() <= 1e-6 * sug.pattern.element.size
    # and accepting it afterwards makes the very placements the shadow showed
    made = demo.accept()
    assert len(made) == len(want_v)


def test_pattern_placements_equal_single_ones(demo: tw.Design) -> None:
    sug = demo.suggestions[0]
    batch = demo._placements(7, sug.pattern.element, sug.specs)
    for i, (spec, got) in enumerate(zip(sug.specs, batch, strict=True)):
        want = demo._placements(7 + i, sug.pattern.element, [spec])[0]
        assert got.id == want.id == 7 + i
        assert got.at == spec.at and got.rotation == spec.rotation and got.scale == spec.scale
        assert np.abs(np.subtract(got.xyz, want.xyz)).max() <= 1e-12
        assert np.abs(np.subtract(got.nxyz, want.nxyz)).max() <= 1e-12
        assert np.linalg.norm(got.xyz - demo.surface.point(spec.at)) <= 1e-12
