"""Reading, repairing and writing meshes.

``read_mesh`` turns a file into one trimesh (scenes are flattened with their transforms),
``prepare`` makes it a closed, consistently wound volume or explains why it cannot.
Writing (``write_solid``, ``encode``, ``decode``) lives in :mod:`tabby_widget.export` and
is re-exported here.
"""

from __future__ import annotations

import os
from pathlib import Path

import manifold3d as m3d
import numpy as np
import trimesh

from .clean import clean_solid, merge_vertices, nondegenerate, signed_volume
from .errors import MeshError
from .export import EXPORT_SUFFIXES, checked_bytes, decode, encode, solid_problem, write_solid
from .files import read_mesh_file
from .limits import limits
from .touching import (
    EdgeCensus,
    back_to_back,
    face_adjacency,
    refuse_fin,
    separate_touching,
    split_touching,
)

#: File types :func:`read_mesh` accepts, by suffix.
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".3mf")

#: Coordinates beyond this (mesh units) are refused: no part is that large, and merging
#: vertices on a 1e-8 grid would overflow.
MAX_COORDINATE = 1e9
#: Bodies whose volume is below this fraction of the largest one are slivers to drop.
SLIVER_FRACTION = 1e-4


def read_mesh(
    path: str | os.PathLike[str], *, decimate: int | None = None
) -> tuple[trimesh.Trimesh, list[str]]:
    """Read a mesh file into one triangle mesh, simplified on request.

    Parameters
    ----------
    path : str or os.PathLike
    decimate : int, optional
      Simplify the part to at most this many triangles if it has more (see
      :mod:`tabby_widget.decimate`). The file may then have up to
      ``limits.max_faces_to_decimate`` triangles instead of ``limits.max_faces``. It is
      repaired (:func:`prepare`) before it is simplified, except over ``max_faces``, where
      those repairs would cost too much memory: it must then be a closed solid once its
      duplicate vertices are merged (see :func:`tabby_widget.decimate.closed_solid`).

    Returns
    -------
    mesh : trimesh.Trimesh
      Unprocessed (vertices not merged yet: :func:`prepare` does it), unless it was
      simplified: then a closed solid of at most ``decimate`` triangles.
    report : list of str
      What was noticed while reading (the repairs and the simplification, if any).
    """
    from .decimate import closed_solid, target_faces
    from .decimate import decimate as simplify

    p = Path(path)
    name = p.name or str(p)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshError(
            f"{name}: unknown mesh type {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(MESH_SUFFIXES)}"
        )
    target = None if decimate is None else target_faces(decimate)
    mesh = read_mesh_file(p, suffix, name, decimating=target is not None)
    if target is None or len(mesh.faces) <= target:
        return mesh, []
    if len(mesh.faces) <= limits.max_faces:  # what loading it whole would cost anyway
        solid, report = prepare(mesh, name=name)
    else:  # over the limit only the cheap clean-up: the repairs follow on the simplified mesh
        solid, report = closed_solid(mesh, name)
    del mesh
    small, done = simplify(solid, target, name)
    return small, [*report, done.describe()]


def drop_degenerate_faces(mesh: trimesh.Trimesh, report: list[str]) -> None:
    """Drop zero-area (below 1e-12 of the mesh's size) and duplicate faces and the
    vertices left unused, in place, noting how many faces went in ``report``."""
    n_faces = len(mesh.faces)
    height = 1e-12 * max(float(mesh.scale), 1e-300)
    # trimesh's nondegenerate_faces(height), by blocks
    mesh.update_faces(
        nondegenerate(mesh.vertices.view(np.ndarray), mesh.faces.view(np.ndarray), height)
    )
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < n_faces:
        report.append(f"dropped {n_faces - len(mesh.faces)} degenerate or duplicate faces")


def prepare(mesh: trimesh.Trimesh, name: str = "mesh") -> tuple[trimesh.Trimesh, list[str]]:
    """Make a mesh a closed, outward-wound volume, or raise :class:`MeshError`.

    Refuses a mesh over ``limits.max_faces`` before any work. Safe repairs, each
    reported: merge duplicate vertices, drop degenerate and duplicate faces, fill small
    holes, fix winding and orientation, drop sliver bodies, and unite overlapping bodies
    (manifold3d); bodies that touch along an edge or at a vertex are
    split there, united, and their touching copies moved a hair apart (see
    :mod:`tabby_widget.touching`). Anything else (an open shell that cannot be closed, a
    fin or dangling sheet) is refused with a message naming the problem and where it is.

    Returns
    -------
    mesh : trimesh.Trimesh
      A new mesh; the input is not modified.
    report : list of str
    """
    report: list[str] = []
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    if len(f) == 0:
        raise MeshError(f"{name} holds no triangles")
    limits.check("max_faces", len(f), MeshError, f"{name} has {len(f):,} triangles")
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise MeshError(
            f"{name} is not a triangle mesh in 3D: its vertices have shape {v.shape} and its "
            f"faces {f.shape} (expected (n, 3) and (m, 3))"
        )
    if not np.all(np.isfinite(v)):
        bad = int((~np.isfinite(v).all(axis=1)).sum())
        raise MeshError(f"{name} has {bad} vertices with NaN or infinite coordinates")
    largest = float(np.abs(v).max())
    if largest > MAX_COORDINATE:
        raise MeshError(
            f"{name} has coordinates as large as {largest:.3g}, over {MAX_COORDINATE:.0e} mesh "
            f"units from the origin: not a printable part (is the file corrupt?)"
        )
    if f.min() < 0 or f.max() >= len(v):
        bad = int(f.min()) if f.min() < 0 else int(f.max())
        raise MeshError(
            f"{name} has a face that refers to vertex {bad}, but the mesh has only "
            f"{len(v):,} vertices (numbered 0 to {len(v) - 1:,})"
        )
    clean = clean_solid(v, f)
    if clean is not None:  # nothing to repair: the same result, without the repairs' work
        return clean, report
    m = trimesh.Trimesh(v, f, process=False)
    n_before = len(m.vertices)
    merge_vertices(m)  # trimesh's merge_vertices(merge_tex=True, merge_norm=True)
    if len(m.vertices) < n_before:
        report.append(f"merged {n_before - len(m.vertices)} duplicate vertices")
        # a triangle soup (STL) is often a clean solid once merged
        clean = clean_solid(m.vertices.view(np.ndarray), m.faces.view(np.ndarray))
        if clean is not None:
            return clean, report
    walls = back_to_back(m.faces)
    wall_centres = m.triangles_center[walls] if walls.any() else np.zeros((0, 3))
    if walls.any():
        m.update_faces(~walls)
        m.remove_unreferenced_vertices()
        report.append(
            f"removed {int(walls.sum()) // 2} pairs of back-to-back triangles "
            f"(bodies touching face to face)"
        )
    n_faces = len(m.faces)
    drop_degenerate_faces(m, report)
    if len(m.faces) == 0:
        raise MeshError(f"{name} has only degenerate (zero-area) triangles")
    if len(m.faces) < n_faces and not walls.any():  # perhaps clean now (no wall to check)
        clean = clean_solid(m.vertices.view(np.ndarray), m.faces.view(np.ndarray))
        if clean is not None:
            return clean, report

    census = _census(m)
    nonmanifold = census.nonmanifold
    if census.open and nonmanifold == 0:
        open_edges = census.open
        trimesh.repair.fill_holes(m)
        if m.is_watertight:
            report.append(f"closed small holes ({open_edges} open edges)")
            census = _census(m)
        else:
            left = int(trimesh.grouping.group_rows(m.edges_sorted, require_count=1).size)
            raise MeshError(
                f"{name} is not closed: {left} edges border a hole that could not be filled "
                f"safely. Close the mesh (make it a solid) in your modelling tool and load it again."
            )

    # A closed shell whose edges are all manifold has E = 3F / 2, so its Euler
    # characteristic is V - F / 2; for a true 2-manifold that is even. Odd means vertices
    # where separate fans of triangles meet (a shell touching itself at a point): free
    # to test, though an even number of such points goes unseen.
    pinched = nonmanifold == 0 and (2 * len(m.vertices) - len(m.faces)) % 4 == 2
    touching = nonmanifold > 0 or pinched
    if touching:
        bodies = split_touching(m, name, report)
    elif _body_count(m) == 1:
        bodies = [m]  # what split would copy out (face adjacency stays cached for Surface)
    else:
        bodies = m.split(only_watertight=False)
    if len(bodies) == 1 and not touching:
        volume = signed_volume(m)
        if not census.consistent or volume < 0:
            trimesh.repair.fix_normals(m, multibody=False)
            report.append("fixed the triangle winding")
            census = _census(m)
            volume = signed_volume(m)
        if not census.consistent:
            # each edge in two faces, wound each way, is all manifold3d asks of a solid:
            # only a mesh that fails it is converted, so the message names its status
            _check_manifold(m, name)
        out = m
        closed = census.closed and census.consistent
    else:
        out = separate_touching(_merge_bodies(bodies, name, report), name, report)
        closed = out.is_watertight and out.is_winding_consistent
        volume = signed_volume(out)
    if not (closed and volume > 0):
        raise MeshError(f"{name} could not be made a closed solid")
    if len(wall_centres):
        outside = ~out.contains(wall_centres)
        if outside.any():  # not a wall between bodies: a double-sided fin
            refuse_fin(int(outside.sum()), wall_centres[np.argmax(outside)], name, out.scale)
    _drop_scratch(out)
    return out, report


def _census(mesh: trimesh.Trimesh) -> EdgeCensus:
    """The edge census of ``mesh``, leaving trimesh's face adjacency (and its edges), read
    off the same sort, in the mesh's cache: the body count, ``split`` and ``fix_normals``
    read it there. trimesh drops it with the rest of the cache when the faces change."""
    census, adjacency, edges = face_adjacency(mesh.faces)
    mesh._cache["face_adjacency"] = adjacency
    mesh._cache["face_adjacency_edges"] = edges
    return census


#: trimesh caches that the repair and checks filled and a Surface never reads again
#: (the per-corner edge lists and the ``(m, 3, 3)`` triangles: about 200 MB at 1M faces)
_SCRATCH = ("edges", "edges_face", "edges_sorted", "triangles", "triangles_cross")


def _drop_scratch(mesh: trimesh.Trimesh) -> None:
    """Free the scratch caches of a prepared mesh, keeping what a Surface reads.

    Face normals and areas come from ``triangles_cross``, so they are computed first;
    the face adjacency (and its edges) stays cached. trimesh recomputes a dropped entry
    if anything asks for it again.
    """
    mesh.face_normals  # noqa: B018 -- cached on the mesh, read by Surface
    mesh.area_faces  # noqa: B018
    for key in _SCRATCH:
        mesh._cache.delete(key)


def _body_count(mesh: trimesh.Trimesh) -> int:
    """How many edge-connected pieces ``mesh`` has (from its cached face adjacency)."""
    labels = trimesh.graph.connected_component_labels(
        mesh.face_adjacency, node_count=len(mesh.faces)
    )
    return int(labels.max()) + 1 if len(labels) else 0


def _check_manifold(mesh: trimesh.Trimesh, name: str) -> m3d.Manifold:
    man = to_manifold(mesh)
    if man.status() != m3d.Error.NoError:
        raise MeshError(f"{name} is not a closed manifold solid ({man.status().name})")
    return man


def _merge_bodies(bodies: list[trimesh.Trimesh], name: str, report: list[str]) -> trimesh.Trimesh:
    """One solid from several closed shells: outer bodies united, enclosed shells as voids.

    A shell's role comes from how deeply it is nested in the others (even depth: a body,
    odd: a cavity); its winding is fixed to match, slivers are dropped, and manifold3d
    unites overlapping bodies and subtracts the cavities.
    """
    vols = np.array([abs(b.volume) for b in bodies])
    keep = vols >= SLIVER_FRACTION * vols.max()
    if not keep.all():
        report.append(f"dropped {int((~keep).sum())} sliver bodies (near-zero volume)")
    bodies = [b for b, k in zip(bodies, keep, strict=True) if k]
    for b in bodies:
        trimesh.repair.fix_normals(b, multibody=False)
    if len(bodies) == 1:
        return bodies[0]
    depth = np.zeros(len(bodies), dtype=int)
    if len(bodies) <= 200:  # nesting test is quadratic; huge part counts are taken as bodies
        probes = np.array([b.vertices[0] for b in bodies])
        for j, other in enumerate(bodies):
            inside = other.contains(probes)
            inside[j] = False
            depth += inside
    solids = [_check_manifold(b, name) for b in bodies]
    outer = [s for s, d in zip(solids, depth, strict=True) if d % 2 == 0]
    voids = [s for s, d in zip(solids, depth, strict=True) if d % 2 == 1]
    solid = m3d.Manifold.batch_boolean(outer, m3d.OpType.Add)
    if voids:
        solid = solid - m3d.Manifold.batch_boolean(voids, m3d.OpType.Add)
        report.append(f"{len(voids)} enclosed shells kept as inner cavities")
    if len(outer) > 1:
        report.append(f"{len(outer)} bodies: united (manifold3d)")
    return from_manifold(solid)


def to_manifold(mesh: trimesh.Trimesh) -> m3d.Manifold:
    """A manifold3d solid from a trimesh (double precision)."""
    return m3d.Manifold(
        m3d.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint64),
        )
    )


def from_manifold(solid: m3d.Manifold) -> trimesh.Trimesh:
    """A trimesh from a manifold3d solid (positions only)."""
    out = solid.to_mesh64()
    v = np.array(out.vert_properties[:, :3], dtype=np.float64, order="C")
    f = np.array(out.tri_verts, dtype=np.int64, order="C")
    return trimesh.Trimesh(v, f, process=False)


__all__ = [
    "EXPORT_SUFFIXES",
    "MESH_SUFFIXES",
    "checked_bytes",
    "decode",
    "encode",
    "from_manifold",
    "prepare",
    "read_mesh",
    "signed_volume",
    "solid_problem",
    "to_manifold",
    "write_solid",
]
