"""Grow a lattice over a surface from an anchor, with seams where it meets itself.

The rule behind ``row`` and ``grid`` patterns. Lattice index ``(i, j)`` is the point
``i`` steps along ``u`` and ``j`` along ``v`` from the anchor ``(0, 0)``. The lattice
grows in rounds, a wavefront out from the anchor: every node laid in one round proposes
those of its four neighbours (two for a row) not proposed before, each reached by one
geodesic step from it (potpourri3d), its frame carried along the step. One convention,
because geodesic steps do not commute on curved surfaces (DESIGN.md section 3): the
anchor's row and the anchor's column are single geodesics; a node off both is reached
up its column from its column neighbour AND one row step from its row neighbour toward
the anchor's column (:func:`_compass`: the crossing of the two geodesic circles, a
Chebyshev net). Plain geodesic columns converge on positively curved regions (by
``cos(d / r)`` at ``d`` from the anchor's row on a body curved at radius ``r``: 8% one
row off the animal's haunch) and diverge on saddles; the compass keeps both spacings
exact along the surface and lets the lattice shear instead. On developable regions
(:func:`developable`) plain column steps are already exact and are used as they are.
Where a column neighbour is missing, the node is reached along its row.

A proposed node is not laid, and never proposed again, when its step ends outside the
region, or when it comes closer than ``reach`` to a node already laid: the lattice has
met itself (it wrapped round a closed body, or sheared so far that a diagonal closed
up). The wavefronts stop there, so the pattern ends in a clean seam instead of
continuing over what is already laid, and every two nodes are at least ``reach`` apart.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import igl
import numpy as np
from scipy.spatial import cKDTree

from .fill import cache, digest
from .surface import Surface
from .walks import both_ways

__all__ = ["Grown", "developable", "grow"]

#: A region is developable for a lattice when its Gaussian curvature times the square of
#: the lattice's step stays under this everywhere: geodesic columns one step apart then
#: converge or spread by well under 0.1% of the step (about K s^2 / 2), far below what the
#: compass corrects. A plain angle-deficit test (1e-9 rad) failed every part read from
#: STL or 3MF: float32 coordinates leave deficits of 3e-8 to 8e-8 rad at flat vertices.
_FLAT_CURVATURE = 1e-3
#: The compass's two steps must meet within this fraction of the shorter spacing.
_COMPASS_TOL = 2e-3
#: Most rounds of the compass's quasi-Newton method; a node keeps its best step if that
#: misses the row neighbour's by at most _COMPASS_ACCEPT tolerances, else its plain one.
_COMPASS_STEPS, _COMPASS_ACCEPT = 8, 5.0
#: Largest turn (radians) of one Newton round, and of a step in all (beyond it the node
#: keeps its plain column step).
_COMPASS_TURN, _COMPASS_MAX = 0.25, 0.8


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
    if v_angle is None:
        return _row(surface, mask, face, bary, u, s_u, reach, bounds[:2], max_nodes, refuse)
    phi = float(v_angle)
    trace = surface.geodesic_polylines
    normals = surface.face_normals
    i_lo, i_hi, j_lo, j_hi = bounds
    bary0 = np.asarray(bary, dtype=np.float64)
    nodes = _Nodes(
        surface.points(np.array([face]), bary0[None]),
        np.array([face], dtype=np.int64),
        bary0[None],
        _tangents(np.asarray(u, dtype=np.float64)[None], normals[[face]]),
        np.zeros((1, 2), dtype=np.int64),
    )
    near = _Near(reach)
    near.add(nodes.points[:1])
    laid = None  # on a developable region plain column steps are already exact
    if not developable(surface, mask, max(s_u, s_v)):
        laid = _Index(np.zeros((1, 2), dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(1))
    moves = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])
    frontier = np.zeros(1, dtype=np.int64)
    width = j_hi - j_lo + 1
    tried = np.array([-i_lo * width - j_lo], dtype=np.int64)  # sorted keys of (i, j)
    while len(frontier):
        # this round's targets: the frontier's neighbours not tried before, each from its
        # conventional parent
        fij = nodes.ij[frontier]
        tij = (fij[:, None, :] + moves[None]).reshape(-1, 2)
        par = np.repeat(frontier, len(moves))
        step = np.tile(moves, (len(frontier), 1))
        ok = (tij[:, 0] >= i_lo) & (tij[:, 0] <= i_hi) & (tij[:, 1] >= j_lo) & (tij[:, 1] <= j_hi)
        key = (tij[:, 0] - i_lo) * width + (tij[:, 1] - j_lo)
        at_key = np.minimum(np.searchsorted(tried, key), len(tried) - 1)
        ok &= tried[at_key] != key
        tij, par, step, key = tij[ok], par[ok], step[ok], key[ok]
        if len(tij) == 0:
            break
        # up the column where the target is off the anchor's row, else along the row
        preferred = np.where(tij[:, 1] != 0, step[:, 0] == 0, step[:, 1] == 0)
        first = np.lexsort((~preferred, key))
        sorted_keys = key[first]
        head = np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]
        unique_keys, pick = sorted_keys[head], first[head]
        tij, par, step = tij[pick], par[pick], step[pick]
        tried = np.insert(tried, np.searchsorted(tried, unique_keys), unique_keys)
        order = np.lexsort((tij[:, 0], tij[:, 1], np.abs(tij[:, 0]), np.abs(tij[:, 1])))
        tij, par, step = tij[order], par[order], step[order]
        along_u = step[:, 1] == 0
        pdir = nodes.u[par]
        vec = np.where(
            along_u[:, None],
            step[:, :1] * pdir * s_u,
            step[:, 1:] * _turn(pdir, normals[nodes.faces[par]], phi) * s_v,
        )
        tail = _tails(trace, nodes.faces[par], nodes.bary[par], vec)
        # off the anchor's row and column: the compass meets the row neighbour too
        meet = np.zeros(0, dtype=np.int64)
        turn = np.zeros(len(tij))
        if laid is not None:
            toward = tij.copy()
            toward[:, 0] -= np.sign(tij[:, 0])
            row_nb = laid.find(toward)
            meet = np.flatnonzero(~along_u & (tij[:, 0] != 0) & (row_nb >= 0))
        if len(meet):
            assert laid is not None
            tail[:, meet], vec[meet], turn[meet] = _compass(
                surface,
                trace,
                (nodes.faces[par[meet]], nodes.bary[par[meet]], vec[meet]),
                (nodes.faces[row_nb[meet]], nodes.bary[row_nb[meet]], nodes.points[row_nb[meet]]),
                tail[:, meet],
                s_u,
                _COMPASS_TOL * min(s_u, s_v),
                laid.turn[row_nb[meet]],  # the row neighbour's turn: the net shears smoothly
            )
        at, faces, bcs = surface.closest(tail[2])
        live = np.flatnonzero(mask[faces])
        live = live[near.free(at[live])]  # a seam: the lattice has met itself here
        if len(live) == 0:
            break
        nf = normals[faces[live]]
        travel = _tangents(_last_move(tail[:, live], vec[live]), nf)
        # the u direction at the new node, from the direction the step arrived in
        du, dv = step[live, :1], step[live, 1:]
        new_u = np.where(along_u[live, None], du * travel, _turn(dv * travel, nf, -phi))
        frontier = nodes.extend(at[live], faces[live], bcs[live], new_u, tij[live])
        if laid is not None:
            laid.add(tij[live], frontier, turn[live])
        near.add(at[live])
        if nodes.count > max_nodes:
            refuse(nodes.count)
            break
    return nodes.grown()


def _row(
    surface: Surface,
    mask: np.ndarray,
    face: int,
    bary: np.ndarray,
    u: np.ndarray,
    s_u: float,
    reach: float,
    bounds: tuple[int, int],
    max_nodes: int,
    refuse: Callable[[int], None],
) -> Grown:
    """:func:`grow` for a row: its two walks are single geodesics, traced in a few long
    chunks (:func:`~tabby_widget.walks.both_ways`), then laid step by step both ways at
    once; each direction ends at its first sample closer than ``reach`` to one laid."""
    bary0 = np.asarray(bary, dtype=np.float64)
    n0 = surface.face_normals[face]
    u0 = _tangents(np.asarray(u, dtype=np.float64)[None], n0[None])[0]
    fwd, back = min(bounds[1], max_nodes), min(-bounds[0], max_nodes)  # no longer walks
    w = both_ways(surface, [face], bary0[None], u0[None], s_u, fwd, back, mask)
    sign = 1 - 2 * w.walk  # the walk is 0 forwards (i > 0), 1 backwards
    pts = np.concatenate([surface.points(np.array([face]), bary0[None]), w.points])
    # laid in rounds of |i|, the backward step first (the order grow uses)
    order = np.r_[0, 1 + np.lexsort((sign, w.step))]
    pairs = cKDTree(pts).query_pairs(reach, output_type="ndarray")
    laid = np.zeros(len(pts), dtype=bool)
    laid[0] = True
    if len(pairs) == 0:
        laid[:] = True
    else:
        rank = np.empty(len(order), dtype=np.int64)
        rank[order] = np.arange(len(order))
        earlier: list[list[int]] = [[] for _ in range(len(pts))]
        for a, b in pairs.tolist():
            later, first = (a, b) if rank[a] > rank[b] else (b, a)
            earlier[later].append(first)
        alive = [True, True]
        for q in order[1:].tolist():
            walk = int(w.walk[q - 1])
            if alive[walk] and not any(laid[e] for e in earlier[q]):
                laid[q] = True
            else:
                alive[walk] = False
    keep = order[laid[order]]
    if len(keep) > max_nodes:
        refuse(len(keep))  # at least that many: the walks stopped at max_nodes steps
    rest = keep[1:] - 1
    ij = np.zeros((len(keep), 2), dtype=np.int64)
    ij[1:, 0] = sign[rest] * w.step[rest]
    return Grown(
        pts[keep],
        np.r_[face, w.faces[rest]].astype(np.int64),
        np.concatenate([bary0[None], w.bary[rest]]),
        np.concatenate([u0[None], sign[rest, None] * w.tangents[rest]]),
        ij,
    )


class _Nodes:
    """Growable arrays of the laid nodes (capacity doubles, so appending is amortised)."""

    def __init__(
        self, points: np.ndarray, faces: np.ndarray, bary: np.ndarray, u: np.ndarray, ij: np.ndarray
    ) -> None:
        self.count = len(points)
        self._arrays = [points, faces, bary, u, ij]

    @property
    def points(self) -> np.ndarray:
        return self._arrays[0]

    @property
    def faces(self) -> np.ndarray:
        return self._arrays[1]

    @property
    def bary(self) -> np.ndarray:
        return self._arrays[2]

    @property
    def u(self) -> np.ndarray:
        return self._arrays[3]

    @property
    def ij(self) -> np.ndarray:
        return self._arrays[4]

    def extend(self, *rows: np.ndarray) -> np.ndarray:
        """Append rows (one array per field); returns the new nodes' indices."""
        n, k = self.count, len(rows[0])
        if n + k > len(self._arrays[0]):
            size = max(2 * (n + k), 64)
            grown = []
            for a in self._arrays:
                b = np.empty((size, *a.shape[1:]), dtype=a.dtype)
                b[:n] = a[:n]
                grown.append(b)
            self._arrays = grown
        for a, r in zip(self._arrays, rows, strict=True):
            a[n : n + k] = r
        self.count = n + k
        return np.arange(n, n + k)

    def grown(self) -> Grown:
        n = self.count
        p, f, b, u, ij = (a[:n].copy() for a in self._arrays)
        return Grown(p, f, b, u, ij)


class _Near:
    """Which new points are at least ``reach`` from every point added so far.

    A KD-tree over most points, rebuilt as they grow by an eighth, and one over the
    recent rest, rebuilt each call: a few rebuilds in all instead of one per round.
    """

    def __init__(self, reach: float) -> None:
        self.reach = reach
        self.old: cKDTree | None = None
        self.n_old = 0
        self.recent: list[np.ndarray] = []
        self.n_recent = 0
        self.all = np.zeros((0, 3))

    def add(self, p: np.ndarray) -> None:
        self.recent.append(p)
        self.n_recent += len(p)
        if self.n_recent > max(256, self.n_old // 8):
            self.all = np.concatenate([self.all, *self.recent])
            self.old, self.n_old = cKDTree(self.all), len(self.all)
            self.recent, self.n_recent = [], 0

    def free(self, p: np.ndarray) -> np.ndarray:
        """(k,) bool for points ``p (k, 3)`` in order: none closer than ``reach`` to an
        added point or to an earlier free one of ``p``."""
        ok = np.ones(len(p), dtype=bool)
        if len(p) == 0:
            return ok
        for tree in (self.old, cKDTree(np.concatenate(self.recent)) if self.recent else None):
            if tree is not None:
                d, _ = tree.query(p, distance_upper_bound=self.reach)
                ok &= ~(d < self.reach)
        live = np.flatnonzero(ok)
        if len(live) > 1:
            pairs = cKDTree(p[live]).query_pairs(self.reach, output_type="ndarray")
            if len(pairs):
                drop = np.zeros(len(live), dtype=bool)
                for a, b in np.sort(pairs, axis=1)[np.lexsort(pairs.T[::-1])].tolist():
                    if not drop[a]:
                        drop[b] = True
                ok[live[drop]] = False
        return ok


def developable(surface: Surface, mask: np.ndarray, step: float) -> bool:
    """Whether the region is developable at the scale of a lattice step ``step`` (mm):
    at every vertex inside it, the Gaussian curvature (angle deficit from
    ``igl.gaussian_curvature`` over a third of the incident faces' area) times ``step**2``
    is under ``_FLAT_CURVATURE``, so geodesic quadrilaterals close and columns stay one
    step apart. Cached per (surface, mask, step)."""
    store = cache(surface)
    key = ("developable", digest(mask), float(step))
    if key not in store:
        inner = np.ones(len(surface.vertices), dtype=bool)
        inner[surface.faces[~mask].ravel()] = False
        inner[np.setdiff1d(np.arange(len(inner)), surface.faces[mask].ravel())] = False
        deficit = igl.gaussian_curvature(surface.vertices, surface.faces)
        third = np.bincount(
            surface.faces.ravel(),
            np.repeat(surface.face_areas / 3.0, 3),
            minlength=len(surface.vertices),
        )
        curvature = np.abs(deficit[inner]) / np.maximum(third[inner], 1e-300)
        store[key] = bool(curvature.max(initial=0.0) * step**2 <= _FLAT_CURVATURE)
    return store[key]


def _tails(
    trace: Callable[[np.ndarray, np.ndarray, np.ndarray], list[np.ndarray]],
    faces: np.ndarray,
    bary: np.ndarray,
    vecs: np.ndarray,
) -> np.ndarray:
    """(3, k, 3): the last three points of the geodesics ``vecs (k, 3)`` traced from
    ``(faces[k], bary[k])`` (the start repeated where a trace has fewer points) by
    ``trace`` (:meth:`Surface.geodesic_polylines`)."""
    tail = np.empty((3, len(vecs), 3))
    for k, poly in enumerate(trace(faces, bary, vecs)):
        tail[:, k] = poly[-3:] if len(poly) > 2 else poly[[0, 0, -1]]
    return tail


def _compass(
    surface: Surface,
    trace: Callable[[np.ndarray, np.ndarray, np.ndarray], list[np.ndarray]],
    column: tuple[np.ndarray, np.ndarray, np.ndarray],
    row: tuple[np.ndarray, np.ndarray, np.ndarray],
    tail: np.ndarray,
    s_row: float,
    tol: float,
    turn: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes one geodesic step from their column parent AND from their row neighbour.

    The point ``P = exp_B(s_col * dir_B) = exp_A(s_row * dir_A)`` (where the two geodesic
    circles cross, on the side the plain column step lands on), found by a quasi-Newton
    method (Broyden) in the two directions' angles: each round traces both steps and
    turns them to close the gap ``P_A - P_B`` by a 2x2 least-squares solve with the
    Jacobian ``[s_row (n x t_A), -s_col (n x t_B)]`` (an end moves sideways by the step
    length per radian turned), updated from the steps taken.

    Parameters
    ----------
    surface : Surface
    trace : callable
      The surface's :meth:`~tabby_widget.Surface.geodesic_polylines`.
    column : (faces (k,), bary (k, 3), vec (k, 3))
      The column parents ``B`` and the plain column steps from them (as long as the
      column spacing).
    row : (faces (k,), bary (k, 3), points (k, 3))
      The row neighbours ``A``.
    tail : (3, k, 3)
      The last points of the plain column steps' traces.
    s_row : float
      The row spacing.
    tol : float
      The two steps' ends have met when they are this close (mm).
    turn : (k,) float
      First guess of each column step's turn (radians CCW from the plain step).

    Returns
    -------
    tail : (3, k, 3), vec : (k, 3), turn : (k,)
      The column steps whose ends meet the row neighbour's step best in
      :data:`_COMPASS_STEPS` rounds, and their turns; the plain steps (turn 0) where
      those miss by more than :data:`_COMPASS_ACCEPT` times ``tol``.
    """
    b_f, b_b, b_vec = column
    a_f, a_b, a_p = row
    normals = surface.face_normals
    k = len(b_f)
    s_col = np.linalg.norm(b_vec, axis=1)
    d_b = b_vec / s_col[:, None]
    perp_b = np.cross(normals[b_f], d_b)
    theta = np.zeros((k, 2))  # turns of the row step (A) and of the column step (B)
    theta[:, 1] = turn
    cur_tail, cur_vec = tail.copy(), b_vec.copy()
    guess = np.flatnonzero(turn != 0.0)
    if len(guess):
        tb = turn[guess, None]
        vb = (np.cos(tb) * d_b[guess] + np.sin(tb) * perp_b[guess]) * s_col[guess, None]
        cur_tail[:, guess], cur_vec[guess] = _tails(trace, b_f[guess], b_b[guess], vb), vb
    d_a = _tangents(cur_tail[2] - a_p, normals[a_f])  # aimed at the first guess
    perp_a = np.cross(normals[a_f], d_a)
    out_tail, out_vec, out_turn = tail.copy(), b_vec.copy(), np.zeros(k)
    best = np.full(k, np.inf)  # the gap of the best step so far
    jac = np.zeros((k, 3, 2))
    last_r, last_theta = np.zeros((k, 3)), np.zeros((k, 2))
    todo = np.arange(k)
    for round_ in range(_COMPASS_STEPS):
        ta = theta[todo, 0, None]
        va = (np.cos(ta) * d_a[todo] + np.sin(ta) * perp_a[todo]) * s_row
        a_tail = _tails(trace, a_f[todo], a_b[todo], va)
        r = a_tail[2] - cur_tail[2, todo]
        gap = np.sqrt(np.einsum("ij,ij->i", r, r))
        better = gap < best[todo]
        won = todo[better]
        out_tail[:, won], out_vec[won], best[won] = cur_tail[:, won], cur_vec[won], gap[better]
        out_turn[won] = theta[won, 1]
        if round_ == 0:  # the Jacobian from the directions the two steps arrive in
            _, f_p, _ = surface.closest(cur_tail[2, todo])
            n_p = normals[f_p]
            t_a = _tangents(_last_move(a_tail, va), n_p)
            t_b = _tangents(_last_move(cur_tail[:, todo], cur_vec[todo]), n_p)
            jac[todo, :, 0] = s_row * np.cross(n_p, t_a)
            jac[todo, :, 1] = -s_col[todo, None] * np.cross(n_p, t_b)
        else:  # Broyden: the Jacobian corrected by the step just taken
            dt = theta[todo] - last_theta[todo]
            miss = r - last_r[todo] - np.einsum("kij,kj->ki", jac[todo], dt)
            dd = np.maximum(np.einsum("ij,ij->i", dt, dt), 1e-300)
            jac[todo] += miss[:, :, None] * (dt / dd[:, None])[:, None, :]
        last_r[todo], last_theta[todo] = r, theta[todo]
        going = gap > tol
        todo, r = todo[going], r[going]
        if len(todo) == 0 or round_ == _COMPASS_STEPS - 1:
            break
        j = jac[todo]
        a11 = np.einsum("ki,ki->k", j[:, :, 0], j[:, :, 0])
        a12 = np.einsum("ki,ki->k", j[:, :, 0], j[:, :, 1])
        a22 = np.einsum("ki,ki->k", j[:, :, 1], j[:, :, 1])
        g1 = -np.einsum("ki,ki->k", j[:, :, 0], r)
        g2 = -np.einsum("ki,ki->k", j[:, :, 1], r)
        det = a11 * a22 - a12 * a12
        solvable = det > 1e-6 * a11 * a22  # the two steps do not arrive parallel
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.stack([(a22 * g1 - a12 * g2) / det, (a11 * g2 - a12 * g1) / det], 1)
        step = np.clip(np.where(solvable[:, None], step, 0.0), -_COMPASS_TURN, _COMPASS_TURN)
        theta[todo] += step
        todo = todo[solvable & (np.abs(theta[todo]) <= _COMPASS_MAX).all(axis=1)]
        tb = theta[todo, 1, None]
        vb = (np.cos(tb) * d_b[todo] + np.sin(tb) * perp_b[todo]) * s_col[todo, None]
        cur_tail[:, todo], cur_vec[todo] = _tails(trace, b_f[todo], b_b[todo], vb), vb
    plain = best > _COMPASS_ACCEPT * tol
    out_tail[:, plain], out_vec[plain], out_turn[plain] = tail[:, plain], b_vec[plain], 0.0
    return out_tail, out_vec, out_turn


class _Index:
    """Lattice index ``(i, j)`` -> laid node, for batches of lookups; and each node's
    compass turn (``turn[node]``, nodes added in order)."""

    def __init__(self, ij: np.ndarray, nodes: np.ndarray, turn: np.ndarray) -> None:
        self.keys = np.zeros(0, dtype=np.int64)
        self.nodes = np.zeros(0, dtype=np.int64)
        self.turn = np.zeros(0)
        self.add(ij, nodes, turn)

    @staticmethod
    def _key(ij: np.ndarray) -> np.ndarray:
        return ij[:, 0].astype(np.int64) * (1 << 32) + ij[:, 1]

    def add(self, ij: np.ndarray, nodes: np.ndarray, turn: np.ndarray) -> None:
        self.turn = np.concatenate([self.turn, turn])
        keys = np.concatenate([self.keys, self._key(ij)])
        order = np.argsort(keys, kind="stable")
        self.keys, self.nodes = keys[order], np.concatenate([self.nodes, nodes])[order]

    def find(self, ij: np.ndarray) -> np.ndarray:
        """(k,) node of each index ``ij (k, 2)``, -1 where none was laid."""
        key = self._key(ij)
        at = np.minimum(np.searchsorted(self.keys, key), len(self.keys) - 1)
        return np.where(self.keys[at] == key, self.nodes[at], -1)


def _last_move(tail: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """(k, 3) directions of travel at the ends of traces, from their last three points
    ``tail (3, k, 3)``: the last segment, or the one before where a trace ending on a
    vertex or an edge repeats its end point (nearly); ``fallback (k, 3)`` if both are."""
    tiny = 1e-12 * np.einsum("ij,ij->i", fallback, fallback)[:, None]
    last, before = tail[2] - tail[1], tail[1] - tail[0]
    out = np.where((last * last).sum(axis=1, keepdims=True) > tiny, last, before)
    return np.where((out * out).sum(axis=1, keepdims=True) > tiny, out, fallback)
