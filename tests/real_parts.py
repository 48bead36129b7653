"""Generated meshes of the kinds people download: bodies that touch, as CAD tools emit.

OpenSCAD, Tinkercad and many CAD exports write solids whose bodies share an edge (an
edge used by four triangles) or a single vertex. Each generator returns the bodies (for
the expected volume) and the combined mesh as one triangle soup; :func:`as_stl` writes a
mesh through trimesh's binary STL writer (float32) and reads the raw triangles back,
which is how such a file reaches :meth:`tabby_widget.Surface.load`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import manifold3d as m3d
import numpy as np
import trimesh


@dataclass(frozen=True)
class TouchingPart:
    """Bodies that touch, combined into one mesh, and what a correct load must give."""

    name: str
    bodies: tuple[trimesh.Trimesh, ...]
    mesh: trimesh.Trimesh  # the bodies as one mesh, as a CAD tool would export them
    shells: int  # closed shells after the load (bodies, and cavities they enclose)
    euler: int  # Euler characteristic of the loaded solid (2 per sphere-like body)

    @property
    def volume(self) -> float:
        return float(sum(b.volume for b in self.bodies))


def _box(size: tuple[float, float, float], at: tuple[float, float, float]) -> trimesh.Trimesh:
    box = trimesh.creation.box(size)
    box.apply_translation(np.asarray(at) + np.asarray(size) / 2.0)
    return box


def joined(bodies: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """The bodies as one mesh (their vertex lists stacked, nothing merged)."""
    offsets = np.cumsum([0] + [len(b.vertices) for b in bodies[:-1]])
    v = np.vstack([b.vertices for b in bodies])
    f = np.vstack([b.faces + o for b, o in zip(bodies, offsets, strict=True)])
    return trimesh.Trimesh(v, f, process=False)


def boxes_sharing_an_edge() -> TouchingPart:
    """Two 10 mm cubes that meet only along one edge (the edge has four triangles)."""
    a = _box((10, 10, 10), (0, 0, 0))
    b = _box((10, 10, 10), (10, 10, 0))
    return TouchingPart("edge", (a, b), joined([a, b]), shells=2, euler=4)


def boxes_sharing_a_vertex() -> TouchingPart:
    """Two cubes that meet at one corner only."""
    a = _box((10, 10, 10), (0, 0, 0))
    b = _box((8, 8, 8), (10, 10, 10))
    return TouchingPart("vertex", (a, b), joined([a, b]), shells=2, euler=4)


def _frustum(r0: float, r1: float, z0: float, z1: float, sections: int) -> trimesh.Trimesh:
    """A closed cone frustum (radius r0 at z0 to r1 at z1) with fan-triangulated caps."""
    return trimesh.creation.revolve(
        np.array([[0.0, z0], [r0, z0], [r1, z1], [0.0, z1]]), sections=sections
    )


def _ring(r_in: float, r_out: float, z0: float, z1: float, sections: int) -> trimesh.Trimesh:
    """A closed ring (annulus) between radii ``r_in`` and ``r_out``."""
    profile = np.array([[r_in, z0], [r_out, z0], [r_out, z1], [r_in, z1], [r_in, z0]])
    return trimesh.creation.revolve(profile, sections=sections)


def chess_piece(sections: int = 48) -> TouchingPart:
    """A pawn-like stack whose parts touch along circles, as OpenSCAD emits them.

    A base frustum (r 8 -> 5), a collar ring (r 5 -> 7) whose inner bottom circle is the
    base's top rim, a neck frustum standing on the collar's top at its inner rim (r 5 ->
    3), and a head ring around the neck's top rim. The collar's hole, closed by the base
    below and the neck above, is an enclosed cavity; manifold3d's union joins the four
    bodies along the rims, so the loaded solid has two shells: the outside and the cavity.
    """
    base = _frustum(8.0, 5.0, 0.0, 6.0, sections)
    collar = _ring(5.0, 7.0, 6.0, 7.5, sections)
    neck = _frustum(5.0, 3.0, 7.5, 16.0, sections)
    head = _ring(3.0, 4.5, 16.0, 19.0, sections)
    bodies = (base, collar, neck, head)
    return TouchingPart("chess", bodies, joined(list(bodies)), shells=2, euler=4)


def union_with_shared_edge() -> TouchingPart:
    """One shell from a CAD union: a plate with a boss, and a block touching an edge.

    The plate and the boss overlap (really united); the block meets the plate only
    along one edge. manifold3d's union keeps the contact as two coincident edges;
    writing it as STL merges them into one edge of four triangles, in a single file.
    """
    plate = _box((20, 12, 4), (0, 0, 0))
    boss = trimesh.creation.cylinder(radius=3.0, height=6.0, sections=32)
    boss.apply_translation((8.0, 6.0, 5.0))
    block = _box((6, 6, 4), (20, 12, 0))

    def man(m: trimesh.Trimesh) -> m3d.Manifold:
        return m3d.Manifold(
            m3d.Mesh(
                vert_properties=np.asarray(m.vertices, np.float32),
                tri_verts=np.asarray(m.faces, np.uint32),
            )
        )

    union = m3d.Manifold.batch_boolean([man(plate), man(boss), man(block)], m3d.OpType.Add)
    out = union.to_mesh()
    mesh = trimesh.Trimesh(out.vert_properties[:, :3], out.tri_verts, process=False)
    body = man(plate) + man(boss)
    return TouchingPart("union", (_from(body), block), mesh, shells=2, euler=4)


def _from(solid: m3d.Manifold) -> trimesh.Trimesh:
    out = solid.to_mesh()
    return trimesh.Trimesh(out.vert_properties[:, :3], out.tri_verts, process=False)


def horn_torus(radius: float = 3.0, sections: int = 48) -> TouchingPart:
    """A bead: a torus whose hole has shrunk to a point, one shell pinched at its centre.

    The revolved circle touches the axis, so every copy of that profile point is the
    same vertex: the upper and lower fans of triangles meet there and nowhere else
    (no edge has more than two triangles).
    """
    t = np.linspace(0.0, 2.0 * np.pi, 33)[:-1] + np.pi
    profile = np.column_stack([radius + radius * np.cos(t), radius * np.sin(t)])
    profile[0] = (0.0, 0.0)
    mesh = trimesh.creation.revolve(np.vstack([profile, profile[:1]]), sections=sections)
    return TouchingPart("horn", (mesh,), mesh, shells=1, euler=2)


def with_fin() -> trimesh.Trimesh:
    """A cube with one extra triangle hanging off an edge (no volume on either side)."""
    box = _box((10, 10, 10), (0, 0, 0))
    box.merge_vertices()
    edge = box.edges_unique[0]
    tip = box.vertices[edge].mean(axis=0)
    outward = box.vertices[edge].mean(axis=0) - box.center_mass
    tip = tip + 5.0 * outward / np.linalg.norm(outward)
    v = np.vstack([box.vertices, tip])
    f = np.vstack([box.faces, [[edge[0], edge[1], len(box.vertices)]]])
    return trimesh.Trimesh(v, f, process=False)


def with_dangling_sheet() -> trimesh.Trimesh:
    """Two cubes sharing an edge plus a square sheet (two triangles) on that edge."""
    part = boxes_sharing_an_edge().mesh.copy()
    part.merge_vertices()
    sheet_v = np.array([[10, 10, 0], [10, 10, 10], [15, 5, 10], [15, 5, 0]], dtype=float)
    n = len(part.vertices)
    v = np.vstack([part.vertices, sheet_v[2:]])
    i0 = int(np.flatnonzero(np.all(part.vertices == sheet_v[0], axis=1))[0])
    i1 = int(np.flatnonzero(np.all(part.vertices == sheet_v[1], axis=1))[0])
    f = np.vstack([part.faces, [[i0, i1, n], [i0, n, n + 1]]])
    return trimesh.Trimesh(v, f, process=False)


def boxes_sharing_a_face(same_triangles: bool) -> TouchingPart:
    """Two cubes stacked face to face (Tinkercad's stacked blocks) as one mesh.

    With ``same_triangles`` the shared square is triangulated alike on both (each
    triangle appears twice, wound each way); otherwise the diagonals differ.
    """
    a = _box((10, 10, 10), (0, 0, 0))
    if same_triangles:
        flip = trimesh.transformations.reflection_matrix([0, 0, 10], [0, 0, 1])
        b = a.copy()
        b.apply_transform(flip)  # the mirror image: its bottom is a's top, triangle by triangle
    else:
        b = _box((10, 10, 10), (0, 0, 10))
    return TouchingPart("face", (a, b), joined([a, b]), shells=1, euler=2)


def stacked_cylinders(sections: int = 40) -> TouchingPart:
    """Cylinders of falling radius stacked on each other's top faces (a turned knob)."""
    bodies = []
    z = 0.0
    for radius, height in ((8.0, 3.0), (5.0, 4.0), (3.0, 6.0)):
        cyl = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
        cyl.apply_translation((0.0, 0.0, z + height / 2.0))
        bodies.append(cyl)
        z += height
    return TouchingPart("stack", tuple(bodies), joined(bodies), shells=1, euler=2)


def with_double_sided_flap() -> trimesh.Trimesh:
    """A cube with a flap of zero thickness (each triangle twice, wound each way)."""
    box = _box((10, 10, 10), (0, 0, 0))
    flap = np.array([[0, 0, 10], [10, 0, 10], [10, -5, 15], [0, -5, 15]], dtype=float)
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    flap_mesh = trimesh.Trimesh(flap, np.vstack([tris, tris[:, ::-1]]), process=False)
    return joined([box, flap_mesh])


TOUCHING = {
    "edge": boxes_sharing_an_edge,
    "vertex": boxes_sharing_a_vertex,
    "chess": chess_piece,
    "union": union_with_shared_edge,
}


def as_stl(mesh: trimesh.Trimesh, path: Path) -> Path:
    """Write ``mesh`` as a binary STL (float32 coordinates) through trimesh."""
    path.write_bytes(trimesh.exchange.stl.export_stl(mesh))
    return path
