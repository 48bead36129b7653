"""The build's batched steps give exactly what one call per footprint gave.

The build measures the walls under all footprints in one batch of rays, tests the
float32 snap for coincident vertices by hashing, and finds a clip region's edges near a
footprint in an index made once per region: each must answer exactly as the plain way
does.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.build import (
    HIDDEN_SIDE,
    Footprint,
    _has_duplicate_rows,
    _segment_distance,
    _signed_boundary_distance,
    footprints,
    hole_axis,
    offsets,
    prism,
    region_boundary,
    solids,
    wall_rays,
)
from tests.conftest import place_grid


def one_call_each(surface: tw.Surface, texture: tw.build.Texture, prints: list[Footprint]):
    """The prisms with the walls measured footprint by footprint (the build before batching)."""
    out = []
    for fp in prints:
        axis = None
        if texture.kind == "hole":
            axis = hole_axis(fp.patch)
            if not np.isfinite(surface.thickness(*wall_rays("hole", fp.patch, axis))).all():
                axis = None
        low, high = offsets(surface, texture, fp.patch, "element", axis)
        out.append(prism(fp.patch, low, high, HIDDEN_SIDE.get(texture.kind), axis))
    return out


def _prints(design: tw.Design) -> list[Footprint]:
    patches = [design.patch(p) for p in design.placements]
    return footprints(design.surface, design.placements, patches, 0.3)


@pytest.mark.parametrize(
    ("kind", "params"),
    [("bump", {"height": 0.6}), ("deboss", {"depth": 0.8}), ("hollow", {"thickness": 0.6})],
)
def test_walls_in_one_batch_give_the_same_prisms(
    grip: tw.Surface, kind: str, params: dict[str, float]
) -> None:
    design = tw.Design(grip)
    place_grid(design, tw.Element.star(), "side", 4.0)
    texture = tw.build.Texture.make(kind, **params)
    prints = _prints(design)
    batched, plain = solids(grip, texture, prints), one_call_each(grip, texture, prints)
    assert len(batched) == len(plain) == 9
    for (v, f), (v0, f0) in zip(batched, plain, strict=True):
        assert np.array_equal(v, v0) and np.array_equal(f, f0)


@pytest.fixture(scope="module")
def rod() -> tw.Surface:
    """A rod of radius 2: a footprint 10 mm across wraps more than half around it."""
    return tw.Surface(trimesh.creation.cylinder(radius=2.0, height=30.0, sections=96))


def test_hole_walls_in_one_batch_keep_the_straight_and_the_bent_cuts(rod: tw.Surface) -> None:
    design = tw.Design(rod)
    design.place(tw.Element.circle(radius=0.8), at=(2.0, 0.0, -8.0))  # straight through
    design.paste(at=(2.0, 0.0, 6.0))
    design.place(tw.Element.circle(radius=5.0), at=(-2.0, 0.0, 0.0))  # wraps round the rod
    texture = tw.build.Texture.make("hole", depth=5.0)
    prints = _prints(design)
    axes = [hole_axis(fp.patch) for fp in prints]
    straight = [
        bool(np.isfinite(rod.thickness(*wall_rays("hole", fp.patch, a))).all())
        for fp, a in zip(prints, axes, strict=True)
    ]
    assert straight.count(False) == 1 and straight.count(True) == 2  # both cases are met
    batched, plain = solids(rod, texture, prints), one_call_each(rod, texture, prints)
    for (v, f), (v0, f0) in zip(batched, plain, strict=True):
        assert np.array_equal(v, v0) and np.array_equal(f, f0)


def _collision() -> np.ndarray:
    """Two different float32 rows whose 64-bit hashes in ``_has_duplicate_rows`` are equal."""
    x, y = np.uint64(np.float32(1.5).view(np.uint32)), np.uint64(np.float32(-2.25).view(np.uint32))
    key = (x << np.uint64(32)) | y
    other = key ^ np.uint64(0x9E3779B97F4A7C15)  # a row with z bits 1 hashes to `key`
    bits = np.array(
        [[x, y, 0], [other >> np.uint64(32), other & np.uint64(0xFFFFFFFF), 1]], dtype=np.uint64
    ).astype(np.uint32)
    rows = bits.view(np.float32)
    assert np.isfinite(rows).all() and not np.array_equal(rows[0], rows[1])
    return rows


def test_duplicate_rows_are_told_exactly_even_when_hashes_collide() -> None:
    rows = _collision()
    assert not _has_duplicate_rows(rows)
    assert _has_duplicate_rows(np.vstack([rows, rows[1:]]))
    rng = np.random.default_rng(7)
    for k in range(200):
        v = rng.integers(-2, 3, size=(int(rng.integers(2, 60)), 3)).astype(np.float32)
        if k % 2:
            v = np.unique(v, axis=0)
        plain = len(np.unique(v.view(np.dtype((np.void, 12))).ravel())) < len(v)
        assert _has_duplicate_rows(v) == plain


def test_the_indexed_region_boundary_gives_the_distances_of_every_edge(grip: tw.Surface) -> None:
    design = tw.Design(grip)
    place_grid(design, tw.Element.circle(radius=1.0), "side", 4.0)
    assert design.region is not None
    mask = design.region.mask
    boundary = region_boundary(grip, mask)
    assert boundary.tree is not None and len(boundary.a) > 100
    near_edge = 0
    for z in (-29.5, -20.0, 0.0, 29.2):  # by the rims and in the middle of the side
        p = design.paste(at=(15.0, 0.0, z))
        patch = design.patch(p)
        indexed = _signed_boundary_distance(grip, mask, patch, boundary)
        # every boundary edge, measured plainly
        every = _segment_distance(patch.points, boundary.a, boundary.b).min(axis=1)
        plain = np.where(mask[patch.faces], 1.0, -1.0) * every
        finite = np.isfinite(indexed)
        # edges beyond twice the patch's reach are left out: there the answer is inf
        assert np.array_equal(indexed[finite], plain[finite])
        if finite.any():
            near_edge += 1
            assert finite.all()
        else:
            reach = np.linalg.norm(patch.points - patch.points.mean(axis=0), axis=1).max()
            assert every.min() > reach
    assert near_edge == 2  # the two by the rims meet the boundary, the others do not
