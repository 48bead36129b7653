"""The clean-solid path of :func:`tabby_widget.io.prepare`.

Most parts (every sample, a CAD export of one body) are already closed, consistently
wound, outward solids with merged vertices: each of ``prepare``'s repairs finds nothing
to do, yet at 1M faces the general path spends about 1.5 s finding that out (trimesh
sorting float rows to merge vertices, sorting face rows for duplicates, computing
degenerate faces and the face adjacency on whole-mesh temporaries).

:func:`clean_solid` tests, exactly, the conditions under which every step of the general
path leaves the mesh as it is, and then returns what that path returns: the same arrays
and the same trimesh caches, bit for bit (``tests/test_io_fast.py`` compares the two).
Per-face arithmetic runs on blocks of :data:`BLOCK` faces through trimesh's own
functions (row by row, so a block's result is the whole array's), which keeps the
temporaries in cache and off fresh pages.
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
    crosses = np.empty((m, 3))
    areas = np.empty(m)
    height = 1e-12 * max(float(mesh.scale), 1e-300)  # drop_degenerate_faces' threshold
    for s in range(0, m, BLOCK):
        tri = v[f[s : s + BLOCK]]
        c = trimesh.triangles.cross(tri)
        a = trimesh.triangles.area(crosses=c)
        if not trimesh.triangles.nondegenerate(tri, areas=a, height=height).all():
            return None
        crosses[s : s + BLOCK] = c
        areas[s : s + BLOCK] = a
    census, adjacency, edges = face_adjacency(f)
    if not (census.closed and census.consistent) or (2 * n - m) % 4 == 2:
        return None
    labels = trimesh.graph.connected_component_labels(adjacency, node_count=m)
    if labels.max() != 0:
        return None
    if not signed_volume(mesh) > 0:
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
    x, y, z = (np.ascontiguousarray(v[:, k]) for k in range(3))
    det = np.empty(len(f))
    for s in range(0, len(f), BLOCK):
        g = f[s : s + BLOCK]
        (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = (
            (c[g[:, 0]], c[g[:, 1]], c[g[:, 2]]) for c in (x, y, z)
        )
        # a . (b x c), coordinate arrays (np.cross on (m, 3) rows is several times slower)
        det[s : s + BLOCK] = (
            x0 * (y1 * z2 - z1 * y2) + y0 * (z1 * x2 - x1 * z2) + z0 * (x1 * y2 - y1 * x2)
        )
    return float(det.sum()) / 6.0


def _distinct_on_merge_grid(v: np.ndarray) -> bool:
    """Whether no two rows of ``v (n, 3)`` round to the same point of trimesh's merge grid.

    The grid points are ``merge_vertices``' own integers (``round(v * 10**digits)``); a
    64-bit key mixes each row's three, and distinct keys mean distinct rows. Equal keys
    (a duplicate, or rarely a collision) answer False.
    """
    scale = 10 ** trimesh.util.decimal_to_digits(trimesh.tol.merge)
    keys = np.empty(len(v), dtype=np.uint64)
    for s in range(0, len(v), BLOCK):
        q = (v[s : s + BLOCK] * scale).round().astype(np.int64).view(np.uint64)
        k = q[:, 0] * _MIX[0]
        k += q[:, 1]
        k *= _MIX[1]
        k += q[:, 2]
        keys[s : s + BLOCK] = k
    keys.sort()
    return not bool((keys[1:] == keys[:-1]).any())


def _face_normals(crosses: np.ndarray) -> np.ndarray:
    """``(m, 3)`` what ``Trimesh.face_normals`` computes from its ``triangles_cross``:
    unit normals, zero rows where a cross product is too small to normalise."""
    normals, valid = trimesh.triangles.normals(crosses=crosses)
    if valid.all():
        return normals
    padded = np.zeros((len(crosses), 3), dtype=np.float64)
    padded[valid] = normals
    return padded
