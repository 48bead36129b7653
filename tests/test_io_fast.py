"""prepare's clean-solid path gives what its general path gives, bit for bit.

Every mesh is prepared twice: as ``prepare`` does it (the clean path where it applies)
and with the clean path switched off (the repairs of the general path). The two must
agree on the mesh arrays, the report, the error, and every trimesh cache left on the
result (face adjacency, normals, areas, bounds).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np
import pytest
import trimesh
from real_parts import (
    boxes_sharing_a_face,
    boxes_sharing_a_vertex,
    boxes_sharing_an_edge,
    chess_piece,
    joined,
    with_fin,
)

import tabby_widget as tw
from tabby_widget import clean, io, touching
from tabby_widget.errors import MeshError
from tabby_widget.touching import face_adjacency


def _general(mesh: trimesh.Trimesh, monkeypatch: pytest.MonkeyPatch) -> tuple:
    with monkeypatch.context() as patch:
        patch.setattr(io, "clean_solid", lambda v, f: None)
        return _outcome(mesh)


def _outcome(mesh: trimesh.Trimesh) -> tuple:
    """Everything a caller can see of ``prepare(mesh)``: the report, the arrays and the
    trimesh caches left on the result (each checked to be what trimesh computes afresh
    on those arrays), or the error."""
    try:
        out, report = io.prepare(mesh, name="part")
    except MeshError as e:
        return ("error", str(e))
    cache = {k: _frozen(v) for k, v in out._cache.cache.items()}
    fresh = trimesh.Trimesh(out.vertices.copy(), out.faces.copy(), process=False)
    for key, value in cache.items():
        assert _frozen(getattr(fresh, key)) == value, key
    return (report, _frozen(np.asarray(out.vertices)), _frozen(np.asarray(out.faces)), cache)


def _agree(fast: tuple, general: tuple) -> bool:
    """The same error, or the same report and arrays and every cache entry the general path
    leaves, bit for bit (the clean path may leave more: bounds after a repair, the face
    adjacency after a winding fix)."""
    if fast[0] == "error" or general[0] == "error":
        return fast == general
    kept = {k: v for k, v in fast[3].items() if k in general[3]}
    return fast[:3] == general[:3] and kept == general[3]


def _frozen(value: object) -> object:
    """``value`` compared by its bits (arrays: dtype, shape and bytes, also inside a
    dataclass such as trimesh's MassProperties)."""
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.flags.writeable, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return tuple(_frozen(getattr(value, f.name)) for f in dataclasses.fields(value))
    return value


def _takes_clean_path(mesh: trimesh.Trimesh) -> bool:
    v, f = np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
    return clean.clean_solid(v, f) is not None


def _grip() -> trimesh.Trimesh:
    return tw.samples.cylinder_grip(resolution=2.0)


def _box() -> trimesh.Trimesh:
    return trimesh.creation.box(extents=(3.0, 4.0, 5.0))


def _with(mesh: trimesh.Trimesh, v: np.ndarray | None = None, f: np.ndarray | None = None):
    return trimesh.Trimesh(
        mesh.vertices if v is None else v, mesh.faces if f is None else f, process=False
    )


def _shuffled() -> trimesh.Trimesh:
    """The grip with its vertices and faces renumbered at random (clean, another order)."""
    m = _grip()
    rng = np.random.default_rng(3)
    new = rng.permutation(len(m.vertices))
    v = np.empty_like(m.vertices)
    v[new] = m.vertices
    return _with(m, v, new[m.faces][rng.permutation(len(m.faces))])


def _jittered() -> trimesh.Trimesh:
    """The grip with every vertex moved at random by about 1 um (rounding of every kind)."""
    m = _grip()
    return _with(m, m.vertices + np.random.default_rng(5).normal(scale=1e-3, size=m.vertices.shape))


def _near_duplicate_vertex() -> trimesh.Trimesh:
    """An extra copy of a vertex 1e-10 away, used by one face: merged onto the grid point."""
    m = _grip()
    v = np.vstack([m.vertices, m.vertices[m.faces[0, 0]] + 1e-10])
    f = m.faces.copy()
    f[0, 0] = len(m.vertices)
    return _with(m, v, f)


def _unused_vertex() -> trimesh.Trimesh:
    m = _box()
    return _with(m, np.vstack([m.vertices, [[9.0, 9.0, 9.0]]]))


def _degenerate_face() -> trimesh.Trimesh:
    """A sliver: a face whose third vertex is on the line of the other two, added on top."""
    m = _grip()
    a, b = m.faces[0, :2]
    v = np.vstack([m.vertices, (m.vertices[a] + m.vertices[b]) / 2.0])
    return _with(m, v, np.vstack([m.faces, [[a, b, len(m.vertices)]]]))


def _repeated_index_face() -> trimesh.Trimesh:
    m = _grip()
    return _with(m, f=np.vstack([m.faces, [[m.faces[5, 0], m.faces[5, 0], m.faces[5, 1]]]]))


def _duplicate_face() -> trimesh.Trimesh:
    m = _grip()
    return _with(m, f=np.vstack([m.faces, m.faces[7:8]]))


def _back_to_back_face() -> trimesh.Trimesh:
    m = _grip()
    return _with(m, f=np.vstack([m.faces, m.faces[7:8, ::-1]]))


def _one_face_flipped() -> trimesh.Trimesh:
    m = _grip()
    f = m.faces.copy()
    f[11] = f[11, ::-1]
    return _with(m, f=f)


def _inside_out() -> trimesh.Trimesh:
    m = _grip()
    return _with(m, f=m.faces[:, ::-1])


def _two_bodies() -> trimesh.Trimesh:
    a = _box()
    b = trimesh.creation.icosphere(subdivisions=2).apply_translation([10.0, 0.0, 0.0])
    return joined([a, b])


def _cavity() -> trimesh.Trimesh:
    outer = trimesh.creation.icosphere(subdivisions=2, radius=5.0)
    inner = trimesh.creation.icosphere(subdivisions=1, radius=2.0)
    return joined([outer, inner])


def _hole() -> trimesh.Trimesh:
    m = _grip()
    return _with(m, f=m.faces[1:])


def _big_hole() -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=3)
    return _with(m, f=m.faces[m.triangles_center[:, 2] < 0.5])


def _pillow() -> trimesh.Trimesh:
    """Two faces on the same three vertices, wound each way: closed, but no volume."""
    return trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 1]], process=False)


def _box_and_pillow() -> trimesh.Trimesh:
    return joined([_box(), _pillow()])


def _soup() -> trimesh.Trimesh:
    """The grip as an STL triangle soup: three vertices of its own per face."""
    m = _grip()
    return trimesh.Trimesh(
        m.triangles.reshape(-1, 3), np.arange(3 * len(m.faces)).reshape(-1, 3), process=False
    )


def _pinched() -> trimesh.Trimesh:
    """Two cubes meeting at a corner, numbered as one vertex there (a pinch)."""
    m = boxes_sharing_a_vertex().mesh.copy()
    m.merge_vertices()
    return m


CLEAN: dict[str, Callable[[], trimesh.Trimesh]] = {
    **{name: functools.partial(tw.samples.get, name) for name in tw.samples.names()},
    "box": _box,
    "box far away": lambda: _box().apply_translation([1e6, -2e6, 3e5]),
    "tiny icosphere": lambda: trimesh.creation.icosphere(subdivisions=3, radius=1e-4),
    # half its cross products too short to normalise: zero normals there, as trimesh does
    "sub-micron chess head": lambda: tw.samples.get("chess_head").apply_scale(6.25e-7),
    "shuffled grip": _shuffled,
    "jittered grip": _jittered,
}

DIRTY: dict[str, Callable[[], trimesh.Trimesh]] = {
    "near-duplicate vertex": _near_duplicate_vertex,
    "unused vertex": _unused_vertex,
    "sliver face": _degenerate_face,
    "face repeating a vertex": _repeated_index_face,
    "duplicate face": _duplicate_face,
    "back-to-back face": _back_to_back_face,
    "one face flipped": _one_face_flipped,
    "inside out": _inside_out,
    "two bodies": _two_bodies,
    "cavity": _cavity,
    "one face missing": _hole,
    "open dome": _big_hole,
    "pillow": _pillow,
    "box and pillow": _box_and_pillow,
    "triangle soup": _soup,
    "shared edge": lambda: boxes_sharing_an_edge().mesh,
    "shared vertex": lambda: boxes_sharing_a_vertex().mesh,
    "pinched": _pinched,
    "shared face": lambda: boxes_sharing_a_face(same_triangles=True).mesh,
    "chess piece": lambda: chess_piece().mesh,
    "fin": with_fin,
}


@pytest.mark.parametrize("make", CLEAN.values(), ids=CLEAN.keys())
def test_a_clean_solid_takes_the_clean_path_to_the_same_result(
    make: Callable[[], trimesh.Trimesh], monkeypatch: pytest.MonkeyPatch
) -> None:
    mesh = make()
    assert _takes_clean_path(mesh)
    fast = _outcome(mesh)
    assert fast[0] == []
    assert _agree(fast, _general(mesh, monkeypatch))


@pytest.mark.parametrize("make", DIRTY.values(), ids=DIRTY.keys())
def test_a_mesh_with_something_to_repair_is_repaired_as_before(
    make: Callable[[], trimesh.Trimesh], monkeypatch: pytest.MonkeyPatch
) -> None:
    mesh = make()
    assert not _takes_clean_path(mesh)
    assert _agree(_outcome(mesh), _general(mesh, monkeypatch))


def test_the_blocks_do_not_change_a_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    mesh = tw.samples.get("blob")
    whole = _outcome(mesh)
    for block in (1, 7, 13, 4096):
        monkeypatch.setattr(clean, "BLOCK", block)
        assert _outcome(mesh) == whole
        assert io.signed_volume(mesh) == pytest.approx(mesh.volume, rel=1e-12)


def test_the_result_shares_no_memory_with_the_input() -> None:
    mesh = _box()
    out, _ = io.prepare(mesh)
    assert not np.shares_memory(out.vertices, mesh.vertices)
    assert not np.shares_memory(out.faces, mesh.faces)
    before = out.vertices.copy()
    mesh.vertices[0] += 1.0
    assert np.array_equal(out.vertices, before)


@pytest.mark.parametrize(
    "rows",
    [
        [[0.0, 0.0, 0.0], [-0.0, 0.0, 0.0]],  # the same grid point
        [[1.0, 2.0, 3.0], [1.0 + 4e-9, 2.0, 3.0]],  # rounds onto the same 1e-8 step
    ],
)
def test_rows_on_one_grid_point_are_not_distinct(rows: list[list[float]]) -> None:
    assert not clean._distinct_on_merge_grid(np.array(rows))
    assert clean._distinct_on_merge_grid(np.array([rows[0], [1.0, 2.0, 3.0 + 2e-8]]))


@pytest.mark.parametrize(
    "make",
    [_grip, _shuffled, _hole, _big_hole, _one_face_flipped, lambda: boxes_sharing_an_edge().mesh],
    ids=["grip", "shuffled", "one face missing", "open dome", "one face flipped", "shared edge"],
)
def test_face_adjacency_is_trimesh_s(make: Callable[[], trimesh.Trimesh]) -> None:
    mesh = make()
    mesh.merge_vertices()
    _, adjacency, edges = face_adjacency(mesh.faces)
    assert adjacency.dtype == mesh.face_adjacency.dtype
    assert np.array_equal(adjacency, mesh.face_adjacency)
    assert np.array_equal(edges, mesh.face_adjacency_edges)


@pytest.mark.parametrize("offset", [0, 2**30], ids=["packed sort", "argsort"])
@pytest.mark.parametrize(
    "faces",
    [
        lambda: _shuffled().faces,
        lambda: _hole().faces,
        lambda: boxes_sharing_an_edge().mesh.faces,
        lambda: np.vstack([_box().faces, [[0, 0, 1], [2, 2, 2]]]),  # faces meeting themselves
    ],
    ids=["shuffled", "one face missing", "unmerged", "repeated vertices"],
)
def test_both_sorts_give_trimesh_s_adjacency(
    faces: Callable[[], np.ndarray], offset: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    f = np.asarray(faces(), dtype=np.int64)
    watertight = trimesh.Trimesh(np.zeros((int(f.max()) + 1, 3)), f, process=False).is_watertight
    if offset:  # vertex numbers past 2**30 leave no room to pack a half-edge in 64 bits
        f = f + offset
        monkeypatch.setattr(touching, "_sorted_half_edges", None)
    census, adjacency, edges = face_adjacency(f)
    expected, expected_edges = trimesh.graph.face_adjacency(f, return_edges=True)
    assert np.array_equal(adjacency, expected) and np.array_equal(edges, expected_edges)
    assert census.closed == watertight


def test_faces_too_small_to_normalise_get_zero_normals_as_in_trimesh() -> None:
    mesh = CLEAN["sub-micron chess head"]()
    out, _ = io.prepare(mesh)
    zero = int((~np.asarray(out.face_normals).any(axis=1)).sum())
    assert 0 < zero < len(out.faces)
    assert np.array_equal(out.face_normals, trimesh.Trimesh(out.vertices, out.faces).face_normals)


@pytest.mark.parametrize(
    "make",
    [_grip, lambda: tw.samples.get("animal"), _degenerate_face, _repeated_index_face],
    ids=["grip", "animal", "sliver face", "face repeating a vertex"],
)
def test_the_degenerate_mask_is_trimesh_s(make: Callable[[], trimesh.Trimesh]) -> None:
    mesh = make()
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    box = trimesh.triangles.extents(mesh.triangles, mesh.area_faces)
    # the smallest nonzero side (that face goes), the median (half go), prepare's height
    for height in (float(box[box > 0].min()), float(np.median(box)), 1e-12 * float(mesh.scale)):
        expected = trimesh.triangles.nondegenerate(mesh.triangles, mesh.area_faces, height)
        assert np.array_equal(clean.nondegenerate(v, f, height), expected)
        assert expected.any() and (height == 1e-12 * float(mesh.scale) or not expected.all())


@pytest.mark.parametrize("make", [_grip, lambda: tw.samples.get("animal")], ids=["grip", "animal"])
def test_the_written_out_face_arithmetic_is_trimesh_s(make: Callable[[], trimesh.Trimesh]) -> None:
    mesh = make()
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    centre = (v.min(axis=0) + v.max(axis=0)) / 2.0
    box = trimesh.triangles.extents(mesh.triangles, mesh.area_faces)
    at = float(box.min())  # the lowest side of a face's box: degenerate at exactly that height
    assert not trimesh.triangles.nondegenerate(mesh.triangles, mesh.area_faces, at).all()
    assert clean._face_geometry(v, f, centre, at) is None
    below = float(np.nextafter(at, 0.0))
    assert trimesh.triangles.nondegenerate(mesh.triangles, mesh.area_faces, below).all()
    geometry = clean._face_geometry(v, f, centre, below)
    assert geometry is not None
    crosses, areas, volume = geometry
    assert crosses.tobytes() == mesh.triangles_cross.tobytes()
    assert areas.tobytes() == mesh.area_faces.tobytes()
    assert volume == io.signed_volume(mesh)


def _stl_soup() -> trimesh.Trimesh:
    """The blob as a binary STL reads: float32 corners, three vertices per face."""
    tri = tw.samples.get("blob").triangles.astype(np.float32).astype(np.float64)
    return trimesh.Trimesh(
        tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3), process=False
    )


@pytest.mark.parametrize(
    ("make", "repair"),
    [
        (_soup, "merged "),
        (_stl_soup, "merged "),
        (_near_duplicate_vertex, "merged 1 duplicate vertices"),
        (_unused_vertex, "merged 1 duplicate vertices"),
        (_duplicate_face, "dropped 1 degenerate or duplicate faces"),
        (_degenerate_face, "dropped 1 degenerate or duplicate faces"),
        (_repeated_index_face, "dropped 1 degenerate or duplicate faces"),
    ],
    ids=[
        "soup",
        "STL soup",
        "near-duplicate vertex",
        "unused vertex",
        "duplicate face",
        "sliver face",
        "face repeating a vertex",
    ],
)
def test_what_is_clean_once_repaired_takes_the_clean_path_after_the_repair(
    make: Callable[[], trimesh.Trimesh], repair: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    mesh = make()
    calls: list[bool] = []

    def spy(v: np.ndarray, f: np.ndarray) -> trimesh.Trimesh | None:
        out = clean.clean_solid(v, f)
        calls.append(out is not None)
        return out

    with monkeypatch.context() as patch:
        patch.setattr(io, "clean_solid", spy)
        fast = _outcome(mesh)
    assert calls == [False, True]
    assert len(fast[0]) == 1 and fast[0][0].startswith(repair)
    assert _agree(fast, _general(mesh, monkeypatch))


@pytest.mark.parametrize("collide", [False, True], ids=["keys", "every key equal"])
@pytest.mark.parametrize(
    "make",
    [_soup, _stl_soup, _near_duplicate_vertex, _unused_vertex, _grip, _shuffled],
    ids=["soup", "STL soup", "near-duplicate vertex", "unused vertex", "grip", "shuffled"],
)
def test_merge_vertices_is_trimesh_s(
    make: Callable[[], trimesh.Trimesh], collide: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    mesh = make()
    if collide:  # every point gets key 0: the comparison finds the collision, trimesh merges
        real = clean._grid_keys

        def colliding(v: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
            real(v, points)  # the grid points are still written
            return np.zeros(len(v), dtype=np.uint64)

        monkeypatch.setattr(clean, "_grid_keys", colliding)
    ours = _with(mesh)
    clean.merge_vertices(ours)
    theirs = _with(mesh)
    theirs.merge_vertices(merge_tex=True, merge_norm=True)
    assert _frozen(np.asarray(ours.vertices)) == _frozen(np.asarray(theirs.vertices))
    assert _frozen(np.asarray(ours.faces)) == _frozen(np.asarray(theirs.faces))
