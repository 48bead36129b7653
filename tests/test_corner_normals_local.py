"""Corner normals of the faces asked for, from their vertices' fans alone, equal the
whole mesh's (:attr:`Surface.corner_normals`) bit for bit."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import tabby_widget as tw
from tabby_widget import corner_normals


def _noisy_grip() -> tw.Surface:
    mesh = tw.samples.cylinder_grip(resolution=2.0)
    rng = np.random.default_rng(1)
    mesh.vertices = mesh.vertices + rng.normal(scale=0.02, size=mesh.vertices.shape)
    return tw.Surface(mesh)


@pytest.mark.parametrize(
    "make",
    [
        lambda: tw.Surface(tw.samples.cylinder_grip()),  # creases at the rims: pair by pair
        lambda: tw.Surface(tw.samples.get("phone_case")),  # CAD: creases and flat facets
        lambda: tw.Surface(tw.samples.get("lampshade")),
        lambda: tw.Surface(tw.samples.get("chess_head")),
        _noisy_grip,
    ],
    ids=["grip", "phone_case", "lampshade", "chess_head", "noisy grip"],
)
def test_the_faces_asked_for_get_the_whole_meshs_normals(
    make: Callable[[], tw.Surface], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(corner_normals, "_MOST_LOCAL", 10**9)  # every face from its fans
    whole = make().corner_normals
    s = make()
    rng = np.random.default_rng(0)
    some = rng.choice(len(s.faces), size=300, replace=False)
    assert np.array_equal(s._corner_normals.at(some), whole[some])
    assert "corner_normals" not in s.__dict__  # computed from the fans, not the whole mesh
    # rough vertices (creases) were among them: the pair-by-pair path is exercised
    assert np.array_equal(s._corner_normals.at(np.arange(len(s.faces))), whole)
    b = s.normals(some, np.full((300, 3), 1 / 3))
    assert np.array_equal(b, make().normals(some, np.full((300, 3), 1 / 3)))


def test_a_fan_the_walk_cannot_close_falls_back_to_the_whole_mesh(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(corner_normals, "_MAX_FAN", 1)
    s = tw.Surface(tw.samples.sphere())
    got = s._corner_normals.at(np.arange(10))
    assert "corner_normals" in s.__dict__
    assert np.array_equal(got, s.corner_normals[:10])


def test_a_vertex_with_more_faces_than_its_fan_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where two fans meet at a vertex the walk finds one of them: the count tells."""
    s = tw.Surface(tw.samples.sphere())
    valence = s._valence.copy()
    valence[s.faces[0, 0]] += 1  # as if another fan met there
    monkeypatch.setitem(s.__dict__, "_valence", valence)
    got = s._corner_normals.at(np.array([0, 1]))
    assert "corner_normals" in s.__dict__
    assert np.array_equal(got, s.corner_normals[[0, 1]])


def test_a_whole_patterns_faces_take_the_whole_meshs_computation() -> None:
    """Past ``_MOST_LOCAL`` faces and an eighth of the mesh at once (accepting a pattern),
    the whole mesh's corner normals are built: per face cheaper, the same values."""
    s = tw.Surface(tw.samples.cylinder_grip())
    few = np.arange(100)
    s._corner_normals.at(few)
    assert "corner_normals" not in s.__dict__
    many = np.arange(len(s.faces))
    got = s._corner_normals.at(many)
    assert "corner_normals" in s.__dict__
    assert np.array_equal(got, tw.Surface(tw.samples.cylinder_grip()).corner_normals)
