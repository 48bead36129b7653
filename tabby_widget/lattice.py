"""Grow a lattice over a surface from an anchor, with seams where it meets itself.

The rule behind ``row`` and ``grid`` patterns. Lattice index ``(i, j)`` is the point
``i`` steps along ``u`` and ``j`` along ``v`` from the anchor ``(0, 0)``. The lattice
grows in rounds, a wavefront in ``|i| + |j|``: every node laid in one round proposes its
four neighbours (two for a row) for the next, each reached by one geodesic step from it
(potpourri3d), its frame carried along the step. One convention, because geodesic steps
do not commute on curved surfaces (DESIGN.md section 3): a node ``(i, j)`` is reached
from ``(i, j - sign j)`` (up its column) when that node was laid, else from its
neighbour along the row; on the anchor's row, from ``(i - sign i, 0)``. Where nothing
stops it, this is exactly the spine-then-columns walk of a geodesic grid.

A proposed node is not laid, and never proposed again, when its step ends outside the
region, or when it comes closer than ``reach`` to a node already laid: the lattice has
met itself (it wrapped round a closed body, or columns converged). The wavefronts stop
there, so the pattern ends in a clean seam instead of continuing over what is already
laid, and every two nodes are at least ``reach`` apart. Where columns diverge (negative
curvature, or a dead column), row steps from the live neighbours fill the gap.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .surface import Surface

__all__ = ["Grown", "grow"]

_NO_LIMIT = 2**63 - 1


@dataclass(frozen=True)
class Grown:
    """The nodes of a grown lattice, in the order they were laid.

    Attributes
    ----------
    points : (k, 3) float
    faces : (k,) int
    bary : (k, 3) float
    u : (k, 3) float
      Unit tangent of the lattice's ``u`` direction at each node.
    ij : (k, 2) int
      Lattice indices, unique; the anchor ``(0, 0)`` first.
    """

    points: np.ndarray
    faces: np.ndarray
    bary: np.ndarray
    u: np.ndarray
    ij: np.ndarray


def _tangents(t: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Vectors ``t (k, 3)`` projected into the tangent planes of normals ``n (k, 3)``,
    unit length."""
    t = t - np.einsum("ij,ij->i", t, n)[:, None] * n
    return t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)


def _turn(t: np.ndarray, n: np.ndarray, angle: float) -> np.ndarray:
    """Tangents ``t (k, 3)`` turned by ``angle`` radians CCW about normals ``n (k, 3)``."""
    t = _tangents(t, n)
    return math.cos(angle) * t + math.sin(angle) * np.cross(n, t)


def grow(
    surface: Surface,
    mask: np.ndarray,
    face: int,
    bary: np.ndarray,
    u: np.ndarray,
    s_u: float,
    v_angle: float | None,
    s_v: float,
    reach: float,
    bounds: tuple[int, int, int, int],
    max_nodes: int,
    refuse: Callable[[int], None],
) -> Grown:
    """Grow the lattice from the anchor ``(face, bary)``.

    Parameters
    ----------
    surface : Surface
    mask : (m,) bool
      The region, per face.
    face, bary : int, (3,) float
      The anchor.
    u : (3,) float
      Tangent of the ``u`` step at the anchor.
    s_u, s_v : float
      Step lengths (mm).
    v_angle : float or None
      Angle (radians, CCW about the normal) from ``u`` to ``v``; None grows a row.
    reach : float
      A proposed node closer than this to a laid one is not laid (a seam).
    bounds : (i_min, i_max, j_min, j_max)
      Index range to grow within.
    max_nodes : int
      Once more nodes than this are laid, call ``refuse(count)`` (which raises) and stop.
    refuse : callable

    Returns
    -------
    Grown
    """
    trace = surface.tracer.bound_tracer.trace_geodesic_from_face
    normals = surface.face_normals
    i_lo, i_hi, j_lo, j_hi = bounds
    bary0 = np.asarray(bary, dtype=np.float64)
    pts = surface.points(np.array([face]), bary0[None])
    fcs = np.array([face], dtype=np.int64)
    bar = bary0[None]
    dirs = _tangents(np.asarray(u, dtype=np.float64)[None], normals[fcs])
    ijs: list[tuple[int, int]] = [(0, 0)]
    tried: set[tuple[int, int]] = {(0, 0)}
    steps = [(1, 0), (-1, 0)] if v_angle is None else [(1, 0), (-1, 0), (0, 1), (0, -1)]
    frontier = [0]
    while frontier:
        # the next round's targets, each with its parent by the convention
        targets: dict[tuple[int, int], int] = {}
        for n in frontier:
            i, j = ijs[n]
            for di, dj in steps:
                t = (i + di, j + dj)
                if t in tried or not (i_lo <= t[0] <= i_hi and j_lo <= t[1] <= j_hi):
                    continue
                if t not in targets or _prefer(t, (i, j)):
                    targets[t] = n
        if not targets:
            break
        order = sorted(targets, key=lambda t: (abs(t[1]), abs(t[0]), t[1], t[0]))
        tried.update(order)
        tgt = np.array(order, dtype=np.int64)
        par = np.array([targets[t] for t in order], dtype=np.int64)
        dij = tgt - np.array([ijs[q] for q in par.tolist()], dtype=np.int64)
        along_u = dij[:, 1] == 0
        step = np.where(
            along_u[:, None],
            dij[:, :1] * dirs[par] * s_u,
            dij[:, 1:] * _turn(dirs[par], normals[fcs[par]], v_angle or 0.0) * s_v,
        )
        ends = np.empty((len(order), 3))
        moves = np.empty((len(order), 3))
        for k, (f, q) in enumerate(zip(fcs[par].tolist(), par.tolist(), strict=True)):
            poly = np.asarray(trace(f, bar[q], step[k], _NO_LIMIT))
            ends[k] = poly[-1]
            moves[k] = _last_move(poly, step[k])
        at, faces, bcs = surface.closest(ends)
        live = np.flatnonzero(mask[faces])
        # a seam: closer than ``reach`` to a node laid before, or earlier in this round
        if len(live):
            d, _ = cKDTree(pts).query(at[live], distance_upper_bound=reach)
            live = live[~(d < reach)]
        if len(live) > 1:
            pairs = cKDTree(at[live]).query_pairs(reach, output_type="ndarray")
            if len(pairs):
                drop = np.zeros(len(live), dtype=bool)
                for a, b in np.sort(pairs, axis=1)[np.lexsort(pairs.T[::-1])].tolist():
                    if not drop[a]:
                        drop[b] = True
                live = live[~drop]
        if len(live) == 0:
            break
        nf = normals[faces[live]]
        travel = _tangents(moves[live], nf)
        du, dv = dij[live, :1], dij[live, 1:]
        # the u direction at the new node, from the direction the step arrived in
        new_u = np.where(
            along_u[live, None], du * travel, _turn(dv * travel, nf, -(v_angle or 0.0))
        )
        frontier = list(range(len(pts), len(pts) + len(live)))
        pts = np.concatenate([pts, at[live]])
        fcs = np.concatenate([fcs, faces[live]])
        bar = np.concatenate([bar, bcs[live]])
        dirs = np.concatenate([dirs, new_u])
        ijs.extend(order[k] for k in live.tolist())
        if len(pts) > max_nodes:
            refuse(len(pts))
            break
    return Grown(pts, fcs, bar, dirs, np.array(ijs, dtype=np.int64).reshape(-1, 2))


def _prefer(target: tuple[int, int], parent: tuple[int, int]) -> bool:
    """Whether ``parent`` is the conventional predecessor of ``target``."""
    ti, tj = target
    if tj != 0:
        return parent == (ti, tj - (1 if tj > 0 else -1))
    return parent == (ti - (1 if ti > 0 else -1), 0)


def _last_move(poly: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """The direction of travel at the end of a traced polyline ``(k, 3)``: its last
    segment longer than ``1e-6`` of the step (a trace ending on a vertex or an edge can
    repeat the point, or nearly)."""
    tiny = 1e-12 * float(fallback @ fallback)
    for k in range(len(poly) - 1, 0, -1):
        seg = poly[k] - poly[k - 1]
        if seg @ seg > tiny:
            return seg
    return fallback
