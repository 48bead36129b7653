"""Feature-aware corner normals: the fast path (one bincount per axis on smooth vertices)
gives what comparing every pair of faces around every vertex gives."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.surface import FEATURE_ANGLE, _corner_normals_pairwise


def _pairwise(surface: tw.Surface) -> np.ndarray:
    """(m, 3, 3) the definition, pair by pair at every vertex (the former implementation)."""
    faces = surface.faces
    m = len(faces)
    angles = np.asarray(surface.mesh.face_angles, dtype=np.float64)
    out = _corner_normals_pairwise(
        faces.ravel(),
        np.repeat(np.arange(m), 3),
        np.tile(np.arange(3), m),
        surface.face_normals,
        angles,
    )
    return out.reshape(m, 3, 3)


def _noisy_sphere() -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=3, radius=10.0)
    rng = np.random.default_rng(7)
    v = m.vertices * (1.0 + 0.04 * rng.standard_normal((len(m.vertices), 1)))
    return trimesh.Trimesh(v, m.faces, process=False)


def _fan_near_the_limit() -> trimesh.Trimesh:
    """A closed cone whose side faces lean just under / over the half-angle test:
    a fan at its apex whose faces are pairwise within FEATURE_ANGLE but far from one
    another's mean (what the smooth test must not misjudge)."""
    meshes = []
    for half in (FEATURE_ANGLE / 2.0 - 0.15, FEATURE_ANGLE / 2.0 + 0.05, FEATURE_ANGLE - 1.0):
        tilt = np.radians(90.0 - half)
        meshes.append(
            trimesh.creation.cone(radius=np.cos(tilt) * 5.0, height=np.sin(tilt) * 5.0, sections=6)
        )
    out = trimesh.util.concatenate(
        [mm.apply_translation([12.0 * i, 0.0, 0.0]) for i, mm in enumerate(meshes)]
    )
    assert isinstance(out, trimesh.Trimesh)
    return out


@pytest.mark.parametrize(
    "mesh",
    [
        pytest.param(lambda: tw.samples.cylinder_grip(resolution=2.0), id="grip"),
        pytest.param(lambda: tw.samples.get("plate"), id="plate"),
        pytest.param(lambda: trimesh.creation.box(extents=(3, 4, 5)), id="box"),
        pytest.param(lambda: trimesh.creation.icosphere(subdivisions=0), id="icosahedron"),
        pytest.param(lambda: trimesh.creation.icosphere(subdivisions=1), id="icosphere1"),
        pytest.param(_noisy_sphere, id="noisy-sphere"),
        pytest.param(_fan_near_the_limit, id="cone-fans"),
    ],
)
def test_corner_normals_equal_the_pairwise_definition(mesh: Callable[[], trimesh.Trimesh]) -> None:
    surface = tw.Surface(mesh())
    fast = surface.corner_normals
    assert fast.shape == (len(surface.faces), 3, 3)
    np.testing.assert_allclose(fast, _pairwise(surface), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(fast, axis=2), 1.0, atol=1e-12)


def test_flat_faces_of_a_box_keep_their_own_normal() -> None:
    surface = tw.Surface(trimesh.creation.box(extents=(3, 4, 5)))
    fast = surface.corner_normals
    np.testing.assert_allclose(
        fast, np.repeat(surface.face_normals[:, None], 3, axis=1), atol=1e-12
    )


def test_a_smooth_vertex_averages_every_face_around_it() -> None:
    surface = tw.Surface(trimesh.creation.icosphere(subdivisions=3, radius=10.0))
    v = 5
    corners = np.argwhere(surface.faces == v)
    around = corners[:, 0]
    ref = (
        surface.mesh.face_angles[around, corners[:, 1], None] * surface.face_normals[around]
    ).sum(0)
    ref /= np.linalg.norm(ref)
    got = surface.corner_normals[corners[:, 0], corners[:, 1]]
    np.testing.assert_allclose(got, np.broadcast_to(ref, got.shape), atol=1e-12)
