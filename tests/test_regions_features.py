"""The region features computed by blocks equal the whole-array arithmetic, bit for bit.

``regions._features`` gathers pairwise rows, builds tangent bases and rotates tensors in
cache-sized blocks (``regions._BLOCK`` rows), and sums the normal-cycle tensor with a
bincount in the order of a sorted incidence matrix. These tests run it with blocks of a
few rows (thousands of blocks) and compare with the default blocks and with the
whole-array forms.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh

import tabby_widget as tw
from tabby_widget import regions


def _noisy_grip() -> tw.Surface:
    mesh = tw.samples.cylinder_grip(resolution=2.0)
    rng = np.random.default_rng(1)
    mesh.vertices = mesh.vertices + rng.normal(scale=0.02, size=mesh.vertices.shape)
    return tw.Surface(mesh)


def _arrays(f: regions._Features) -> dict[str, Any]:
    """Every field of ``f`` that is set."""
    out: dict[str, Any] = {}
    for field in dataclasses.fields(f):
        value = getattr(f, field.name)
        if value is not None:
            out[field.name] = value
    return out


def _assert_same(a: Any, b: Any, where: str) -> None:
    if isinstance(a, regions._FaceGraph):
        a, b = (a.indptr, a.cols, a.pair, a.rows), (b.indptr, b.cols, b.pair, b.rows)
    if isinstance(a, tuple):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert np.array_equal(a, b), f"{where}: {int((a != b).sum())} entries differ"
    else:
        assert a == b, where


@pytest.mark.parametrize(
    ("make", "noisy"),
    [
        (lambda: tw.Surface(tw.samples.cylinder_grip(resolution=1.0)), False),  # coplanar caps
        (lambda: tw.Surface(tw.samples.get("phone_case")), False),
        (_noisy_grip, True),  # the quadric-fit path (tensors rotated into each face's basis)
    ],
    ids=["grip", "phone_case", "noisy_grip"],
)
def test_features_do_not_depend_on_the_block_size(
    make: Any, noisy: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    surface = make()
    whole = _arrays(regions._features(surface))
    assert whole["noisy"] is noisy
    monkeypatch.setattr(regions, "_BLOCK", 13)  # thousands of blocks
    blocked = _arrays(regions._features(surface))
    assert whole.keys() == blocked.keys()
    for name in whole:
        _assert_same(blocked[name], whole[name], name)


def test_block_helpers_are_the_whole_array_arithmetic(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(5)
    x = rng.normal(size=(101, 3))
    a, b = rng.integers(0, 101, size=(2, 250))
    monkeypatch.setattr(regions, "_BLOCK", 16)
    # written out per coordinate in the einsum's order of addition: its very result
    assert np.array_equal(regions._pair_dots(x, a, b), np.einsum("ij,ij->i", x[a], x[b]))
    assert not np.array_equal(
        regions._pair_dots(x, a, b),
        x[a, 0] * x[b, 0] + x[a, 1] * x[b, 1] + x[a, 2] * x[b, 2],
    )  # (the order matters: left to right rounds differently)
    assert np.array_equal(regions._pair_distances(x, a, b), np.linalg.norm(x[a] - x[b], axis=1))
    assert np.array_equal(regions._row_norms(x), np.linalg.norm(x, axis=1))
    n = x / np.linalg.norm(x, axis=1, keepdims=True)
    u, v = regions._tangent_basis(n)
    assert np.allclose(np.einsum("ij,ij->i", u, n), 0.0, atol=1e-15)
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-15)
    assert np.allclose(np.cross(u, v), n, atol=1e-15)
    t6 = rng.normal(size=(101, 6))
    full = np.array(
        [[[t[0], t[1], t[2]], [t[1], t[3], t[4]], [t[2], t[4], t[5]]] for t in t6]
    )  # (101, 3, 3)
    uv = regions._in_plane(t6, u, v)
    assert np.allclose(uv[:, 0], np.einsum("ij,ijk,ik->i", u, full, u), atol=1e-12)
    assert np.allclose(uv[:, 1], np.einsum("ij,ijk,ik->i", u, full, v), atol=1e-12)
    assert np.allclose(uv[:, 2], np.einsum("ij,ijk,ik->i", v, full, v), atol=1e-12)


def test_normal_cycle_tensor_sums_as_a_sorted_csr_incidence_does(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The bincount adds each facet's pairs in the order of scipy's sorted CSR incidence."""
    seen: dict[str, Any] = {}
    real = regions._normal_cycle_tensor

    def spy(*args: Any) -> np.ndarray:
        seen["args"] = args
        seen["out"] = real(*args)
        return seen["out"]

    monkeypatch.setattr(regions, "_normal_cycle_tensor", spy)
    surface = tw.Surface(tw.samples.cylinder_grip(resolution=1.0))
    regions._features(surface)
    fgraph, of_face, pairs, beta, edge_dir, edge_len, area, weights = seen["args"]
    assert len(area) < len(surface.faces)  # facets of several faces (the caps) take part
    assert (beta != 0).sum() > len(pairs) // 2  # most pairs bend: the sums are real
    k, count = len(pairs), len(area)
    a, b = [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]
    per_pair = (beta * edge_len / 2.0)[:, None] * (edge_dir[:, a] * edge_dir[:, b])
    rows = np.r_[of_face[pairs[:, 0]], of_face[pairs[:, 1]]]
    inc = sp.csr_matrix((np.ones(2 * k), (rows, np.r_[np.arange(k), np.arange(k)])), (count, k))
    tensor = inc @ per_pair
    smooth = fgraph.matrix(weights[fgraph.pair])
    acc = area.copy()
    for _ in range(2):
        tensor = tensor + smooth @ tensor
        acc = acc + smooth @ acc
    assert np.array_equal(seen["out"], tensor / acc[:, None])


def test_lone_face_facet_pairs_are_their_face_pairs() -> None:
    """What lets a facet pair of two lone faces reuse its face pair's centroid distance."""
    surface = tw.Surface(tw.samples.cylinder_grip(resolution=1.0))
    pairs = surface.face_adjacency
    fac = regions._facets(
        pairs, surface.face_normals, surface.face_areas, surface.face_centers, np.ones(len(pairs))
    )
    n_plain = len(fac.plain)
    assert 0 < n_plain < len(fac.pairs)  # both kinds of facet pair occur
    faces_in = np.bincount(fac.of_face, minlength=fac.count)
    ends = fac.of_face[pairs[fac.plain]]
    assert np.array_equal(ends, fac.pairs[:n_plain])
    assert (faces_in[ends] == 1).all()
    assert np.array_equal(fac.centers[ends], surface.face_centers[pairs[fac.plain]])
    # and every other facet pair touches a facet of several faces
    rest = fac.pairs[n_plain:]
    assert ((faces_in[rest[:, 0]] > 1) | (faces_in[rest[:, 1]] > 1)).all()


def test_folded_is_the_arccos_test_of_every_pair() -> None:
    """``_folded`` decides what trimesh's ``arccos(dot) > angle`` decides, also for pairs
    right at the angle (normals turned by it, and by it plus or minus an ulp), where the
    order of a dot product's sum can tip the decision."""
    rng = np.random.default_rng(4)
    n = rng.normal(size=(4000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    angle = np.radians(75.0)
    # pairs exactly at the angle: each normal turned by angle (+- a few ulps) about a
    # perpendicular axis
    axis = np.cross(n[:1000], rng.normal(size=(1000, 3)))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    turned = []
    for t in (angle, np.nextafter(angle, 0.0), np.nextafter(angle, 4.0)):
        turned.append(np.cos(t) * n[:1000] + np.sin(t) * np.cross(axis, n[:1000]))
    x = np.concatenate([n, *turned])
    a = np.r_[rng.integers(0, 4000, 6000), np.tile(np.arange(1000), 3)]
    b = np.r_[rng.integers(0, 4000, 6000), 4000 + np.arange(3000)]
    # what the crease test used to read: trimesh's dihedral angles over 75 degrees
    want = np.arccos(np.clip(trimesh.util.diagonal_dot(x[a], x[b]), -1.0, 1.0)) > angle
    got = regions._folded(x, a, b, angle)
    assert np.array_equal(got, want)
    assert 0 < got[6000:].sum() < 3000  # the threshold pairs fall either way
    # and on a part: the creases of trimesh's face adjacency angles
    s = tw.Surface(tw.samples.get("phone_case"))
    pairs = s.face_adjacency
    assert np.array_equal(
        regions._folded(s.face_normals, pairs[:, 0], pairs[:, 1], angle),
        s.dihedral_angles > angle,
    )
