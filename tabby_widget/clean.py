"""The fast paths of :func:`tabby_widget.io.prepare`: a clean solid, and the vertex merge.

Most parts (every sample, a CAD export of one body, an STL soup once its vertices are
merged) are already closed, consistently wound, outward solids: each of ``prepare``'s
repairs finds nothing to do, yet at 1M faces the general path spent about 1.5 s finding
that out (trimesh sorting float rows to merge vertices, face rows for duplicates, the
edges for the face adjacency, and computing degenerate faces on whole-mesh temporaries).

:func:`clean_solid` tests, exactly, the conditions under which every step of the general
path leaves the mesh as it is, and then returns what that path returns: the same arrays
and the same trimesh caches, bit for bit. :func:`merge_vertices` is trimesh's vertex
merge, bit for bit, from 64-bit keys. Per-face arithmetic is trimesh's and numpy's,
operation for operation, on blocks of :data:`BLOCK` faces, which keeps the temporaries
in cache and off fresh pages. ``tests/test_io_fast.py`` compares both paths on clean and
dirty meshes.
"""

from __future__ import annotations

import numpy as np
import trimesh

from .touching import face_adjacency

#: Faces (or vertices) per block of per-row arithmetic: its temporaries stay in cache.
BLOCK = 8192

#: Odd 64-bit multipliers mixing a vertex's three grid coordinates into one key.
_MIX = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F))


def clean_solid(v: np.ndarray, f: np.ndarray) -> trimesh.Trimesh | None:
    """What :func:`~tabby_widget.io.prepare` returns for a mesh it need not repair, or None.

    Parameters
    ----------
    v : (n, 3) float64
      Finite vertices, already checked by ``prepare``.
    f : (m, 3) int64
      Faces with indices in ``[0, n)``, ``m >= 1``.

    Returns
    -------
    mesh : trimesh.Trimesh or None
      A new mesh (copies of ``v`` and ``f``) with the caches ``prepare`` leaves, when
      the general path would change nothing; None when it would (or might: a hash
      collision among vertices), and ``prepare`` then takes that path.

    Notes
    -----
    Each test stands for a step of the general path that then does nothing:

    - every vertex is used and no two round to the same point of trimesh's merge grid
      (``tol.merge``): ``merge_vertices`` keeps every vertex in its order, and
      ``remove_unreferenced_vertices`` removes none;
    - no face is degenerate by the test ``drop_degenerate_faces`` applies (which also
      catches a face repeating a vertex: its area is exactly zero);
    - every edge is in exactly two faces, wound opposite ways, the Euler characteristic
      is even (no pinch detected) and the faces form one edge-connected body of more
      than two faces: then no two faces share their three vertices (they would share
      all three edges, so nothing else could touch them: a body of two faces), so
      ``back_to_back`` and ``unique_faces`` find nothing, no hole is filled, nothing is
      split;
    - the signed volume is positive: the winding is not flipped.
    """
    n, m = len(v), len(f)
    if n >= 2**31 - 1 or m <= 2:  # trimesh compares larger vertex numbers another way
        return None
    used = np.zeros(n, dtype=bool)
    used[f] = True
    if not used.all() or not _distinct_on_merge_grid(v):
        return None
    mesh = trimesh.Trimesh(v.copy(), f.copy(), process=False)
    v, f = mesh.vertices.view(np.ndarray), mesh.faces.view(np.ndarray)
    # Trimesh.bounds' own reductions (over the used vertices: all of them), shared with
    # the signed volume's centre; extents and scale then come from trimesh
    low, high = v.min(axis=0), v.max(axis=0)
    mesh._cache["referenced_vertices"] = used
    mesh._cache["bounds"] = np.array([low, high])
    height = 1e-12 * max(float(mesh.scale), 1e-300)  # drop_degenerate_faces' threshold
    geometry = _face_geometry(v, f, (low + high) / 2.0, height)
    if geometry is None:
        return None
    crosses, areas, volume = geometry
    if not volume > 0:
        return None
    census, adjacency, edges = face_adjacency(f)
    if not (census.closed and census.consistent) or (2 * n - m) % 4 == 2:
        return None
    labels = trimesh.graph.connected_component_labels(adjacency, node_count=m)
    if labels.max() != 0:
        return None
    mesh._cache["face_adjacency"] = adjacency
    mesh._cache["face_adjacency_edges"] = edges
    mesh._cache["area_faces"] = areas
    mesh._cache["face_normals"] = _face_normals(crosses)
    return mesh


def signed_volume(mesh: trimesh.Trimesh) -> float:
    """The volume enclosed by a closed mesh, negative when it is wound inside out.

    The sum of signed tetrahedra to the bounding box centre: only the volume, where
    ``mesh.volume`` integrates every mass property (inertia included) to get it. The
    tetrahedra are computed by blocks of faces and summed as one array (numpy's pairwise
    sum), so the result does not depend on the block size.
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    if len(f) == 0:
        return 0.0
    v = v - (v.min(axis=0) + v.max(axis=0)) / 2.0
    cols = [np.ascontiguousarray(v[:, k]) for k in range(3)]
    det = np.empty(len(f))
    for s in range(0, len(f), BLOCK):
        g = f[s : s + BLOCK]
        det[s : s + BLOCK] = _tetrahedra(*[(c[g[:, 0]], c[g[:, 1]], c[g[:, 2]]) for c in cols])
    return float(det.sum()) / 6.0


Corners = tuple[np.ndarray, np.ndarray, np.ndarray]


def _tetrahedra(x: Corners, y: Corners, z: Corners) -> np.ndarray:
    """Six times the signed volumes of the tetrahedra (origin, corners) of a block of faces.

    ``a . (b x c)`` from each coordinate of the three corners (``x = (x0, x1, x2)``, ...)
    as arrays: ``np.cross`` on ``(m, 3)`` rows is several times slower.
    """
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = x, y, z
    return x0 * (y1 * z2 - z1 * y2) + y0 * (z1 * x2 - x1 * z2) + z0 * (x1 * y2 - y1 * x2)


def nondegenerate(v: np.ndarray, f: np.ndarray, height: float) -> np.ndarray:
    """``(m,) bool``: ``trimesh.triangles.nondegenerate`` of the faces ``f (m, 3)`` of ``v``.

    What ``Trimesh.nondegenerate_faces(height)`` answers, bit for bit, by blocks of faces
    (:func:`_block_geometry`), without its ``(m, 3, 3)`` and ``(m, 3)`` temporaries.
    """
    cols = [np.ascontiguousarray(v[:, k]) for k in range(3)]
    ok = np.empty(len(f), dtype=bool)
    for s in range(0, len(f), BLOCK):
        ok[s : s + BLOCK] = _block_geometry(cols, f[s : s + BLOCK], height)[2]
    return ok


def _face_geometry(
    v: np.ndarray, f: np.ndarray, centre: np.ndarray, height: float
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The per-face numbers of the general path, or None at the first degenerate face.

    Parameters
    ----------
    v : (n, 3) float64
    f : (m, 3) int64
    centre : (3,) float64
      The bounding box centre, :func:`signed_volume`'s origin.
    height : float
      The degenerate test's (see :func:`_block_geometry`).

    Returns
    -------
    crosses : (m, 3) float64
      ``Trimesh.triangles_cross``: ``(p1 - p0) x (p2 - p1)``.
    areas : (m,) float64
      ``Trimesh.area_faces``.
    volume : float
      :func:`signed_volume`.
    """
    cols = [np.ascontiguousarray(v[:, k]) for k in range(3)]
    m = len(f)
    crosses = np.empty((m, 3))
    areas = np.empty(m)
    det = np.empty(m)
    for s in range(0, m, BLOCK):
        corners, (cx, cy, cz), ok, area = _block_geometry(cols, f[s : s + BLOCK], height)
        if not ok.all():
            return None
        crosses[s : s + BLOCK, 0] = cx
        crosses[s : s + BLOCK, 1] = cy
        crosses[s : s + BLOCK, 2] = cz
        areas[s : s + BLOCK] = area
        x, y, z = (
            (c0 - o, c1 - o, c2 - o) for (c0, c1, c2), o in zip(corners, centre, strict=True)
        )
        det[s : s + BLOCK] = _tetrahedra(x, y, z)
    return crosses, areas, float(det.sum()) / 6.0


def _block_geometry(
    cols: list[np.ndarray], g: np.ndarray, height: float
) -> tuple[list[Corners], Corners, np.ndarray, np.ndarray]:
    """Corners, cross products, the degenerate test and areas of the faces ``g (b, 3)``.

    Parameters
    ----------
    cols : list of three (n,) float64
      The vertices' x, y and z.
    g : (b, 3) int64
    height : float
      A face is degenerate when a side of its 2D bounding box (twice its area over the
      edge from corner 0 to 1, or to 2) is at most this, or that edge is at most
      ``tol.merge`` long: the test of ``trimesh.triangles.nondegenerate``.

    Returns
    -------
    corners : ``[(x0, x1, x2), (y0, y1, y2), (z0, z1, z2)]``, each (b,)
    cross : ``(cx, cy, cz)``, each (b,): ``trimesh.triangles.cross``, ``(p1 - p0) x (p2 - p1)``
    ok : (b,) bool
      Not degenerate.
    area : (b,) float64
      ``trimesh.triangles.area``.

    The arithmetic is trimesh's and numpy's, operation for operation (``np.cross``'s
    products, row sums of three squares from the left, ``** 0.5`` as ``sqrt``), written
    out on coordinate columns: the same numbers bit for bit (``tests/test_io_fast.py``)
    in a fraction of the time of trimesh's functions, whose row reductions and masked
    writes on three columns are slow.
    """
    corners = [(c[g[:, 0]], c[g[:, 1]], c[g[:, 2]]) for c in cols]
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = corners
    ux, uy, uz = x1 - x0, y1 - y0, z1 - z0
    wx, wy, wz = x2 - x1, y2 - y1, z2 - z1
    cross = (uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx)
    cx, cy, cz = cross
    area = np.sqrt(cx * cx + cy * cy + cz * cz) / 2.0
    ax, ay, az = x2 - x0, y2 - y0, z2 - z0
    side_u = np.sqrt(ux * ux + uy * uy + uz * uz)
    side_a = np.sqrt(ax * ax + ay * ay + az * az)
    tol = trimesh.tol.merge
    ok = (side_u > tol) & (side_a > tol)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero edge failed its length test
        ok &= area * 2 / side_u > height
        ok &= area * 2 / side_a > height
    return corners, cross, ok, area


def _distinct_on_merge_grid(v: np.ndarray) -> bool:
    """Whether no two rows of ``v (n, 3)`` round to the same point of trimesh's merge grid.

    Distinct keys (:func:`_grid_keys`) mean distinct grid points; equal keys (a
    duplicate, or rarely a collision) answer False.
    """
    keys = _grid_keys(v)
    keys.sort()
    return not bool((keys[1:] == keys[:-1]).any())


def _grid_keys(v: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
    """``(n,)`` uint64 keys of the points of trimesh's merge grid that ``v (n, 3)`` rounds to.

    The grid points are ``merge_vertices``' own integers, ``round(v * 10**digits)`` for
    ``tol.merge``; a 64-bit key mixes each row's three (equal points, equal keys). With
    ``points`` (``(n, 3)`` int64) the grid points are written there too.
    """
    scale = 10 ** trimesh.util.decimal_to_digits(trimesh.tol.merge)
    keys = np.empty(len(v), dtype=np.uint64)
    for s in range(0, len(v), BLOCK):
        p = (v[s : s + BLOCK] * scale).round().astype(np.int64)
        if points is not None:
            points[s : s + BLOCK] = p
        q = p.view(np.uint64)
        k = q[:, 0] * _MIX[0]
        k += q[:, 1]
        k *= _MIX[1]
        k += q[:, 2]
        keys[s : s + BLOCK] = k
    return keys


def merge_vertices(mesh: trimesh.Trimesh) -> None:
    """``mesh.merge_vertices(merge_tex=True, merge_norm=True)``, in place, in less time.

    trimesh finds the used vertices that round to the same grid point by sorting the
    points as 24-byte rows (1.6 s for an STL soup of 1M faces); here a 64-bit key per
    point is sorted, every point is compared with the first use of its key (a collision:
    trimesh merges), and the same ``mask`` and ``inverse`` as trimesh's (vertices kept in
    the order of their first use, each used vertex mapped to the first use of its point)
    go to ``Trimesh.update_vertices``, so the mesh is trimesh's, bit for bit.
    """
    v, f = mesh.vertices.view(np.ndarray), mesh.faces.view(np.ndarray)
    if len(v) == 0:
        return
    used = np.ones(len(v), dtype=bool)
    if len(f):
        used[:] = False
        used[f] = True
    every = bool(used.all())
    rows = np.arange(len(v)) if every else np.flatnonzero(used)
    points = np.empty((len(rows), 3), dtype=np.int64)
    keys = _grid_keys(v if every else v[rows], points)
    order = np.argsort(keys)  # any order within a key: the first use is found below
    keys = keys[order]
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    del keys
    first = np.minimum.reduceat(order, starts)  # the first use of each key
    first_of = np.empty(len(rows), dtype=np.int64)
    first_of[order] = np.repeat(first, np.diff(np.r_[starts, len(order)]))
    del order
    for s in range(0, len(rows), BLOCK):
        if not np.array_equal(points[s : s + BLOCK], points[first_of[s : s + BLOCK]]):
            mesh.merge_vertices(merge_tex=True, merge_norm=True)  # two points share a key
            return
    kept = np.zeros(len(rows), dtype=bool)
    kept[first] = True
    rank = np.cumsum(kept) - 1  # a first use's place among the kept vertices
    if every:
        inverse = rank[first_of]
    else:  # unused vertices map to 0, as in trimesh
        inverse = np.zeros(len(v), dtype=np.int64)
        inverse[used] = rank[first_of]
    mesh.update_vertices(mask=rows[np.flatnonzero(kept)], inverse=inverse)


def _face_normals(crosses: np.ndarray) -> np.ndarray:
    """``(m, 3)``: what ``Trimesh.face_normals`` makes of its ``triangles_cross``.

    ``trimesh.util.unitize`` by blocks, without its five ``(m, 3)`` temporaries: each
    row's numbers are its own (the length is a BLAS dot of the row's three squares with
    ones), the same as on the whole array (tests compare them with trimesh's); where some
    cross product is too small to normalise, the whole array as trimesh does it (zero
    rows there).
    """
    normals = np.empty_like(crosses)
    for s in range(0, len(crosses), BLOCK):
        unit, valid = trimesh.util.unitize(crosses[s : s + BLOCK], check_valid=True)
        if not valid.all():
            return _padded_normals(crosses)
        normals[s : s + BLOCK] = unit
    return normals


def _padded_normals(crosses: np.ndarray) -> np.ndarray:
    """``Trimesh.face_normals`` from ``triangles_cross`` when some rows cannot be
    normalised: unit normals, zero rows there."""
    normals, valid = trimesh.triangles.normals(crosses=crosses)
    padded = np.zeros((len(crosses), 3), dtype=np.float64)
    padded[valid] = normals
    return padded
