"""The geodesic walk's per-face tables, built a block of faces at a time as walks reach them.

:meth:`Surface._trace_many <tabby_widget.surface.Surface._trace_many>` walks rays face to
face in barycentric coordinates; it reads, per face, the map from 3D directions to
barycentric ones and, per edge, the unfolding into the face across it. On a 1M-face part
building them all takes 1-2 s of CPU, while a first placement crosses a few hundred faces:
so :class:`WalkTables` holds the full-size arrays (allocated with ``np.zeros``: pages stay
untouched until written) and fills a block of :data:`BLOCK` faces when a walk first needs
one. A block is computed with the same arithmetic whether it is built alone, on demand, or
by :meth:`WalkTables.complete` (the warm-up's background fill), so the tables do not depend
on the order the blocks were built in.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .surface import Surface

#: Faces per block (its temporaries, ~20 of (block, 3) floats, stay in cache).
BLOCK = 8192


class WalkTables:
    """Per-face tables of the batched geodesic walk, filled block by block on demand.

    Attributes
    ----------
    bary_t : (3, 3, m) float
      ``bary_t[i, c, f]``: component ``c`` of the gradient of barycentric ``i`` in face
      ``f`` (a 3D vector in ``f``'s plane -> its barycentric components, summing to 0).
    hinge : (9, 3 m) float
      Column ``3 f + k`` is the 3x3 matrix (row-major) taking a barycentric direction of
      face ``f`` across the edge opposite corner ``k`` into the face there (the unfolding
      about that edge, an isometry), in that face's barycentrics. Component-major, so
      that a batch gathers contiguous rows.
    slots : (2, 3 m) int8
      Column ``3 f + k``: the corners, in the face across edge ``k``, of corners ``k + 1``
      and ``k + 2`` of ``f`` (the edge's ends).

    Only the rows of blocks :meth:`need_bary` / :meth:`need_hinge` were asked for are
    filled; read a face's rows only after asking for it. Thread-safe: blocks are built
    under a lock and marked built after their values are written.
    """

    def __init__(self, surface: Surface) -> None:
        self._surface = surface
        self._block = BLOCK
        m = len(surface.faces)
        self.bary_t = np.zeros((3, 3, m))
        self._hinge = np.zeros((9, m, 3))
        self._slots = np.zeros((2, m, 3), dtype=np.int8)
        self.hinge = self._hinge.reshape(9, -1)  # views: filled in place
        self.slots = self._slots.reshape(2, -1)
        count = -(-m // self._block)
        self._has_bary = np.zeros(count, dtype=bool)
        self._has_hinge = np.zeros(count, dtype=bool)
        self._lock = threading.Lock()

    @property
    def to_bary(self) -> np.ndarray:
        """``(m, 3, 3)`` view of :attr:`bary_t`: ``to_bary[f] @ d`` is ``d``'s barycentrics."""
        return self.bary_t.transpose(2, 0, 1)

    @property
    def built(self) -> bool:
        """Whether every block is built."""
        return bool(self._has_hinge.all())

    def need_bary(self, faces: np.ndarray) -> None:
        """Make sure :attr:`bary_t` holds ``faces`` ``(k,) int``."""
        blocks = self._blocks(faces)
        if not self._has_bary[blocks].all():
            with self._lock:
                self._bary_blocks(np.unique(blocks))

    def need_hinge(self, faces: np.ndarray) -> None:
        """Make sure :attr:`hinge` and :attr:`slots` hold the edges of ``faces`` ``(k,) int``
        (and :attr:`bary_t` the faces themselves)."""
        blocks = self._blocks(faces)
        if not self._has_hinge[blocks].all():
            with self._lock:
                for b in np.unique(blocks).tolist():
                    self._hinge_block(b)

    def complete(self) -> None:
        """Build every block not built yet, one at a time (so a walk waits at most one)."""
        for b in np.flatnonzero(~self._has_hinge).tolist():
            with self._lock:
                self._hinge_block(b)

    def _blocks(self, faces: np.ndarray) -> np.ndarray:
        """The blocks of ``faces (k,) int`` (faces of the mesh: the walk checks the faces
        it is given once, at its start, not at every step)."""
        return np.asarray(faces, dtype=np.int64) // self._block

    # ------------------------------------------------------------------ building
    def _rows(self, b: int) -> slice:
        return slice(b * self._block, min((b + 1) * self._block, len(self._surface.faces)))

    def _bary_blocks(self, blocks: np.ndarray) -> None:
        """Pass 1 for ``blocks`` not built yet: barycentric gradients (under the lock)."""
        faces, vt = self._surface.faces, self._surface._vertices_t
        for blk in blocks[~self._has_bary[blocks]].tolist():
            b = self._rows(blk)
            p = vt[:, faces[b]]  # (3, block, 3): component c of corner j
            e0, e1 = p[:, :, 1] - p[:, :, 0], p[:, :, 2] - p[:, :, 0]
            d00, d01, d11 = (e0 * e0).sum(axis=0), (e0 * e1).sum(axis=0), (e1 * e1).sum(axis=0)
            with np.errstate(divide="ignore", invalid="ignore"):  # degenerate faces: non-finite
                den = d00 * d11 - d01 * d01
                rv = (d11 * e0 - d01 * e1) / den
                rw = (d00 * e1 - d01 * e0) / den
            self.bary_t[0, :, b] = -rv - rw
            self.bary_t[1, :, b] = rv
            self.bary_t[2, :, b] = rw
            self._has_bary[blk] = True

    def _hinge_block(self, blk: int) -> None:
        """Pass 2 for block ``blk``: the unfolding about each edge and the edge's ends
        (under the lock; builds the barycentric gradients it reads first)."""
        if self._has_hinge[blk]:
            return
        s = self._surface
        faces, vt, g = s.faces, s._vertices_t, s._across
        normals = s._normals_t
        b = self._rows(blk)
        f = faces[b]
        gb = g[b]
        g_or_f = np.where(gb < 0, np.arange(b.start, b.stop)[:, None], gb)  # (block, 3 k)
        self._bary_blocks(np.unique(np.r_[blk, g_or_f.ravel() // self._block]))
        bary_t = self.bary_t
        p = vt[:, f]
        # unit edge directions: axis[c][:, k] = p[k + 2] - p[k + 1]
        axis = p[:, :, [2, 0, 1]] - p[:, :, [1, 2, 0]]  # (3, block, 3 k)
        with np.errstate(divide="ignore", invalid="ignore"):
            axis /= np.sqrt((axis * axis).sum(axis=0))
        ax, ay, az = axis
        # Unfold: keep the component along the edge, turn the one across it onto g's
        # plane. With d = sum_j db_j p_j: db -> to_bary[g] (axis (axis . d) + out_g
        # (out_f . d)), the sum of two outer products.
        nx, ny, nz = (c[b, None] for c in normals)
        out = (ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx)  # axis x n_f
        pj = [p[:, :, j, None] for j in range(3)]
        along_f = [q[0] * ax + q[1] * ay + q[2] * az for q in pj]  # p_j . axis
        across_f = [q[0] * out[0] + q[1] * out[1] + q[2] * out[2] for q in pj]
        nx, ny, nz = (c[g_or_f] for c in normals)
        out = (ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx)  # axis x n_g
        hinge = self._hinge
        for i in range(3):
            r0, r1, r2 = (bary_t[i, c][g_or_f] for c in range(3))  # to_bary[g, i, c]
            along_g = r0 * ax + r1 * ay + r2 * az
            across_g = r0 * out[0] + r1 * out[1] + r2 * out[2]
            for j in range(3):
                hinge[3 * i + j, b] = along_g * along_f[j] + across_g * across_f[j]
        # the ends of edge k (corners k + 1, k + 2 of f) among the corners of g: the
        # first corner that matches, as argmax would find it
        there = faces[g_or_f]  # (block, 3 k, 3)
        for side in (0, 1):
            hit = there == f[:, [(1 + side) % 3, (2 + side) % 3, side], None]
            self._slots[side, b] = np.where(
                hit[..., 0], 0, np.where(hit[..., 1], 1, np.where(hit[..., 2], 2, 0))
            )
        self._has_hinge[blk] = True  # after the values: a reader never sees zeros
