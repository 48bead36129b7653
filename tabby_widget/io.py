"""Reading, repairing and writing meshes.

``read_mesh`` turns a file into one trimesh (scenes are flattened with their transforms),
``prepare`` makes it a closed, consistently wound volume or explains why it cannot, and
``write_solid`` writes STL / 3MF / OBJ atomically and reads the file back to check it is
still watertight before reporting success.
"""

from __future__ import annotations

import io as _io
import os
import tempfile
import zipfile
from pathlib import Path

import manifold3d as m3d
import numpy as np
import trimesh

from .errors import ExportError, MeshError
from .files import read_mesh_file
from .limits import limits
from .touching import back_to_back, nonmanifold_edges, refuse_fin, separate_touching, split_touching

#: File types :func:`read_mesh` accepts, by suffix.
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".3mf")
#: File types :func:`write_solid` writes, by suffix.
EXPORT_SUFFIXES = (".stl", ".3mf", ".obj")

#: Coordinates beyond this (mesh units) are refused: no part is that large, and merging
#: vertices on a 1e-8 grid would overflow.
MAX_COORDINATE = 1e9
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
    name = p.name or str(p)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshError(
            f"{name}: unknown mesh type {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(MESH_SUFFIXES)}"
        )
    return read_mesh_file(p, suffix, name), []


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
    m = trimesh.Trimesh(v, f, process=False)
    n_before = len(m.vertices)
    m.merge_vertices(merge_tex=True, merge_norm=True)
    if len(m.vertices) < n_before:
        report.append(f"merged {n_before - len(m.vertices)} duplicate vertices")
    walls = back_to_back(m.faces)
    wall_centres = m.triangles_center[walls]
    if walls.any():
        m.update_faces(~walls)
        m.remove_unreferenced_vertices()
        report.append(
            f"removed {int(walls.sum()) // 2} pairs of back-to-back triangles "
            f"(bodies touching face to face)"
        )
    n_faces = len(m.faces)
    m.update_faces(m.nondegenerate_faces(height=1e-12 * max(float(m.scale), 1e-300)))
    m.update_faces(m.unique_faces())
    m.remove_unreferenced_vertices()
    if len(m.faces) < n_faces:
        report.append(f"dropped {n_faces - len(m.faces)} degenerate or duplicate faces")
    if len(m.faces) == 0:
        raise MeshError(f"{name} has only degenerate (zero-area) triangles")

    nonmanifold = nonmanifold_edges(m.faces)
    if not m.is_watertight and nonmanifold == 0:
        open_edges = int((trimesh.grouping.group_rows(m.edges_sorted, require_count=1)).size)
        trimesh.repair.fill_holes(m)
        if m.is_watertight:
            report.append(f"closed small holes ({open_edges} open edges)")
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
    bodies = split_touching(m, name, report) if touching else m.split(only_watertight=False)
    if len(bodies) == 1 and not touching:
        if not m.is_winding_consistent or m.volume < 0:
            trimesh.repair.fix_normals(m, multibody=False)
            report.append("fixed the triangle winding")
        _check_manifold(m, name)
        out = m
    else:
        out = separate_touching(_merge_bodies(bodies, name, report), name, report)
    if not (out.is_watertight and out.is_winding_consistent and out.volume > 0):
        raise MeshError(f"{name} could not be made a closed solid")
    if len(wall_centres):
        outside = ~out.contains(wall_centres)
        if outside.any():  # not a wall between bodies: a double-sided fin
            refuse_fin(int(outside.sum()), wall_centres[np.argmax(outside)], name, out.scale)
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


# ---------------------------------------------------------------------- writing
def encode(mesh: trimesh.Trimesh, suffix: str) -> bytes:
    """Deterministic file bytes of a mesh for ``suffix`` (.stl, .3mf, .obj)."""
    suffix = suffix.lower()
    if suffix == ".stl":
        return trimesh.exchange.stl.export_stl(mesh)
    if suffix == ".obj":
        text = trimesh.exchange.obj.export_obj(
            mesh, include_normals=False, include_texture=False, include_color=False, digits=9
        )
        return text.encode()
    if suffix == ".3mf":
        return _encode_3mf(mesh)
    raise ExportError(f"cannot export {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")


def _encode_3mf(mesh: trimesh.Trimesh) -> bytes:
    """A minimal 3MF package with fixed timestamps, so equal meshes give equal bytes."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    verts = "".join(f'<vertex x="{x:.9g}" y="{y:.9g}" z="{z:.9g}"/>' for x, y, z in v.tolist())
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in f.tolist())
    model = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<model unit="millimeter" xml:lang="en-US" '
        'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
        '<metadata name="Application">tabby_widget</metadata>'
        f'<resources><object id="1" type="model"><mesh><vertices>{verts}</vertices>'
        f"<triangles>{tris}</triangles></mesh></object></resources>"
        '<build><item objectid="1"/></build></model>'
    )
    content_types = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
        "</Types>"
    )
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
        "</Relationships>"
    )
    buf = _io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for arcname, data in (
            ("[Content_Types].xml", content_types),
            ("_rels/.rels", rels),
            ("3D/3dmodel.model", model),
        ):
            info = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return buf.getvalue()


def decode(data: bytes, suffix: str) -> trimesh.Trimesh:
    """Read file bytes back into a mesh, merging vertices as a slicer would."""
    loaded = trimesh.load(
        _io.BytesIO(data), file_type=suffix.lower().lstrip("."), force="mesh", process=False
    )
    mesh = trimesh.Trimesh(loaded.vertices, loaded.faces, process=False)
    mesh.merge_vertices()
    return mesh


def write_solid(mesh: trimesh.Trimesh, path: str | os.PathLike[str], *, check: bool = True) -> Path:
    """Write a solid atomically, after checking its file reads back watertight.

    The bytes are encoded in memory, decoded again and checked (watertight, consistent
    winding, positive volume) before anything touches the disk; then they go to a
    temporary file in the target folder that is renamed over ``path``. With
    ``check=False`` (a deliberate choice by the caller) an unchecked file is written.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ExportError(
            f"cannot export {p.name}: unknown type {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(EXPORT_SUFFIXES)}"
        )
    data = encode(mesh, suffix)
    if check:
        back = decode(data, suffix)
        if not (back.is_watertight and back.is_winding_consistent and back.volume > 0):
            raise ExportError(
                f"{p.name} was not written: the {suffix[1:].upper()} file would not read back as "
                f"a watertight solid (float32 rounding merged or split vertices)"
            )
    if not p.parent.is_dir():
        raise ExportError(f"cannot write {p}: the folder {p.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, p)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise ExportError(f"cannot write {p}: {exc.strerror}") from exc
    return p
