"""prepare's cheap checks: the signed volume, one body kept as it is, several split."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.io import prepare, signed_volume
from tabby_widget.touching import edge_census, nonmanifold_edges


@pytest.mark.parametrize(
    "mesh",
    [
        lambda: tw.samples.cylinder_grip(resolution=2.0),
        lambda: trimesh.creation.box(extents=(3, 4, 5)).apply_translation([1e4, -2e4, 3e4]),
        lambda: trimesh.creation.icosphere(subdivisions=2, radius=7.0),
    ],
)
def test_signed_volume_is_the_enclosed_volume(mesh: Callable[[], trimesh.Trimesh]) -> None:
    m = mesh()
    assert signed_volume(m) == pytest.approx(m.volume, rel=1e-12)
    m.invert()
    assert signed_volume(m) == pytest.approx(-abs(m.volume), rel=1e-12)


def test_one_inside_out_body_is_turned_and_kept_whole() -> None:
    m = trimesh.creation.icosphere(subdivisions=2, radius=7.0)
    m.invert()
    out, report = prepare(m)
    assert "fixed the triangle winding" in report
    assert len(out.faces) == len(m.faces) and out.is_watertight and out.is_winding_consistent
    assert signed_volume(out) == pytest.approx(abs(m.volume), rel=1e-12)


def test_two_overlapping_bodies_are_still_united() -> None:
    a = trimesh.creation.box(extents=(2, 2, 2))
    b = trimesh.creation.box(extents=(2, 2, 2)).apply_translation([1.0, 0.0, 0.0])
    both = trimesh.util.concatenate([a, b])
    assert isinstance(both, trimesh.Trimesh)
    out, report = prepare(both)
    assert any("2 bodies: united" in r for r in report)
    assert signed_volume(out) == pytest.approx(12.0, rel=1e-9)
    assert np.ptp(out.vertices[:, 0]) == pytest.approx(3.0)


def _census_cases() -> list[tuple[str, trimesh.Trimesh]]:
    box = trimesh.creation.box()
    open_box = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    flipped = trimesh.Trimesh(box.vertices, box.faces.copy(), process=False)
    flipped.faces[0] = flipped.faces[0][::-1]
    a = trimesh.creation.box()
    b = trimesh.creation.box().apply_translation([1.0, 1.0, 0.0])  # shares an edge with a
    fin = trimesh.util.concatenate([a, b])
    assert isinstance(fin, trimesh.Trimesh)
    fin.merge_vertices()
    return [
        ("sphere", trimesh.creation.icosphere(subdivisions=2)),
        ("grip", tw.samples.cylinder_grip(resolution=3.0)),
        ("open", open_box),
        ("flipped", flipped),
        ("edge-shared", fin),
    ]


@pytest.mark.parametrize(
    "mesh", [m for _, m in _census_cases()], ids=[n for n, _ in _census_cases()]
)
def test_edge_census_agrees_with_trimesh(mesh: trimesh.Trimesh) -> None:
    census = edge_census(mesh.faces)
    assert census.nonmanifold == nonmanifold_edges(mesh.faces)
    assert census.closed == mesh.is_watertight
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert census.open == int((counts == 1).sum())
    if census.closed:
        assert census.consistent == mesh.is_winding_consistent
