"""Results of batched geodesic traces (:meth:`tabby_widget.Surface.trace_geodesics`).

:class:`Geodesics` holds where many geodesics end, the direction each arrives in and,
when asked, each one's polyline (its start, every point where it crosses an edge or
passes a vertex, in order, and its end) with the face each segment lies in.
:class:`Recorder` is what the batched walk writes those extras into as it goes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Geodesics", "Recorder"]


@dataclass(frozen=True)
class Geodesics:
    """Many traced geodesics, ray by ray in the order given.

    Attributes
    ----------
    points : (n, 3) float
      Where each geodesic ends.
    faces : (n,) int
    bary : (n, 3) float
      The ends as surface points (``points == surface.points(faces, bary)``).
    directions : (n, 3) float
      Unit direction of travel at each end, in its end face's plane (zero for a ray of
      length zero).
    path_points : (p, 3) float or None
      The polylines, one after the other: ray ``r``'s is
      ``path_points[path_offsets[r]:path_offsets[r + 1]]``, from its start to its end.
    path_faces : (p,) int or None
      The face the segment leaving each polyline point lies in (the end face at a
      polyline's last point).
    path_offsets : (n + 1,) int or None
    """

    points: np.ndarray
    faces: np.ndarray
    bary: np.ndarray
    directions: np.ndarray
    path_points: np.ndarray | None = None
    path_faces: np.ndarray | None = None
    path_offsets: np.ndarray | None = None

    def path(self, r: int) -> np.ndarray:
        """(q, 3) float: the polyline of ray ``r``."""
        if self.path_points is None or self.path_offsets is None:
            raise ValueError("these geodesics were traced without their paths")
        return self.path_points[self.path_offsets[r] : self.path_offsets[r + 1]]


class Recorder:
    """What the batched walk records besides the ends: each ray's barycentric direction
    at its end, and (with ``paths``) every crossing, batch by batch.

    Parameters
    ----------
    n : int
      Number of rays.
    paths : bool
      Record the crossings too.
    """

    def __init__(self, n: int, paths: bool) -> None:
        self.paths = paths
        self.end_db = np.zeros((3, n))  # component-major, like the walk's state
        self.rays: list[np.ndarray] = []
        self.faces: list[np.ndarray] = []
        self.bary: list[np.ndarray] = []

    def cross(self, rays: np.ndarray, faces: np.ndarray, bary: np.ndarray) -> None:
        """Rays ``rays (k,)`` enter ``faces (k,)`` at barycentrics ``bary (3, k)``."""
        self.rays.append(rays)
        self.faces.append(faces)
        self.bary.append(bary)

    def crossings(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``rays (c,)``, ``faces (c,)``, ``bary (c, 3)`` of every crossing, ray by ray in
        the order walked."""
        if not self.rays:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        rays = np.concatenate(self.rays)
        order = np.argsort(rays, kind="stable")
        faces = np.concatenate(self.faces)[order]
        bary = np.concatenate(self.bary, axis=1).T[order]
        return rays[order], faces, bary
