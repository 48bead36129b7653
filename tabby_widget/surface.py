"""The surface a texture is designed on: a closed triangle mesh plus cached operators.

:class:`Surface` owns one watertight, winding-consistent mesh and lazily builds what the
rest of the toolkit asks of it: feature-aware normals, closest-point queries (libigl
AABB), raycasts (embree through trimesh), and a geodesic tracer (potpourri3d) used by the
exponential map that bends an element onto the surface.

Loading and repair live in :mod:`tabby_widget.io`; a Surface only accepts meshes that are
already closed volumes, so everything downstream can rely on that.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import igl
import numpy as np
import potpourri3d as pp3d
import trimesh

from .errors import MeshError, PlacementError

#: Faces whose normals differ by more than this many degrees meet at a sharp edge; normals
#: are not averaged across it.
FEATURE_ANGLE = 40.0


#: Faces a batched geodesic walk crosses before it hands its unfinished rays to potpourri3d.
_MAX_CROSSINGS = 5_000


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
    def load(cls, path: str | Path) -> Surface:
        """Read a mesh file (STL, OBJ, PLY, OFF, GLB, 3MF) and repair it where safe."""
        from .io import read_mesh

        mesh, report = read_mesh(path)
        surface = cls(mesh, source={"path": str(path)}, name=Path(path).name)
        surface.report = tuple(report) + surface.report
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

        trimesh's ``face_angles``, without caching the mesh's ``(m, 3, 3)`` triangles.
        """
        return trimesh.triangles.angles(self.vertices[self.faces])

    @cached_property
    def face_centers(self) -> np.ndarray:
        """(m, 3) float: face centroids (trimesh's ``triangles_center``, likewise)."""
        return self.vertices[self.faces].mean(axis=1)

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

    @cached_property
    def _walk(self) -> tuple[np.ndarray, ...]:
        """Per-face data for :meth:`_trace_many`, computed once.

        ``corner (m, 3)``, ``to_bary (m, 2, 3)`` (3D offset -> barycentric v, w), and per
        corner edge ``axis, out_f, out_g (m, 3, 3)``: the edge direction and the in-plane
        perpendicular to it in this face and in the face across.
        """
        tri = self.vertices[self.faces]
        a, e0, e1 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        d00 = (e0 * e0).sum(axis=1)
        d01 = (e0 * e1).sum(axis=1)
        d11 = (e1 * e1).sum(axis=1)
        den = (d00 * d11 - d01 * d01)[:, None]
        to_bary = np.stack(
            [
                (d11[:, None] * e0 - d01[:, None] * e1) / den,
                (d00[:, None] * e1 - d01[:, None] * e0) / den,
            ],
            axis=1,
        )
        axis = np.stack([tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2], tri[:, 1] - tri[:, 0]], 1)
        axis /= np.linalg.norm(axis, axis=2, keepdims=True)
        n_f = np.broadcast_to(self.face_normals[:, None, :], axis.shape)
        g = self._across
        n_g = self.face_normals[np.where(g < 0, np.arange(len(g))[:, None], g)]
        return a, to_bary, axis, np.cross(axis, n_f), np.cross(axis, n_g)

    def _trace_many(
        self, faces: np.ndarray, starts: np.ndarray, vecs: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Geodesic ends of many rays at once, walked face to face and unfolded at edges.

        The same straightest geodesics potpourri3d traces (straight within a face, turned
        about each crossed edge onto the next face), for all rays in one numpy loop. A ray
        that meets a vertex or an open edge is left to potpourri3d.

        Parameters
        ----------
        faces : (n,) int
          Start faces.
        starts : (n, 3) float
          Start points on them.
        vecs : (n, 3) float
          Directions in the start faces' planes, as long as the geodesics.

        Returns
        -------
        ends : (n, 3) float
        end_faces : (n,) int
        end_bary : (n, 3) float
          Where each walk ended (clamped barycentrics, as :meth:`barycentric`).
        ok : (n,) bool
          False where the ray was not walked (its rows are meaningless).
        """
        n = len(faces)
        ends = np.array(starts, dtype=np.float64, copy=True)
        end_faces = np.array(faces, dtype=np.int64, copy=True)
        end_bary = np.zeros((n, 3))
        ok = np.ones(n, dtype=bool)
        length = np.sqrt((vecs * vecs).sum(axis=1))
        live = np.flatnonzero(length > 0.0)
        still = np.flatnonzero(length == 0.0)
        if len(still):
            end_bary[still] = self.barycentric(ends[still], end_faces[still])
        f = np.asarray(faces, dtype=np.int64)[live]
        p = ends[live]
        d = vecs[live] / length[live, None]
        left = length[live]
        corner, to_bary, axes, out_f, out_g = self._walk
        across = self._across
        eps = 1e-9
        for _ in range(_MAX_CROSSINGS):
            if len(live) == 0:
                break
            m = to_bary[f]
            vw = np.einsum("nij,nj->ni", m, p - corner[f])
            b = np.clip(np.stack([1.0 - vw[:, 0] - vw[:, 1], vw[:, 0], vw[:, 1]], 1), 0.0, None)
            dvw = np.einsum("nij,nj->ni", m, d)
            db = np.stack([-dvw[:, 0] - dvw[:, 1], dvw[:, 0], dvw[:, 1]], 1)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(db < 0.0, b / -db, np.inf)
            k = np.argmin(t, axis=1)  # the edge the ray leaves by
            first_two = np.partition(t, 1, axis=1)
            tk, t2 = first_two[:, 0], first_two[:, 1]
            degenerate = ~np.isfinite(m[:, :, 0]).all(axis=1) | ~np.isfinite(vw).all(axis=1)
            done = (tk >= left) & ~degenerate
            if done.any():
                q = p[done] + left[done, None] * d[done]
                qvw = np.einsum("nij,nj->ni", m[done], q - corner[f[done]])
                qb = np.clip(
                    np.stack([1.0 - qvw[:, 0] - qvw[:, 1], qvw[:, 0], qvw[:, 1]], 1), 0, None
                )
                ends[live[done]] = q
                end_faces[live[done]] = f[done]
                end_bary[live[done]] = qb / qb.sum(axis=1, keepdims=True)
            g = across[f, k]
            # a crossing that is also (nearly) at a second edge passes through a vertex
            bad = ~done & ((t2 - tk <= eps * np.maximum(left, 1.0)) | (g < 0) | degenerate)
            ok[live[bad]] = False
            go = np.flatnonzero(~done & ~bad)
            if len(go) == 0:
                break
            f0, k, g, dg = f[go], k[go], g[go], d[go]
            q = p[go] + tk[go, None] * dg
            axis = axes[f0, k]
            along = (dg * axis).sum(axis=1)
            out = (dg * out_f[f0, k]).sum(axis=1)
            dn = along[:, None] * axis + out[:, None] * out_g[f0, k]
            dn /= np.sqrt((dn * dn).sum(axis=1))[:, None]
            live, f, p, d, left = live[go], g, q, dn, left[go] - tk[go]
        else:  # rays still walking after so many faces (or circling an edge): potpourri3d
            ok[live] = False
        return ends, end_faces, end_bary, ok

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
        """(n, 3) unit normals interpolated from :attr:`corner_normals`."""
        n = np.einsum("ij,ijk->ik", bary, self.corner_normals[faces])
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
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        vec = uv[:, :1] * x_axis + uv[:, 1:] * y_axis
        start = self.point(origin)
        flat = self._flat_map(origin, start, vec)
        if flat is not None:
            return flat
        return self._geodesic_ends([origin], [start], [vec])

    def _geodesic_ends(
        self, origins: Sequence[SurfacePoint], starts: list[np.ndarray], vecs: list[np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ends of the geodesics ``vecs[i] (n_i, 3)`` from ``origins[i]``: points, faces, bary.

        Walked by :meth:`_trace_many` in one batch; potpourri3d traces the rays it leaves
        (their ends found on the surface by :meth:`closest`). Shapes ``(sum n_i, 3)``,
        ``(sum n_i,)``, ``(sum n_i, 3)``.
        """
        sizes = [len(v) for v in vecs]
        faces = np.repeat(np.array([o.face for o in origins], dtype=np.int64), sizes)
        start = np.repeat(np.array(starts, dtype=np.float64).reshape(-1, 3), sizes, axis=0)
        vec = np.concatenate(vecs).reshape(-1, 3)
        ends, end_faces, end_bary, ok = self._trace_many(faces, start, vec)
        missed = np.flatnonzero(~ok)
        if len(missed):
            owner = np.repeat(np.arange(len(origins)), sizes)
            traced = np.array([self._trace_one(origins[owner[i]], vec[i]) for i in missed])
            ends[missed], end_faces[missed], end_bary[missed] = self.closest(traced)
        return ends, end_faces, end_bary

    def _trace_one(self, origin: SurfacePoint, vec: np.ndarray) -> np.ndarray:
        """(3,) end of one geodesic from ``origin`` along ``vec (3,)``, by potpourri3d."""
        if not vec.any():
            return self.point(origin)
        trace = self.tracer.bound_tracer.trace_geodesic_from_face
        return np.asarray(trace(origin.face, np.asarray(origin.bary), vec, 2**62)[-1])

    def exp_map_many(
        self,
        origins: Sequence[SurfacePoint],
        x_axes: np.ndarray,
        y_axes: np.ndarray,
        uvs: Sequence[np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`exp_map` of many charts at once, with the same result point for point.

        One closest-point query for every flat-patch test, one for every traced end, and
        one loop over the traces: a pattern of a thousand elements pays the per-call
        overhead of those queries once instead of a thousand times.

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
        vecs = [
            np.asarray(uv, dtype=np.float64).reshape(-1, 2)[:, :1] * x_axes[i]
            + np.asarray(uv, dtype=np.float64).reshape(-1, 2)[:, 1:] * y_axes[i]
            for i, uv in enumerate(uvs)
        ]
        starts = [self.point(o) for o in origins]
        flat = self._flat_many(origins, starts, vecs)
        out_p: list[np.ndarray | None] = [None] * e
        out_f: list[np.ndarray | None] = [None] * e
        out_b: list[np.ndarray | None] = [None] * e
        for i, hit in flat.items():
            out_p[i], out_f[i], out_b[i] = hit
        curved = [i for i in range(e) if i not in flat]
        if curved:
            ends = self._geodesic_ends(
                [origins[i] for i in curved], [starts[i] for i in curved], [vecs[i] for i in curved]
            )
            points, faces, bary = ends
            cut = np.cumsum([len(vecs[i]) for i in curved])[:-1]
            for i, p, f, b in zip(
                curved,
                np.split(points, cut),
                np.split(faces, cut),
                np.split(bary, cut),
                strict=True,
            ):
                out_p[i], out_f[i], out_b[i] = p, f, b
        return (
            np.concatenate(out_p),  # type: ignore[arg-type]
            np.concatenate(out_f),  # type: ignore[arg-type]
            np.concatenate(out_b),  # type: ignore[arg-type]
        )

    def _flat_many(
        self,
        origins: Sequence[SurfacePoint],
        starts: list[np.ndarray],
        vecs: list[np.ndarray],
    ) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """:meth:`_flat_map` of many charts: chart index -> its exact flat map, if flat."""
        normals = [self.face_normals[o.face] for o in origins]
        norms = [np.sqrt((v * v).sum(axis=1)) for v in vecs]
        todo = [i for i in range(len(vecs)) if norms[i].max(initial=0.0) != 0.0]
        # cheap rejection first: the farthest few targets must lie on the origin's plane
        probes = [starts[i] + vecs[i][np.argsort(norms[i])[-8:]] for i in todo]
        todo = [
            i
            for i, ok in zip(todo, self._on_planes(probes, [normals[i] for i in todo]), strict=True)
            if ok
        ]
        fractions = (0.25, 0.5, 0.75, 1.0)
        probes = [np.concatenate([starts[i] + f * vecs[i] for f in fractions]) for i in todo]
        hits = self._on_planes(probes, [normals[i] for i in todo], keep=True)
        out: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        for i, hit in zip(todo, hits, strict=True):
            if hit:
                k = len(vecs[i])
                out[i] = (hit[0][-k:], hit[1][-k:], hit[2][-k:])
        return out

    def _on_planes(
        self, probes: list[np.ndarray], normals: list[np.ndarray], keep: bool = False
    ) -> list[Any]:
        """:meth:`_on_plane` of many probe sets in one query: a hit (or True) or None each."""
        if not probes:
            return []
        sizes = np.array([len(p) for p in probes])
        flat = np.concatenate(probes)
        points, faces, bary = self.closest(flat)
        off = np.linalg.norm(points - flat, axis=1) > 1e-7 * self.scale
        align = (self.face_normals[faces] * np.repeat(np.array(normals), sizes, axis=0)).sum(
            axis=1
        ) < 1.0 - 1e-9
        bad = np.logical_or.reduceat(off | align, np.r_[0, np.cumsum(sizes)[:-1]])
        cut = np.cumsum(sizes)[:-1]
        if not keep:
            return [None if b else True for b in bad]
        parts = zip(np.split(points, cut), np.split(faces, cut), np.split(bary, cut), strict=True)
        return [None if b else hit for b, hit in zip(bad, parts, strict=True)]

    def _flat_map(
        self, origin: SurfacePoint, start: np.ndarray, vec: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The exact exp map when every target lies on the origin's own plane, else None.

        On a flat patch geodesics are straight, so ``start + vec`` is the answer when
        those points, and the ring of points around them, lie on faces coplanar with the
        origin face. This is what makes plates and CAD faces cheap.
        """
        n = self.face_normals[origin.face]
        norms = np.sqrt((vec * vec).sum(axis=1))
        if norms.max(initial=0.0) == 0.0:
            return None
        # cheap rejection first: the farthest few targets must lie on the origin's plane
        if self._on_plane(start + vec[np.argsort(norms)[-8:]], n) is None:
            return None
        # then the straight segments start -> targets, sampled at several fractions
        fractions = (0.25, 0.5, 0.75, 1.0)
        hit = self._on_plane(np.concatenate([start + f * vec for f in fractions]), n)
        if hit is None:
            return None
        k = len(vec)
        return hit[0][-k:], hit[1][-k:], hit[2][-k:]

    def _on_plane(
        self, probes: np.ndarray, n: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``closest(probes)`` if every probe lies on a face with normal ``n``, else None."""
        points, faces, bary = self.closest(probes)
        if np.linalg.norm(points - probes, axis=1).max() > 1e-7 * self.scale:
            return None
        if (self.face_normals[faces] @ n).min() < 1.0 - 1e-9:
            return None
        return points, faces, bary
