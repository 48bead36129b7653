"""Batched geodesic traces with their polylines (:meth:`Surface.trace_geodesics`) equal
potpourri3d's traces, from the same walk as the placements' exp maps."""

from __future__ import annotations

import numpy as np
import pytest

import tabby_widget as tw


@pytest.fixture(scope="module", params=["cylinder_grip", "sphere", "cone", "blob"])
def surface(request: pytest.FixtureRequest) -> tw.Surface:
    return tw.Surface(tw.samples.get(request.param))


def _rays(surface: tw.Surface, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random rays: a random point of a random face, a random tangent direction, a length
    from a tenth of a millimetre to half the part's size."""
    rng = np.random.default_rng(seed)
    faces = rng.integers(0, len(surface.faces), n)
    bary = rng.dirichlet([2.0, 2.0, 2.0], n)
    nrm = surface.face_normals[faces]
    vec = rng.normal(size=(n, 3))
    vec -= np.einsum("ij,ij->i", vec, nrm)[:, None] * nrm
    vec *= rng.uniform(0.1, 0.5 * surface.scale, n)[:, None] / np.linalg.norm(vec, axis=1)[:, None]
    return faces, bary, vec


def test_paths_equal_potpourri3d(surface: tw.Surface) -> None:
    """Every polyline point (start, each edge crossing, end), end and arrival direction of
    random rays matches potpourri3d's trace to 1e-9 of the ray's length."""
    faces, bary, vec = _rays(surface, 150, seed=3)
    g = surface.trace_geodesics(faces, bary, vec, paths=True)
    assert "tracer" not in surface.__dict__  # all walked: potpourri3d was not needed
    assert g.path_offsets is not None and g.path_offsets[-1] == len(g.path_points)
    trace = surface.tracer.bound_tracer.trace_geodesic_from_face
    crossings = 0
    for i in range(len(faces)):
        want = np.asarray(trace(int(faces[i]), bary[i], vec[i], 2**62))
        got = g.path(i)
        length = np.linalg.norm(vec[i])
        assert got.shape == want.shape
        assert np.abs(got - want).max() <= 1e-9 * length
        arrive = want[-1] - want[-2]
        assert np.linalg.norm(g.directions[i] - arrive / np.linalg.norm(arrive)) <= 1e-8
        crossings += len(got) - 2
    assert crossings > 10 * len(faces)  # the rays cross many faces, not just their own
    assert np.abs(g.points - surface.points(g.faces, g.bary)).max() <= 1e-12 * surface.scale
    assert np.array_equal(g.points, g.path_points[g.path_offsets[1:] - 1])


def test_path_faces_hold_their_segments(surface: tw.Surface) -> None:
    """Each segment of a polyline lies in the face named for it: its midpoint is on that
    face's plane with non-negative barycentrics, and directions lie in the end faces."""
    faces, bary, vec = _rays(surface, 100, seed=4)
    g = surface.trace_geodesics(faces, bary, vec, paths=True)
    assert g.path_points is not None and g.path_faces is not None
    last = g.path_offsets[1:] - 1
    seg = np.setdiff1d(np.arange(len(g.path_points)), last)
    mid = 0.5 * (g.path_points[seg] + g.path_points[seg + 1])
    f = g.path_faces[seg]
    tri = surface.vertices[surface.faces[f]]
    off_plane = np.einsum("ij,ij->i", mid - tri[:, 0], surface.face_normals[f])
    assert np.abs(off_plane).max() <= 1e-9 * surface.scale
    # unclamped barycentrics of the midpoints in their faces
    e0, e1, d = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], mid - tri[:, 0]
    gram = np.stack(
        [np.c_[(e0 * e0).sum(1), (e0 * e1).sum(1)], np.c_[(e0 * e1).sum(1), (e1 * e1).sum(1)]], 1
    )
    vw = np.linalg.solve(gram, np.c_[(d * e0).sum(1), (d * e1).sum(1)][..., None])[..., 0]
    assert (np.c_[1 - vw.sum(1), vw] >= -1e-9).all()
    assert np.array_equal(g.path_faces[last], g.faces)
    assert np.allclose(np.linalg.norm(g.directions, axis=1), 1.0, atol=1e-12)
    assert np.abs(np.einsum("ij,ij->i", g.directions, surface.face_normals[g.faces])).max() < 1e-9


def test_recording_does_not_change_the_walk() -> None:
    """The ends with paths recorded are bit for bit those of the plain walk (one walk)."""
    surface = tw.Surface(tw.samples.blob())
    faces, bary, vec = _rays(surface, 200, seed=5)
    ends, end_faces, end_bary, ok = surface._trace_many(faces, bary, vec)
    assert ok.all()
    g = surface.trace_geodesics(faces, bary, vec, paths=True)
    assert np.array_equal(g.points, ends) and np.array_equal(g.faces, end_faces)
    assert np.array_equal(g.bary, end_bary)
    plain = surface.trace_geodesics(faces, bary, vec)
    assert plain.path_points is None and np.array_equal(plain.directions, g.directions)


def test_rays_handed_back_are_potpourri3ds() -> None:
    """A ray starting on the cone's most curved vertex is traced by potpourri3d: its
    polyline is potpourri3d's, its end snapped onto the surface; the walked rays beside it
    are unaffected; a ray of length zero ends where it starts."""
    cone = tw.Surface(tw.samples.cone())
    angles = np.asarray(cone.mesh.face_angles)
    defect = 2 * np.pi - np.bincount(cone.faces.ravel(), angles.ravel())
    apex = int(np.argmax(np.abs(defect)))
    assert abs(defect[apex]) > 0.1
    f = int(np.flatnonzero((cone.faces == apex).any(axis=1))[0])
    b = (cone.faces[f] == apex).astype(float)
    tip = cone.vertices[apex]
    d = cone.face_centers[f] - tip
    d -= (d @ cone.face_normals[f]) * cone.face_normals[f]
    vec = -5.0 * d / np.linalg.norm(d)  # out of f, across the vertex: the walk refuses
    faces, bary, rays = _rays(cone, 3, seed=6)
    faces = np.r_[faces[:1], f, faces[1:2], faces[2]]
    bary = np.r_[bary[:1], b[None], bary[1:2], bary[2:]]
    rays = np.r_[rays[:1], vec[None], rays[1:2], np.zeros((1, 3))]
    _, _, _, ok = cone._trace_many(faces, bary, rays)
    assert ok.tolist() == [True, False, True, True]
    g = cone.trace_geodesics(faces, bary, rays, paths=True)
    want = np.asarray(cone.tracer.bound_tracer.trace_geodesic_from_face(f, b, vec, 2**62))
    assert np.array_equal(g.path(1), want)
    assert np.linalg.norm(g.points[1] - want[-1]) < 1e-9
    assert g.faces[1] == g.path_faces[g.path_offsets[2] - 1]
    assert np.linalg.norm(cone.points(g.faces[1:2], g.bary[1:2])[0] - g.points[1]) < 1e-12
    for i in (0, 2):
        ref = np.asarray(
            cone.tracer.bound_tracer.trace_geodesic_from_face(
                int(faces[i]), bary[i], rays[i], 2**62
            )
        )
        assert np.abs(g.path(i) - ref).max() <= 1e-9 * np.linalg.norm(rays[i])
    start = cone.points(faces[3:], bary[3:])[0]
    assert np.array_equal(g.path(3), np.stack([start, start]))
    assert not g.directions[3].any() and g.faces[3] == faces[3]


_EL = tw.Element.circle(radius=1.0)


@pytest.mark.parametrize(
    ("name", "at", "kind", "step_u", "step_v", "loop"),
    [
        ("sphere", (14.0, 0.0, 14.0), "grid", (3.0, 3.0), (3.0, -3.0), False),  # compass net
        ("blob", None, "grid", (3.0, 0.5), (0.5, -3.0), False),
        ("cylinder_grip", (15.0, 0.0, 0.0), "row", (4.1, 0.2), None, True),  # walks
        ("cylinder_grip", (15.0, 0.0, 5.0), "grid", (4.0, 0.0), (0.0, 4.0), False),  # flat steps
    ],
)
def test_patterns_on_a_large_part_are_walked_like_potpourri3ds(
    monkeypatch: pytest.MonkeyPatch,
    name: str,
    at: tuple[float, float, float] | None,
    kind: str,
    step_u: tuple[float, float],
    step_v: tuple[float, float] | None,
    loop: bool,
) -> None:
    """On a part of at least ``WALKED_PATTERN_FACES`` faces the pattern code traces with
    the batched walk and never builds potpourri3d's tracer; the pattern is the one
    potpourri3d's traces give (the same count, centres within 1e-6 of the part's size)."""
    from tabby_widget import surface as surface_module
    from tabby_widget.patterns import Pattern

    def generate(surface: tw.Surface) -> np.ndarray:
        sp = surface.snap(at if at is not None else surface.vertices[0] * 0.999)
        kwargs = {"step_v": step_v} if step_v is not None else {"loop": loop}
        specs = Pattern(kind, _EL, sp, step_u=step_u, **kwargs).generate(surface)
        return surface.points(
            np.array([s.at.face for s in specs]), np.array([s.at.bary for s in specs])
        )

    mesh = tw.samples.get(name)
    want = generate(tw.Surface(mesh))
    monkeypatch.setattr(surface_module, "WALKED_PATTERN_FACES", 0)
    walked = tw.Surface(mesh)
    got = generate(walked)
    assert "tracer" not in walked.__dict__
    assert len(got) == len(want) > 10
    assert np.abs(got - want).max() <= 1e-6 * walked.scale


@pytest.mark.parametrize("walked", [False, True])
def test_no_rays_and_faces_off_the_part(monkeypatch: pytest.MonkeyPatch, walked: bool) -> None:
    """No rays give no polylines on either path (the compass asks for none at times);
    a face off the part, negative too, is a PlacementError and leaves the walk's tables
    as they were (a negative face must not name a block from the end)."""
    from tabby_widget import surface as surface_module

    monkeypatch.setattr(surface_module, "WALKED_PATTERN_FACES", 0 if walked else 10**12)
    s = tw.Surface(tw.samples.sphere())
    none = np.zeros((0, 3))
    assert s.geodesic_polylines(np.zeros(0, dtype=np.int64), none, none) == []
    assert len(s.trace_geodesics(np.zeros(0, dtype=np.int64), none, none).points) == 0
    m = len(s.faces)
    for face in (-1, m):
        for trace in (s.geodesic_polylines, s.trace_geodesics):
            with pytest.raises(tw.PlacementError, match=f"face {face} is not on this surface"):
                trace([face], [[1 / 3, 1 / 3, 1 / 3]], [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="start faces must be from 0"):
        s._trace_many(np.array([-1]), np.full((1, 3), 1 / 3), np.array([[1.0, 0.0, 0.0]]))
    assert not s._walk_tables._has_bary.any()  # nothing was marked built
