"""Fill policy: where an element's footprint fits in a region, and which elements stay.

A region is a boolean mask over the surface's faces. :func:`boundary_clearance` bounds
from below the geodesic distance of points to the region's boundary (the Euclidean
distance to the boundary curve: no path on the surface is shorter), so an element whose
radius is within it never crosses the boundary; :func:`no_overlap` keeps, greedily in a
given priority order, elements whose footprints stay apart. The boundary's samples and
KD-tree are cached per (surface, mask), as is anything else keyed by :func:`cache` and
:func:`digest`.
"""

from __future__ import annotations

import hashlib
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .surface import Surface

__all__ = ["boundary_clearance", "cache", "digest", "no_overlap"]

_CACHE: weakref.WeakKeyDictionary[Surface, dict[Any, Any]] = weakref.WeakKeyDictionary()


def cache(surface: Surface) -> dict[Any, Any]:
    """A dict of derived data kept as long as ``surface`` lives."""
    c = _CACHE.get(surface)
    if c is None:
        c = {}
        _CACHE[surface] = c
    return c


def digest(mask: np.ndarray) -> str:
    """A short stable key for a face mask ``(m,) bool``."""
    return hashlib.blake2b(np.packbits(mask).tobytes(), digest_size=16).hexdigest()


@dataclass(frozen=True)
class _Boundary:
    """A region's boundary segments and a KD-tree over samples along them."""

    tree: cKDTree
    sample_segment: np.ndarray  # (s,) segment of each sample
    start: np.ndarray  # (k, 3) segment starts
    delta: np.ndarray  # (k, 3) segment vectors
    length2: np.ndarray  # (k,) squared segment lengths
    spacing: float  # largest sample spacing along a segment
    face_bound: np.ndarray  # (m,) lower bound per face (filled lazily, nan = not yet)


def _boundary(surface: Surface, mask: np.ndarray) -> _Boundary | None:
    """The region's boundary as segments with a KD-tree over samples along them, or None.

    The boundary is every edge shared by a face inside and a face outside the mask, plus
    vertices where inside and outside faces meet only at a corner. Cached per (surface,
    mask); None when the region has no boundary (the whole of a closed surface).
    """
    store = cache(surface)
    key = ("boundary", digest(mask))
    if key in store:
        return store[key]
    f = surface.faces
    nv = len(surface.vertices)
    inside = np.zeros(nv, dtype=bool)
    outside = np.zeros(nv, dtype=bool)
    inside[f[mask].ravel()] = True
    outside[f[~mask].ravel()] = True
    on = inside & outside
    result = None
    if on.any():
        near = on[f].sum(axis=1) >= 2  # only these faces can have a boundary edge

        def edge_keys(faces: np.ndarray) -> np.ndarray:
            e = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
            e = np.sort(e[on[e].all(axis=1)], axis=1)
            return np.unique(e[:, 0].astype(np.int64) * nv + e[:, 1])

        keys = np.intersect1d(edge_keys(f[near & mask]), edge_keys(f[near & ~mask]), True)
        ea, eb = keys // nv, keys % nv
        corner = np.setdiff1d(np.flatnonzero(on), np.r_[ea, eb])
        ea, eb = np.r_[ea, corner], np.r_[eb, corner]
        a = surface.vertices[ea]
        d = surface.vertices[eb] - a
        ln = np.sqrt((d * d).sum(axis=1))
        pos = ln[ln > 0]
        delta = 0.5 * float(np.median(pos)) if len(pos) else 1e-3 * surface.scale
        k = np.maximum(np.ceil(ln / delta).astype(np.int64), 1)
        seg = np.repeat(np.arange(len(a)), k + 1)
        start = np.cumsum(k + 1) - (k + 1)
        frac = (np.arange(len(seg)) - start[seg]) / k[seg]
        samples = a[seg] + frac[:, None] * d[seg]
        result = _Boundary(
            cKDTree(samples), seg, a, d, (d * d).sum(axis=1), delta, np.full(len(f), np.nan)
        )
    store[key] = result
    return result


#: Nearest boundary samples examined per point by :func:`boundary_clearance`.
_NEIGHBOURS = 16


def boundary_clearance(
    surface: Surface,
    mask: np.ndarray,
    points: np.ndarray,
    upto: float = np.inf,
    faces: np.ndarray | None = None,
) -> np.ndarray:
    """(k,) lower bound on the geodesic distance of ``points (k, 3)`` to the region boundary,
    capped at ``upto``.

    The Euclidean distance to the boundary curve, which no path on the surface can beat,
    so a footprint of geodesic radius up to this value never crosses the boundary (where
    the surface folds back within that radius it is conservative). Exact (point to
    boundary segments) wherever the nearest samples along the boundary prove it, else the
    distance to the nearest sample less half the sample spacing. ``inf`` everywhere when
    the region has no boundary. A finite ``upto`` makes far points cheap (KD-tree queries
    are slow when many samples are nearly equidistant, e.g. from a cylinder's rims), and
    with the points' ``faces`` a bound per face (cached) settles most points at once.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    b = _boundary(surface, mask)
    if b is None:
        return np.full(len(p), np.inf)
    if faces is None or not np.isfinite(upto) or len(p) == 0:
        return _clearance(b, p, upto)
    faces = np.asarray(faces, dtype=np.int64)
    bound = b.face_bound[faces]
    new = np.unique(faces[np.isnan(bound)])
    if len(new):
        tri = surface.vertices[surface.faces[new]]
        centre = tri.mean(axis=1)
        reach = np.sqrt(((tri - centre[:, None]) ** 2).sum(axis=2)).max(axis=1)
        cap = max(2.0 * upto, 0.05 * surface.scale)
        b.face_bound[new] = _clearance(b, centre, cap) - reach
        bound = b.face_bound[faces]
    out = np.full(len(p), float(upto))
    todo = np.flatnonzero(bound < upto)
    out[todo] = _clearance(b, p[todo], upto)
    return out


def _clearance(b: _Boundary, p: np.ndarray, upto: float) -> np.ndarray:
    """:func:`boundary_clearance` of points ``p (k, 3)`` from the boundary ``b``."""
    half = 0.5 * b.spacing
    d1, _ = b.tree.query(p, distance_upper_bound=upto + half)
    out = np.minimum(np.maximum(d1 - half, 0.0), upto)
    near = np.flatnonzero(d1 - half < upto)
    if len(near) == 0:
        return out
    q = p[near]
    k = min(_NEIGHBOURS, b.tree.n)
    dist, idx = b.tree.query(q, k=k)
    dist, idx = dist.reshape(len(q), k), idx.reshape(len(q), k)
    seg = b.sample_segment[idx]  # (n, k)
    a, d, l2 = b.start[seg], b.delta[seg], b.length2[seg]
    w = q[:, None, :] - a
    t = np.clip(np.einsum("nkc,nkc->nk", w, d) / np.maximum(l2, 1e-300), 0.0, 1.0)
    r = w - t[..., None] * d
    exact = np.sqrt(np.einsum("nkc,nkc->nk", r, r).min(axis=1))
    # the nearest segment has a sample within spacing/2 of its nearest point: if that
    # is closer than the k-th sample, the nearest segment was among those examined
    proven = (dist[:, -1] > exact + half) | (k == b.tree.n)
    out[near[proven]] = np.minimum(exact[proven], upto)
    return out


def no_overlap(pts: np.ndarray, radius: np.ndarray, gap: float, dup: float | None) -> np.ndarray:
    """Greedy (in the given order) selection of points whose footprints stay apart.

    Two elements conflict when their centres are closer than ``r_a + r_b + gap``, or, if
    ``dup`` is given (the demonstration overlaps), closer than ``dup``.
    """
    n = len(pts)
    if n < 2:
        return np.ones(n, dtype=bool)
    tree = cKDTree(pts)
    reach = dup if dup is not None else 2 * float(radius.max()) + gap
    pairs = tree.query_pairs(reach * (1 - 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        return np.ones(n, dtype=bool)
    if dup is None:
        d = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
        lim = (radius[pairs[:, 0]] + radius[pairs[:, 1]] + gap) * (1 - 1e-6)
        pairs = pairs[d < lim]
    keep = np.ones(n, dtype=bool)
    pairs = np.sort(pairs, axis=1)
    pairs = pairs[np.argsort(pairs[:, 0], kind="stable")]
    for a, b in pairs:
        if keep[a]:
            keep[b] = False
    return keep
