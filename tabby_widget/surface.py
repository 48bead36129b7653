"""The surface a texture is designed on: a closed triangle mesh plus cached operators.

:class:`Surface` owns one watertight, winding-consistent mesh and lazily builds what the
rest of the toolkit asks of it: feature-aware normals, closest-point queries (libigl
AABB), raycasts (embree through trimesh), and a geodesic tracer (potpourri3d) used by the
exponential map that bends an element onto the surface.

Loading and repair live in :mod:`tabby_widget.io`; a Surface only accepts meshes that are
already closed volumes, so everything downstream can rely on that.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, TypeVar

import igl
import numpy as np
import potpourri3d as pp3d
import trimesh

from .corner_normals import CornerNormals
from .errors import MeshError, PlacementError
from .traces import Geodesics, Recorder
from .walk_tables import WalkTables

#: Faces whose normals differ by more than this many degrees meet at a sharp edge; normals
#: are not averaged across it.
FEATURE_ANGLE = 40.0


#: Faces a batched geodesic walk crosses before it hands its unfinished rays to potpourri3d.
_MAX_CROSSINGS = 5_000

#: Faces per block of the per-face arrays computed from gathered triangles (a block's
#: ``(b, 3, 3)`` corners and temporaries stay in cache).
_FACE_BLOCK = 8192

_T = TypeVar("_T")

#: Held while a Surface makes its walk tables or corner-normal cache (only the making:
#: the filling has its own lock).
_TABLES_LOCK = threading.Lock()

#: potpourri3d's iteration limit for a trace: none (a geodesic ends where its length does).
_NO_LIMIT = 2**62

#: Parts of this many faces or more trace their patterns' geodesics with the batched walk,
#: not potpourri3d (see :meth:`Surface.geodesic_polylines`).
WALKED_PATTERN_FACES = 400_000

#: Faces a ray going on from a vertex turns past, at most (a vertex's valence bounds it).
_MAX_FAN = 256


@dataclass(frozen=True)
class SurfacePoint:
    """A point on a surface given intrinsically: a face and barycentric coordinates.

    Attributes
    ----------
    face : int
      Index of the triangle.
    bary : (3,) tuple of float
      Barycentric coordinates in that triangle, non-negative, summing to one.
    """

    face: int
    bary: tuple[float, float, float]

    def __post_init__(self) -> None:
        try:
            face = int(self.face)
            bary = tuple(float(b) for b in self.bary)
        except (TypeError, ValueError) as exc:
            raise PlacementError(
                f"a surface point needs an integer face and three barycentric numbers, "
                f"got face={self.face!r}, bary={self.bary!r}"
            ) from exc
        if face != self.face or len(bary) != 3:
            raise PlacementError(
                f"a surface point needs an integer face and three barycentric numbers, "
                f"got face={self.face!r}, bary={self.bary!r}"
            )
        if not all(np.isfinite(bary)):
            raise PlacementError(f"barycentric coordinates must be finite, got {bary}")
        if min(bary) < -1e-6 or abs(sum(bary) - 1.0) > 1e-6:
            raise PlacementError(
                f"barycentric coordinates must be non-negative and sum to 1, got {bary}"
            )
        object.__setattr__(self, "face", face)
        object.__setattr__(self, "bary", bary)

    def to_dict(self) -> dict[str, Any]:
        return {"face": self.face, "bary": list(self.bary)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SurfacePoint:
        return cls(d["face"], tuple(d["bary"]))


def _corner_normals_pairwise(
    vert: np.ndarray, face: np.ndarray, corner: np.ndarray, fn: np.ndarray, angles: np.ndarray
) -> np.ndarray:
    """Feature-aware corner normals of the incidences given, compared pair by pair.

    Parameters
    ----------
    vert, face, corner : (c,) int
      Incidences (vertex, face, corner of that face): every incidence of each vertex
      named, in any order.
    fn : (m, 3) float
      Unit face normals.
    angles : (m, 3) float
      Corner angles.

    Returns
    -------
    (c, 3) float
      Per incidence, the unit angle-weighted mean of the normals of the faces around
      its vertex within :data:`FEATURE_ANGLE` of its own face's normal.
    """
    order = np.argsort(vert, kind="stable")
    vert, face, corner = vert[order], face[order], corner[order]
    starts = np.flatnonzero(np.r_[True, vert[1:] != vert[:-1]])
    counts = np.diff(np.r_[starts, len(vert)])
    # all ordered pairs (a, b) of incidences sharing a vertex
    group = np.repeat(np.arange(len(starts)), counts)
    pair_count = counts[group]
    a = np.repeat(np.arange(len(vert)), pair_count)
    offs = np.arange(len(a)) - np.repeat(np.cumsum(pair_count) - pair_count, pair_count)
    b = starts[group[a]] + offs
    cos_limit = np.cos(np.radians(FEATURE_ANGLE))
    keep = np.einsum("ij,ij->i", fn[face[a]], fn[face[b]]) >= cos_limit
    a, b = a[keep], b[keep]
    weights = angles[face[b], corner[b]][:, None] * fn[face[b]]
    acc: np.ndarray = np.column_stack(
        [np.bincount(a, weights=weights[:, k], minlength=len(vert)) for k in range(3)]
    )
    acc /= np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-300)
    out = np.empty_like(acc)
    out[order] = acc
    return out


class Surface:
    """A closed triangle mesh with the operators texture design needs.

    Parameters
    ----------
    mesh : trimesh.Trimesh
      The part. It is repaired where that is safe (see :func:`tabby_widget.io.prepare`);
      a mesh that cannot be made a closed volume raises :class:`MeshError`.
    source : dict, optional
      Where the mesh came from: ``{"path": str}`` (the file it was read from, recorded
      with its hash) or ``{"sample": name}`` (checked: it must be that sample, unchanged).
      By default a mesh made by :mod:`tabby_widget.samples` is recognised by a digest of
      its arrays, and any other mesh is embedded in saved designs.
    """

    def __init__(
        self,
        mesh: trimesh.Trimesh,
        *,
        source: dict[str, Any] | None = None,
        name: str = "mesh",
    ) -> None:
        from .io import prepare
        from .provenance import surface_source

        if not isinstance(mesh, trimesh.Trimesh):
            raise MeshError(f"Surface needs a trimesh.Trimesh, got {type(mesh).__name__}")
        prepared, report = prepare(mesh, name=name)
        self.mesh: trimesh.Trimesh = prepared
        #: What loading and repair did, in words (merged vertices, dropped slivers, ...).
        self.report: tuple[str, ...] = tuple(report)
        # never from mesh.metadata: trimesh fills it from a file's glTF extras
        self.source: dict[str, Any] = surface_source(mesh, source)
        self.name = name

    @classmethod
    def load(cls, path: str | Path, *, decimate: int | None = None) -> Surface:
        """Read a mesh file (STL, OBJ, PLY, OFF, GLB, 3MF) and repair it where safe.

        ``decimate=N`` simplifies a part of more than ``N`` triangles to at most ``N``
        (a file over ``limits.max_faces`` is refused without it); the surface's report says
        by how much it moved, and saved designs record ``N`` with the file to replay it.
        """
        from .io import read_mesh

        mesh, report = read_mesh(path, decimate=decimate)
        source: dict[str, Any] = {"path": str(path)}
        if decimate is not None:
            source["decimate"] = decimate
        surface = cls(mesh, source=source, name=Path(path).name)
        # a simplified mesh was repaired before simplifying: say each repair once
        surface.report = tuple(dict.fromkeys(tuple(report) + surface.report))
        return surface

    def __repr__(self) -> str:
        return (
            f"<Surface {self.name!r}: {len(self.vertices)} vertices, {len(self.faces)} faces, "
            f"{self.extent[0]:.1f} x {self.extent[1]:.1f} x {self.extent[2]:.1f}>"
        )

    # ------------------------------------------------------------------ arrays
    @cached_property
    def vertices(self) -> np.ndarray:
        """(n, 3) float64, C-contiguous, read-only."""
        v = np.ascontiguousarray(self.mesh.vertices, dtype=np.float64)
        v.flags.writeable = False
        return v

    @cached_property
    def faces(self) -> np.ndarray:
        """(m, 3) int64, C-contiguous, read-only."""
        f = np.ascontiguousarray(self.mesh.faces, dtype=np.int64)
        f.flags.writeable = False
        return f

    @cached_property
    def extent(self) -> np.ndarray:
        """(3,) float: axis-aligned bounding box size."""
        return np.ptp(self.vertices, axis=0)

    @cached_property
    def scale(self) -> float:
        """Length of the bounding box diagonal."""
        return float(np.linalg.norm(self.extent))

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) float: unit outward face normals."""
        return np.asarray(self.mesh.face_normals, dtype=np.float64)

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) float."""
        return np.asarray(self.mesh.area_faces, dtype=np.float64)

    @cached_property
    def face_angles(self) -> np.ndarray:
        """(m, 3) float: the angle (radians) at each corner of each face.

        trimesh's ``face_angles``, without caching the mesh's ``(m, 3, 3)`` triangles:
        computed a block of faces at a time (row by row the same arithmetic), so the
        triangles gathered stay in cache.
        """
        return self._per_face_block(trimesh.triangles.angles)

    @cached_property
    def face_centers(self) -> np.ndarray:
        """(m, 3) float: face centroids (trimesh's ``triangles_center``, likewise)."""
        return self._per_face_block(lambda tri: tri.mean(axis=1))

    def _per_face_block(self, fn: Any) -> np.ndarray:
        """``fn(triangles)`` (``(b, 3, 3)`` -> ``(b, 3)``) of every face, by blocks of
        :data:`_FACE_BLOCK` faces."""
        v, f = self.vertices, self.faces
        out = np.empty((len(f), 3))
        for lo in range(0, len(f), _FACE_BLOCK):
            out[lo : lo + _FACE_BLOCK] = fn(v[f[lo : lo + _FACE_BLOCK]])
        return out

    @cached_property
    def corner_normals(self) -> np.ndarray:
        """(m, 3, 3) float: a unit normal per face corner, smoothed only across soft edges.

        Corner ``(f, i)`` averages (angle-weighted) the normals of the faces around vertex
        ``faces[f, i]`` that are within :data:`FEATURE_ANGLE` of face ``f``, so offsets
        along interpolated normals stay perpendicular to flat faces of CAD parts while
        following curved ones smoothly.

        Most vertices are *smooth*: every face around them is within half of
        :data:`FEATURE_ANGLE` (less a margin far above rounding) of their angle-weighted
        mean normal, so any two of those faces are within :data:`FEATURE_ANGLE` of each
        other and each corner there averages all of them: one ``np.bincount`` per axis.
        Only the faces around the other vertices (creases, corners) are compared pair by
        pair (:func:`_corner_normals_pairwise`).
        """
        faces, fn = self.faces, self.face_normals
        angles = self.face_angles
        n_v = len(self.vertices)
        vert = faces.ravel()
        fn3 = np.repeat(fn, 3, axis=0)  # (3m, 3): the normal of each corner's face
        weights = angles.reshape(-1, 1) * fn3
        total: np.ndarray = np.column_stack(
            [np.bincount(vert, weights=weights[:, k], minlength=n_v) for k in range(3)]
        )
        del weights
        length = np.sqrt((total * total).sum(axis=1))
        total /= np.maximum(length, 1e-300)[:, None]
        cos_mean = np.einsum("ij,ij->i", fn3, total[vert])
        del fn3
        # within FEATURE_ANGLE / 2 - 0.1 degree of the mean: pairs within FEATURE_ANGLE - 0.2
        rough = (cos_mean < np.cos(np.radians(FEATURE_ANGLE / 2.0 - 0.1))) | (length[vert] <= 0.0)
        bad = np.zeros(n_v, dtype=bool)
        bad[vert[rough]] = True
        out = total[vert].reshape(-1, 3, 3)
        if bad.any():
            corners = np.flatnonzero(bad[vert])
            out.reshape(-1, 3)[corners] = _corner_normals_pairwise(
                vert[corners], corners // 3, corners % 3, fn, angles
            )
        return out

    @property
    def _corner_normals(self) -> CornerNormals:
        """:attr:`corner_normals` of the faces asked for (:class:`~tabby_widget.
        corner_normals.CornerNormals`), made once."""
        return self._once("_corner_normals_made", CornerNormals)

    def _once(self, key: str, make: Callable[[Surface], _T]) -> _T:
        """``make(self)``, made the first time and kept as ``key``, under a lock: from
        Python 3.12 ``cached_property`` does not lock, and the warm-up and a first drop
        may ask at once."""
        made = self.__dict__.get(key)
        if made is None:
            with _TABLES_LOCK:
                made = self.__dict__.get(key)
                if made is None:
                    made = self.__dict__[key] = make(self)
        return made

    @cached_property
    def _valence(self) -> np.ndarray:
        """(n,) int: how many faces meet at each vertex."""
        return np.bincount(self.faces.ravel(), minlength=len(self.vertices))

    @cached_property
    def face_adjacency(self) -> np.ndarray:
        """(k, 2) int: pairs of faces sharing an edge (trimesh's, cached)."""
        return np.asarray(self.mesh.face_adjacency, dtype=np.int64)

    @cached_property
    def dihedral_angles(self) -> np.ndarray:
        """(k,) float: angle in radians between the normals of each adjacent face pair."""
        return np.asarray(self.mesh.face_adjacency_angles, dtype=np.float64)

    # ------------------------------------------------------------------ queries
    @cached_property
    def _aabb(self) -> igl.AABB:
        tree = igl.AABB()
        tree.init(self.vertices, self.faces)
        return tree

    @cached_property
    def tracer(self) -> pp3d.GeodesicTracer:
        """potpourri3d geodesic tracer over this mesh (built on first use)."""
        return pp3d.GeodesicTracer(self.vertices, self.faces)

    @cached_property
    def _across(self) -> np.ndarray:
        """(m, 3) int: the face across the edge opposite each corner (-1: open edge).

        From trimesh's face adjacency (cached, and shared with the region code).
        """
        pairs = self.face_adjacency
        edges = np.asarray(self.mesh.face_adjacency_edges, dtype=np.int64)
        out = np.full((len(self.faces), 3), -1, dtype=np.int64)
        for side in (0, 1):
            f = self.faces[pairs[:, side]]
            corner = np.argmax((f != edges[:, :1]) & (f != edges[:, 1:]), axis=1)
            out[pairs[:, side], corner] = pairs[:, 1 - side]
        return out

    @property
    def _walk_tables(self) -> WalkTables:
        """The walk's per-face tables, built a block of faces at a time as walks reach
        them (:class:`~tabby_widget.walk_tables.WalkTables`), made once."""
        return self._once("_walk_tables_made", WalkTables)

    @cached_property
    def _walk(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The walk's tables, every block built: ``to_bary (m, 3, 3)``, ``hinge (9, 3 m)``,
        ``slots (2, 3 m)`` (see :class:`~tabby_widget.walk_tables.WalkTables`)."""
        tables = self._walk_tables
        tables.complete()
        return tables.to_bary, tables.hinge, tables.slots

    @cached_property
    def _normals_t(self) -> np.ndarray:
        """(3, m) float: :attr:`face_normals` component-major, for batched gathers."""
        return np.ascontiguousarray(self.face_normals.T)

    @cached_property
    def _vertices_t(self) -> np.ndarray:
        """(3, n) float: :attr:`vertices` component-major, for batched gathers."""
        return np.ascontiguousarray(self.vertices.T)

    @cached_property
    def _faces_t(self) -> np.ndarray:
        """(3, m) int: :attr:`faces` corner-major, for batched gathers."""
        return np.ascontiguousarray(self.faces.T)

    @cached_property
    def _fans(self) -> tuple[np.ndarray, np.ndarray]:
        """``corner_angles (m, 3)`` and ``angle_sums (n,)`` (radians) for vertex crossings."""
        angles = self.face_angles  # shared with corner_normals (trimesh's, uncached there)
        sums = np.bincount(self.faces.ravel(), angles.ravel(), minlength=len(self.vertices))
        return angles, sums

    def _trace_many(
        self,
        faces: np.ndarray,
        bary: np.ndarray,
        vecs: np.ndarray,
        record: Recorder | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Geodesic ends of many rays at once, walked face to face and unfolded at edges.

        The straightest geodesics potpourri3d traces (straight within a face, turned
        about each crossed edge onto the next face), for all rays in one numpy loop over
        barycentric coordinates; a ray that runs into a vertex leaves it with equal angles
        on either side (:meth:`_leave_vertex`). A ray that starts on a vertex heading out
        of its start face across one edge at the vertex is unfolded across that edge like
        any crossing (exact on a flat vertex; on a curved one, the continuation from the
        given face's side), and from there on a vertex it meets counts as passed through.
        Left to the caller (``ok`` False): rays that start on a vertex that is not flat
        heading out across both its edges at once (the equal-angle rule has no incoming
        side there), meet an open edge, are not finite, or cross more than
        ``_MAX_CROSSINGS`` faces.

        Parameters
        ----------
        faces : (n,) int
          Start faces.
        bary : (n, 3) float
          Start points in them.
        vecs : (n, 3) float
          Directions in the start faces' planes, as long as the geodesics.
        record : Recorder, optional
          Where to write each ray's barycentric direction at its end and (if it asks for
          paths) every edge or vertex crossing, as the walk goes.

        Returns
        -------
        ends : (n, 3) float
        end_faces : (n,) int
        end_bary : (n, 3) float
          Where each walk ended (``ends == points(end_faces, end_bary)``).
        ok : (n,) bool
          False where the ray was not walked (its rows are meaningless).

        Raises
        ------
        ValueError
          If a start face is not a face of the mesh (a negative one would name a block
          of the walk's tables from the end).
        """
        n = len(faces)
        end_faces = np.array(faces, dtype=np.int64, copy=True)
        if n and (end_faces.min() < 0 or end_faces.max() >= len(self.faces)):
            raise ValueError(f"start faces must be from 0 to {len(self.faces) - 1}")
        # component-major (3, n) like the walk's state, so that writes are contiguous rows
        end_bary = np.array(np.asarray(bary, dtype=np.float64).reshape(-1, 3).T, order="C")
        ok = np.ones(n, dtype=bool)
        vx, vy, vz = np.asarray(vecs, dtype=np.float64).T
        length = np.sqrt(vx * vx + vy * vy + vz * vz)
        live = np.flatnonzero(length > 0.0)
        tables = self._walk_tables
        across = self._across.ravel()
        f = end_faces[live]
        left = length[live]
        # component-major state: b[i], db[i] (3, n) are contiguous rows
        b = np.take(end_bary, live, axis=1)
        tables.need_bary(f)
        bt = tables.bary_t
        u = [c[live] / left for c in (vx, vy, vz)]
        db = np.stack(
            [bt[i, 0][f] * u[0] + bt[i, 1][f] * u[1] + bt[i, 2][f] * u[2] for i in range(3)]
        )
        moved = np.zeros(len(live), dtype=bool)  # crossed an edge yet (not at its start)
        eps = 1e-9
        for _ in range(_MAX_CROSSINGS):
            if len(live) == 0:
                break
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(db < 0.0, b / -db, np.inf)
            t0, t1, t2 = t
            low, high = np.minimum(t0, t1), np.maximum(t0, t1)
            last = t2 < low
            k = np.where(last, 2, (t1 < t0).astype(np.int64))  # the edge the ray leaves by
            tk = np.where(last, t2, low)
            second = np.where(last, low, np.minimum(high, t2))
            sane = np.isfinite(db).all(axis=0)
            done = (tk >= left) & sane
            if done.any():
                idx = np.flatnonzero(done)
                q = np.take(b, idx, axis=1) + left[idx] * np.take(db, idx, axis=1)
                np.clip(q, 0.0, None, out=q)
                end_faces[live[idx]] = f[idx]
                end_bary[:, live[idx]] = q / q.sum(axis=0)
                if record is not None:
                    record.end_db[:, live[idx]] = np.take(db, idx, axis=1)
            fk = f * 3 + k
            g = across[fk]
            corner = second - tk <= eps * np.maximum(left, 1.0)  # through a vertex, not an edge
            bad = ~done & (~sane | (g < 0))
            ok[live[bad]] = False
            go = np.flatnonzero(~done & ~bad & ~corner)
            at = np.flatnonzero(~done & ~bad & corner)
            # across an edge: the exit point's two barycentrics move to the edge's ends in g
            tables.need_hinge(f[go])
            fk, kk, tg, dg = fk[go], k[go], tk[go], np.take(db, go, axis=1)
            q = np.take(b, go, axis=1) + tg * dg
            s0, s1 = np.take(tables.slots, fk, axis=1)
            qa, qb = np.choose((kk + 1) % 3, q), np.choose((kk + 2) % 3, q)
            nb = np.stack([np.where(s0 == c, qa, np.where(s1 == c, qb, 0.0)) for c in range(3)])
            np.clip(nb, 0.0, None, out=nb)
            nb /= nb.sum(axis=0)
            h = np.take(tables.hinge, fk, axis=1)  # (9, n)
            ndb = np.stack(
                [h[3 * i] * dg[0] + h[3 * i + 1] * dg[1] + h[3 * i + 2] * dg[2] for i in range(3)]
            )
            g_go = g[go]
            if len(at):
                # the vertex is the corner shared by the two edges hit at once
                t[k[at], at] = np.inf
                j = 3 - k[at] - np.argmin(t[:, at], axis=0)
                starting = ~moved[at] & (tk[at] <= eps)  # from the vertex, not through it
                hf, hj, hdb, fine = self._leave_vertex(f[at], j, db[:, at].T, starting)
                ok[live[at[~fine]]] = False
                at, hf, hj, hdb = at[fine], hf[fine], hj[fine], hdb[fine]
                hb = np.zeros((3, len(at)))
                hb[hj, np.arange(len(at))] = 1.0
                go = np.r_[go, at]
                g_go = np.r_[g_go, hf]
                nb, ndb = np.c_[nb, hb], np.c_[ndb, hdb.T]
            if record is not None and record.paths:
                record.cross(live[go], g_go, nb)
            live, f, b, db, left = live[go], g_go, nb, ndb, left[go] - tk[go]
            moved = np.ones(len(live), dtype=bool)
        else:  # rays still walking after so many faces (or circling an edge): potpourri3d
            ok[live] = False
        corner_ids = np.take(self._faces_t, end_faces, axis=1)
        ends = np.zeros((3, n))
        for c in range(3):
            ends += end_bary[c] * np.take(self._vertices_t, corner_ids[c], axis=1)
        return np.ascontiguousarray(ends.T), end_faces, np.ascontiguousarray(end_bary.T), ok

    def _leave_vertex(
        self, faces: np.ndarray, corners: np.ndarray, db: np.ndarray, starting: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where rays that run into a vertex go on: the straightest continuation.

        The outgoing direction leaves half the total angle around the vertex on either
        side of the ray (Polthier and Schmies' straightest geodesics). potpourri3d instead
        passes the vertex on the side its rounding puts the ray on (an angle of pi there);
        the two agree where the vertex is flat (total angle 2 pi), as on a grid's lines.

        Parameters
        ----------
        faces : (e,) int
          The faces the rays arrive in.
        corners : (e,) int
          The corner of each face the vertex is.
        db : (e, 3) float
          The rays' barycentric directions in those faces.
        starting : (e,) bool
          Rays that start on the vertex, heading out of the face they are given in: they
          go on at that angle around the vertex, which is one way only on a flat vertex
          (total angle 2 pi); on any other they are refused (left to potpourri3d).

        Returns
        -------
        faces : (e,) int
          The faces the rays leave into.
        corners : (e,) int
          The vertex's corner in each of them.
        db : (e, 3) float
          The outgoing barycentric directions there (unit length in 3D).
        ok : (e,) bool
          False where the way on is not a face interior (along an edge, an open fan).
        """
        angles, sums = self._fans
        fv = self.faces
        e = len(faces)
        r = np.arange(e)
        tri = self.vertices[fv[faces]]
        v = tri[r, corners]
        back = -np.einsum("nij,ni->nj", tri, db)  # back along the incoming ray, into the face
        back[starting] *= -1.0  # a ray starting here: its own direction
        first = tri[r, (corners + 1) % 3] - v
        first /= np.linalg.norm(first, axis=1, keepdims=True)
        n = self.face_normals[faces]
        beta = np.arctan2((np.cross(first, back) * n).sum(axis=1), (first * back).sum(axis=1))
        vertex = fv[faces, corners]
        # counter-clockwise around the vertex from the face's first edge, face by face
        phi = np.where(starting, beta % sums[vertex], beta + 0.5 * sums[vertex])
        face, corner = faces.copy(), corners.copy()
        ok = ~starting | (np.abs(sums[vertex] - 2 * np.pi) <= 1e-9)
        todo = np.flatnonzero(phi > angles[face, corner])
        for _ in range(_MAX_FAN):
            if len(todo) == 0:
                break
            phi[todo] -= angles[face[todo], corner[todo]]
            nxt = self._across[face[todo], (corner[todo] + 1) % 3]
            ok[todo[nxt < 0]] = False
            todo, nxt = todo[nxt >= 0], nxt[nxt >= 0]
            face[todo] = nxt
            corner[todo] = np.argmax(fv[nxt] == vertex[todo, None], axis=1)
            todo = todo[phi[todo] > angles[face[todo], corner[todo]]]
        else:
            ok[todo] = False
        tri = self.vertices[fv[face]]
        first = tri[r, (corner + 1) % 3] - tri[r, corner]
        first /= np.linalg.norm(first, axis=1, keepdims=True)
        side = np.cross(self.face_normals[face], first)
        out = np.cos(phi)[:, None] * first + np.sin(phi)[:, None] * side
        eps = 1e-9
        ok &= (phi > eps) & (phi < angles[face, corner] - eps) & np.isfinite(phi)
        tables = self._walk_tables
        tables.need_bary(face)
        return face, corner, np.einsum("nij,nj->ni", tables.to_bary[face], out), ok

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points.

        Parameters
        ----------
        points : (n, 3) float

        Returns
        -------
        closest : (n, 3) float
        faces : (n,) int
        bary : (n, 3) float
        """
        p = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        if len(p) == 0:
            return np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        _, faces, closest = self._aabb.squared_distance(self.vertices, self.faces, p)
        bary = self.barycentric(closest, faces)
        return closest, faces, bary

    def barycentric(self, points: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """(n, 3) barycentric coordinates of ``points (n, 3)`` in ``faces (n,)``, clamped."""
        tri = self.vertices[self.faces[faces]]
        a = tri[:, 0]
        e0, e1, d = tri[:, 1] - a, tri[:, 2] - a, points - a
        d00 = (e0 * e0).sum(axis=1)
        d01 = (e0 * e1).sum(axis=1)
        d11 = (e1 * e1).sum(axis=1)
        d20 = (d * e0).sum(axis=1)
        d21 = (d * e1).sum(axis=1)
        denom = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / denom
        w = (d00 * d21 - d01 * d20) / denom
        bary = np.clip(np.stack([1.0 - v - w, v, w], axis=1), 0.0, None)
        return bary / bary.sum(axis=1, keepdims=True)

    def snap(self, at: Any) -> SurfacePoint:
        """A :class:`SurfacePoint` from a 3D point (closest point) or a SurfacePoint."""
        if isinstance(at, SurfacePoint):
            if not 0 <= at.face < len(self.faces):
                raise PlacementError(
                    f"face {at.face} is not on this surface (it has {len(self.faces)} faces)"
                )
            return at
        try:
            p = np.asarray(at, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise PlacementError(f"a point must be three numbers (x, y, z), got {at!r}") from exc
        if p.shape != (3,):
            raise PlacementError(f"a point must be three numbers (x, y, z), got {at!r}")
        if not np.all(np.isfinite(p)):
            raise PlacementError(f"the point {tuple(p.tolist())} is not finite")
        _, faces, bary = self.closest(p[None])
        return SurfacePoint(int(faces[0]), tuple(float(b) for b in bary[0]))  # type: ignore[arg-type]

    def point(self, sp: SurfacePoint) -> np.ndarray:
        """(3,) float: the position of a surface point."""
        return np.asarray(sp.bary) @ self.vertices[self.faces[sp.face]]

    def points(self, faces: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """(n, 3) positions of ``faces (n,)`` / ``bary (n, 3)``."""
        return np.einsum("ij,ijk->ik", bary, self.vertices[self.faces[faces]])

    def normals(self, faces: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """(n, 3) unit normals interpolated from :attr:`corner_normals` (computed for the
        faces asked for only, until the whole mesh's are built: the same values)."""
        n = np.einsum("ij,ijk->ik", bary, self._corner_normals.at(faces))
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    def normal(self, sp: SurfacePoint) -> np.ndarray:
        """(3,) unit interpolated normal at a surface point."""
        return self.normals(np.array([sp.face]), np.array([sp.bary]))[0]

    def thickness(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Wall thickness under surface points: distance along ``-normal`` to the next wall.

        Parameters
        ----------
        points : (n, 3) float
          Points on the surface.
        normals : (n, 3) float
          Outward unit normals there.

        Returns
        -------
        (n,) float
          ``inf`` where the inward ray leaves without hitting anything (cannot happen on
          a closed surface unless the ray grazes an edge).
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        d = -np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        eps = 1e-5 * self.scale
        origins = p + d * eps
        index_ray, dist = self._ray_first(origins, d)
        out = np.full(len(p), np.inf)
        out[index_ray] = dist + eps
        return out

    def _ray_first(
        self, origins: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """First hits of rays: (indices of rays that hit, distances)."""
        if len(origins) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        faces, dist, _ = self._aabb.intersect_ray_first(
            self.vertices,
            self.faces,
            np.ascontiguousarray(origins),
            np.ascontiguousarray(directions),
        )
        hit = (faces >= 0) & np.isfinite(dist)
        idx = np.flatnonzero(hit)
        dist_hit = dist[hit]
        missed = np.flatnonzero(~hit)
        if len(missed):
            # libigl can miss rays passing exactly through an edge; embree does not
            _, rays, locs = self.mesh.ray.intersects_id(
                origins[missed], directions[missed], multiple_hits=False, return_locations=True
            )
            if len(rays):
                extra = np.linalg.norm(locs - origins[missed][rays], axis=1)
                idx = np.r_[idx, missed[rays]]
                dist_hit = np.r_[dist_hit, extra]
        return idx, dist_hit

    def tangent_frame(
        self, sp: SurfacePoint, rotation: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An element's axes at a surface point.

        The element's "up" (+y) is world +Z projected into the tangent plane (world +Y where
        the surface faces up or down), so elements stand upright on a vertical wall and
        face +Y on a table-like top; ``rotation`` (degrees, counter-clockwise seen from
        outside) turns it from there.

        Returns
        -------
        x, y, n : (3,) float
          Orthonormal, ``x × y = n``, ``n`` the face normal.
        """
        n = self.face_normals[sp.face]
        ref = np.array([0.0, 0.0, 1.0])
        if abs(n @ ref) > 0.99:
            ref = np.array([0.0, 1.0, 0.0])
        y = ref - (ref @ n) * n
        y /= np.linalg.norm(y)
        x = np.cross(y, n)
        if rotation:
            c, s = np.cos(np.radians(rotation)), np.sin(np.radians(rotation))
            x, y = c * x + s * y, -s * x + c * y
        return x, y, n

    def tangent_frames(
        self, faces: np.ndarray, rotations: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`tangent_frame` of many elements at once.

        Parameters
        ----------
        faces : (e,) int
          The faces the elements stand on.
        rotations : (e,) float
          Degrees, as in :meth:`tangent_frame`.

        Returns
        -------
        x, y, n : (e, 3) float
        """
        n = self.face_normals[np.asarray(faces, dtype=np.int64)]
        ref = np.where(
            (np.abs(n[:, 2]) > 0.99)[:, None], np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
        )
        y = ref - (ref * n).sum(axis=1, keepdims=True) * n
        y /= np.sqrt((y * y).sum(axis=1, keepdims=True))
        x = np.cross(y, n)
        r = np.radians(np.asarray(rotations, dtype=np.float64))[:, None]
        turned = r[:, 0] != 0.0
        c, s = np.cos(r), np.sin(r)
        x, y = (
            np.where(turned[:, None], c * x + s * y, x),
            np.where(turned[:, None], -s * x + c * y, y),
        )
        return x, y, n

    def exp_map(
        self, origin: SurfacePoint, x_axis: np.ndarray, y_axis: np.ndarray, uv: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Map plane points onto the surface by tracing geodesics from ``origin``.

        The plane point ``(u, v)`` goes to the end of the geodesic that leaves ``origin`` in
        direction ``u * x_axis + v * y_axis`` and runs for length ``hypot(u, v)``.

        Parameters
        ----------
        origin : SurfacePoint
        x_axis, y_axis : (3,) float
          Orthonormal tangent vectors at the origin.
        uv : (n, 2) float

        Returns
        -------
        points : (n, 3) float
        faces : (n,) int
        bary : (n, 3) float
        """
        x = np.asarray(x_axis, dtype=np.float64).reshape(1, 3)
        y = np.asarray(y_axis, dtype=np.float64).reshape(1, 3)
        return self.exp_map_many([origin], x, y, [uv])

    def exp_map_many(
        self,
        origins: Sequence[SurfacePoint],
        x_axes: np.ndarray,
        y_axes: np.ndarray,
        uvs: Sequence[np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`exp_map` of many charts at once, with the same result point for point.

        Every geodesic of every chart is walked by :meth:`_trace_many` in one batch (exact
        on flat patches too: there the walk is the straight segment). The rare ray the walk
        leaves (starting on a vertex, running along an edge) is the straight segment when
        that lies on the origin's own plane, and is traced by potpourri3d otherwise.

        Parameters
        ----------
        origins : sequence of SurfacePoint, length e
        x_axes, y_axes : (e, 3) float
        uvs : sequence of (n_i, 2) float

        Returns
        -------
        points : (sum n_i, 3) float
        faces : (sum n_i,) int
        bary : (sum n_i, 3) float
          Chart after chart, in the order given.
        """
        e = len(origins)
        if e == 0:
            return np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        uv = [np.asarray(u, dtype=np.float64).reshape(-1, 2) for u in uvs]
        owner = np.repeat(np.arange(e), [len(u) for u in uv])
        flat_uv = np.concatenate(uv)
        x = np.asarray(x_axes, dtype=np.float64).reshape(-1, 3)[owner]
        y = np.asarray(y_axes, dtype=np.float64).reshape(-1, 3)[owner]
        vec = flat_uv[:, :1] * x + flat_uv[:, 1:] * y
        faces = np.array([o.face for o in origins], dtype=np.int64)[owner]
        bary = np.array([o.bary for o in origins], dtype=np.float64).reshape(-1, 3)[owner]
        points, end_faces, end_bary, ok = self._trace_many(faces, bary, vec)
        missed = np.flatnonzero(~ok)
        if len(missed):
            hit = self._straight(faces[missed], bary[missed], vec[missed])
            for i, h in zip(missed, hit, strict=True):
                if h is None:
                    h = self.closest(self._trace_one(origins[owner[i]], vec[i])[None])
                    h = (h[0][0], h[1][0], h[2][0])
                points[i], end_faces[i], end_bary[i] = h
        return points, end_faces, end_bary

    def _straight(
        self, faces: np.ndarray, bary: np.ndarray, vecs: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
        """Ends of rays that run straight on their start face's plane, else None each.

        A ray runs straight when its end, and the points at a quarter, half and three
        quarters of the way, lie on faces coplanar with the start face (as on a plate or
        a CAD face).

        Parameters
        ----------
        faces : (r,) int
        bary : (r, 3) float
        vecs : (r, 3) float

        Returns
        -------
        list of ``(point (3,), face, bary (3,))`` or None
        """
        starts = self.points(faces, bary)
        fractions = np.array([0.25, 0.5, 0.75, 1.0])
        probes = starts[:, None, :] + fractions[None, :, None] * vecs[:, None, :]
        points, hit, hit_bary = self.closest(probes.reshape(-1, 3))
        off = np.linalg.norm(points - probes.reshape(-1, 3), axis=1) > 1e-7 * self.scale
        n = np.repeat(self.face_normals[faces], len(fractions), axis=0)
        tilted = (self.face_normals[hit] * n).sum(axis=1) < 1.0 - 1e-9
        bad = (off | tilted).reshape(-1, len(fractions)).any(axis=1)
        last = np.arange(len(faces)) * len(fractions) + len(fractions) - 1
        return [
            None if b else (points[i], hit[i], hit_bary[i]) for b, i in zip(bad, last, strict=True)
        ]

    def _trace_one(self, origin: SurfacePoint, vec: np.ndarray) -> np.ndarray:
        """(3,) end of one geodesic from ``origin`` along ``vec (3,)``, by potpourri3d."""
        if not vec.any():
            return self.point(origin)
        trace = self.tracer.bound_tracer.trace_geodesic_from_face
        return np.asarray(trace(origin.face, np.asarray(origin.bary), vec, _NO_LIMIT)[-1])

    def geodesic_polylines(
        self, faces: np.ndarray, bary: np.ndarray, vecs: np.ndarray
    ) -> list[np.ndarray]:
        """The polylines of geodesics: ray ``r`` from ``(faces[r], bary[r])`` along
        ``vecs[r]``, as ``(q_r, 3)`` points (its start, every edge crossing, its end).

        What the pattern code traces with. On a part of fewer than
        :data:`WALKED_PATTERN_FACES` faces, potpourri3d's tracer a ray at a time (~15 us a
        ray once built); on a larger part, one batched walk
        (:meth:`trace_geodesics`), because building potpourri3d's tracer takes ~4 us per
        face and holds the interpreter lock all along (4.3 s at 1M faces: the kernel
        would freeze at the first suggestion), while the walk builds its tables only where
        it goes, at ~0.15 ms per face crossed per batch. Which one is used depends on the
        part alone, so a design replays the same.
        """
        faces, bary, vecs = self._rays(faces, bary, vecs)
        if len(faces) == 0:
            return []
        if len(self.faces) < WALKED_PATTERN_FACES:
            trace = self.tracer.bound_tracer.trace_geodesic_from_face
            return [
                np.asarray(trace(f, bary[k], vecs[k], _NO_LIMIT))
                for k, f in enumerate(faces.tolist())
            ]
        g = self.trace_geodesics(faces, bary, vecs, paths=True)
        assert g.path_points is not None and g.path_offsets is not None
        return np.split(g.path_points, g.path_offsets[1:-1])

    def trace_geodesics(
        self, faces: np.ndarray, bary: np.ndarray, vecs: np.ndarray, *, paths: bool = False
    ) -> Geodesics:
        """Trace many geodesics at once: their ends, arrival directions and, if asked,
        their polylines.

        The batched walk of :meth:`_trace_many` (the straightest geodesics potpourri3d
        traces, one numpy loop for all rays); a ray it hands back (starting on a curved
        vertex, running along an edge, meeting an open edge) is traced by potpourri3d, its
        end snapped to the surface.

        Parameters
        ----------
        faces : (n,) int
          Start faces.
        bary : (n, 3) float
          Start points in them.
        vecs : (n, 3) float
          Directions in the start faces' planes, as long as the geodesics.
        paths : bool
          Also return each geodesic's polyline (start, every edge and vertex crossing,
          end) and the face of each of its segments.

        Returns
        -------
        Geodesics
        """
        faces, bary, vecs = self._rays(faces, bary, vecs)
        n = len(faces)
        record = Recorder(n, paths)
        ends, end_faces, end_bary, ok = self._trace_many(faces, bary, vecs, record)
        corners = self.vertices[self.faces[end_faces]]
        dirs = np.einsum("in,nij->nj", record.end_db, corners)
        dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-300)
        missed = np.flatnonzero(~ok)
        polys: dict[int, np.ndarray] = {}
        if len(missed):
            trace = self.tracer.bound_tracer.trace_geodesic_from_face
            for i in missed.tolist():
                polys[i] = np.asarray(trace(int(faces[i]), bary[i], vecs[i], _NO_LIMIT))
            tip, tip_f, tip_b = self.closest(np.array([polys[i][-1] for i in polys]))
            ends[missed], end_faces[missed], end_bary[missed] = tip, tip_f, tip_b
            for k, i in enumerate(polys):
                dirs[i] = self._arrival(polys[i], int(tip_f[k]), vecs[i])
        if not paths:
            return Geodesics(ends, end_faces, end_bary, dirs)
        rays, cross_f, cross_b = record.crossings()
        keep = ok[rays]
        rays, cross_f, cross_b = rays[keep], cross_f[keep], cross_b[keep]
        walked = np.bincount(rays, minlength=n)  # crossings of each walked ray
        count = walked + 2
        for i, poly in polys.items():
            count[i] = max(len(poly), 2)
        offsets = np.r_[0, np.cumsum(count)]
        pts = np.empty((offsets[-1], 3))
        pfs = np.empty(offsets[-1], dtype=np.int64)
        pts[offsets[:-1]], pfs[offsets[:-1]] = self.points(faces, bary), faces
        pts[offsets[1:] - 1], pfs[offsets[1:] - 1] = ends, end_faces
        first = np.cumsum(walked) - walked  # each ray's first crossing in ``rays``
        at = offsets[rays] + 1 + np.arange(len(rays)) - first[rays]
        pts[at], pfs[at] = self.points(cross_f, cross_b), cross_f
        for i, poly in polys.items():
            a, b = offsets[i], offsets[i + 1]
            if len(poly) >= 2:
                pts[a:b] = poly
                mid = 0.5 * (poly[1:] + poly[:-1])
                pfs[a : b - 1] = self.closest(mid)[1]
            pfs[b - 1] = end_faces[i]
        return Geodesics(ends, end_faces, end_bary, dirs, pts, pfs, offsets)

    def _rays(self, faces: Any, bary: Any, vecs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rays as ``faces (n,) int64``, ``bary (n, 3)``, ``vecs (n, 3)`` float, or a
        :class:`PlacementError` for a face not on this surface or arrays that disagree."""
        f = np.asarray(faces, dtype=np.int64).reshape(-1)
        b = np.asarray(bary, dtype=np.float64).reshape(-1, 3)
        v = np.asarray(vecs, dtype=np.float64).reshape(-1, 3)
        if not len(f) == len(b) == len(v):
            raise PlacementError(
                f"{len(f)} start faces, {len(b)} start points and {len(v)} directions: "
                "give one of each per ray"
            )
        m = len(self.faces)
        if len(f) and (f.min() < 0 or f.max() >= m):
            bad = int(f.min()) if f.min() < 0 else int(f.max())
            raise PlacementError(f"face {bad} is not on this surface (it has {m} faces)")
        return f, b, v

    def _arrival(self, poly: np.ndarray, face: int, vec: np.ndarray) -> np.ndarray:
        """(3,) unit direction of travel at the end of a traced polyline ``poly (q, 3)``,
        in the plane of its end face: its last segment that is not (nearly) a point, else
        ``vec (3,)``."""
        seg = np.diff(poly, axis=0)[::-1]
        tiny = 1e-12 * float(vec @ vec)
        long = np.flatnonzero((seg * seg).sum(axis=1) > tiny)
        d = seg[long[0]] if len(long) else vec
        nrm = self.face_normals[face]
        d = d - (d @ nrm) * nrm
        return d / max(float(np.linalg.norm(d)), 1e-300)
