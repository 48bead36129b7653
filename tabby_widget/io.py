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

from .errors import MeshError
from .export import EXPORT_SUFFIXES, decode, encode, solid_problem, write_solid

#: File types :func:`read_mesh` accepts, by suffix.
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".3mf")

#: Bodies whose volume is below this fraction of the largest one are slivers to drop.
SLIVER_FRACTION = 1e-4


def read_mesh(path: str | os.PathLike[str]) -> tuple[trimesh.Trimesh, list[str]]:
    """Read a mesh file into one triangle mesh.

    Returns
    -------
    mesh : trimesh.Trimesh
      Unprocessed (vertices not merged yet: :func:`prepare` does it).
    report : list of str
      What was noticed while reading.
    """
    p = Path(path)
    name = p.name
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshError(
            f"{name}: unknown mesh type {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(MESH_SUFFIXES)}"
        )
    if not p.is_file():
        raise MeshError(f"{name}: no such file ({p})")
    if p.stat().st_size == 0:
        raise MeshError(f"{name} is empty (0 bytes)")
    try:
        loaded = trimesh.load(p, file_type=suffix[1:], process=False, force="mesh")
    except Exception as exc:  # trimesh raises many types for corrupt input
        raise MeshError(f"{name} could not be read as {suffix[1:].upper()}: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"{name} holds no triangles")
    return loaded, []


def prepare(mesh: trimesh.Trimesh, name: str = "mesh") -> tuple[trimesh.Trimesh, list[str]]:
    """Make a mesh a closed, outward-wound volume, or raise :class:`MeshError`.

    Safe repairs, each reported: merge duplicate vertices, drop degenerate and duplicate
    faces, fill small holes, fix winding and orientation, drop sliver bodies, and unite
    overlapping bodies (manifold3d). Anything else (an open shell that cannot be closed,
    non-manifold edges) is refused with a message naming the problem.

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
    if not np.all(np.isfinite(v)):
        bad = int((~np.isfinite(v).all(axis=1)).sum())
        raise MeshError(f"{name} has {bad} vertices with NaN or infinite coordinates")
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"{name} has faces that refer to missing vertices")
    m = trimesh.Trimesh(v, f, process=False)
    n_before = len(m.vertices)
    m.merge_vertices(merge_tex=True, merge_norm=True)
    if len(m.vertices) < n_before:
        report.append(f"merged {n_before - len(m.vertices)} duplicate vertices")
    n_faces = len(m.faces)
    m.update_faces(m.nondegenerate_faces(height=1e-12 * max(float(m.scale), 1e-300)))
    m.update_faces(m.unique_faces())
    m.remove_unreferenced_vertices()
    if len(m.faces) < n_faces:
        report.append(f"dropped {n_faces - len(m.faces)} degenerate or duplicate faces")
    if len(m.faces) == 0:
        raise MeshError(f"{name} has only degenerate (zero-area) triangles")

    edges_sorted = np.sort(m.edges, axis=1)
    _, edge_counts = np.unique(edges_sorted, axis=0, return_counts=True)
    nonmanifold = int((edge_counts > 2).sum())
    if not m.is_watertight and nonmanifold == 0:
        open_edges = int((edge_counts == 1).sum())
        trimesh.repair.fill_holes(m)
        if m.is_watertight:
            report.append(f"closed small holes ({open_edges} open edges)")
        else:
            left = int(
                (np.unique(np.sort(m.edges, axis=1), axis=0, return_counts=True)[1] == 1).sum()
            )
            raise MeshError(
                f"{name} is not closed: {left} edges border a hole that could not be filled "
                f"safely. Close the mesh (make it a solid) in your modelling tool and load it again."
            )

    if nonmanifold:
        raise MeshError(
            f"{name} is not a manifold solid: {nonmanifold} edges are shared by more "
            f"than two triangles. Fix or remesh it in your modelling tool."
        )
    bodies = m.split(only_watertight=False)
    if len(bodies) == 1:
        if not m.is_winding_consistent or m.volume < 0:
            trimesh.repair.fix_normals(m, multibody=False)
            report.append("fixed the triangle winding")
        _check_manifold(m, name)
        out = m
    else:
        out = _merge_bodies(bodies, name, report)
    if not (out.is_watertight and out.is_winding_consistent and out.volume > 0):
        raise MeshError(f"{name} could not be made a closed solid")
    return out, report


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
        report.append(f"{len(outer)} bodies: united into one solid")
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
    "decode",
    "encode",
    "from_manifold",
    "prepare",
    "read_mesh",
    "solid_problem",
    "to_manifold",
    "write_solid",
]
