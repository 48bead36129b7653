"""The batched geodesic walk goes through mesh vertices itself (potpourri3d is not needed)."""

from __future__ import annotations

import numpy as np
import pytest

import tabby_widget as tw


def _aimed_at(surface: tw.Surface, vertices: np.ndarray, seed: int) -> list[tuple]:
    """Rays from a random point of a face around each vertex, aimed through it (2.5x as far)."""
    rng = np.random.default_rng(seed)
    rays = []
    for v in vertices:
        f = int(np.flatnonzero((surface.faces == v).any(axis=1))[0])
        bary = rng.dirichlet([3.0, 3.0, 3.0])
        start = bary @ surface.vertices[surface.faces[f]]
        rays.append((f, bary, 2.5 * (surface.vertices[v] - start), int(v)))
    return rays


def _walk(surface: tw.Surface, rays: list[tuple]) -> tuple[np.ndarray, ...]:
    return surface._trace_many(
        np.array([r[0] for r in rays]),
        np.array([r[1] for r in rays]),
        np.array([r[2] for r in rays]),
    )


def _defects(surface: tw.Surface) -> np.ndarray:
    angles = np.asarray(surface.mesh.face_angles)
    return 2 * np.pi - np.bincount(surface.faces.ravel(), angles.ravel())


def test_rays_through_flat_vertices_agree_with_potpourri3d() -> None:
    """On the grip's side (a grid of flat vertices) the walk ends where potpourri3d ends."""
    surface = tw.Surface(tw.samples.cylinder_grip())
    flat = np.flatnonzero(np.abs(_defects(surface)) < 1e-12)
    rays = _aimed_at(surface, flat[:: max(1, len(flat) // 40)], seed=5)
    ends, faces, bary, ok = _walk(surface, rays)
    assert ok.all()  # walked, none handed back
    assert "tracer" not in surface.__dict__  # so potpourri3d's tracer was never built
    assert np.abs(surface.points(faces, bary) - ends).max() <= 1e-12 * surface.scale
    for (f, b, vec, _), got in zip(rays, ends, strict=True):
        want = surface._trace_one(tw.SurfacePoint(f, tuple(b)), vec)
        assert np.linalg.norm(got - want) <= 1e-9 * np.linalg.norm(vec)


def _around(surface: tw.Surface, v: int, f: int, d_in: np.ndarray, h: int, d_out: np.ndarray):
    """Counter-clockwise angle around vertex ``v`` from direction ``d_in`` (in face ``f``)
    to ``d_out`` (in face ``h``), summing the corner angles of the faces between."""
    angles = np.asarray(surface.mesh.face_angles)
    tri = surface.faces

    def offset(face: int, d: np.ndarray) -> tuple[int, float]:
        j = int(np.flatnonzero(tri[face] == v)[0])
        e = surface.vertices[tri[face, (j + 1) % 3]] - surface.vertices[v]
        n = surface.face_normals[face]
        return j, float(np.arctan2(np.cross(e, d) @ n, e @ d))

    j, a_in = offset(f, d_in)
    _, a_out = offset(h, d_out)
    total, face = -a_in, f
    while face != h:
        total += angles[face, j]
        face = int(surface._across[face, (j + 1) % 3])
        j = int(np.flatnonzero(tri[face] == v)[0])
    return total + a_out


@pytest.mark.parametrize("sample", ["cylinder_grip", "cone"])
def test_rays_through_curved_vertices_leave_half_the_angle_each_side(sample: str) -> None:
    """At a vertex with an angle defect (the grip's rims, the cone's apex and base) the walk
    goes on with half the total angle on either side: the straightest continuation, halfway
    between potpourri3d's traces of the ray nudged to either side of the vertex."""
    surface = tw.Surface(tw.samples.get(sample))
    defect = _defects(surface)
    curved = np.argsort(-np.abs(defect))[:12]
    assert np.abs(defect[curved]).min() > 0.05
    rays = _aimed_at(surface, curved, seed=2)
    # short enough to end in a face around the vertex, so the path there is straight
    rays = [(f, b, vec * 1.1 / 2.5, v) for f, b, vec, v in rays]
    ends, faces, _, ok = _walk(surface, rays)
    assert ok.all()
    sums = 2 * np.pi - defect
    for (f, b, vec, v), end, h in zip(rays, ends, faces, strict=True):
        vx = surface.vertices[v]
        start = b @ surface.vertices[surface.faces[f]]
        assert v in surface.faces[h]
        turned = _around(surface, v, f, start - vx, int(h), end - vx)
        assert turned == pytest.approx(sums[v] / 2, abs=1e-9)
        # the length past the vertex is kept
        assert np.linalg.norm(end - vx) == pytest.approx(0.1 / 1.1 * np.linalg.norm(vec), rel=1e-9)
        # potpourri3d passes the vertex on one side: the ray nudged either way turns by pi
        # there on one side and by the rest of the total angle on the other; the walk halves it
        if sums[v] <= np.pi:  # a sharp cone apex: one side cannot hold pi
            continue
        side = np.cross(surface.face_normals[f], vec)
        side *= 1e-8 * np.linalg.norm(vec) / np.linalg.norm(side)
        sp = tw.SurfacePoint(f, tuple(b))
        ends_pp = surface.closest(
            np.array([surface._trace_one(sp, vec + s * side) for s in (1, -1)])
        )
        pp = []
        for e, g in zip(ends_pp[0], ends_pp[1], strict=True):
            assert v in surface.faces[g]
            pp.append(_around(surface, v, f, start - vx, int(g), e - vx))
        assert sorted(pp) == pytest.approx(sorted([sums[v] - np.pi, np.pi]), abs=1e-6)
        assert turned == pytest.approx(np.mean(pp), abs=1e-6)


def test_rays_from_a_flat_vertex_agree_with_potpourri3d() -> None:
    """An origin snapped onto a (flat) vertex: rays every way out of it are walked too."""
    surface = tw.Surface(tw.samples.cylinder_grip())
    flat = np.flatnonzero(np.abs(_defects(surface)) < 1e-12)
    v = int(flat[len(flat) // 2])
    f = int(np.flatnonzero((surface.faces == v).any(axis=1))[0])
    bary = (surface.faces[f] == v).astype(np.float64)
    x, y, _ = surface.tangent_frame(tw.SurfacePoint(f, tuple(bary)))
    turns = np.radians(np.arange(0.0, 360.0, 7.0) + 0.5)  # off the grid's own directions
    vecs = 1.7 * (np.cos(turns)[:, None] * x + np.sin(turns)[:, None] * y)
    rays = [(f, bary, vec, v) for vec in vecs]
    ends, _, _, ok = _walk(surface, rays)
    assert ok.all()
    assert "tracer" not in surface.__dict__
    for vec, got in zip(vecs, ends, strict=True):
        want = surface._trace_one(tw.SurfacePoint(f, tuple(bary)), vec)
        assert np.linalg.norm(got - want) <= 1e-9 * np.linalg.norm(vec)
    # and a curved vertex (a rim's) is left to potpourri3d, when the ray leaves the face
    rim = int(np.argmax(np.abs(_defects(surface))))
    f = int(np.flatnonzero((surface.faces == rim).any(axis=1))[0])
    bary = (surface.faces[f] == rim).astype(np.float64)
    x, y, _ = surface.tangent_frame(tw.SurfacePoint(f, tuple(bary)))
    vecs = 1.7 * (np.cos(turns)[:, None] * x + np.sin(turns)[:, None] * y)
    _, _, _, ok = _walk(surface, [(f, bary, vec, rim) for vec in vecs])
    assert 0 < ok.sum() < len(ok)  # the rays into the face itself are walked, the rest not


def test_walk_tables_built_in_blocks_unfold_edges_isometrically(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The tables are built block by block: blocks that split the faces anywhere (a prime
    size, so every block edge falls inside a strip of neighbours) give the same tables as one
    block of all faces; and each hinge is an isometry that takes an edge's direction into
    the face across it (barycentric directions sum to 0 and keep their 3D length)."""
    from tabby_widget import walk_tables

    mesh = tw.samples.get("lampshade")  # irregular faces of many shapes
    monkeypatch.setattr(walk_tables, "BLOCK", 997)
    split = tw.Surface(mesh)._walk
    monkeypatch.setattr(walk_tables, "BLOCK", 10**9)
    whole = tw.Surface(mesh)._walk
    for a, b in zip(split, whole, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=True)
    s = tw.Surface(mesh)
    to_bary, hinge, slots = s._walk
    m = len(s.faces)
    rng = np.random.default_rng(3)
    f = rng.choice(m, size=200, replace=False)
    k = rng.integers(0, 3, size=200)
    tri = s.vertices[s.faces[f]]  # (n, 3, 3)
    direction = tri[np.arange(200), (k + 2) % 3] - tri[np.arange(200), (k + 1) % 3]
    db = np.einsum("nij,nj->ni", to_bary[f], direction)
    h = hinge[:, 3 * f + k].T.reshape(-1, 3, 3)
    moved = np.einsum("nij,nj->ni", h, db)
    g = s._across[f, k]
    inner = g >= 0
    g_or_f = np.where(inner, g, f)
    there = np.einsum("nij,ni->nj", s.vertices[s.faces[g_or_f]], moved)  # back to 3D
    assert np.abs(moved.sum(axis=1)).max() < 1e-9
    assert np.allclose(there[inner], direction[inner], rtol=0, atol=1e-9 * s.scale)
    ends = s.faces[f][np.arange(200)[:, None], (k[:, None] + [1, 2]) % 3]
    assert np.array_equal(s.faces[g_or_f][np.arange(200)[:, None], slots[:, 3 * f + k].T], ends)


def test_walk_tables_are_built_on_demand_and_equal_a_full_build(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A walk builds only the blocks of faces it reaches (a short ray: its start block
    and the blocks across its edges), walks exactly as with every block built, and
    blocks built on demand, in any order, equal a full build bit for bit."""
    from tabby_widget import walk_tables

    monkeypatch.setattr(walk_tables, "BLOCK", 257)
    mesh = tw.samples.get("lampshade")
    full = tw.Surface(mesh)
    tables_full = full._walk
    lazy = tw.Surface(mesh)
    tables = lazy._walk_tables
    m = len(lazy.faces)
    rng = np.random.default_rng(11)
    f = rng.choice(m, size=6, replace=False)
    bary = rng.dirichlet([3.0, 3.0, 3.0], size=6)
    x, y, _ = lazy.tangent_frames(f, np.zeros(6))
    vecs = 3.0 * float(np.mean(lazy.mesh.edges_unique_length)) * (x + 0.5 * y)
    got = lazy._trace_many(f, bary, vecs)
    built = tables._has_hinge.sum()
    assert 0 < built < len(tables._has_hinge) // 2  # a few blocks, not the mesh
    want = full._trace_many(f, bary, vecs)
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a, b)
    tables.complete()
    assert tables.built
    for a, b in zip(lazy._walk, tables_full, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
