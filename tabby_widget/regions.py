"""Which faces a texture fills: semantic region selection.

When an element is dropped on a part, the designer means a *region*: the side of a
cylinder, not its caps; the flat top of a rounded box up to its fillets; the ball of a
chess pawn, not its neck. :class:`Region` is such a set of faces (immutable, hashable,
JSON-able) and :class:`RegionSelector` finds them.

A selector is built once per :class:`~tabby_widget.Surface` (:func:`selector` caches it)
and precomputes, in vectorised numpy / scipy.sparse, per *planar facet* (coplanar faces
joined across edges, so that a CAD export subdivided to a maximum edge length, whose
flat facets are fans of slivers, is seen as the CAD mesh it was; on other meshes a facet
is one face):

- crease edges: the angle between *bilaterally filtered* face normals (noise is smoothed,
  creases are kept) above :data:`SHARP_ANGLE`;
- a curvature magnitude per face, ``max(|k1|, |k2|)``: on clean and CAD meshes the
  normal-cycle estimate (dihedral angle times edge length, integrated over a face's
  neighbourhood, which stays exact for long thin CAD triangles); on noisy, scan-like
  meshes ``igl.principal_curvature`` (a quadric fit in a ball, robust to noise) on the
  mesh cut open along the creases, so that a fit never straddles one;
- :attr:`RegionSelector.labels`, a segmentation into candidate regions that the browser
  highlights under the cursor without asking Python (made on first use: a drop does not
  need it, and on a clean mesh the principal directions border refinement reads are
  fitted on first use too, at the border faces only).

A drop is then refined by one of two methods (``infer(seed, method=...)``):

``"grow"`` (the default)
    region growing from the seed face over face adjacency, stopped by crease edges and by
    faces whose curvature differs from the seed's by more than :data:`CURVATURE_RATIO`
    (fillets, handles, rims), followed by a border refinement that walks back out to
    where the surface really starts to bend (curvature estimates are blurred over a few
    faces): a face is added while its normal is the one predicted by bending on from
    the region at the seed's curvature, along principal directions fitted to the normals
    (so a cylinder's bend is told from its axis). Noise holes are filled.
``"harmonic"``
    the paper's harmonic field (Zheng & Tai 2010): a Laplace problem on the vertices of
    the mesh cut open along its creases (libigl's intrinsic-Delaunay cotangent
    Laplacian) with terminals held at 0 on highly distorted vertices (an angle deficit
    above :data:`DEFICIT_ANGLE`: cone tips, corners; or a curvature far from the
    drop's: the principal-curvature barrier that catches fillets, which have no angle
    deficit) and a unit source at the drop. The region is where the field, normalised to
    1 at the drop, is at least :data:`HARMONIC_THRESHOLD` (beyond a small gap in the
    barrier the field is attenuated; along a long thin region it decays too, so a strip
    much longer than wide is cut short); the same border refinement follows. The matrix is factored once per
    curvature level (the drop's curvature rounded to half octaves) and block of free
    vertices, on first use; a query is then one back-substitution. A terminal's pull on
    the field falls off with its distance from the drop, which is the cursor-distance
    weighting of terminals; weighting the constraints explicitly would need a
    factorisation per drop.

``"grow"`` is the default: on the labelled test set (``tests/region_shapes.py``, 18
shapes and variants) its worst area-weighted min(precision, recall) is 0.961 (near a
cone's tip) and its mean 0.996, against 0.203 and 0.952 for the harmonic field, which
decays along a band much longer than wide (the rim of a phone case); it also needs no
factorisation (the harmonic field's first drop at a new level costs one: about 1 s at
100k faces, 10 to 15 s at 1M) and its queries are faster. On the nine shapes triangulated
cleanly, as CAD strips, as those strips subdivided, and remeshed at another resolution
(``RETRIANGULATIONS``), its worst min(precision, recall), against the labels and against
each other triangulation, is 0.958.

Every query returns a new :class:`Region`; nothing is mutated.
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import igl
import numpy as np
import scipy.sparse as sp
import trimesh
from scipy.sparse import csgraph

from .errors import PlacementError, TabbyError
from .surface import Surface, SurfacePoint

__all__ = [
    "DEFAULT_METHOD",
    "METHODS",
    "Region",
    "RegionError",
    "RegionSelector",
    "selector",
    "warm",
]

#: Degrees between (filtered) normals of adjacent faces above which their edge is a crease.
SHARP_ANGLE = 30.0
#: Radians (sine) between the normals of adjacent faces below which they are one planar
#: facet: far below any bend a mesh resolves, above float32 rounding.
COPLANAR_ANGLE = 3e-4
#: A face belongs with the seed while its curvature is within this factor of the seed's.
CURVATURE_RATIO = 3.0
#: Curvatures below ``FLAT_CURVATURE / surface.scale`` (1/mm) count as flat.
FLAT_CURVATURE = 2.0
#: Area-weighted median angle (degrees) between raw and filtered normals above which a
#: mesh is treated as noisy (scan-like) and its curvature comes from quadric fits.
NOISE_ANGLE = 1.0
#: Degrees a face's normal may deviate, beyond what the seed's curvature explains, from
#: the nearest face of the grown region during border refinement (noise-free meshes).
BORDER_ANGLE = 0.5
#: Holes (face sets enclosed by a region and not bounded by creases) smaller than this
#: fraction of the region's area are filled.
HOLE_FRACTION = 0.01
#: Harmonic method: faces whose normalised field value is at least this are in. Low,
#: because the field of a point source decays along long regions (a mug's wall) and
#: beside CAD fillets, where the terminals sit one thin triangle from the border.
HARMONIC_THRESHOLD = 1e-4
#: Harmonic method: an angle deficit (radians) above this makes a vertex a terminal.
DEFICIT_ANGLE = 0.5
#: Inference methods, and the default.
METHODS = ("grow", "harmonic")
DEFAULT_METHOD = "grow"

#: Share of a facet's own turn (seed curvature times face size) tolerated in border
#: refinement.
_FACET_SHARE = 0.15
#: Rings of faces around the seed whose (area-weighted median) curvature is the seed's.
_SEED_RINGS = 3
#: Iterations of the bilateral normal filter.
_FILTER_ITERATIONS = 4
#: Range parameter of the bilateral filter, on ``1 - cos(angle)``.
_FILTER_RANGE = 0.2
#: Segmentation stops flooding once this fraction of the area has a label, after this
#: many floods, or once a flood labels less than :data:`_SPECK_AREA` with 90% of the
#: area labelled; leftover faces become connected-component segments.
_SEGMENT_AREA = 0.995
_SEGMENT_FLOODS = 96
#: ...at most this many faces times floods (16 floods at least).
_SEGMENT_WORK = 20_000_000
#: Segments smaller than this fraction of the total area are merged into a neighbour.
_SPECK_AREA = 1e-3


class RegionError(TabbyError):
    """A region is malformed, belongs to another mesh, or a region operation is invalid."""


# ====================================================================== Region


class Region:
    """An immutable set of faces of one mesh: the part of the surface a texture fills.

    Parameters
    ----------
    faces : (k,) int array-like, or (face_count,) bool mask
      Face indices (any order, repeats allowed) or a per-face mask.
    face_count : int
      Number of faces of the whole mesh.
    surface : Surface, optional
      The surface the region lies on; only used so that ``repr`` can show the area and
      topology. It is held weakly and plays no part in equality.

    Attributes
    ----------
    faces : (k,) int64
      Sorted, unique, read-only.
    face_count : int
    mask : (face_count,) bool
      Read-only.
    """

    __slots__ = ("__weakref__", "_cache", "_face_count", "_faces", "_hash", "_surface")

    def __init__(self, faces: Any, face_count: int, *, surface: Surface | None = None) -> None:
        if isinstance(face_count, (bool, np.bool_)) or not isinstance(
            face_count, (int, np.integer)
        ):
            raise RegionError(f"face_count must be an integer, got {face_count!r}")
        m = int(face_count)
        if m < 0:
            raise RegionError(f"face_count must be >= 0, got {m}")
        arr = np.asarray(faces)
        if arr.dtype == bool:
            if arr.shape != (m,):
                raise RegionError(
                    f"a face mask must have one entry per face ({m}), got shape {arr.shape}"
                )
            idx = np.flatnonzero(arr)
        else:
            arr = arr.reshape(-1) if arr.ndim == 0 else arr
            if arr.ndim != 1:
                raise RegionError(f"faces must be a 1-D list of indices, got shape {arr.shape}")
            if arr.size == 0:
                idx = np.zeros(0, dtype=np.int64)
            else:
                if not np.issubdtype(arr.dtype, np.integer):
                    raise RegionError(f"faces must be integers, got {arr.dtype} values")
                idx = np.unique(arr.astype(np.int64))
                if idx[0] < 0 or idx[-1] >= m:
                    bad = idx[0] if idx[0] < 0 else idx[-1]
                    raise RegionError(f"face {bad} is not on this mesh (it has {m} faces)")
        self._init(np.ascontiguousarray(idx, dtype=np.int64), m, surface)

    def _init(self, faces: np.ndarray, m: int, surface: Surface | None) -> None:
        faces.flags.writeable = False
        self._faces = faces
        self._face_count = m
        self._hash: int | None = None
        self._cache: dict[str, Any] = {}
        self._surface = weakref.ref(surface) if surface is not None else None

    @classmethod
    def _trusted(cls, faces: np.ndarray, m: int, surface: Surface | None = None) -> Region:
        """A region from already sorted, unique, in-range int64 indices (no checks)."""
        r = cls.__new__(cls)
        r._init(np.ascontiguousarray(faces, dtype=np.int64), m, surface)
        return r

    @classmethod
    def from_mask(cls, mask: Any, *, surface: Surface | None = None) -> Region:
        """The region of a ``(m,) bool`` per-face mask."""
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.ndim != 1:
            raise RegionError(
                f"a face mask must be a 1-D bool array, got {mask.dtype} {mask.shape}"
            )
        return cls._trusted(np.flatnonzero(mask), len(mask), surface)

    # ------------------------------------------------------------------ basics
    @property
    def faces(self) -> np.ndarray:
        """(k,) int64: sorted unique face indices (read-only)."""
        return self._faces

    @property
    def face_count(self) -> int:
        """Number of faces of the whole mesh."""
        return self._face_count

    @property
    def mask(self) -> np.ndarray:
        """(face_count,) bool: True on the region's faces (read-only)."""
        mask = self._cache.get("mask")
        if mask is None:
            mask = np.zeros(self._face_count, dtype=bool)
            mask[self._faces] = True
            mask.flags.writeable = False
            self._cache["mask"] = mask
        return mask

    @property
    def is_empty(self) -> bool:
        """True when the region has no faces."""
        return len(self._faces) == 0

    def contains(self, faces: Any) -> np.ndarray:
        """Whether each of ``faces`` is in the region.

        Parameters
        ----------
        faces : int or (n,) int array-like

        Returns
        -------
        (n,) bool  (a 0-d array for a single int)
        """
        idx = np.asarray(faces)
        if idx.size and not np.issubdtype(idx.dtype, np.integer):
            raise RegionError(f"faces must be integers, got {idx.dtype} values")
        idx = idx.astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= self._face_count):
            bad = idx.min() if idx.min() < 0 else idx.max()
            raise RegionError(f"face {bad} is not on this mesh (it has {self._face_count} faces)")
        return self.mask[idx]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Region):
            return NotImplemented
        return self._face_count == other._face_count and np.array_equal(self._faces, other._faces)

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash((self._face_count, self._faces.tobytes()))
        return self._hash

    def __reduce__(self) -> tuple[Any, ...]:
        return (Region, (np.array(self._faces), self._face_count))

    def __repr__(self) -> str:
        n = len(self._faces)
        surface = self._surface() if self._surface is not None else None
        if surface is None or len(surface.faces) != self._face_count:
            return f"<Region: {n:,} of {self._face_count:,} faces>"
        return f"<Region: {n:,} faces, {self.area(surface):,.1f} mm², {self.topology(surface)}>"

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """JSON-able and exact: ``{"face_count": m, "runs": [[start, length], ...]}``.

        ``runs`` run-length encode the sorted faces, so a region made of a few surface
        pieces stays a few numbers however fine the mesh.
        """
        f = self._faces
        if len(f) == 0:
            runs: list[list[int]] = []
        else:
            breaks = np.flatnonzero(np.diff(f) != 1) + 1
            starts = f[np.r_[0, breaks]]
            lengths = np.diff(np.r_[0, breaks, len(f)])
            runs = np.column_stack([starts, lengths]).tolist()
        return {"face_count": self._face_count, "runs": runs}

    @classmethod
    def from_dict(cls, d: Any) -> Region:
        """Inverse of :meth:`to_dict`; :class:`RegionError` if ``d`` is malformed."""
        if not isinstance(d, dict) or set(d) != {"face_count", "runs"}:
            raise RegionError(
                f"a saved region must be a JSON object with 'face_count' and 'runs', got {d!r:.80}"
            )
        m, runs = d["face_count"], d["runs"]
        if isinstance(m, bool) or not isinstance(m, int) or m < 0:
            raise RegionError(f"a saved region's face_count must be an integer >= 0, got {m!r}")
        if not isinstance(runs, list) or not all(
            isinstance(r, (list, tuple))
            and len(r) == 2
            and all(isinstance(x, int) and not isinstance(x, bool) for x in r)
            for r in runs
        ):
            raise RegionError("a saved region's runs must be a list of [start, length] integers")
        if not runs:
            return cls._trusted(np.zeros(0, dtype=np.int64), m)
        arr = np.asarray(runs, dtype=np.int64).reshape(-1, 2)
        starts, lengths = arr[:, 0], arr[:, 1]
        if (lengths <= 0).any() or starts.min() < 0 or (starts + lengths).max() > m:
            raise RegionError(f"a saved region's runs leave the mesh's {m} faces")
        total = int(lengths.sum())
        offsets = np.repeat(starts - np.r_[0, np.cumsum(lengths)[:-1]], lengths)
        faces = np.arange(total, dtype=np.int64) + offsets
        if (np.diff(faces) <= 0).any():
            faces = np.unique(faces)
        return cls._trusted(faces, m)

    # ------------------------------------------------------------------ geometry
    def _check(self, surface: Surface) -> None:
        if not isinstance(surface, Surface):
            raise RegionError(f"expected a tw.Surface, got {type(surface).__name__}")
        if len(surface.faces) != self._face_count:
            raise RegionError(
                f"this region is on a mesh of {self._face_count:,} faces, "
                f"not this surface of {len(surface.faces):,}"
            )

    def area(self, surface: Surface) -> float:
        """Total area of the region's faces on ``surface`` (mm²)."""
        self._check(surface)
        return float(surface.face_areas[self._faces].sum())

    def boundary_loops(self, surface: Surface) -> list[np.ndarray]:
        """Closed loops of vertex indices bounding the region.

        Each loop runs with the region on its left (seen from outside), starting anywhere;
        loops are ordered longest first. A closed region has none.

        Returns
        -------
        list of (k_i,) int64
        """
        self._check(surface)
        key = "loops"
        if key not in self._cache:
            self._cache[key] = _boundary_loops(surface.faces, self._faces, len(surface.vertices))
        return [loop.copy() for loop in self._cache[key]]

    def topology(self, surface: Surface) -> str:
        """``'disc'``, ``'band'`` (an annulus), ``'closed'`` or ``'other'``.

        ``'closed'``: a whole closed component of the mesh. ``'disc'``: connected, one
        boundary loop, Euler characteristic 1. ``'band'``: connected, two boundary loops,
        Euler characteristic 0 (the side of a cylinder). Anything else (several pieces,
        holes, handles, an empty region) is ``'other'``.
        """
        self._check(surface)
        if "topology" not in self._cache:
            self._cache["topology"] = self._topology(surface)
        return self._cache["topology"]

    def _topology(self, surface: Surface) -> str:
        f = self._faces
        if len(f) == 0:
            return "other"
        sub = surface.faces[f]
        pairs = surface.face_adjacency
        inside = self.mask[pairs[:, 0]] & self.mask[pairs[:, 1]]
        local = np.full(self._face_count, -1, dtype=np.int64)
        local[f] = np.arange(len(f))
        p = local[pairs[inside]]
        g = sp.coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(len(f), len(f)))
        if csgraph.connected_components(g, directed=False)[0] != 1:
            return "other"
        n_v = len(np.unique(sub))
        edges = np.sort(np.concatenate([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]]), axis=1)
        n_e = len(np.unique(edges[:, 0] * (int(sub.max()) + 1) + edges[:, 1]))
        chi = n_v - n_e + len(f)
        loops = len(self.boundary_loops(surface))
        if loops == 0:
            return "closed"
        if loops == 1 and chi == 1:
            return "disc"
        if loops == 2 and chi == 0:
            return "band"
        return "other"


def _boundary_loops(faces: np.ndarray, region: np.ndarray, n_vertices: int) -> list[np.ndarray]:
    """Boundary loops of the faces ``region`` of a closed, consistently wound mesh.

    A half-edge ``a -> b`` of a region face is on the boundary when its twin ``b -> a``
    (in the neighbouring face) is not in the region. Loops follow boundary half-edges
    head to tail; at a vertex where the region touches itself (two boundary half-edges
    leave it) the next one is found by turning around the vertex through region faces.
    """
    if len(region) == 0:
        return []
    tri = faces[region]
    a = tri.reshape(-1)
    b = tri[:, [1, 2, 0]].reshape(-1)
    n = np.int64(n_vertices)
    keys = a * n + b
    boundary = ~np.isin(b * n + a, keys)
    if not boundary.any():
        return []
    ha, hb = a[boundary], b[boundary]
    # half-edge lookup: key -> (position in the flat corner list)
    order = np.argsort(keys)
    sorted_keys = keys[order]

    def find(k: np.ndarray) -> np.ndarray:
        pos = np.searchsorted(sorted_keys, k)
        pos = np.minimum(pos, len(sorted_keys) - 1)
        hit = sorted_keys[pos] == k
        return np.where(hit, order[pos], -1)

    bpos = np.flatnonzero(boundary)  # flat corner index of each boundary half-edge
    # outgoing boundary half-edges per vertex
    starts_sorted = np.argsort(ha, kind="stable")
    counts = np.bincount(ha, minlength=n_vertices)
    first = np.full(n_vertices, -1, dtype=np.int64)
    uniq = np.flatnonzero(counts)
    first[uniq] = starts_sorted[np.searchsorted(ha[starts_sorted], uniq)]
    index_of_pos = np.full(len(a), -1, dtype=np.int64)
    index_of_pos[bpos] = np.arange(len(bpos))
    nxt = first[hb].copy()
    ambiguous = np.flatnonzero(counts[hb] > 1)
    for h in ambiguous.tolist():
        # turn around vertex v = hb[h] inside the region until a boundary half-edge leaves v
        pos = bpos[h]
        face, corner = divmod(int(pos), 3)
        out_pos = face * 3 + (corner + 1) % 3  # the half-edge leaving v in the same face
        for _ in range(len(a)):
            if boundary[out_pos]:
                break
            twin = int(find(np.array([b[out_pos] * n + a[out_pos]]))[0])
            tface, tcorner = divmod(twin, 3)
            out_pos = tface * 3 + (tcorner + 1) % 3
        nxt[h] = index_of_pos[out_pos]
    loops: list[np.ndarray] = []
    seen = np.zeros(len(ha), dtype=bool)
    for start in range(len(ha)):
        if seen[start]:
            continue
        loop = []
        h = start
        while not seen[h]:
            seen[h] = True
            loop.append(ha[h])
            h = int(nxt[h])
            if h < 0:
                break
        loops.append(np.asarray(loop, dtype=np.int64))
    loops.sort(key=len, reverse=True)
    return loops


# ====================================================================== face graph


class _FaceGraph:
    """Symmetric CSR structure of face adjacency, reused for every masked subgraph.

    Entry ``e`` of the CSR arrays is the directed edge ``rows[e] -> cols[e]`` of adjacency
    pair ``pair[e]``; masking nodes or pairs only filters these arrays (no sorting).
    """

    def __init__(self, pairs: np.ndarray, m: int) -> None:
        k = len(pairs)
        # int32 indices (what scipy.sparse uses below 2**31 entries) halve the memory
        # traffic of the per-query gathers and spare scipy a conversion per subgraph
        itype = np.int32 if max(2 * k, m) < 2**31 else np.int64
        pid = np.arange(k, dtype=itype)
        # scipy's COO -> CSR conversion orders the entries by (row, col) in linear time
        # (a counting sort by row, then each row's few columns): 2.5x faster than an
        # argsort of a (row, col) key; (row, col) is unique, so nothing is summed
        csr = sp.csr_matrix(
            (np.r_[pid, pid], (np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]])),
            shape=(m, m),
        )
        self.m = m
        self.indptr = csr.indptr.astype(itype, copy=False)
        self.cols = csr.indices.astype(itype, copy=False)
        self.pair = csr.data.astype(itype, copy=False)
        self.rows = np.repeat(np.arange(m, dtype=itype), np.diff(self.indptr))
        self.cols32 = self.cols
        self.every_row = bool(k) and bool((np.diff(self.indptr) > 0).all())

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """The (m, m) CSR matrix with ``data`` per entry."""
        return sp.csr_matrix((data, self.cols, self.indptr), shape=(self.m, self.m))

    def sub(self, keep: np.ndarray, pair_values: np.ndarray | None = None) -> sp.csr_matrix:
        """The CSR matrix of the entries where ``keep`` (per entry) is True.

        Entry values are 1, or ``pair_values`` of the entry's adjacency pair.
        """
        idx = np.flatnonzero(keep)
        if self.every_row:
            # entries are sorted by row: the running count of kept entries at each
            # row's end is the new row pointer
            kept = np.cumsum(keep, dtype=self.cols32.dtype)
            indptr = np.r_[kept.dtype.type(0), kept[self.indptr[1:] - 1]]
        else:
            counts = np.bincount(self.rows[idx], minlength=self.m)
            indptr = np.r_[0, np.cumsum(counts)].astype(self.cols32.dtype)
        vals = np.ones(len(idx)) if pair_values is None else pair_values[self.pair[idx]]
        return sp.csr_matrix((vals, self.cols32[idx], indptr), shape=(self.m, self.m), copy=False)


def _flood(graph: sp.csr_matrix, seed: int, m: int) -> np.ndarray:
    """(m,) bool: the faces reachable from ``seed`` in ``graph``."""
    mask = np.zeros(m, dtype=bool)
    mask[csgraph.breadth_first_order(graph, seed, directed=True, return_predecessors=False)] = True
    return mask


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    order = np.argsort(values)
    cw = np.cumsum(weights[order])
    return float(values[order][min(np.searchsorted(cw, cw[-1] / 2.0), len(order) - 1)])


# ====================================================================== features


@dataclass
class _Features:
    """What a selector precomputes once per mesh (see :func:`_features`)."""

    graph: _FaceGraph
    pairs: np.ndarray  # (k, 2) adjacent faces
    sharp: np.ndarray  # (k,) bool crease
    dist: np.ndarray  # (k,) centroid distance
    edge_len: np.ndarray  # (k,) shared edge length
    normals: np.ndarray  # (m, 3) normals compared during border refinement
    kappa: np.ndarray  # (m,) curvature magnitude, 1/mm
    of_face: np.ndarray  # (m,) planar facet of each face
    facet_basis: tuple[np.ndarray, np.ndarray]  # (count, 3) u and v of each facet
    centers: np.ndarray  # (m, 3) face centroids
    facet_size: np.ndarray  # (m,) size of each face's planar facet, mm
    flat: float  # curvatures below this are flat
    reach: float  # how far border refinement may walk, mm
    noisy: bool
    fit_radius: int  # igl ball radius (average edges) when noisy, else 0
    edges: np.ndarray  # (k, 2) shared edge of each pair, a -> b in the first face
    vertices: np.ndarray
    faces: np.ndarray
    _cut: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    #: (m, 3) every face's unit shape operator, when computed up front (noisy meshes)
    _shape: np.ndarray | None = None
    #: what the per-facet normal-gradient fit reads: facet pairs, centres, raw normals,
    #: which pairs are smooth, and the facet graph (see :meth:`shape_at`)
    _fit: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, _FaceGraph] | None = None
    _facet_shape: np.ndarray | None = None
    _facet_done: np.ndarray | None = None

    def basis_at(self, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(len(faces), 3)`` ``u`` and ``v`` tangent axes of ``faces``."""
        facets = self.of_face[faces]
        return self.facet_basis[0][facets], self.facet_basis[1][facets]

    def shape_at(self, faces: np.ndarray) -> np.ndarray:
        """``(len(faces), 3)`` unit shape operators of ``faces`` in their ``(u, v)`` basis.

        Border refinement reads them at a region's border faces only, so on a clean
        mesh they are fitted per facet on first use (:func:`_normal_gradient` of just
        those facets, the same sums in the same order as a fit of every facet), not for
        the whole mesh up front.
        """
        if self._shape is not None:
            return self._shape[faces]
        assert self._fit is not None
        facets = self.of_face[faces]
        pairs, centers, normals, smooth, fgraph = self._fit
        assert self._facet_shape is not None and self._facet_done is not None
        need = np.unique(facets[~self._facet_done[facets]])
        if len(need):
            starts = fgraph.indptr[need].astype(np.int64)
            counts = fgraph.indptr[need + 1] - starts
            entries = np.arange(int(counts.sum())) + np.repeat(
                starts - np.r_[0, np.cumsum(counts)[:-1]], counts
            )
            touching = np.unique(fgraph.pair[entries])
            kept = touching[smooth[touching]]
            u, v = self.facet_basis
            fitted = _normal_gradient(pairs, centers, normals, u, v, kept, rows=need)
            self._facet_shape[need] = _bending(fitted)[1]
            self._facet_done[need] = True  # after the values: a reader never sees zeros
        return self._facet_shape[facets]

    def cut(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The mesh cut open along its creases: ``(vertices, faces, original vertex)``."""
        if self._cut is None:
            self._cut = _cut_along(self.vertices, self.faces, self.pairs, self.edges, self.sharp)
        return self._cut


#: rows per block of the pairwise loops below: a block's gathered ``(b, 3)`` rows and
#: products stay in cache (at 1M faces, whole-array temporaries of 1.5M rows are fresh
#: pages every time, what most of the time went to)
_BLOCK = 1 << 13


def _pair_dots(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(len(a),)`` row dot products ``x[a[k]] . x[b[k]]`` of ``x`` ``(n, 3)``, by blocks.

    Gathered per coordinate from contiguous columns (1.8x faster than gathering rows)
    and summed as ``(x0 y0 + x2 y2) + x1 y1``: the order numpy 2's
    ``einsum("ij,ij->i", ...)`` adds three products in, so the result is the einsum's,
    bit for bit (``tests/test_regions_features.py`` checks it).
    """
    cx, cy, cz = (np.ascontiguousarray(x[:, c]) for c in range(3))
    out = np.empty(len(a))
    for s in range(0, len(a), _BLOCK):
        e = s + _BLOCK
        ia, ib = a[s:e], b[s:e]
        r = cx[ia] * cx[ib]
        r += cz[ia] * cz[ib]
        r += cy[ia] * cy[ib]
        out[s:e] = r
    return out


def _row_norms(x: np.ndarray) -> np.ndarray:
    """``(n,)`` lengths of the rows of ``x`` ``(n, 3)``.

    Written out on the columns, ``sqrt((x0 x0 + x1 x1) + x2 x2)``: the arithmetic of
    ``np.linalg.norm(x, axis=1)`` (a sequential reduce of the squares) at a fifth of its
    time.
    """
    r = x[:, 0] * x[:, 0]
    r += x[:, 1] * x[:, 1]
    r += x[:, 2] * x[:, 2]
    return np.sqrt(r, out=r)


def _pair_distances(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(len(a),)`` ``|x[a[k]] - x[b[k]]|`` of points ``x`` ``(n, 3)``, by blocks.

    The same arithmetic, row by row, as ``np.linalg.norm(x[a] - x[b], axis=1)``.
    """
    out = np.empty(len(a))
    for s in range(0, len(a), _BLOCK):
        e = s + _BLOCK
        out[s:e] = _row_norms(x[a[s:e]] - x[b[s:e]])
    return out


def _folded(normals: np.ndarray, a: np.ndarray, b: np.ndarray, angle: float) -> np.ndarray:
    """``(len(a),)`` bool: the angle between unit normals ``a[k]`` and ``b[k]`` (rows of
    ``normals`` ``(m, 3)``) is over ``angle`` radians, as ``Trimesh.face_adjacency_angles``
    decides it.

    Decided on the dot product (arccos is decreasing) and, within 1e-12 of
    ``cos(angle)``, where the order of the dot product's sum can tip it, by trimesh's own
    arithmetic (``arccos(clip(diagonal_dot))``): the very decision at a tenth of the
    time of every pair's arccos.
    """
    cos = _pair_dots(normals, a, b)
    out = cos < math.cos(angle)
    near = np.flatnonzero(np.abs(cos - math.cos(angle)) <= 1e-12)
    if len(near):
        dots = trimesh.util.diagonal_dot(normals[a[near]], normals[b[near]])
        out[near] = np.arccos(np.clip(dots, -1.0, 1.0)) > angle
    return out


def _oriented_edges(faces: np.ndarray, pairs: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The shared edge of each pair, as ``(a, b)`` with ``a -> b`` in the first face's winding.

    ``(k, 2)`` int, computed in cache-sized blocks of pairs.
    """
    out = np.empty_like(edges)
    for s in range(0, len(pairs), _BLOCK):
        eb = edges[s : s + _BLOCK]
        f0 = faces[pairs[s : s + _BLOCK, 0]]
        p0 = np.argmax(f0 == eb[:, :1], axis=1)
        p1 = np.argmax(f0 == eb[:, 1:], axis=1)
        out[s : s + _BLOCK] = np.where((p1 == (p0 + 1) % 3)[:, None], eb, eb[:, ::-1])
    return out


def _edge_vectors(verts: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(k,)`` lengths and ``(k, 3)`` unit directions of ``edges`` ``(k, 2)``, by blocks.

    Row by row the arithmetic of ``ev = verts[b] - verts[a]``, ``sqrt(ev . ev)``,
    ``ev / max(length, 1e-300)``.
    """
    k = len(edges)
    length, direction = np.empty(k), np.empty((k, 3))
    for s in range(0, k, _BLOCK):
        eb = edges[s : s + _BLOCK]
        ev = verts[eb[:, 1]] - verts[eb[:, 0]]
        lb = np.sqrt(np.einsum("ij,ij->i", ev, ev))
        length[s : s + _BLOCK] = lb
        np.divide(ev, np.maximum(lb, 1e-300)[:, None], out=direction[s : s + _BLOCK])
    return length, direction


@dataclass
class _Facets:
    """Planar facets: maximal sets of coplanar faces joined across edges.

    A CAD export subdivided to a maximum edge length (``trimesh.remesh.
    subdivide_to_size``) is the CAD mesh with extra vertices inside its flat facets;
    computed per facet, the curvature does not see those vertices. On a mesh without
    coplanar neighbours every facet is one face and nothing changes.
    """

    of_face: np.ndarray  # (m,) facet of each face
    count: int
    pairs: np.ndarray  # (kf, 2) adjacent facets
    of_pair: np.ndarray  # (k,) facet pair of each face pair, -1 inside a facet
    area: np.ndarray  # (count,)
    centers: np.ndarray  # (count, 3) area-weighted centroids
    normals: np.ndarray  # (count, 3)
    border: np.ndarray  # (kf,) length of the shared border
    #: (n_plain,) the face pair of each of the first ``n_plain`` facet pairs: two lone
    #: faces, whose facet centres are their face centres
    plain: np.ndarray


def _facets(
    pairs: np.ndarray, raw: np.ndarray, area: np.ndarray, centers: np.ndarray, edge_len: np.ndarray
) -> _Facets:
    """Group faces into planar facets (normals within :data:`COPLANAR_ANGLE`)."""
    m = len(raw)
    i, j = pairs[:, 0], pairs[:, 1]
    # the facets are few and most faces are their own: only coplanar faces are joined,
    # and only facet pairs that touch a joined facet need de-duplicating (a sort)
    same = _pair_dots(raw, i, j) > 1.0 - 0.5 * COPLANAR_ANGLE**2
    if not same.any():  # no coplanar neighbours: the facets are the faces
        count, of_face = m, np.arange(m, dtype=np.int64)
        f_pairs = pairs
        of_pair = np.arange(len(pairs), dtype=np.int64)
        inter = np.ones(len(pairs), dtype=bool)
        plain_pairs = of_pair
    else:
        si, sj = i[same], j[same]
        nodes, local = np.unique(np.r_[si, sj], return_inverse=True)
        k = len(si)
        g = sp.coo_matrix((np.ones(k), (local[:k], local[k:])), shape=(len(nodes), len(nodes)))
        joined, comp = csgraph.connected_components(g, directed=False)
        of_face = np.full(m, -1, dtype=np.int64)
        of_face[nodes] = comp  # joined facets first, then every other face its own
        alone = of_face < 0
        of_face[alone] = joined + np.arange(int(alone.sum()))
        count = joined + int(alone.sum())
        fi, fj = of_face[i], of_face[j]
        inter = fi != fj
        touch = inter & ((fi < joined) | (fj < joined))
        plain = inter & ~touch  # two lone faces share one edge: a facet pair of its own
        key = np.minimum(fi, fj)[touch] * count + np.maximum(fi, fj)[touch]
        uk, inv = np.unique(key, return_inverse=True)
        plain_pairs = np.flatnonzero(plain)
        n_plain = len(plain_pairs)
        f_pairs = np.empty((n_plain + len(uk), 2), dtype=np.int64)
        np.take(fi, plain_pairs, out=f_pairs[:n_plain, 0])
        np.take(fj, plain_pairs, out=f_pairs[:n_plain, 1])
        np.floor_divide(uk, count, out=f_pairs[n_plain:, 0])
        np.remainder(uk, count, out=f_pairs[n_plain:, 1])
        of_pair = np.full(len(pairs), -1, dtype=np.int64)
        of_pair[plain_pairs] = np.arange(n_plain)
        of_pair[touch] = n_plain + inv
    # a lone face is its own facet; joined facets average their faces by area
    if count == m:
        f_area, f_centers, f_normals = area.copy(), np.array(centers), np.array(raw)
    else:
        f_area, f_centers, f_normals = (
            np.empty(count),
            np.empty((count, 3)),
            np.empty((count, 3)),
        )
        lone = np.flatnonzero(of_face >= joined)  # in facet order: joined + arange
        np.take(area, lone, out=f_area[joined:])
        np.take(centers, lone, axis=0, out=f_centers[joined:])
        np.take(raw, lone, axis=0, out=f_normals[joined:])
        sub = of_face[nodes]
        a_sub = area[nodes]
        f_area[:joined] = np.bincount(sub, weights=a_sub, minlength=joined)
        for c in range(3):
            f_centers[:joined, c] = np.bincount(
                sub, weights=a_sub * centers[nodes, c], minlength=joined
            ) / np.maximum(f_area[:joined], 1e-300)
            f_normals[:joined, c] = np.bincount(
                sub, weights=a_sub * raw[nodes, c], minlength=joined
            )
        f_normals[:joined] /= np.maximum(
            np.linalg.norm(f_normals[:joined], axis=1, keepdims=True), 1e-300
        )
    return _Facets(
        of_face=of_face,
        count=count,
        pairs=f_pairs,
        of_pair=of_pair,
        area=f_area,
        centers=f_centers,
        normals=f_normals,
        border=np.bincount(of_pair[inter], weights=edge_len[inter], minlength=len(f_pairs)),
        plain=plain_pairs,
    )


def _facet_size(
    fac: _Facets, of: np.ndarray, pairs: np.ndarray, edge_len: np.ndarray
) -> np.ndarray:
    """(count,) how far each facet spans across, mm: ``sqrt(2 area)`` for one triangle
    (its size), at most ``2 area / perimeter`` for several (a strip's width)."""
    size = np.sqrt(2.0 * fac.area)
    faces_in = np.bincount(of, minlength=fac.count)
    inter = fac.of_pair >= 0
    perimeter = np.bincount(of[pairs[inter, 0]], weights=edge_len[inter], minlength=fac.count)
    perimeter += np.bincount(of[pairs[inter, 1]], weights=edge_len[inter], minlength=fac.count)
    several = (faces_in > 1) & (perimeter > 0)
    size[several] = np.minimum(size[several], 2.0 * fac.area[several] / perimeter[several])
    return size


def _features(surface: Surface) -> _Features:
    """Crease edges, filtered normals and a per-face curvature magnitude.

    Normals are filtered, creases found and curvature estimated per planar facet
    (:class:`_Facets`), then handed to the facet's faces.
    """
    mesh = surface.mesh
    faces, verts = surface.faces, surface.vertices
    m = len(faces)
    area = surface.face_areas
    pairs = surface.face_adjacency
    graph = _FaceGraph(pairs, m)
    i, j = pairs[:, 0], pairs[:, 1]
    e = _oriented_edges(faces, pairs, np.asarray(mesh.face_adjacency_edges, dtype=np.int64))
    edge_len, edge_dir = _edge_vectors(verts, e)
    centers = surface.face_centers
    dist = _pair_distances(centers, i, j)
    raw = surface.face_normals
    fac = _facets(pairs, raw, area, centers, edge_len)
    of = fac.of_face
    fgraph = graph if fac.count == m else _FaceGraph(fac.pairs, fac.count)
    fi, fj = fac.pairs[:, 0], fac.pairs[:, 1]
    f_area = fac.area
    # a facet pair of two lone faces is that face pair: its distance is known
    n_plain = len(fac.plain)
    f_dist = np.empty(len(fac.pairs))
    f_dist[:n_plain] = dist[fac.plain]
    f_dist[n_plain:] = _pair_distances(fac.centers, fi[n_plain:], fj[n_plain:])
    rho = float(np.median(fac.border)) if len(fac.border) else 1.0
    # spatial weight of a neighbour: large facets far away (CAD) barely mix
    w_space = np.exp(-((f_dist / max(rho, 1e-300)) ** 2))

    # bilateral normal filter (Zheng et al. 2011 style): averages noise, keeps creases.
    # Hand-written because no library filters face normals; it is a few sparse products.
    # A neighbouring facet weighs by its faces along the shared border (spatial weight
    # from their centroid distance), not by its whole area: a large flat facet must not
    # flatten the first faces of the fillet beside it.
    inter = fac.of_pair >= 0
    ki = np.flatnonzero(inter)
    w_face = np.exp(-((dist[ki] / max(rho, 1e-300)) ** 2))
    low = of[i[ki]] == fac.pairs[fac.of_pair[ki], 0]  # face i is in the pair's first facet
    kf = len(fac.pairs)
    into_first = np.bincount(
        fac.of_pair[ki], weights=w_face * area[np.where(low, j[ki], i[ki])], minlength=kf
    )
    into_second = np.bincount(
        fac.of_pair[ki], weights=w_face * area[np.where(low, i[ki], j[ki])], minlength=kf
    )
    into = np.where(
        fgraph.rows == fi[fgraph.pair], into_first[fgraph.pair], into_second[fgraph.pair]
    )
    n = fac.normals.copy()
    for _ in range(_FILTER_ITERATIONS):
        cos = _pair_dots(n, fi, fj)
        w = np.exp(-(1.0 - cos) / _FILTER_RANGE**2)
        acc = fgraph.matrix(w[fgraph.pair] * into) @ n
        acc += f_area[:, None] * n
        acc /= np.maximum(_row_norms(acc), 1e-300)[:, None]
        n = acc
    f_cos = np.clip(_pair_dots(n, fi, fj), -1.0, 1.0)
    f_sharp = f_cos < math.cos(math.radians(SHARP_ANGLE))
    # a fold of 75 degrees or more is a crease whatever the filter made of it
    sharp = _folded(raw, i, j, math.radians(75.0))
    sharp[inter] |= f_sharp[fac.of_pair[inter]]

    # the bend between two facets, once per facet pair: the sine of a face pair's bend is
    # the facet pair's normal cross product along the shared edge, signed by which
    # side face i is on; inside a facet, and across creases, nothing bends
    sin = np.empty(len(ki))
    for s in range(0, len(ki), _BLOCK):
        kb = ki[s : s + _BLOCK]
        pb = fac.of_pair[kb]
        axis = np.cross(n[fi[pb]], n[fj[pb]])
        np.einsum("ij,ij->i", axis, edge_dir[kb], out=sin[s : s + _BLOCK])
    beta = np.zeros(len(pairs))
    beta[ki] = np.arctan2(np.where(low, sin, -sin), f_cos[fac.of_pair[ki]])
    beta[sharp] = 0.0
    tensor = _normal_cycle_tensor(
        fgraph, of, pairs, beta, edge_dir, edge_len, f_area, w_space * ~f_sharp
    )
    fu, fv = _tangent_basis(n)
    t2 = _in_plane(tensor, fu, fv)
    # the normal-cycle tensor bends along edges: swap its eigenvalues (tr I - T in 2D)
    f_kappa, _ = _bending(np.column_stack([t2[:, 2], -t2[:, 1], t2[:, 0]]))
    dev = np.arccos(np.clip(np.einsum("ij,ij->i", fac.normals, n), -1.0, 1.0))
    noisy = bool(m) and math.degrees(_weighted_median(dev, f_area)) > NOISE_ANGLE
    kappa = f_kappa[of]
    n = n[of] if noisy else raw  # the filtered normals are compared only on noisy meshes
    smooth_f = ~f_sharp
    reach = 3.0 * rho
    fit_radius = 0
    cut = None
    shape = None
    if noisy:  # the quadric fits replace the shape operators everywhere: all of them now
        every = np.flatnonzero(smooth_f)
        _, f_shape = _bending(_normal_gradient(fac.pairs, fac.centers, fac.normals, fu, fv, every))
        cut = _cut_along(verts, faces, pairs, e, sharp)
        kappa, shape, fit_radius, ball = _fitted_curvature(
            faces, verts, cut[0], cut[1], fu[of], fv[of], kappa, f_shape[of]
        )
        reach = 1.5 * ball
    flat = FLAT_CURVATURE / max(surface.scale, 1e-300)
    return _Features(
        graph=graph,
        pairs=pairs,
        sharp=sharp,
        dist=dist,
        edge_len=edge_len,
        normals=n,
        kappa=kappa,
        of_face=of,
        facet_basis=(fu, fv),
        centers=centers,
        facet_size=_facet_size(fac, of, pairs, edge_len)[of],
        flat=flat,
        reach=reach,
        noisy=noisy,
        fit_radius=fit_radius,
        edges=e,
        vertices=verts,
        faces=faces,
        _cut=cut,
        _shape=shape,
        _fit=None if noisy else (fac.pairs, fac.centers, fac.normals, smooth_f, fgraph),
        # made here, not on first use, so that two threads never swap them under each
        # other (zeros: pages untouched until written)
        _facet_shape=None if noisy else np.zeros((fac.count, 3)),
        _facet_done=None if noisy else np.zeros(fac.count, dtype=bool),
    )


def _cut_along(
    verts: np.ndarray, faces: np.ndarray, pairs: np.ndarray, edges: np.ndarray, sharp: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh cut open along crease edges (``igl.cut_mesh``), faces in the same order.

    ``edges[k]`` runs ``a -> b`` in the first face of pair ``k`` and so ``b -> a`` in
    the second; libigl flags edge ``c`` of a face as ``faces[f, c] -> faces[f, c + 1]``.
    """
    if not sharp.any():
        return verts, faces, np.arange(len(verts))
    cut = np.zeros(faces.shape, dtype=bool)
    a = edges[sharp]
    first, second = pairs[sharp, 0], pairs[sharp, 1]
    cut[first, np.argmax(faces[first] == a[:, :1], axis=1)] = True
    cut[second, np.argmax(faces[second] == a[:, 1:], axis=1)] = True
    v, f, idx = igl.cut_mesh(verts, faces, cut)
    return v, f, idx


def _normal_cycle_tensor(
    fgraph: _FaceGraph,
    of_face: np.ndarray,
    pairs: np.ndarray,
    beta: np.ndarray,
    edge_dir: np.ndarray,
    edge_len: np.ndarray,
    area: np.ndarray,
    weights: np.ndarray,
) -> np.ndarray:
    """(count, 6) the normal-cycle curvature tensor per facet (Cohen-Steiner & Morvan 2003).

    Each edge adds ``beta * length / 2 * e e^T`` (``beta`` per face pair: the signed
    angle between the filtered normals of its facets, positive where convex, 0 inside a
    facet and across creases) to both facets; the integrated tensor is summed over a facet's neighbourhood (``weights``
    per facet pair) and divided by the neighbourhood's area. Unlike k-ring or ball
    quadric fits this stays exact on long thin CAD triangles, so it is the estimate for
    noise-free meshes (hand-written: libigl has no normal-cycle estimator). Entries are
    ``xx, xy, xz, yy, yz, zz``; the tensor bends *along* edges, so its eigenvectors are
    the principal directions swapped.
    """
    count, k = len(area), len(pairs)
    scale = beta * edge_len / 2.0
    # each pair adds its entry to both its facets: a bincount over the pairs' facets
    # interleaved (a0, b0, a1, b1, ...) adds each facet's pairs in ascending order from
    # 0, the very sums of the product with scipy's (row, col) sorted (count, k) incidence
    # (a pair inside a facet adds 0 twice: beta is 0 there), without building it. One
    # tensor entry at a time (xx, xy, xz, yy, yz, zz, each written out): no (k, 6)
    # temporary is made.
    ends = of_face[pairs.ravel()]
    tensor = np.empty((count, 6))
    entry = np.empty(k)
    for c, (p, q) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        np.multiply(edge_dir[:, p], edge_dir[:, q], out=entry)
        entry *= scale
        tensor[:, c] = np.bincount(ends, weights=np.repeat(entry, 2), minlength=count)
    smooth = fgraph.matrix(weights[fgraph.pair])
    acc_a = area.copy()
    for _ in range(2):
        step = smooth @ tensor  # tensor + smooth @ tensor, summed in place (a + b == b + a)
        step += tensor
        tensor = step
        acc_a = acc_a + smooth @ acc_a
    return tensor / acc_a[:, None]


def _normal_gradient(
    pairs: np.ndarray,
    centers: np.ndarray,
    normals: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    kept: np.ndarray,
    rows: np.ndarray | None = None,
) -> np.ndarray:
    """(m, 3) shape operators ``(uu, uv, vv)``: least-squares fits of ``dn = S dx``.

    ``kept`` (sorted indices into ``pairs``) are the pairs across non-crease edges;
    ``rows`` (sorted), if given, the only faces fitted (the result is ``(len(rows), 3)``;
    ``kept`` must then hold every kept pair of those faces), with the very sums, in the
    same order, that fitting every face would make for them.

    Per face, ``S`` (symmetric, in the face's ``u, v`` basis) best maps the centroid
    offsets to the neighbours across non-crease edges onto their normal differences
    (each offset weighted by its inverse square length, so that the fit is scale-free).
    The normal-cycle tensor gets the curvature *magnitude* right but blurs the
    principal directions of near-equilateral triangles; this fit keeps them (the
    border refinement needs them to tell a cylinder's bend from its axis).
    Hand-written: a 3x3 solve per face, vectorised.
    """
    m = len(centers)
    a, b = pairs[kept, 0], pairs[kept, 1]
    h = len(kept)
    # once per pair, seen from both faces: from b the offsets are the same, negated.
    # At 1M faces the time goes to fresh (2k,) arrays, so each is written in place.
    d = centers[b] - centers[a]
    dn = normals[b] - normals[a]
    r = np.concatenate([a, b])
    if rows is not None:  # number the fitted faces; every other face shares a spare bin
        pos = np.minimum(np.searchsorted(rows, r), len(rows) - 1)
        r = np.where(rows[pos] == r, pos, len(rows))
        m = len(rows) + 1
    ua, ub, va, vb = u[a], u[b], v[a], v[b]

    def both(x: np.ndarray, at_a: np.ndarray, at_b: np.ndarray) -> np.ndarray:
        out = np.empty(2 * h)
        np.einsum("ij,ij->i", x, at_a, out=out[:h])
        np.einsum("ij,ij->i", x, at_b, out=out[h:])
        np.negative(out[h:], out=out[h:])
        return out

    du, dv, nu, nv = both(d, ua, ub), both(d, va, vb), both(dn, ua, ub), both(dn, va, vb)
    del d, dn, ua, ub, va, vb
    w = du * du
    tmp = dv * dv
    w += tmp
    np.maximum(w, 1e-300, out=w)
    np.divide(1.0, w, out=w)
    other = np.empty(2 * h)

    def gather(
        x: np.ndarray, y: np.ndarray, x2: np.ndarray | None = None, y2: np.ndarray | None = None
    ) -> np.ndarray:
        # the normal-equation entry sum_r w (x y [+ x2 y2]), per face
        np.multiply(x, y, out=tmp)
        if x2 is not None and y2 is not None:
            np.multiply(x2, y2, out=other)
            np.add(tmp, other, out=tmp)
        np.multiply(tmp, w, out=tmp)
        return np.bincount(r, weights=tmp, minlength=m)

    # normal equations of the residual (nu - a du - b dv, nv - b du - c dv) in (a, b, c)
    acc = [
        gather(du, du),
        gather(du, dv),
        gather(dv, dv, du, du),
        gather(dv, dv),
        gather(du, nu),
        gather(dv, nu, du, nv),
        gather(dv, nv),
    ]
    if rows is not None:
        m = len(rows)
        acc = [x[:m] for x in acc]
    mat = np.zeros((m, 3, 3))
    mat[:, 0, 0], mat[:, 0, 1], mat[:, 1, 1] = acc[0], acc[1], acc[2]
    mat[:, 1, 0], mat[:, 1, 2], mat[:, 2, 1], mat[:, 2, 2] = acc[1], acc[1], acc[1], acc[3]
    mat += 1e-9 * np.eye(3)  # a face with fewer than two independent offsets stays finite
    rhs = np.column_stack(acc[4:])
    return np.linalg.solve(mat, rhs[:, :, None])[:, :, 0]


def _tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) unit ``u``, ``v`` with ``u x v = n`` spanning each face's tangent plane.

    Computed in cache-sized blocks of rows (row by row the same arithmetic).
    """
    u, v = np.empty_like(normals, dtype=float), np.empty_like(normals, dtype=float)
    for s in range(0, len(normals), _BLOCK):
        nb = normals[s : s + _BLOCK]
        helper = np.where(np.abs(nb[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        ub = np.cross(helper, nb)
        ub /= np.maximum(_row_norms(ub), 1e-300)[:, None]
        u[s : s + _BLOCK] = ub
        v[s : s + _BLOCK] = np.cross(nb, ub)
    return u, v


def _in_plane(t6: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(m, 3) ``(uu, uv, vv)`` entries of symmetric tensors ``(m, 6)`` in the basis u, v.

    Computed in cache-sized blocks of rows (row by row the same arithmetic).
    """
    out = np.empty((len(t6), 3))
    for s in range(0, len(t6), _BLOCK):
        e = s + _BLOCK
        tb, ub, vb = t6[s:e], u[s:e], v[s:e]
        out[s:e, 0], out[s:e, 1], out[s:e, 2] = (
            _quad(tb, ub, ub),
            _quad(tb, ub, vb),
            _quad(tb, vb, vb),
        )
    return out


def _quad(t6: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(m,) ``p^T T q`` of symmetric tensors ``t6`` ``(m, 6)`` and vectors ``(m, 3)``."""
    xx, xy, xz, yy, yz, zz = t6.T
    px, py, pz = p.T
    qx, qy, qz = q.T
    return (
        xx * px * qx
        + yy * py * qy
        + zz * pz * qz
        + xy * (px * qy + py * qx)
        + xz * (px * qz + pz * qx)
        + yz * (py * qz + pz * qy)
    )


def _bending(shape2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``max(|k1|, |k2|)`` of 2x2 shape operators ``(m, 3)``, and the operators scaled to 1.

    Returns
    -------
    kappa : (m,) float
    unit : (m, 3) float
      ``shape2 / kappa`` (zero where ``kappa`` is 0): the bending pattern, whose
      magnitude border refinement takes from the seed.
    """
    a, b, c = shape2.T
    kappa = np.abs((a + c) / 2.0) + np.sqrt(((a - c) / 2.0) ** 2 + b**2)
    unit = shape2 / np.where(kappa > 0, kappa, np.inf)[:, None]
    return kappa, unit


def _fitted_curvature(
    faces: np.ndarray,
    verts: np.ndarray,
    cut_v: np.ndarray,
    cut_f: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    kappa: np.ndarray,
    shape: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, int, float]:
    """Per-face curvature from ``igl.principal_curvature`` on the crease-cut mesh.

    The ball radius (in average edge lengths, libigl's unit) is about twice the long
    edges of skinny triangles, so every ball holds a two-dimensional patch of points;
    on the cut mesh no ball reaches across a crease. Faces larger than the ball, and
    degenerate fits, keep the given ``kappa`` and ``shape``.

    Returns
    -------
    kappa : (m,) float
      ``max(|k1|, |k2|)``.
    shape : (m, 3) float
      Unit shape operators in each face's ``(u, v)`` basis (see :func:`_bending`).
    radius : int
      Ball radius passed to libigl.
    ball : float
      The same in mm.
    """
    corner = np.linalg.norm(verts[faces] - verts[np.roll(faces, -1, axis=1)], axis=2)
    longest = corner.max(axis=1)
    mean_edge = float(corner.mean())
    radius = max(2, round(2.0 * float(np.percentile(longest, 90)) / mean_edge))
    ball = radius * mean_edge
    d1, _, k1, k2, _ = igl.principal_curvature(cut_v, cut_f, radius, False)
    nv = igl.per_vertex_normals(cut_v, cut_f)
    # vertex shape operators k1 d1 d1^T + k2 (P - d1 d1^T), averaged over each face
    a, b = [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]
    dd = d1[:, a] * d1[:, b]
    proj = np.array([1.0, 0.0, 0.0, 1.0, 0.0, 1.0]) - nv[:, a] * nv[:, b]
    sv = k1[:, None] * dd + k2[:, None] * (proj - dd)
    fitted_kappa, fitted_shape = _bending(_in_plane(sv[cut_f].mean(axis=1), u, v))
    good = (longest <= ball) & np.isfinite(fitted_kappa) & (fitted_kappa > 1e-9 / ball)
    return (
        np.where(good, fitted_kappa, kappa),
        np.where(good[:, None], fitted_shape, shape),
        radius,
        ball,
    )


# ====================================================================== selector


class RegionSelector:
    """Finds the region a designer means on one surface.

    Build it with :func:`selector` (cached per surface). Construction precomputes the
    crease edges and per-face curvature, the :attr:`labels` segmentation is made on
    first use; the harmonic
    method builds its Laplacian on first use and factors it once per curvature level and
    block (see :class:`_Harmonic`).

    Parameters
    ----------
    surface : Surface

    Attributes
    ----------
    surface : Surface
    curvature : (m,) float
      ``max(|k1|, |k2|)`` per face, 1/mm, read-only.
    noisy : bool
      Whether the mesh was treated as a noisy scan (curvature from quadric fits).
    """

    def __init__(self, surface: Surface) -> None:
        if not isinstance(surface, Surface):
            raise RegionError(f"RegionSelector needs a tw.Surface, got {type(surface).__name__}")
        self.surface = surface
        self._m = len(surface.faces)
        self._f = _features(surface)
        self.noisy = self._f.noisy
        self.curvature = self._f.kappa
        self.curvature.flags.writeable = False
        f = self._f
        # the non-crease face graph, used by every query
        self._smooth_entries = ~f.sharp[f.graph.pair]
        self._smooth = f.graph.sub(self._smooth_entries)
        self._labels: np.ndarray | None = None
        self._labels_lock = threading.Lock()

    @cached_property
    def _components(self) -> np.ndarray:
        """(m,) connected component of each face (what :meth:`whole` needs only)."""
        g = self._f.graph
        return csgraph.connected_components(g.matrix(np.ones(len(g.cols))), directed=False)[1]

    @property
    def labels(self) -> np.ndarray:
        """(m,) int64: candidate region of every face (0 is the largest by area), read-only.

        Segmented on first use (what the view's hover highlight needs; a drop does not):
        a second thread asking meanwhile waits for that one.
        """
        labels = self._labels
        if labels is None:
            with self._labels_lock:
                if self._labels is None:
                    fresh = self._segment()
                    fresh.flags.writeable = False
                    self._labels = fresh
                labels = self._labels
        return labels

    def __repr__(self) -> str:
        if self._labels is None:
            return f"<RegionSelector: {self._m:,} faces, not segmented yet>"
        n = int(self._labels.max()) + 1 if self._m else 0
        return f"<RegionSelector: {self._m:,} faces, {n} segments>"

    # ------------------------------------------------------------------ queries
    def segment(self, face: int) -> Region:
        """The precomputed candidate region (segment) containing ``face``."""
        face = self._face(face)
        return self._region(self.labels == self.labels[face])

    def whole(self, face: int) -> Region:
        """The connected component of the mesh containing ``face``."""
        face = self._face(face)
        return self._region(self._components == self._components[face])

    def infer(self, seed: SurfacePoint | Any, method: str = DEFAULT_METHOD) -> Region:
        """The region meant by a drop at ``seed``.

        Parameters
        ----------
        seed : SurfacePoint or (3,) float
          Where the element was dropped; a 3D point is snapped to the surface and must
          be within a tenth of the model's size of it.
        method : {"grow", "harmonic"}
          See the module docstring; ``"grow"`` is the default.

        Returns
        -------
        Region
          Never empty: it holds at least the seed's face.
        """
        if method not in METHODS:
            raise RegionError(f"unknown region method {method!r}; use one of {', '.join(METHODS)}")
        face, bary = self._seed(seed)
        mask = self._harmonic_mask(face, bary) if method == "harmonic" else self._grow_mask(face)
        return self._region(mask)

    def grow(self, region: Region, rings: int = 1) -> Region:
        """``region`` plus ``rings`` rings of faces around it (faces sharing a vertex)."""
        mask = self._mask_of(region).copy()
        faces = self.surface.faces
        for _ in range(self._rings(rings)):
            touched = np.zeros(len(self.surface.vertices), dtype=bool)
            touched[faces[mask]] = True
            grown = touched[faces].any(axis=1)
            if np.array_equal(grown, mask):
                break
            mask = grown
        return self._region(mask)

    def shrink(self, region: Region, rings: int = 1) -> Region:
        """``region`` less ``rings`` rings of faces along its border (may become empty)."""
        mask = self._mask_of(region).copy()
        faces = self.surface.faces
        for _ in range(self._rings(rings)):
            outside = np.zeros(len(self.surface.vertices), dtype=bool)
            outside[faces[~mask]] = True
            shrunk = mask & ~outside[faces].any(axis=1)
            if np.array_equal(shrunk, mask):
                break
            mask = shrunk
        return self._region(mask)

    def add(self, region: Region, faces: Any) -> Region:
        """``region`` with ``faces`` (indices or a Region) added: a brush stroke."""
        mask = self._mask_of(region).copy()
        mask[self._faces_arg(faces)] = True
        return self._region(mask)

    def remove(self, region: Region, faces: Any) -> Region:
        """``region`` with ``faces`` (indices or a Region) removed: an eraser stroke."""
        mask = self._mask_of(region).copy()
        mask[self._faces_arg(faces)] = False
        return self._region(mask)

    # ------------------------------------------------------------------ argument checks
    def _region(self, mask: np.ndarray) -> Region:
        return Region._trusted(np.flatnonzero(mask), self._m, self.surface)

    def _mask_of(self, region: Any) -> np.ndarray:
        if not isinstance(region, Region):
            raise RegionError(f"expected a tw.Region, got {type(region).__name__}")
        if region.face_count != self._m:
            raise RegionError(
                f"this region is on a mesh of {region.face_count:,} faces, "
                f"not this surface of {self._m:,}"
            )
        return region.mask

    def _faces_arg(self, faces: Any) -> np.ndarray:
        if isinstance(faces, Region):
            self._mask_of(faces)
            return faces.faces
        idx = np.asarray(faces)
        if idx.size == 0:
            return np.zeros(0, dtype=np.int64)
        if idx.dtype == bool or not np.issubdtype(idx.dtype, np.integer):
            raise RegionError(f"faces must be integer face indices, got {idx.dtype} values")
        idx = idx.reshape(-1).astype(np.int64)
        if idx.min() < 0 or idx.max() >= self._m:
            bad = idx.min() if idx.min() < 0 else idx.max()
            raise RegionError(f"face {bad} is not on this surface (it has {self._m:,} faces)")
        return idx

    def _face(self, face: Any) -> int:
        if isinstance(face, (bool, np.bool_)) or not isinstance(face, (int, np.integer)):
            raise PlacementError(f"a face must be an integer index, got {face!r}")
        if not 0 <= int(face) < self._m:
            raise PlacementError(
                f"face {int(face)} is not on this surface (it has {self._m:,} faces)"
            )
        return int(face)

    @staticmethod
    def _rings(rings: Any) -> int:
        if isinstance(rings, (bool, np.bool_)) or not isinstance(rings, (int, np.integer)):
            raise RegionError(f"rings must be an integer >= 0, got {rings!r}")
        if rings < 0:
            raise RegionError(f"rings must be an integer >= 0, got {int(rings)}")
        return int(rings)

    def _seed(self, seed: Any) -> tuple[int, np.ndarray]:
        """(face, barycentric coordinates) of a drop."""
        if isinstance(seed, SurfacePoint):
            sp_ = self.surface.snap(seed)
            return sp_.face, np.asarray(sp_.bary)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            return self._face(seed), np.full(3, 1.0 / 3.0)
        sp_ = self.surface.snap(seed)  # PlacementError for NaN / malformed points
        p = np.asarray(seed, dtype=np.float64)
        gap = float(np.linalg.norm(self.surface.point(sp_) - p))
        if gap > 0.1 * self.surface.scale:
            raise PlacementError(
                f"the point {tuple(round(float(x), 3) for x in p)} is {gap:.1f} mm from the "
                f"surface; drop the element on the model"
            )
        return sp_.face, np.asarray(sp_.bary)

    # ------------------------------------------------------------------ grow method
    def _seed_curvature(self, face: int, available: np.ndarray | None) -> float:
        """Area-weighted median curvature of the faces within a few rings of the seed."""
        f = self._f
        dist = csgraph.dijkstra(
            self._smooth, directed=True, indices=face, unweighted=True, limit=_SEED_RINGS
        )
        near = np.isfinite(dist)
        if available is not None:
            near &= available
        near[face] = True
        return _weighted_median(f.kappa[near], self.surface.face_areas[near])

    def _level(self, ks: float, upward: bool = False) -> int:
        """Half-octave level of a seed curvature ``ks`` (0: flat), rounded to the
        nearest level or, ``upward``, to the next one up."""
        flat = self._f.flat
        x = 2.0 * math.log2(max(ks, flat) / flat)
        return max(0, math.ceil(x) if upward else round(x))

    def _band(self, level: int) -> tuple[float, float]:
        """Curvatures ``(lo, hi)`` that go with a seed of this level."""
        flat = self._f.flat
        ref = flat * 2.0 ** (level / 2.0)
        lo = ref / CURVATURE_RATIO if ref / CURVATURE_RATIO > flat else -np.inf
        return lo, CURVATURE_RATIO * ref

    def _level_components(self, level: int) -> np.ndarray:
        """(m,) connected components of the faces in a level's band (-1 outside it)."""
        comps = self.__dict__.setdefault("_components_by_level", {})
        if level not in comps:
            if len(comps) >= 8:
                comps.pop(next(iter(comps)))
            f = self._f
            g = f.graph
            lo, hi = self._band(level)
            ok = (f.kappa <= hi) & (f.kappa >= lo)
            keep = self._smooth_entries & ok[g.rows] & ok[g.cols]
            _, comp = csgraph.connected_components(g.sub(keep), directed=True, connection="weak")
            comps[level] = np.where(ok, comp, -1)
        return comps[level]

    def _core(
        self, face: int, ks: float, available: np.ndarray | None, upward: bool = False
    ) -> np.ndarray:
        """Faces reached from ``face`` across non-crease edges with curvature like ``ks``.

        The seed's curvature is rounded to half octaves, so that the connected pieces of
        each curvature band are computed once and a drop only looks its piece up.
        """
        f = self._f
        g = f.graph
        level = self._level(ks, upward)
        if available is None:
            comp = self._level_components(level)
            if comp[face] >= 0:
                return comp == comp[face]
            # the seed face itself is off the band: join the pieces around it
            around = comp[g.cols[g.indptr[face] : g.indptr[face + 1]]]
            mask = np.isin(comp, around[around >= 0])
            mask[face] = True
            return mask
        lo, hi = self._band(level)
        ok = (f.kappa <= hi) & (f.kappa >= lo) & available
        ok[face] = True
        keep = self._smooth_entries & ok[g.rows] & ok[g.cols]
        return _flood(g.sub(keep), face, self._m)

    def _refine(
        self, mask: np.ndarray, face: int, ks: float, available: np.ndarray | None
    ) -> np.ndarray:
        """Walk the border out to where the surface really bends, then fill noise holes.

        Curvature estimates blur over a few faces, so a grown core stops short of a
        fillet or rim. Faces within :attr:`_Features.reach` of the core (a Dijkstra
        walk from its border) are added while their normal is, within a noise and
        faceting allowance, the one predicted from the nearest core face bending on at
        the seed's curvature (:meth:`_deviation`), and they connect to the core through
        added faces. Face sets left out of the walk and enclosed by the region, smaller
        than :data:`HOLE_FRACTION` of it and not bounded by a crease, are filled (noise
        specks, not features).
        """
        f = self._f
        g = f.graph
        n = f.normals
        smooth = self._smooth_entries
        core = mask
        mr, mc = mask[g.rows], mask[g.cols]
        if available is None:
            allowed = ~mask
            ent = smooth & ~mc
        else:
            allowed = ~mask & available
            ar, ac = allowed[g.rows], allowed[g.cols]
            ent = smooth & ac & (mr | ar)
        border = np.unique(g.rows[ent & mr])
        if len(border) == 0:
            return core
        # noise of the normals inside the core (a sample is enough)
        e_in = np.flatnonzero(smooth & mr & mc)
        e_in = e_in[:: max(1, len(e_in) // 4096)]
        ri, ci = g.rows[e_in], g.cols[e_in]
        ang = np.arccos(np.clip(np.einsum("ij,ij->i", n[ri], n[ci]), -1.0, 1.0))
        resid = np.maximum(ang - ks * f.dist[g.pair[e_in]], 0.0)
        noise = float(np.median(resid)) if len(resid) else 0.0
        tol = max(math.radians(BORDER_ANGLE), 3.0 * noise)
        dist, _, src = csgraph.dijkstra(
            g.sub(ent, f.dist),
            directed=True,
            indices=border,
            limit=f.reach,
            min_only=True,
            return_predecessors=True,
        )
        near = allowed & np.isfinite(dist)
        cand = np.flatnonzero(near)
        if len(cand) == 0:
            return core
        dev = self._deviation(cand, src[cand], ks)
        # facets of size h on a surface bending at ks differ by up to ks h from the
        # smooth prediction: a coarse mesh's own faceting is not a border
        size = f.facet_size
        good = dev <= tol + _FACET_SHARE * ks * np.minimum(size[cand], size[src[cand]])
        # accepted faces join when connected to the core through accepted faces
        ok = np.flatnonzero(good)
        good[ok] = self._reaches(cand[ok], border)
        mask = mask.copy()
        mask[cand[good]] = True
        mask[face] = True
        # holes: pieces of the walked faces left out, enclosed by the region
        rest_idx = cand[~good & (cand != face)]
        if len(rest_idx) == 0:
            return mask
        return mask | self._holes(mask, rest_idx)

    def _reaches(self, faces: np.ndarray, border: np.ndarray) -> np.ndarray:
        """(len(faces),) bool: which of ``faces`` connect to ``border`` faces through
        ``faces`` (non-crease edges; a graph of just these faces)."""
        f = self._f
        g = f.graph
        m = self._m
        nodes = np.union1d(faces, border)
        member = np.zeros(m, dtype=bool)
        member[nodes] = True
        starts = g.indptr[nodes].astype(np.int64)
        counts = g.indptr[nodes + 1] - starts
        e = np.arange(int(counts.sum())) + np.repeat(
            starts - np.r_[0, np.cumsum(counts)[:-1]], counts
        )
        e = e[self._smooth_entries[e] & member[g.cols[e]]]
        local = np.full(m, -1, dtype=np.int64)
        local[nodes] = np.arange(len(nodes))
        k = len(nodes)
        adj = sp.coo_matrix((np.ones(len(e)), (local[g.rows[e]], local[g.cols[e]])), shape=(k, k))
        n_comp, comp = csgraph.connected_components(adj, directed=False)
        rooted = np.zeros(n_comp, dtype=bool)
        rooted[comp[local[border]]] = True
        return rooted[comp[local[faces]]]

    def _deviation(self, faces: np.ndarray, src: np.ndarray, ks: float) -> np.ndarray:
        """Angles between the normals of ``faces`` and those predicted from ``src`` faces.

        The prediction turns the normal of the source face as a surface bending like
        the source (its unit shape operator) at the seed's curvature ``ks`` would: by
        ``asin(ks |S dx|)`` towards ``S dx``, ``dx`` the tangential offset, which is
        exact along a cylinder or a sphere of that curvature.
        """
        f = self._f
        n = f.normals
        u, v = f.basis_at(src)
        d = f.centers[faces] - f.centers[src]
        du, dv = np.einsum("ij,ij->i", d, u), np.einsum("ij,ij->i", d, v)
        sa, sb, sc = f.shape_at(src).T
        w = (sa * du + sb * dv)[:, None] * u + (sb * du + sc * dv)[:, None] * v
        size = np.linalg.norm(w, axis=1)
        turn = np.arcsin(np.clip(ks * size, 0.0, 1.0))
        # the bending direction in the plane of the source's own normal (the basis
        # comes from filtered normals, which may lean)
        toward = w - np.einsum("ij,ij->i", w, n[src])[:, None] * n[src]
        toward /= np.maximum(np.linalg.norm(toward, axis=1), 1e-300)[:, None]
        pred = np.cos(turn)[:, None] * n[src] + np.sin(turn)[:, None] * toward
        return np.arccos(np.clip(np.einsum("ij,ij->i", n[faces], pred), -1.0, 1.0))

    def _holes(self, mask: np.ndarray, rest_idx: np.ndarray) -> np.ndarray:
        """(m,) bool: faces of ``rest_idx`` (sorted) in pieces enclosed by ``mask``.

        A piece is a hole when it is smaller than :data:`HOLE_FRACTION` of the region
        and every face around it is in the region across a non-crease edge.
        """
        f = self._f
        g = f.graph
        m = self._m
        rest = np.zeros(m, dtype=bool)
        rest[rest_idx] = True
        # the CSR entries of the rest faces only (their rows are contiguous ranges)
        starts = g.indptr[rest_idx].astype(np.int64)
        counts = g.indptr[rest_idx + 1] - starts
        e = np.arange(int(counts.sum())) + np.repeat(
            starts - np.r_[0, np.cumsum(counts)[:-1]], counts
        )
        r, c = g.rows[e], g.cols[e]
        inner = rest[c]
        local = np.full(m, -1, dtype=np.int64)
        local[rest_idx] = np.arange(len(rest_idx))
        k = len(rest_idx)
        adj = sp.coo_matrix(
            (np.ones(int(inner.sum())), (local[r[inner]], local[c[inner]])), shape=(k, k)
        )
        n_comp, comp = csgraph.connected_components(adj, directed=False)
        area = self.surface.face_areas
        ok = np.bincount(comp, weights=area[rest_idx], minlength=n_comp) < HOLE_FRACTION * float(
            area[mask].sum()
        )
        # enclosed: every neighbour outside the piece is in the region, across no crease
        bad = ~inner & (~mask[c] | f.sharp[g.pair[e]])
        ok[comp[local[r[bad]]]] = False
        out = np.zeros(m, dtype=bool)
        out[rest_idx[ok[comp]]] = True
        return out

    def _grow_mask(
        self, face: int, available: np.ndarray | None = None, upward: bool = False
    ) -> np.ndarray:
        ks = self._seed_curvature(face, available)
        core = self._core(face, ks, available, upward)
        return self._refine(core, face, ks, available)

    # ------------------------------------------------------------------ harmonic method
    @cached_property
    def _harmonic(self) -> _Harmonic:
        return _Harmonic(self)

    def _harmonic_mask(self, face: int, bary: np.ndarray) -> np.ndarray:
        h = self._harmonic
        ks = self._seed_curvature(face, None)
        lev = self._level(ks)
        start = h.source(face, lev)
        if start is None:
            return self._grow_mask(face)  # the drop sits inside a barrier: nothing to solve
        if start != face:
            bary = np.full(3, 1.0 / 3.0)
        u = h.field(start, bary, lev)
        ok = u >= HARMONIC_THRESHOLD
        ok[face] = ok[start] = True
        g = self._f.graph
        keep = self._smooth_entries & ok[g.rows] & ok[g.cols]
        mask = _flood(g.sub(keep), start, self._m)
        mask[face] = True
        return self._refine(mask, face, ks, None)

    # ------------------------------------------------------------------ segmentation
    def _segment(self) -> np.ndarray:
        """Greedy floods from the flattest unlabelled face; leftovers by connectivity."""
        m = self._m
        labels = np.full(m, -1, dtype=np.int64)
        if m == 0:
            return labels
        area = self.surface.face_areas
        total = float(area.sum())
        available = np.ones(m, dtype=bool)
        order = np.argsort(self._f.kappa, kind="stable")
        done_area = 0.0
        k = 0
        ptr = 0
        # each flood costs a few passes over the mesh: fewer of them on big meshes
        floods = max(16, min(_SEGMENT_FLOODS, int(_SEGMENT_WORK / m)))
        while done_area < _SEGMENT_AREA * total and k < floods:
            while ptr < m and not available[order[ptr]]:
                ptr += 1
            if ptr == m:
                break
            seed = int(order[ptr])
            # the seed is its region's flattest face: the region lies at and above
            # its curvature, so the band is rounded up
            mask = self._grow_mask(seed, available, upward=True) & available
            labels[mask] = k
            available &= ~mask
            got = float(area[mask].sum())
            done_area += got
            k += 1
            if got < _SPECK_AREA * total and done_area > 0.9 * total:
                break  # floods are down to noise fragments: connectivity does the rest
        if available.any():
            g = self._f.graph
            keep = self._smooth_entries & available[g.rows] & available[g.cols]
            _, comp = csgraph.connected_components(g.sub(keep), directed=True, connection="weak")
            rest = np.flatnonzero(available)
            _, rank = np.unique(comp[rest], return_inverse=True)
            labels[rest] = k + rank
        labels = self._merge_specks(labels)
        # renumber: largest area first
        n_lab = int(labels.max()) + 1
        seg_area = np.bincount(labels, weights=area, minlength=n_lab)
        new = np.empty(n_lab, dtype=np.int64)
        new[np.argsort(-seg_area, kind="stable")] = np.arange(n_lab)
        return new[labels]

    def _merge_specks(self, labels: np.ndarray) -> np.ndarray:
        """Clean up noise fragments of the segmentation.

        Segments below :data:`_SPECK_AREA` of the total area are pooled with the specks
        they touch; a pool big enough becomes one segment, a smaller one joins the big
        neighbour it shares the longest border with.
        """
        f = self._f
        g = f.graph
        area = self.surface.face_areas
        limit = _SPECK_AREA * float(area.sum())
        _, labels = np.unique(labels, return_inverse=True)
        n_lab = int(labels.max()) + 1
        small = np.bincount(labels, weights=area, minlength=n_lab) < limit
        speck = small[labels]
        if not speck.any() or speck.all():
            return labels
        _, pool = csgraph.connected_components(
            g.sub(speck[g.rows] & speck[g.cols]), directed=True, connection="weak"
        )
        n_pool = int(pool.max()) + 1
        pool_area = np.bincount(pool, weights=area * speck, minlength=n_pool)
        # border length of each (pool, big label) pair
        e = np.flatnonzero(speck[g.rows] & ~speck[g.cols])
        key = pool[g.rows[e]] * n_lab + labels[g.cols[e]]
        uk, inv = np.unique(key, return_inverse=True)
        total = np.bincount(inv, weights=f.edge_len[g.pair[e]])
        src, dst = uk // n_lab, uk % n_lab
        order = np.lexsort((-total, src))
        first = np.r_[True, src[order][1:] != src[order][:-1]] if len(order) else order
        target = np.full(n_pool, -1, dtype=np.int64)
        target[src[order][first]] = dst[order][first]
        own = (pool_area >= limit) | (target < 0)
        target[own] = n_lab + np.arange(int(own.sum()))
        out = labels.copy()
        out[speck] = target[pool[speck]]
        return out


class _Harmonic:
    """The harmonic field of the paper, factored once per curvature level and block.

    The field lives on the vertices of the mesh cut open along its creases, with
    libigl's intrinsic-Delaunay cotangent Laplacian (non-negative weights, so the field
    obeys the maximum principle even on skinny scan and CAD triangles) plus a tiny
    screening term (``igl.massmatrix``) that keeps closed blocks (a whole sphere) well
    posed. Cutting makes creases natural borders: a CAD cylinder side whose vertices all
    lie on its rims keeps them as unknowns. Terminals, held at 0:

    - vertices all of whose faces are *distorted*: curvature more than
      :data:`CURVATURE_RATIO` times the drop's (or less than a third of it, on a clearly
      curved drop); the drop's curvature is rounded to half-octave levels so that one
      factorisation serves every drop of a level;
    - vertices whose angle deficit (``igl.gaussian_curvature``) exceeds
      :data:`DEFICIT_ANGLE`: cone tips and corners.

    The source is a unit load at the drop (barycentric on its face) and the field is
    normalised to 1 there; a terminal's pull on it falls off with its distance from the
    drop. A face's value is the smallest of its corners' (cone tips aside), or the
    largest on a calm face: a coarse CAD facet's corners may all sit beside thin fillet
    triangles, which pull them towards the terminals.
    """

    _KEEP_LEVELS = 2  # factorised levels kept (each may be as large as the mesh)

    def __init__(self, sel: RegionSelector) -> None:
        f = sel._f
        surface = sel.surface
        v, faces, original = f.cut()
        lap = igl.intrinsic_delaunay_cotmatrix(v, faces)[0]
        mass = igl.massmatrix(v, faces, igl.MASSMATRIX_TYPE_VORONOI)
        self.k0 = (-lap + mass / (100.0 * surface.scale**2)).tocsr()
        deficit = np.abs(igl.gaussian_curvature(surface.vertices, surface.faces))
        self.tip = deficit[original] > DEFICIT_ANGLE
        n, m = len(v), len(faces)
        self.incidence = sp.csr_matrix(
            (np.ones(3 * m), (faces.reshape(-1), np.repeat(np.arange(m), 3))), shape=(n, m)
        )
        coo = sp.triu(self.k0, k=1).tocoo()
        nonzero = coo.data != 0
        self.edges = np.column_stack([coo.row[nonzero], coo.col[nonzero]])
        self.faces = faces
        self.corner_columns = [np.ascontiguousarray(faces[:, c]) for c in range(3)]
        self.tip_corners = [self.tip[c] for c in self.corner_columns] if self.tip.any() else None
        self.n, self.m = n, m
        self._sel = sel
        self._levels: dict[int, dict[str, Any]] = {}

    def _level(self, lev: int) -> dict[str, Any]:
        if lev not in self._levels:
            while len(self._levels) >= self._KEEP_LEVELS:
                self._levels.pop(next(iter(self._levels)))
            f = self._sel._f
            lo, hi = self._sel._band(lev)
            calm = ((f.kappa <= hi) & (f.kappa >= lo)).astype(np.float64)
            terminal = (self.incidence @ calm == 0) | self.tip
            free = ~terminal
            e = self.edges[free[self.edges[:, 0]] & free[self.edges[:, 1]]]
            g = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(self.n, self.n))
            _, comp = csgraph.connected_components(g, directed=False)
            self._levels[lev] = {
                "calm": calm > 0,
                "terminal": terminal,
                "block": np.where(free, comp, -1),
                "solvers": {},
            }
        return self._levels[lev]

    def source(self, face: int, lev: int) -> int | None:
        """The drop's face, or the nearest face within a few rings with a free vertex."""
        terminal = self._level(lev)["terminal"]
        if not terminal[self.faces[face]].all():
            return face
        sel = self._sel
        dist = csgraph.dijkstra(
            sel._smooth, directed=True, indices=face, unweighted=True, limit=_SEED_RINGS
        )
        near = np.flatnonzero(np.isfinite(dist) & ~terminal[self.faces].all(axis=1))
        if len(near) == 0:
            return None
        return int(near[np.argmin(dist[near])])

    def _solver(self, lev: int, b: int) -> tuple[np.ndarray, Any]:
        lv = self._level(lev)
        if b not in lv["solvers"]:
            idx = np.flatnonzero(lv["block"] == b)
            a = self.k0[idx][:, idx].tocsc()
            data = igl.min_quad_with_fixed_data()
            igl.min_quad_with_fixed_precompute(
                A=a, known=np.zeros(0, dtype=np.int64), pd=True, data=data
            )
            lv["solvers"][b] = (idx, data)
        return lv["solvers"][b]

    def field(self, face: int, bary: np.ndarray, lev: int) -> np.ndarray:
        """(m,) per-face field of a unit load at ``bary`` in ``face``, 1 at the load."""
        lv = self._level(lev)
        corners = self.faces[face]
        free = ~lv["terminal"][corners]
        weights = np.where(free, np.maximum(bary, 1e-3), 0.0)
        b = int(lv["block"][corners[free][np.argmax(weights[free])]])
        idx, data = self._solver(lev, b)
        local = np.searchsorted(idx, corners)
        inside = free & (local < len(idx))
        inside[inside] &= idx[local[inside]] == corners[inside]
        rhs = np.zeros((len(idx), 1))
        np.add.at(rhs[:, 0], local[inside], -weights[inside])  # libigl solves A z = -B
        z = igl.min_quad_with_fixed_solve(data, rhs, np.zeros((0, 1)), np.zeros((0, 1)))[:, 0]
        peak = float((z[local[inside]] * weights[inside]).sum() / weights[inside].sum())
        u = np.zeros(self.n)
        u[idx] = z / max(peak, 1e-300)
        # a distorted face is judged by its lowest corner, a calm one (curvature in
        # the drop's band) by its highest: a coarse CAD facet whose corners all sit
        # beside thin fillet triangles (which pull them towards the terminals) stays in;
        # a cone tip is a point sink: a face is judged by its other corners
        # (column by column: reductions along a short axis are slow in numpy)
        corners = [u[c] for c in self.corner_columns]
        lows, highs = corners, corners
        if self.tip_corners is not None:
            lows = [np.where(t, np.inf, x) for t, x in zip(self.tip_corners, corners, strict=True)]
            highs = [
                np.where(t, -np.inf, x) for t, x in zip(self.tip_corners, corners, strict=True)
            ]
        low = np.minimum(np.minimum(lows[0], lows[1]), lows[2])
        high = np.maximum(np.maximum(highs[0], highs[1]), highs[2])
        value = np.where(lv["calm"], high, low)
        return np.where(np.isfinite(value), value, 0.0)


#: guards the creation of each Surface's own lock (see :func:`selector`)
_LOCKS_LOCK = threading.Lock()


def selector(surface: Surface) -> RegionSelector:
    """The :class:`RegionSelector` of ``surface``, built on first use and cached on it.

    Thread-safe: while one thread (e.g. :func:`warm`'s) builds it, another asking for it
    waits for that one instead of building a second.
    """
    cached = surface.__dict__.get("_region_selector")
    if cached is not None:
        return cached
    with _LOCKS_LOCK:
        lock = surface.__dict__.setdefault("_region_selector_lock", threading.Lock())
    with lock:
        cached = surface.__dict__.get("_region_selector")
        if cached is None:
            cached = RegionSelector(surface)
            surface.__dict__["_region_selector"] = cached
    return cached


logger = logging.getLogger(__name__)


def built_labels(surface: Surface) -> np.ndarray | None:
    """``selector(surface).labels`` if they are built already, else None (never waits).

    What a view publishes at once; :func:`warm`'s ``on_labels`` hands it the rest.
    """
    sel = surface.__dict__.get("_region_selector")
    return None if sel is None else sel._labels


#: Threads :func:`warm` uses by default: the region precompute in one, the Surface's own
#: caches a first drop reads (the face-to-face table its walk and corner normals read) in
#: another. numpy releases the GIL in its large operations, so on two free cores the two
#: overlap (see ``benchmarks/bench_large.py --warm-threads``).
WARM_THREADS = 2


def warm(
    surface: Surface,
    *,
    on_labels: Callable[[np.ndarray], None] | None = None,
    threads: int | None = None,
) -> threading.Thread:
    """Start building what a first placement needs in daemon threads, then the rest.

    First what a drop from the view waits for: ``surface``'s selector (:func:`selector`:
    the region precompute) in one thread and the Surface's caches a placement reads
    (the face-to-face table the geodesic walk and the corner normals of its faces read)
    in a second one (or after the selector, with ``threads=1``). Then, once both are
    built, what comes after a first drop: the selector's :attr:`~RegionSelector.labels`
    (the view's hover segmentation), the closest-point tree (snapping 3D points: pattern
    suggestions, the build), every face's corner normals and the rest of the walk's
    per-face tables (a placement computes the corner normals and builds the table
    blocks of the faces it reads itself). Call it when the part is shown, so
    that the first placement finds them built (or waits only for the rest:
    :func:`selector` waits for a build under way, and so do the Surface's cached
    properties up to Python 3.11; from 3.12 a property asked for meanwhile is computed
    twice, which costs time, not correctness). An error is not raised here: the call
    that needs the piece raises it.

    Parameters
    ----------
    surface : Surface
    on_labels : callable, optional
        Called in the warm-up thread with the ``(m,)`` labels once they are built (at
        once if they were already): how a view publishes them without waiting. Not
        called if the region precompute fails; an error it raises is logged.
    threads : int, optional
        1 or 2 (default :data:`WARM_THREADS`).

    Returns
    -------
    threading.Thread
        Already started; ``join()`` it to wait for every piece (the labels included).
    """
    if threads is None:
        threads = WARM_THREADS
    if threads not in (1, 2):
        raise ValueError(f"threads must be 1 or 2, got {threads!r}")

    def geometry() -> None:
        with contextlib.suppress(Exception):
            surface._across  # noqa: B018 -- what the geodesic walk, its tables and the fans read
            surface._normals_t  # noqa: B018
            surface._valence  # noqa: B018 -- corner normals are computed per face from the fans

    def after_drop() -> None:
        # an error is raised again by the foreground call that needs the piece
        with contextlib.suppress(Exception):
            surface.closest(surface.vertices[:1])  # builds the closest-point tree
        with contextlib.suppress(Exception):
            surface.corner_normals  # noqa: B018 -- every face's, for accepting a whole pattern
        with contextlib.suppress(Exception):
            surface._walk_tables.complete()

    def run() -> None:
        side = None
        if threads == 2:
            with contextlib.suppress(Exception):  # read by both threads: built once, here
                surface.face_normals  # noqa: B018
                surface.face_adjacency  # noqa: B018 -- trimesh computes its edges with it
            side = threading.Thread(target=geometry, name="tabby-surface-warm", daemon=True)
            side.start()
        sel = None
        with contextlib.suppress(Exception):
            sel = selector(surface)
        if side is None:
            geometry()
        labels = None
        if sel is not None:
            with contextlib.suppress(Exception):
                labels = sel.labels
        if labels is not None and on_labels is not None:
            try:
                on_labels(labels)
            except Exception:
                logger.exception("tabby_widget: the warm-up's on_labels failed")
        if side is not None:
            side.join()
        after_drop()

    thread = threading.Thread(target=run, name="tabby-regions-warm", daemon=True)
    thread.start()
    return thread
