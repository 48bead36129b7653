"""Demo meshes: closed, consistently wound, the right volume and shape, good triangles."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
import trimesh

from tabby_widget import samples
from tabby_widget.errors import MeshError

EULER = {
    "plate": 2,
    "cylinder_grip": 0,
    "sphere": 2,
    "cone": 2,
    "lampshade": 0,
    "phone_case": 2,
}
#: Free-form bodies (no symmetry axis but the chess head's), and their Euler numbers.
FREEFORM = {"blob": 2, "animal": 2, "torus_knot": 0, "chess_head": 2}


@cache
def default(name: str) -> trimesh.Trimesh:
    return samples.get(name)


def aspect_ratios(mesh: trimesh.Trimesh) -> np.ndarray:
    """Longest edge over (2 sqrt 3 x inradius): 1 for an equilateral triangle."""
    tri = mesh.triangles
    edges = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)
    inradius = mesh.area_faces / (edges.sum(axis=1) / 2)
    return edges.max(axis=1) / (2 * math.sqrt(3) * inradius)


def pappus(profile: np.ndarray) -> float:
    """Volume of revolution about z of a simple (r, z) polygon."""
    r, z = profile[:, 0], profile[:, 1]
    r1, z1 = np.roll(r, -1), np.roll(z, -1)
    cross = r * z1 - r1 * z
    area = cross.sum() / 2
    centroid_r = ((r + r1) * cross).sum() / (6 * area)
    return abs(2 * math.pi * centroid_r * area)


def test_names() -> None:
    assert samples.names() == list(EULER) + list(FREEFORM)


@pytest.mark.parametrize("name", list(EULER))
def test_sample_is_a_good_closed_solid(name: str) -> None:
    mesh = default(name)
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.is_volume
    assert mesh.volume > 0
    assert mesh.euler_number == EULER[name]
    assert 5_000 <= len(mesh.faces) <= 40_000
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    # no duplicate vertices, no degenerate or sliver triangles
    assert len(np.unique(mesh.vertices, axis=0)) == len(mesh.vertices)
    assert mesh.area_faces.min() > 1e-3 * mesh.area_faces.mean()
    ratio = aspect_ratios(mesh)
    assert ratio.max() < 4.0
    assert np.percentile(ratio, 95) < 1.6
    if EULER[name] == 2:  # convex samples: every face normal points away from the centre
        c = mesh.triangles_center
        assert (np.einsum("ij,ij->i", mesh.face_normals, c) > 0).all()
    # centred: the bounding box is symmetric about z = 0 and (nearly) about x, y = 0
    lo, hi = mesh.bounds
    assert lo[2] == -hi[2]
    assert np.allclose(lo, -hi, atol=1e-2 * (hi - lo).max())


@pytest.mark.parametrize("name", list(EULER) + list(FREEFORM))
def test_sample_is_deterministic_and_records_its_recipe(name: str) -> None:
    a, b = default(name), samples.get(name)
    assert a.vertices.tobytes() == b.vertices.tobytes()
    assert a.faces.tobytes() == b.faces.tobytes()
    recipe = a.metadata["tabby_sample"]
    assert recipe["sample"] == name
    again = samples.get(recipe["sample"], **recipe["params"])
    assert again.vertices.tobytes() == a.vertices.tobytes()


def test_plate() -> None:
    mesh = samples.plate(width=60, depth=40, thickness=3)
    assert mesh.volume == pytest.approx(60 * 40 * 3, rel=1e-12)
    assert np.array_equal(mesh.bounds, [[-30, -20, -1.5], [30, 20, 1.5]])
    top = mesh.face_normals[:, 2] > 0.99
    assert np.allclose(mesh.triangles_center[top, 2], 1.5)
    assert mesh.area_faces[top].sum() == pytest.approx(60 * 40)
    # the top face is finely and evenly gridded
    assert mesh.edges_unique_length.max() <= math.sqrt(2) * 1.0 + 1e-9
    coarse = samples.plate(width=10, depth=10, thickness=1, resolution=2.5)
    assert coarse.volume == pytest.approx(100.0)
    assert coarse.is_volume


def test_cylinder_grip() -> None:
    R, H, w = 15.0, 60.0, 3.0
    mesh = samples.cylinder_grip(radius=R, height=H, wall=w)
    assert mesh.volume == pytest.approx(math.pi * (R**2 - (R - w) ** 2) * H, rel=0.01)
    r = np.linalg.norm(mesh.vertices[:, :2], axis=1)
    assert r.max() == pytest.approx(R) and r.min() == pytest.approx(R - w)
    assert mesh.bounds[:, 2] == pytest.approx([-H / 2, H / 2])
    # the bore is open: the axis is outside the solid
    assert not mesh.contains([[0.0, 0.0, 0.0]])[0]
    assert mesh.contains([[R - w / 2, 0.0, 0.0]])[0]


def test_sphere() -> None:
    mesh = samples.sphere(radius=20)
    assert mesh.volume == pytest.approx(4 / 3 * math.pi * 20**3, rel=0.01)
    assert np.allclose(np.linalg.norm(mesh.vertices, axis=1), 20.0)
    assert mesh.edges_unique_length.max() <= 1.0
    assert len(samples.sphere(radius=20, resolution=2.0).faces) == 5120


def test_cone_and_frustum() -> None:
    R, H = 20.0, 40.0
    mesh = samples.cone(radius=R, height=H)
    assert mesh.volume == pytest.approx(math.pi * R * R * H / 3, rel=0.01)
    assert mesh.bounds[:, 2] == pytest.approx([-H / 2, H / 2])
    apex = mesh.vertices[np.argmax(mesh.vertices[:, 2])]
    assert np.allclose(apex, [0, 0, H / 2])
    frustum = samples.cone(radius=R, height=H, top_radius=8.0)
    assert frustum.is_volume and frustum.euler_number == 2
    expected = math.pi * H * (R * R + R * 8 + 64) / 3
    assert frustum.volume == pytest.approx(expected, rel=0.01)


def test_lampshade() -> None:
    r0, r1, H, w = 40.0, 25.0, 50.0, 1.6
    mesh = samples.lampshade(bottom_radius=r0, top_radius=r1, height=H, wall=w)
    rim = w * math.hypot(r0 - r1, H) / H
    profile = np.array([[r0 - rim, -H / 2], [r0, -H / 2], [r1, H / 2], [r1 - rim, H / 2]])
    assert mesh.volume == pytest.approx(pappus(profile), rel=0.01)
    r = np.linalg.norm(mesh.vertices[:, :2], axis=1)
    assert r.max() == pytest.approx(r0)
    # open at both ends: the axis is outside the solid, the wall inside it
    assert not mesh.contains([[0.0, 0.0, 0.0]])[0]
    mid = (r0 + r1) / 2 - rim / 2
    assert mesh.contains([[mid, 0.0, 0.0]])[0]
    # the wall is ``w`` thick normal to itself: inner vertices are w from the outer cone
    slope = (r0 - r1) / H
    outer_r = (r0 + r1) / 2 - slope * mesh.vertices[:, 2]
    depth = (outer_r - r) * H / math.hypot(r0 - r1, H)
    assert depth.max() == pytest.approx(w, rel=0.01)


def test_phone_case() -> None:
    W, L, D, c = 70.0, 140.0, 9.0, 8.0
    mesh = samples.phone_case(width=W, height=L, depth=D, corner=c)
    assert mesh.bounds == pytest.approx(np.array([[-W / 2, -L / 2, -D / 2], [W / 2, L / 2, D / 2]]))
    f, k = D / 2, c - D / 2
    a, b = W - 2 * f, L - 2 * f
    area = a * b - (4 - math.pi) * k * k
    perimeter = 2 * (a + b) - 8 * k + 2 * math.pi * k
    expected = 2 * area * f + math.pi / 2 * perimeter * f * f + 4 / 3 * math.pi * f**3
    assert mesh.volume == pytest.approx(expected, rel=0.01)
    # every vertex is f from the inner rounded rectangle (the offset surface)
    v = mesh.vertices
    core = np.array([W / 2 - c, L / 2 - c])
    d_xy = np.maximum(np.linalg.norm(v[:, :2] - np.clip(v[:, :2], -core, core), axis=1) - k, 0)
    assert np.allclose(np.hypot(d_xy, v[:, 2]), f)
    # the back is flat: almost all of the inner rounded rectangle is in flat faces
    top = mesh.face_normals[:, 2] > 1 - 1e-9
    assert np.allclose(mesh.triangles_center[top, 2], D / 2)
    assert area * 0.99 < mesh.area_faces[top].sum() <= area + 1e-6


@pytest.mark.parametrize("name", list(FREEFORM))
def test_free_form_body_is_a_good_closed_solid(name: str) -> None:
    mesh = default(name)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    assert mesh.volume > 0
    assert mesh.euler_number == FREEFORM[name]
    assert 20_000 <= len(mesh.faces) <= 60_000
    assert 40.0 <= mesh.extents.max() <= 60.0  # in mm, like the other samples
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    assert len(np.unique(mesh.vertices, axis=0)) == len(mesh.vertices)
    assert mesh.area_faces.min() > 1e-3 * mesh.area_faces.mean()
    ratio = aspect_ratios(mesh)  # marching tetrahedra (the animal) make the worst
    assert ratio.max() < 4.0 and np.percentile(ratio, 95) < 2.2
    lo, hi = mesh.bounds
    assert np.allclose(lo, -hi, atol=1e-9)  # centred
    # smooth enough to texture: 99% of neighbouring faces within 20 degrees (the worst
    # are the tips of the animal's ears)
    assert np.percentile(np.degrees(mesh.face_adjacency_angles), 99) < 20.0


def test_blob() -> None:
    r, amp = 22.0, 0.22
    mesh = samples.blob(radius=r, amplitude=amp)
    d = samples.sphere(radius=1.0, resolution=1.0 / r).vertices  # the directions
    # every vertex is c + rho d for one centre c (the blob is re-centred): solve for c
    # from (v - c) x d = 0, then rho along d
    v = mesh.vertices
    cross = np.cross(v, d)  # = c x d
    rows = np.stack([np.cross(np.eye(3)[k], d) for k in range(3)], axis=2)  # (n, 3, 3)
    c, *_ = np.linalg.lstsq(rows.reshape(-1, 3), cross.reshape(-1), rcond=None)
    assert np.abs(np.cross(v - c, d)).max() < 1e-9
    ratio = np.einsum("ij,ij->i", v - c, d) / r
    assert ratio.min() >= 1 - amp - 1e-9 and ratio.max() <= 1 + amp + 1e-9
    assert np.ptp(ratio) > amp  # visibly lumpy
    other = samples.blob(seed=1)
    assert other.vertices.tobytes() != samples.blob().vertices.tobytes()
    assert samples.get("blob", seed=1.0).vertices.tobytes() == other.vertices.tobytes()
    with pytest.raises(MeshError, match="seed"):
        samples.blob(seed=1.5)
    with pytest.raises(MeshError, match="amplitude"):
        samples.blob(amplitude=0.9)


def test_animal() -> None:
    from tabby_widget.samples import _ANIMAL_PARTS, _animal_field

    mesh = samples.animal()
    centres = np.array([c for c, _, _ in _ANIMAL_PARTS])
    assert (_animal_field(centres) > 0).all()  # every part is inside the body
    # mirror-symmetric about y = 0 as the parts are, to within the 0.9 mm meshing grid
    # (marching tetrahedra are not mirror-symmetric), with ears on top
    v = mesh.vertices
    d, _ = trimesh.proximity.ProximityQuery(mesh).vertex(v[::40] * [1.0, -1.0, 1.0])
    assert d.max() < 0.5 and np.median(d) < 0.05
    top = v[np.argmax(v[:, 2])]
    assert abs(top[1]) > 1.0  # the top is an ear's tip, off the mirror plane
    assert samples.animal(scale=0.5).volume * 8 == pytest.approx(mesh.volume, rel=0.03)
    # the haunch (where the designer textures) is smooth: no crease over 12 degrees
    # within 12 mm of its outermost point
    sel = (v[:, 0] < -6) & (v[:, 0] > -16) & (v[:, 2] > -8) & (v[:, 2] < 2)
    seat = v[np.flatnonzero(sel)[np.argmax(v[sel, 1])]]
    mid = mesh.triangles_center[mesh.face_adjacency].mean(axis=1)
    near = np.linalg.norm(mid - seat, axis=1) < 12.0
    assert np.degrees(mesh.face_adjacency_angles[near]).max() < 12.0


def test_torus_knot() -> None:
    R, r, a = 15.0, 7.0, 4.0
    mesh = samples.torus_knot(radius=R, winding_radius=r, tube=a)
    t = np.linspace(0, 2 * np.pi, 20001)
    curve = np.c_[
        (R + r * np.cos(3 * t)) * np.cos(2 * t),
        (R + r * np.cos(3 * t)) * np.sin(2 * t),
        r * np.sin(3 * t),
    ]
    curve -= 0.5 * (curve.min(axis=0) + curve.max(axis=0))  # roughly as the mesh is centred
    lo_c = curve.min(axis=0) - a
    curve += mesh.bounds[0] - lo_c
    from scipy.spatial import cKDTree

    d, _ = cKDTree(curve).query(mesh.vertices)
    assert d == pytest.approx(np.full(len(d), a), abs=0.02)  # a tube of radius a
    length = np.linalg.norm(np.diff(curve, axis=0), axis=1).sum()
    assert mesh.volume == pytest.approx(np.pi * a * a * length, rel=0.01)
    with pytest.raises(MeshError, match="touch itself"):
        samples.torus_knot(tube=6.0)


def test_chess_head() -> None:
    mesh = samples.chess_head(height=50.0)
    v = mesh.vertices
    assert np.ptp(v[:, 2]) == pytest.approx(50.0, abs=1e-6)
    r = np.linalg.norm(v[:, :2], axis=1)
    # a solid of revolution about z: a ball of radius 10 on a neck, a knob on top
    head = (v[:, 2] > 8.0) & (v[:, 2] < 18.0)
    assert r[head].max() == pytest.approx(10.0, abs=0.05)
    assert samples.chess_head(height=25.0).volume * 8 == pytest.approx(mesh.volume, rel=0.01)
    neck = (v[:, 2] > -12.0) & (v[:, 2] < -8.0)
    assert r[neck].max() < 7.5
    base = v[:, 2] < -23.0
    assert r[base].max() == pytest.approx(12.0, abs=0.05)
    assert mesh.contains([[0.0, 0.0, 23.0]])[0]  # the knob is solid


def test_get_with_params_and_errors() -> None:
    mesh = samples.get("plate", width=10, depth=10, thickness=2)
    assert mesh.volume == pytest.approx(200.0)
    with pytest.raises(MeshError, match="unknown sample 'teapot'"):
        samples.get("teapot")
    with pytest.raises(MeshError, match="bad parameters"):
        samples.get("sphere", colour="red")
    with pytest.raises(MeshError, match="radius must be a positive finite number"):
        samples.sphere(radius=-1)
    with pytest.raises(MeshError, match="wall"):
        samples.cylinder_grip(radius=5, wall=6)
    with pytest.raises(MeshError, match="wall"):
        samples.lampshade(bottom_radius=5, top_radius=1, wall=3)
    with pytest.raises(MeshError, match="corner radius"):
        samples.phone_case(width=10, height=20, corner=6)
    with pytest.raises(MeshError, match="top_radius"):
        samples.cone(top_radius=-1)
