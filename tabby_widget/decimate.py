"""Simplifying a mesh that is over the face limit, on request.

``tw.Surface.load(path, decimate=N)`` reads a file of up to
:attr:`~tabby_widget.limits.max_faces_to_decimate` triangles, merges its vertices into a
closed solid (:func:`closed_solid`), and simplifies it here to at most ``N`` triangles with libigl's quadric edge
collapse (``igl.qslim``, Garland & Heckbert), which keeps the shape to a fraction of the
edge length where shortest-edge collapse (``igl.decimate``) moves it by a whole edge.
The result must still be a closed, consistently wound 2-manifold with the same number
of bodies and the same Euler number (so the same genus) as the input; otherwise it is
refused. How far the surface moved is measured with closest-point queries
(``igl.point_mesh_squared_distance``) in both directions, at the vertices of each mesh.

The collapse order depends only on the arrays, so the same file and ``N`` always give the
same mesh, array for array: a saved design records ``decimate=N`` with the file and
replays it.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Any

import igl
import manifold3d as m3d
import numpy as np
import trimesh

from . import progress
from ._checks import shown
from .errors import MeshError
from .io import drop_degenerate_faces, to_manifold
from .limits import limits

#: Fewest triangles a target may ask for (a tetrahedron).
MIN_FACES = 4

__all__ = ["MIN_FACES", "Decimation", "closed_solid", "decimate", "target_faces"]


@dataclass(frozen=True)
class Decimation:
    """What simplifying a mesh did.

    Attributes
    ----------
    faces_before, faces_after : int
      Triangle counts of the repaired input and of the result.
    target : int
      The most triangles asked for.
    max_deviation : float
      Largest closest-point distance, mm (mesh units), from a vertex of either mesh to the
      other mesh's surface (a vertex-sampled Hausdorff distance).
    euler : int
      Euler number of both meshes (unchanged by construction: checked).
    """

    faces_before: int
    faces_after: int
    target: int
    max_deviation: float
    euler: int

    def describe(self) -> str:
        """One line for a surface's report."""
        return (
            f"simplified from {self.faces_before:,} to {self.faces_after:,} triangles "
            f"(decimate={self.target:,}, libigl qslim); the surface moved at most "
            f"{self.max_deviation:.3g} mm (closest-point distance at the vertices)"
        )


def target_faces(value: Any) -> int:
    """A checked ``decimate=`` value: a whole number from :data:`MIN_FACES` to ``max_faces``.

    Raises
    ------
    MeshError
      Naming the value and the range.
    """
    try:
        n = operator.index(value)  # int and numpy integers, not bool-like floats or strings
    except TypeError:
        n = None
    if n is None and isinstance(value, float) and math.isfinite(value) and value == int(value):
        n = int(value)  # 5e5, or 500000.0 from a JSON document
    if n is None or isinstance(value, (bool, np.bool_)):
        raise MeshError(f"decimate must be a whole number of triangles, got {shown(value)}")
    if n < MIN_FACES:
        raise MeshError(f"decimate must be at least {MIN_FACES} triangles, got {n:,}")
    if n > limits.max_faces:
        raise MeshError(
            f"decimate={n:,} asks for more triangles than a surface may have "
            f"(tabby_widget.limits.max_faces = {limits.max_faces:,}); ask for fewer, or "
            f"raise the limit"
        )
    return int(n)


def closed_solid(mesh: trimesh.Trimesh, name: str = "mesh") -> tuple[trimesh.Trimesh, list[str]]:
    """The cheap clean-up a mesh gets before it is simplified, at any size.

    Merges duplicate vertices, drops degenerate and duplicate triangles and turns an
    inside-out solid the right way out; the result must then be a closed, oriented
    2-manifold (manifold3d's check), because the edge collapse assumes one. The other
    repairs of :func:`tabby_widget.io.prepare` (holes, touching bodies, winding of single
    triangles) cost several times the memory at full size: they are made on the
    simplified mesh instead.

    Parameters
    ----------
    mesh : trimesh.Trimesh
      As read from a file (a triangle soup); modified in place.
    name : str
      The file's name, for messages.

    Returns
    -------
    mesh : trimesh.Trimesh
      ``vertices (n, 3) float64``, ``faces (m, 3) int64``.
    report : list of str
    """
    report: list[str] = []
    v = np.asarray(mesh.vertices)
    if v.size and not np.isfinite(v).all():
        raise MeshError(f"{name} has vertices with NaN or infinite coordinates")
    n = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) < n:
        report.append(f"merged {n - len(mesh.vertices)} duplicate vertices")
    drop_degenerate_faces(mesh, report)
    problem = _not_manifold(mesh) if len(mesh.faces) else "NoTriangles"
    if problem is not None:
        raise MeshError(
            f"{name} can be simplified as it loads only if it is a closed solid once its "
            f"duplicate vertices are merged, and it is not ({problem}): it has holes, "
            f"touching bodies or inconsistently wound triangles. Repair it in a mesh tool, "
            f"or raise tabby_widget.limits.max_faces to {len(mesh.faces):,} to load it whole, "
            f"which repairs it"
        )
    if mesh.volume < 0:
        mesh.invert()
        report.append("turned the solid the right way out (it was wound inside out)")
    return mesh, report


def decimate(
    mesh: trimesh.Trimesh, faces: int, name: str = "mesh"
) -> tuple[trimesh.Trimesh, Decimation]:
    """Simplify a closed solid to at most ``faces`` triangles, keeping its topology.

    Parameters
    ----------
    mesh : trimesh.Trimesh
      A closed, outward-wound 2-manifold (as :func:`tabby_widget.io.prepare` returns);
      not modified.
    faces : int
      The most triangles the result may have (checked with :func:`target_faces`).
    name : str
      The file's name, for messages.

    Returns
    -------
    mesh : trimesh.Trimesh
      ``vertices (n, 3) float64``, ``faces (m, 3) int64`` with ``m <= faces``; the input
      itself if it has no more than ``faces`` triangles already.
    decimation : Decimation

    Raises
    ------
    MeshError
      If the target cannot be reached or the result is no longer a closed 2-manifold
      of the same topology.
    """
    target = target_faces(faces)
    v = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    euler = int(mesh.euler_number)
    if len(f) <= target:
        return mesh, Decimation(len(f), len(f), target, 0.0, euler)
    bodies = int(mesh.body_count)
    with progress.task(f"simplifying {name}"):
        progress.step(f"simplifying {name}", 0, 3)
        u, g, _, _ = igl.qslim(v, f.astype(np.int32), target, False)
        u = np.ascontiguousarray(u, dtype=np.float64)
        g = np.ascontiguousarray(g, dtype=np.int64)
        progress.step(f"simplifying {name}", 1, 3)
        out = trimesh.Trimesh(u, g, process=False)
        _check_result(out, target, euler, bodies, name)
        progress.step(f"simplifying {name}", 2, 3)
        deviation = _max_deviation(v, f, u, g)
        progress.step(f"simplifying {name}", 3, 3)
    return out, Decimation(len(f), len(g), target, deviation, euler)


def _check_result(out: trimesh.Trimesh, target: int, euler: int, bodies: int, name: str) -> None:
    """Refuse a simplified mesh that is over the target or not the input's topology."""
    n = len(out.faces)
    if n > target:
        raise MeshError(
            f"{name} could only be simplified to {n:,} triangles, not the {target:,} asked "
            f"for (decimate=): ask for more triangles"
        )
    problem = None
    if n == 0 or not out.is_watertight:
        problem = "it is no longer closed"
    elif not out.is_winding_consistent or out.volume <= 0:
        problem = "its triangles are no longer consistently wound outward"
    elif int(out.euler_number) != euler:
        problem = (
            f"its Euler number changed from {euler} to {int(out.euler_number)} (the genus changed)"
        )
    else:
        parts = int(out.body_count)
        if parts != bodies:
            problem = f"it has {parts} bodies instead of {bodies}"
        elif (status := _not_manifold(out)) is not None:
            problem = f"it is not a 2-manifold ({status})"
    if problem is not None:
        raise MeshError(
            f"simplifying {name} to {target:,} triangles broke the solid: {problem}. "
            f"Ask for more triangles (decimate=), or simplify the part in a mesh tool"
        )


def _max_deviation(v: np.ndarray, f: np.ndarray, u: np.ndarray, g: np.ndarray) -> float:
    """Largest closest-point distance between ``(v, f)`` and ``(u, g)``, at their vertices.

    ``v (n, 3)``, ``f (m, 3)``: the input; ``u (k, 3)``, ``g (l, 3)``: the result.
    """
    to_result = igl.point_mesh_squared_distance(v, u, g)[0]
    to_input = igl.point_mesh_squared_distance(u, v, f)[0]
    return float(math.sqrt(max(float(to_result.max()), float(to_input.max()))))


def _not_manifold(mesh: trimesh.Trimesh) -> str | None:
    """manifold3d's name for why ``mesh`` is not a closed oriented 2-manifold, or None."""
    try:
        status = to_manifold(mesh).status()
    except m3d.ManifoldError as exc:  # manifold3d 4 raises where 3 returned a status
        return str(exc) or "NotManifold"
    return None if status == m3d.Error.NoError else status.name
