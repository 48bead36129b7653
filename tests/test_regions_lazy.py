"""What the region selector defers to first use gives what computing it up front gives."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget import regions
from tabby_widget.regions import RegionSelector


@pytest.mark.parametrize("name", ["cylinder_grip", "phone_case", "lampshade", "sphere"])
def test_shape_operators_fitted_on_demand_equal_the_fit_of_every_facet(name: str) -> None:
    surface = tw.Surface(tw.samples.get(name))
    f = regions._features(surface)
    assert f._fit is not None and f._shape is None  # clean meshes: fitted on demand
    pairs, centers, normals, smooth, _ = f._fit
    fu, fv = f.facet_basis
    every = regions._normal_gradient(pairs, centers, normals, fu, fv, np.flatnonzero(smooth))
    full = regions._bending(every)[1][f.of_face]
    m = len(surface.faces)
    some = np.random.default_rng(3).choice(m, 300, replace=False)
    assert np.array_equal(f.shape_at(some), full[some])  # the same sums in the same order
    assert np.array_equal(f.shape_at(np.arange(m)), full)  # and the cache fills consistently


def test_a_noisy_mesh_fits_every_shape_operator_up_front() -> None:
    mesh = tw.samples.cylinder_grip()
    rng = np.random.default_rng(1)
    mesh.vertices = mesh.vertices + rng.normal(scale=0.02, size=mesh.vertices.shape)
    f = regions._features(tw.Surface(mesh))
    assert f.noisy and f._shape is not None and f._fit is None


def test_segmentation_waits_for_first_use_and_is_built_once() -> None:
    surface = tw.Surface(tw.samples.cylinder_grip(resolution=2.0))
    sel = RegionSelector(surface)
    assert sel._labels is None and "not segmented yet" in repr(sel)
    face = int(np.argmax(surface.face_normals[:, 0]))
    side = sel.infer(face)  # a drop needs no segmentation
    assert sel._labels is None
    seen: list[np.ndarray] = []
    threads = [threading.Thread(target=lambda: seen.append(sel.labels)) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(x is seen[0] for x in seen)  # one segmentation, shared
    labels = sel.labels
    assert labels.max() == 3  # outer wall, inner wall, two caps
    # the outer wall is one segment and the inferred region
    assert np.array_equal(np.flatnonzero(labels == labels[face]), side.faces)
