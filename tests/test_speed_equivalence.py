"""The batched footprint mapping of patterns equals the one-element-at-a-time mapping."""

from __future__ import annotations

import numpy as np
import pytest
from shapely import affinity

import tabby_widget as tw
from tabby_widget.errors import PlacementError
from tabby_widget.geodesic import Patch, map_patch, map_patches, plane_mesh

ELEMENTS = [
    tw.Element.circle(radius=1.5),
    tw.Element.star(points=5, outer=2.0),
    tw.Element.rectangle(width=3.0, height=1.0),
]


def _jobs(surface: tw.Surface, count: int, seed: int) -> list[tuple]:
    """``count`` placements at face centroids picked by a seeded generator, mixed elements."""
    rng = np.random.default_rng(seed)
    faces = rng.choice(len(surface.faces), size=count, replace=False)
    jobs = []
    for i, f in enumerate(faces):
        at = surface.snap(surface.vertices[surface.faces[f]].mean(axis=0))
        x, y, _ = surface.tangent_frame(at, float(rng.uniform(0.0, 360.0)))
        geom = ELEMENTS[i % len(ELEMENTS)].geometry
        scale = float(rng.uniform(0.5, 1.5))
        jobs.append((at, x, y, affinity.scale(geom, scale, scale, origin=(0, 0))))
    return jobs


def _one(surface: tw.Surface, job: tuple) -> Patch | PlacementError:
    try:
        return map_patch(surface, *job)
    except PlacementError as exc:
        return exc


@pytest.mark.parametrize("name", ["plate", "grip", "cone", "sphere"])
def test_batched_patches_equal_single_ones(name: str, request: pytest.FixtureRequest) -> None:
    surface: tw.Surface = request.getfixturevalue(name)
    jobs = _jobs(surface, 24, seed=7)
    # an element larger than the part is refused in a batch exactly as alone
    big = affinity.scale(ELEMENTS[0].geometry, 200.0, 200.0, origin=(0, 0))
    jobs.append((jobs[0][0], jobs[0][1], jobs[0][2], big))
    batched = map_patches(surface, jobs)
    assert len(batched) == len(jobs)
    refused = 0
    for job, got in zip(jobs, batched, strict=True):
        want = _one(surface, job)
        if isinstance(want, PlacementError):
            assert isinstance(got, PlacementError)
            assert str(got) == str(want)
            refused += 1
            continue
        assert isinstance(got, Patch)
        size = max(np.ptp(want.uv, axis=0))
        assert np.array_equal(got.uv, want.uv)
        assert np.array_equal(got.triangles, want.triangles)
        assert np.array_equal(got.boundary, want.boundary)
        assert np.abs(got.points - want.points).max() <= 1e-6 * size
        assert np.abs(got.normals - want.normals).max() <= 1e-6
    assert refused >= 1  # the oversized one at least


def test_accepted_pattern_equals_one_by_one_mapping(grip: tw.Surface) -> None:
    """``accept`` maps a pattern in one batch; each patch is the one ``patch`` would map."""
    d = tw.Design(grip)
    first = d.place(tw.Element.circle(radius=0.8), at=(15.0, 0.0, 0.0))
    x, y, _ = grip.tangent_frame(first.at)
    right, below = grip.exp_map(first.at, x, y, np.array([[2.5, 0.0], [0.0, -2.5]]))[0]
    d.paste(at=right)
    d.paste(at=below)
    made = d.accept()
    assert len(made) > 100
    assert [p.id for p in made] == list(range(made[0].id, made[0].id + len(made)))
    fresh = tw.Design(grip)
    for p in made[:: max(1, len(made) // 40)]:
        fresh._patches.clear()
        want = fresh.patch(p)
        got = d.patch(p)
        assert np.abs(got.points - want.points).max() <= 1e-6 * p.element.size * p.scale


@pytest.mark.parametrize("name", ["grip", "cone", "sphere"])
def test_walked_geodesics_equal_potpourri3d_traces(
    name: str, request: pytest.FixtureRequest
) -> None:
    """The batched face walk ends where potpourri3d's tracer ends, vertex by vertex."""
    surface: tw.Surface = request.getfixturevalue(name)
    for at, x, y, geom in _jobs(surface, 12, seed=3):
        uv, *_ = plane_mesh(geom)
        got, faces, bary = surface.exp_map(at, x, y, uv)
        # the face and barycentrics the walk ends in name the very point it returns
        assert np.abs(surface.points(faces, bary) - got).max() <= 1e-9 * surface.scale
        vec = uv[:, :1] * x + uv[:, 1:] * y
        want = surface.closest(np.array([surface._trace_one(at, v) for v in vec]))[0]
        size = float(np.ptp(uv, axis=0).max())
        assert np.abs(got - want).max() <= 1e-6 * size


def test_tangent_frames_equal_one_by_one(sphere: tw.Surface, plate: tw.Surface) -> None:
    for surface in (sphere, plate):
        faces = np.arange(0, len(surface.faces), 37)
        rotations = np.where(faces % 2 == 0, 0.0, faces * 1.7)
        xs, ys, ns = surface.tangent_frames(faces, rotations)
        for f, r, x, y, n in zip(faces, rotations, xs, ys, ns, strict=True):
            want = surface.tangent_frame(tw.SurfacePoint(int(f), (1 / 3, 1 / 3, 1 / 3)), r)
            assert np.abs(np.stack([x, y, n]) - np.stack(want)).max() <= 1e-12
