"""Bodies that touch: split where they meet, then keep the copies a hair apart.

CAD exports (OpenSCAD, Tinkercad, many others) write solids whose bodies share an edge
(an edge used by four triangles) or a single vertex. Every slicer prints them, but they
are not 2-manifold, so nothing downstream can work on them as they are.

:func:`split_touching` cuts such a mesh into closed bodies with ``igl.split_nonmanifold``
(or refuses, naming the place, when what hangs on a non-manifold edge encloses no volume:
a fin or a dangling sheet). The bodies are then united with manifold3d by the caller;
where the union still touches itself it keeps two coincident copies of the contact,
which any file format would merge again. :func:`separate_touching` moves each copy a
tiny distance away from the other, towards its own neighbours (:data:`SEPARATION` of
the part's size, far below a printer's resolution), so that the solid is a true
2-manifold that survives a float32 STL round trip.
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np
import trimesh

from .errors import MeshError

#: How far (as a fraction of the part's bounding-box diagonal) each touching copy moves.
SEPARATION = 1e-4
#: ... but at most this, in mesh units (10 um when the mesh is in mm).
MAX_SEPARATION = 0.01
#: The separation is at least this many float32 steps at the part's largest coordinate
#: (measured: 1e-7 of the size, about one step, is the least a float32 STL keeps apart).
MIN_FLOAT32_STEPS = 64
#: Faces per block where per-face work is written out (temporaries stay in cache).
_BLOCK = 8192


def nonmanifold_edges(faces: np.ndarray) -> int:
    """How many edges of ``faces (m, 3) int`` are used by more than two triangles."""
    f = np.asarray(faces, dtype=np.int64)
    edges = np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    keys = np.sort(edges[:, 0] * (int(f.max()) + 1) + edges[:, 1])
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1], True])
    return int((np.diff(starts) > 2).sum())


@dataclass(frozen=True)
class EdgeCensus:
    """How the edges of a triangle mesh are shared (see :func:`edge_census`)."""

    nonmanifold: int  # edges used by more than two triangles
    open: int  # edges used by one triangle
    consistent: bool  # every edge of two triangles runs opposite ways in them

    @property
    def closed(self) -> bool:
        """Every edge in exactly two triangles (trimesh's ``is_watertight``)."""
        return self.nonmanifold == 0 and self.open == 0


def edge_census(faces: np.ndarray) -> EdgeCensus:
    """Count open and non-manifold edges of ``faces (m, 3) int`` and check the winding.

    One sort of the ``3 m`` half-edges answers what trimesh's ``is_watertight`` and
    ``is_winding_consistent`` and :func:`nonmanifold_edges` would each sort for.
    """
    return _edge_groups(np.asarray(faces, dtype=np.int64))[0]


def face_adjacency(faces: np.ndarray) -> tuple[EdgeCensus, np.ndarray, np.ndarray]:
    """:func:`edge_census`, and trimesh's face adjacency of ``faces (m, 3) int``, from one sort.

    Returns
    -------
    census : EdgeCensus
    adjacency : (k, 2) int64
      Pairs of faces sharing an edge that no other face uses, smaller face first, in the
      order of trimesh's ``grouping.group_rows`` (by the larger vertex of the edge, then
      the smaller: the order of its packed row keys while vertex numbers are below
      ``2**31 - 1``); a face using an edge twice (a repeated vertex) is not its own
      neighbour. ``Trimesh.face_adjacency``, bit for bit.
    edges : (k, 2) int64
      The shared edges, smaller vertex first: ``Trimesh.face_adjacency_edges``.
    """
    f = np.asarray(faces, dtype=np.int64)
    census, bits, key, a, b = _edge_groups(f)
    adjacency = np.column_stack((a, b))
    edges = np.column_stack((key & ((1 << bits) - 1), key >> bits))
    keep = a != b
    if not keep.all():
        adjacency, edges = adjacency[keep], edges[keep]
    return census, adjacency, edges


def _edge_groups(f: np.ndarray) -> tuple[EdgeCensus, int, np.ndarray, np.ndarray, np.ndarray]:
    """Sort the half-edges of ``f (m, 3) int64`` by edge, and read the census off the runs.

    Returns the census and, for each edge used by exactly two half-edges, its key
    ``larger vertex << bits | smaller`` and its two faces, smaller first (``(k,)`` int64
    arrays; ``bits`` is returned too).

    Each half-edge is packed into one ``uint64`` (edge key, face, whether it runs from
    the smaller vertex), so one in-place sort orders them by edge, then face; a mesh too
    large to pack (about 2M faces on one closed body) takes a stable argsort of the keys
    instead, which gives the same groups in the same order.
    """
    m = len(f)
    if m == 0:
        empty = np.zeros(0, dtype=np.int64)
        return EdgeCensus(0, 0, True), 1, empty, empty, empty
    if f.min() < 0 or f.max() >= 2**31 - 1:  # an edge key must fit in an int64
        raise ValueError(
            f"vertex numbers must be from 0 to {2**31 - 2:,}, got {int(f.min()):,} to {int(f.max()):,}"
        )
    bits = max(int(f.max()).bit_length(), 1)  # per vertex number in an edge key
    shift = max(m - 1, 1).bit_length() + 1  # the face and the direction below the key
    if 2 * bits + shift <= 64:
        packed = _sorted_half_edges(f, bits, shift)
        closed = _closed_pairs(packed, shift)
        if closed is not None:
            return closed[0], bits, *closed[1:]
        key = (packed >> np.uint64(shift)).view(np.int64)
        low = np.uint64((1 << shift) - 1)

        def face_and_direction(at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            below = (packed[at] & low).view(np.int64)
            return below >> 1, (below & 1).astype(bool)

    else:
        a, b = f.ravel(), f[:, [1, 2, 0]].ravel()
        keys = (np.maximum(a, b) << bits) | np.minimum(a, b)
        order = np.argsort(keys, kind="stable")
        key = keys[order]

        def face_and_direction(at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            half = order[at]
            return half // 3, a[half] < b[half]

    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1], True])
    counts = np.diff(starts)
    pair = starts[:-1][counts == 2]
    face_a, forward_a = face_and_direction(pair)
    face_b, forward_b = face_and_direction(pair + 1)
    census = EdgeCensus(
        nonmanifold=int((counts > 2).sum()),
        open=int((counts == 1).sum()),
        consistent=bool((forward_a != forward_b).all()),
    )
    return census, bits, key[pair], face_a, face_b


def _sorted_half_edges(f: np.ndarray, bits: int, shift: int) -> np.ndarray:
    """``(3 m,)`` uint64 ``key << shift | face << 1 | forward`` of every half-edge, sorted.

    Written by blocks of faces (``key = larger vertex << bits | smaller``, ``forward``:
    the half-edge runs from the smaller vertex) and sorted in place: by edge, then face.
    """
    m = len(f)
    packed = np.empty((m, 3), dtype=np.uint64)
    rows = np.arange(_BLOCK, dtype=np.uint64)[:, None] << np.uint64(1)
    for s in range(0, m, _BLOCK):
        a = f[s : s + _BLOCK]
        b = a[:, [1, 2, 0]]
        k = np.maximum(a, b) << bits
        k |= np.minimum(a, b)
        out = packed[s : s + _BLOCK]
        np.left_shift(k.view(np.uint64), np.uint64(shift), out=out)
        out |= rows[: len(a)] + np.uint64(2 * s)
        out |= a < b
    flat = packed.reshape(-1)
    flat.sort()
    return flat


def _closed_pairs(
    packed: np.ndarray, shift: int
) -> tuple[EdgeCensus, np.ndarray, np.ndarray, np.ndarray] | None:
    """What :func:`_edge_groups` returns when every edge has exactly two half-edges.

    Then they are the sorted ``packed``'s positions ``(0, 1), (2, 3), ...``: each pair
    shares its key and the next pair's key is larger. None when that is not so.
    """
    first, second = packed[0::2], packed[1::2]
    key = first >> np.uint64(shift)
    if len(packed) % 2 or not np.array_equal(key, second >> np.uint64(shift)):
        return None
    if not (key[1:] > key[:-1]).all():
        return None
    consistent = bool(((first ^ second) & np.uint64(1)).all())  # opposite directions
    face = np.uint64((1 << (shift - 1)) - 1)
    face_a = ((first >> np.uint64(1)) & face).view(np.int64)
    face_b = ((second >> np.uint64(1)) & face).view(np.int64)
    return EdgeCensus(0, 0, consistent), key.view(np.int64), face_a, face_b


def pinched_vertices(faces: np.ndarray) -> int:
    """How many vertices of ``faces (m, 3) int`` join separate fans of triangles."""
    f = np.ascontiguousarray(faces, dtype=np.int64)
    used = np.zeros(int(f.max()) + 1, dtype=bool)
    used[f.ravel()] = True
    return int((~igl.is_vertex_manifold(f) & used).sum())


def back_to_back(faces: np.ndarray) -> np.ndarray:
    """Mask ``(m,) bool`` of triangles that come in pairs with opposite winding.

    Two bodies that touch face to face, exported as one mesh, share those faces: each
    triangle appears once per body, wound each way. Both copies are inside the united
    solid (a wall of no thickness) and go; a triangle repeated with the same winding is
    a plain duplicate and is left to the duplicate-face repair.
    """
    f = np.asarray(faces, dtype=np.int64)
    drop = np.zeros(len(f), dtype=bool)
    key = np.sort(f, axis=1)
    order = np.lexsort(key.T[::-1])
    same = np.all(key[order[1:]] == key[order[:-1]], axis=1)
    if not same.any():
        return drop
    # keep runs of exactly two equal triangles
    before = np.r_[False, same[:-1]]
    after = np.r_[same[1:], False]
    first = np.flatnonzero(same & ~before & ~after)
    pairs = np.column_stack([order[first], order[first + 1]])
    # rotate each triangle so that its smallest index comes first; the winding is then
    # told by the index that follows it
    lowest = np.argmin(f, axis=1)
    follower = f[np.arange(len(f)), (lowest + 1) % 3]
    opposite = follower[pairs[:, 0]] != follower[pairs[:, 1]]
    drop[pairs[opposite].ravel()] = True
    return drop


def split_touching(mesh: trimesh.Trimesh, name: str, report: list[str]) -> list[trimesh.Trimesh]:
    """The closed bodies of a mesh whose bodies touch at edges or vertices.

    Parameters
    ----------
    mesh : trimesh.Trimesh
      Vertices merged, with some edges used by more than two triangles or some
      vertices where separate fans of triangles meet.

    Raises
    ------
    MeshError
      When a piece is open after the split (a fin or a dangling sheet: triangles with no
      volume on either side), naming a coordinate where it is.
    """
    v = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    edges, vertices = nonmanifold_edges(f), pinched_vertices(f)
    sv, sf, _ = igl.split_nonmanifold(v, f)
    pieces = trimesh.Trimesh(sv, sf, process=False).split(only_watertight=False)
    scale = float(mesh.scale)
    for piece in pieces:
        if not piece.is_watertight:
            _refuse_fin(piece, name, scale)
    parts = []
    if edges:
        parts.append(f"{edges} edge{'s' * (edges != 1)} shared by more than two triangles")
    if vertices:
        parts.append(
            f"{vertices} vertex{'es' * (vertices != 1)} where the surface touches itself at a point"
        )
    report.append(f"split {' and '.join(parts)}: {len(pieces)} piece{'s' * (len(pieces) != 1)}")
    with np.errstate(invalid="ignore", divide="ignore"):  # flat pieces have no centre
        volumes = np.array([abs(p.volume) for p in pieces])
    flat = [p for p, vol in zip(pieces, volumes, strict=True) if vol <= 1e-9 * scale**3]
    solid = [p for p, vol in zip(pieces, volumes, strict=True) if vol > 1e-9 * scale**3]
    if flat:
        walls = _inside(flat, solid)
        for piece, inside in zip(flat, walls, strict=True):
            if not inside:
                _refuse_fin(piece, name, scale)
        n = sum(len(p.faces) for p in flat)
        report.append(
            f"removed {n} triangles of inner walls (bodies touching face to face, their "
            f"shared faces enclosing no volume)"
        )
        pieces = solid
    return list(pieces)


def _inside(flat: list[trimesh.Trimesh], solid: list[trimesh.Trimesh]) -> list[bool]:
    """For each zero-volume piece, whether all its triangle centres are inside ``solid``."""
    if not solid:
        return [False] * len(flat)
    v = np.vstack([p.vertices for p in solid])
    offsets = np.cumsum([0] + [len(p.vertices) for p in solid[:-1]])
    f = np.vstack([p.faces + o for p, o in zip(solid, offsets, strict=True)])
    body = trimesh.Trimesh(v, f, process=False)
    trimesh.repair.fix_normals(body, multibody=True)
    return [bool(body.contains(p.triangles_center).all()) for p in flat]


def _refuse_fin(piece: trimesh.Trimesh, name: str, scale: float) -> None:
    """Refuse ``piece`` (open, or closed with no volume), naming a place on its problem."""
    if piece.is_watertight:
        refuse_fin(len(piece.faces), piece.triangles_center[0], name, scale)
    edges = np.sort(piece.edges, axis=1)
    _, first, counts = np.unique(edges, axis=0, return_index=True, return_counts=True)
    if (counts == 1).any():
        where = piece.vertices[edges[first[counts == 1][0]]].mean(axis=0)
        refuse_fin(len(piece.faces), where, name, scale)
    where = piece.vertices[edges[first[counts > 2][0]]].mean(axis=0)
    raise MeshError(
        f"{name} is not a manifold solid: {int((counts > 2).sum())} edges are still shared by "
        f"more than two triangles after splitting its bodies apart, at ({_at(where, scale)}). "
        f"Fix or remesh it in your modelling tool."
    )


def _at(where: np.ndarray, scale: float) -> str:
    """A coordinate for messages, to about four significant digits of the part's size."""
    digits = max(0, 3 - int(np.floor(np.log10(max(scale, 1e-300)))))
    return ", ".join(f"{c:.{digits}f}" for c in where)


def refuse_fin(count: int, where: np.ndarray, name: str, scale: float) -> None:
    """Raise :class:`MeshError`: ``count`` triangles with no volume on either side, at ``where``."""
    raise MeshError(
        f"{name} is not a solid: it has {count} triangle{'s' * (count != 1)} with no volume "
        f"on either side (a fin or a dangling sheet) at ({_at(where, scale)}). Delete them in "
        f"your modelling tool and load it again."
    )


def separate_touching(mesh: trimesh.Trimesh, name: str, report: list[str]) -> trimesh.Trimesh:
    """``mesh`` with coincident copies of vertices moved apart, each into its own body.

    A vertex whose float32 position equals another's is moved by ``d`` towards the mean
    of its own neighbours (its fan of triangles is a wedge; the other copy's wedge lies
    on the other side, so the copies move apart whichever way the union paired the
    triangles: bodies kept apart shrink by ``d`` at the contact, bodies the union joined
    get a neck ``2 d`` thick), where ``d`` is :data:`SEPARATION` of the bounding-box
    diagonal, at most :data:`MAX_SEPARATION` and a quarter of the shortest edge at a
    moved vertex, and at least :data:`MIN_FLOAT32_STEPS` float32 steps at the largest
    coordinate.

    Returns
    -------
    mesh : trimesh.Trimesh
      ``mesh`` itself when nothing touches, else a new mesh.

    Raises
    ------
    MeshError
      If the edges at the contact are too short to move along, or the moved solid would
      still not read back as a closed 2-manifold from float32.
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    shared, places = coincident(v)
    if not places:
        return mesh
    scale = float(mesh.scale)
    step = float(np.spacing(np.float32(np.abs(v).max())))
    least = MIN_FLOAT32_STEPS * step
    which = np.flatnonzero(shared)
    # never more than a quarter of the shortest edge at a moved vertex, so that no
    # triangle next to the contact can fold over
    edges = np.asarray(mesh.edges_unique)
    touched = shared[edges].any(axis=1)
    shortest = float(np.linalg.norm(np.diff(v[edges[touched]], axis=1), axis=2).min())
    distance = max(min(SEPARATION * scale, MAX_SEPARATION, 0.25 * shortest), least)
    moved = v.copy()
    moved[which] += distance * _apart(mesh, which)
    out = trimesh.Trimesh(moved, np.asarray(mesh.faces), process=False)
    if distance > 0.25 * shortest or not float32_round_trip_ok(out):
        raise MeshError(
            f"{name}: its bodies touch at {places} places and could not be "
            f"separated safely (features near the contact are smaller than {distance:.2g})"
        )
    report.append(
        f"separated touching bodies at {places} place{'s' * (places != 1)}: moved "
        f"{int(shared.sum())} vertices {distance:.2g} apart "
        f"({distance / scale:.0e} of the part's size)"
    )
    return out


def coincident(v: np.ndarray) -> tuple[np.ndarray, int]:
    """Vertices of ``v (n, 3)`` whose float32 position another vertex shares.

    Returns
    -------
    shared : (n,) bool
    places : int
      How many distinct positions are shared.
    """
    bits = np.ascontiguousarray(v, dtype=np.float32).view(np.uint32).reshape(-1, 3)
    order = np.lexsort(bits.T[::-1])
    same = np.all(bits[order[1:]] == bits[order[:-1]], axis=1)
    shared = np.zeros(len(v), dtype=bool)
    shared[order[1:][same]] = True
    shared[order[:-1][same]] = True
    starts = same & ~np.r_[False, same[:-1]]
    return shared, int(starts.sum())


def _apart(mesh: trimesh.Trimesh, which: np.ndarray) -> np.ndarray:
    """Unit directions ``(len(which), 3)`` from vertices ``which`` to their neighbours' mean.

    Falls back to the inward vertex normal where the neighbours' mean is the vertex
    itself (a flat fan).
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    edges = np.asarray(mesh.edges_unique)
    pick = np.zeros(len(v), dtype=bool)
    pick[which] = True
    total = np.zeros_like(v)
    count = np.zeros(len(v))
    for a, b in ((0, 1), (1, 0)):
        rows = pick[edges[:, a]]
        np.add.at(total, edges[rows, a], v[edges[rows, b]])
        np.add.at(count, edges[rows, a], 1.0)
    direction = total[which] / np.maximum(count[which], 1.0)[:, None] - v[which]
    length = np.linalg.norm(direction, axis=1)
    flat = length <= 1e-9 * float(mesh.scale)
    direction[flat] = -np.asarray(mesh.vertex_normals)[which[flat]]
    length[flat] = 1.0
    return direction / length[:, None]


def float32_round_trip_ok(mesh: trimesh.Trimesh) -> bool:
    """Whether ``mesh`` stays a closed, consistently wound volume with float32 vertices.

    This is what a binary STL or a slicer sees: positions rounded to float32 and equal
    positions merged.
    """
    v32 = np.asarray(mesh.vertices, dtype=np.float32).astype(np.float64)
    back = trimesh.Trimesh(v32, np.asarray(mesh.faces), process=False)
    back.merge_vertices()
    if len(back.vertices) != len(mesh.vertices):
        return False
    if not (back.is_watertight and back.is_winding_consistent and back.volume > 0):
        return False
    return not (~igl.is_vertex_manifold(np.asarray(back.faces, dtype=np.int64))).any()
