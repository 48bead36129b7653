"""Labelled test shapes for semantic region selection.

Every generator builds a closed, outward-wound mesh and labels its faces *while it builds
them* (by the profile segment of a solid of revolution, by the part of a boolean union via
manifold3d's ``face_id``, or by the grid face of a mapped box), never by running the
algorithm under test. Each returns ``(mesh, truth, seed)``:

``mesh``
    a :class:`trimesh.Trimesh`, 5k to 100k faces, already a clean closed volume, so
    :class:`tabby_widget.Surface` keeps its faces in order;
``truth``
    ``(m,) bool``, the faces of the region a designer means when dropping an element at
    ``seed``;
``seed``
    ``(3,) float``, a point on (or within noise of) that region, away from its border.

Variants of each shape:

``"clean"``
    near-equilateral triangles about ``h`` mm across;
``"scan"``
    like a scan: anisotropic spacing (skinny triangles, aspect ratio 5 to 8) and
    Gaussian noise of ``NOISE`` mm along the vertex normals;
``"cad"``
    like a CAD export: flat and straight parts spanned by long thin triangles (one
    triangle strip per straight profile segment, fans for discs), arcs tessellated by
    angle.

========================= ==================================================================
``capped_cylinder``       the side (not the caps)
``cone``                  the conical side (not the base)
``rounded_box``           the top face up to the tangent lines of its fillets (fillets out)
``mug``                   the outer side wall, around the handle (not rim, handle, inside)
``lampshade``             the outer conical wall (not the rims, not the inside)
``sphere_on_stand``       the ball (not the post or the base it stands on)
``chess_piece``           the ball-shaped head of a pawn (not its neck, collar or base)
``phone_rim``             the fully rounded rim of a phone-case-like slab: a band 30 times
                          longer than wide (not the flat front and back)
========================= ==================================================================

What the designer means on a rounded box: dropping on the top face means the flat face,
the way a texture on a box lid stops where the edge starts to roll over. The fillets are
their own regions (a drop on a fillet selects the fillet strip).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import igl
import manifold3d as m3d
import numpy as np
import trimesh

#: Standard deviation, mm, of the normal noise of ``"scan"`` variants.
NOISE = 0.02
#: Degrees between the cuts of a CAD tessellation of an arc or circle.
CAD_ANGLE = 7.5
#: ``"remeshed"`` variants: the clean triangulation with spacing this many times coarser.
REMESH_FACTOR = 1.37

Shape = tuple[trimesh.Trimesh, np.ndarray, np.ndarray]
#: A mesh and its labelled regions, each ``(truth, seed)``.
Labelled = tuple[trimesh.Trimesh, list[tuple[np.ndarray, np.ndarray]]]


# --------------------------------------------------------------------- profiles


@dataclass(frozen=True)
class Seg:
    """One piece of an ``(r, z)`` profile: a line or a circular arc, with a label.

    A line goes from ``a`` to ``b``; an arc of ``radius`` about ``a`` runs from angle
    ``t0`` to ``t1`` (radians, counter-clockwise when ``t1 > t0``).
    """

    label: int
    a: tuple[float, float]
    b: tuple[float, float] | None = None
    radius: float = 0.0
    t0: float = 0.0
    t1: float = 0.0

    @property
    def arc(self) -> bool:
        return self.b is None

    def length(self) -> float:
        if self.arc:
            return abs(self.t1 - self.t0) * self.radius
        return math.dist(self.a, self.b)  # type: ignore[arg-type]

    def at(self, s: np.ndarray) -> np.ndarray:
        """(k, 2) points at parameters ``s`` in [0, 1]."""
        if self.arc:
            t = self.t0 + (self.t1 - self.t0) * s
            pts = np.c_[self.a[0] + self.radius * np.cos(t), self.a[1] + self.radius * np.sin(t)]
        else:
            a, b = np.asarray(self.a), np.asarray(self.b)
            pts = a + (b - a) * s[:, None]
        pts[np.abs(pts[:, 0]) < 1e-9, 0] = 0.0
        return pts


def line(label: int, a: tuple[float, float], b: tuple[float, float]) -> Seg:
    return Seg(label, a, b)


def arc(label: int, c: tuple[float, float], radius: float, t0: float, t1: float) -> Seg:
    return Seg(label, c, None, radius, t0, t1)


def sample_profile(segs: list[Seg], step: float, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """Profile points ``(k, 2)`` and the label of each step between them ``(k - 1,)``.

    ``mode="cad"`` (and ``"strips"``) keeps lines as single steps and splits arcs every
    7.5 degrees.
    """
    pts: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    for seg in segs:
        if mode in ("cad", "strips"):
            n = max(1, math.ceil(abs(seg.t1 - seg.t0) / math.radians(CAD_ANGLE))) if seg.arc else 1
        else:
            n = max(1, math.ceil(seg.length() / step - 1e-9))
        p = seg.at(np.linspace(0.0, 1.0, n + 1))
        pts.append(p[:-1])
        labels.append(np.full(n, seg.label))
    pts.append(segs[-1].at(np.ones(1)))
    return np.concatenate(pts), np.concatenate(labels)


def _zip_rings(ia: np.ndarray, ta: np.ndarray, ib: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Triangles joining ring ``a`` to ring ``b`` (either may be a one-vertex pole).

    The merged order of the rings' next angles says which ring advances at each step;
    a step advancing ``a`` makes ``(a_i, a_i+1, b_j)``, one advancing ``b`` makes
    ``(a_i, b_j+1, b_j)``.
    """
    na, nb = len(ia), len(ib)
    if na == 1:
        return np.c_[np.full(nb, ia[0]), np.roll(ib, -1), ib]
    if nb == 1:
        return np.c_[ia, np.roll(ia, -1), np.full(na, ib[0])]
    keys = np.r_[np.r_[ta[1:], ta[0] + 2 * math.pi], np.r_[tb[1:], tb[0] + 2 * math.pi]]
    is_a = np.r_[np.ones(na, bool), np.zeros(nb, bool)]
    order = np.argsort(keys, kind="stable")
    step_a = is_a[order]
    i = np.cumsum(step_a) - step_a  # a-advances before each step
    j = np.cumsum(~step_a) - ~step_a
    out = np.empty((na + nb, 3), dtype=np.int64)
    out[:, 0] = ia[i % na]
    out[step_a, 1] = ia[(i[step_a] + 1) % na]
    out[step_a, 2] = ib[j[step_a] % nb]
    out[~step_a, 1] = ib[(j[~step_a] + 1) % nb]
    out[~step_a, 2] = ib[j[~step_a] % nb]
    return out


def revolve(
    segs: list[Seg],
    *,
    closed: bool,
    h_ring: float,
    h_profile: float,
    mode: str = "clean",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface of revolution about z of a labelled profile.

    The profile runs with the solid on its left (counter-clockwise in ``(r, z)``); an
    open profile starts and ends on the axis.

    Returns
    -------
    vertices : (n, 3) float
    faces : (m, 3) int64
    labels : (m,) int
        The label of the segment each face was swept from.
    """
    pts, step_labels = sample_profile(segs, h_profile, mode)
    if closed:
        pts = pts[:-1]  # the last point repeats the first
    rings, angles, chunks = [], [], []
    offset = 0
    for k, (r, z) in enumerate(pts):
        if r <= 0.0:
            theta = np.zeros(1)
            xyz = np.array([[0.0, 0.0, z]])
        elif mode == "strips":  # a CAD export: every ring cut at the same angles
            n = round(360.0 / CAD_ANGLE)
            theta = 2 * math.pi * np.arange(n) / n
        else:
            n = max(3, round(2 * math.pi * r / h_ring))
            theta = 2 * math.pi * (np.arange(n) + 0.5 * (k % 2)) / n
        if r > 0.0:
            xyz = np.c_[r * np.cos(theta), r * np.sin(theta), np.full(len(theta), z)]
        rings.append(np.arange(len(xyz)) + offset)
        angles.append(theta)
        chunks.append(xyz)
        offset += len(xyz)
    pairs = [(k, k + 1) for k in range(len(pts) - 1)]
    if closed:
        pairs.append((len(pts) - 1, 0))
    faces, labels = [], []
    for (a, b), lab in zip(pairs, step_labels, strict=True):
        tri = _zip_rings(rings[a], angles[a], rings[b], angles[b])
        faces.append(tri)
        labels.append(np.full(len(tri), lab))
    return np.concatenate(chunks), np.concatenate(faces), np.concatenate(labels)


# --------------------------------------------------------------------- finishing


def finish(
    vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, noise: float = 0.0, seed: int = 0
) -> tuple[trimesh.Trimesh, np.ndarray]:
    """A clean closed Trimesh (outward, welded) and its face labels, optionally noisy."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.merge_vertices()
    if mesh.volume < 0:
        mesh.invert()
    if noise > 0:
        rng = np.random.default_rng(seed)
        normals = np.asarray(mesh.vertex_normals)
        shift = rng.normal(0.0, noise, len(mesh.vertices))[:, None] * normals
        mesh = trimesh.Trimesh(np.asarray(mesh.vertices) + shift, mesh.faces, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    return mesh, np.asarray(labels)


#: ``to_manifold(..., keep=True)`` encodes a triangle's label as ``label * _KEEP + index``.
_KEEP = 1 << 20


def to_manifold(
    vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, keep: bool = False
) -> m3d.Manifold:
    """A manifold3d solid whose triangles carry ``labels`` as ``face_id``.

    manifold3d's booleans merge coplanar triangles of equal ``face_id`` (a flat side
    comes out as a CAD-like fan); ``keep=True`` gives every triangle its own id, so the
    triangulation away from the cut survives (:func:`from_manifold` decodes the label).
    """
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.merge_vertices()
    if mesh.volume < 0:
        mesh.invert()
    return m3d.Manifold(
        m3d.Mesh64(
            np.array(mesh.vertices, dtype=np.float64),
            np.array(mesh.faces, dtype=np.uint64),
            face_id=np.array(
                np.asarray(labels, dtype=np.int64) * _KEEP + np.arange(len(labels))
                if keep
                else labels,
                dtype=np.uint64,
            ),
        )
    )


def from_manifold(
    solid: m3d.Manifold, keep: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, faces and the ``face_id`` labels that survived the booleans."""
    assert solid.status() == m3d.Error.NoError
    out = solid.to_mesh64()
    return (
        np.array(out.vert_properties[:, :3], dtype=np.float64),
        np.array(out.tri_verts, dtype=np.int64),
        np.array(out.face_id, dtype=np.int64) // _KEEP
        if keep
        else np.array(out.face_id, dtype=np.int64),
    )


def _spacing(variant: str, h: float) -> tuple[float, float, str]:
    """(ring spacing, profile spacing, sampling mode) of a variant."""
    if variant == "clean":
        return h, h * 0.866, "clean"
    if variant == "scan":
        return 2.2 * h, 0.3 * h, "clean"  # skinny: 7x longer around than along
    if variant == "cad":
        return h, h, "cad"
    if variant == "strips":
        return h, h, "strips"
    if variant == "remeshed":
        return REMESH_FACTOR * h, REMESH_FACTOR * h * 0.866, "clean"
    raise ValueError(f"unknown variant {variant!r}")


def _h(table: dict[str, float], variant: str) -> float:
    """The spacing of a variant from a shape's ``clean / scan / cad`` table."""
    if variant in ("strips", "remeshed"):
        return table["clean"]  # strips cut by angle; remeshed scales it (see _spacing)
    return table[variant]


def _revolved(
    segs: list[Seg],
    truth_label: int,
    seed: tuple[float, float, float],
    variant: str,
    h: float,
    closed: bool = False,
) -> Shape:
    h_ring, h_profile, mode = _spacing(variant, h)
    v, f, lab = revolve(segs, closed=closed, h_ring=h_ring, h_profile=h_profile, mode=mode)
    mesh, lab = finish(v, f, lab, noise=NOISE if variant == "scan" else 0.0)
    mesh.metadata["labels"] = lab  # every profile segment / part, for extra regions
    return mesh, lab == truth_label, np.asarray(seed, dtype=np.float64)


# --------------------------------------------------------------------- shapes


def capped_cylinder(variant: str = "clean") -> Shape:
    """A solid cylinder r 15, height 50 (axis z); truth: the side."""
    r, z = 15.0, 25.0
    segs = [line(0, (0, -z), (r, -z)), line(1, (r, -z), (r, z)), line(2, (r, z), (0, z))]
    h = _h({"clean": 0.7, "scan": 0.7, "cad": 0.07}, variant)
    return _revolved(segs, 1, (r, 0.0, 5.0), variant, h)


def cone(variant: str = "clean") -> Shape:
    """A solid cone, base radius 20, height 40; truth: the conical side."""
    r, z = 20.0, 20.0
    segs = [line(0, (0, -z), (r, -z)), line(1, (r, -z), (0, z))]
    h = _h({"clean": 0.6, "scan": 0.6, "cad": 0.04}, variant)
    return _revolved(segs, 1, (r / 2, 0.0, 0.0), variant, h)


def lampshade(variant: str = "clean") -> Shape:
    """A conical shell, radii 40 to 25 over 50, wall 1.6; truth: the outer wall."""
    r0, r1, z, rim = 40.0, 25.0, 25.0, 1.6 * math.hypot(15.0, 50.0) / 50.0
    segs = [
        line(0, (r0 - rim, -z), (r0, -z)),
        line(1, (r0, -z), (r1, z)),
        line(2, (r1, z), (r1 - rim, z)),
        line(3, (r1 - rim, z), (r0 - rim, -z)),
    ]
    h = _h({"clean": 1.2, "scan": 1.2, "cad": 0.12}, variant)
    return _revolved(segs, 1, (32.5, 0.0, 0.0), variant, h, closed=True)


def chess_piece(variant: str = "clean") -> Shape:
    """A revolved pawn 47 mm tall; truth: its ball-shaped head (radius 8)."""
    head_c = 32.0 + math.sqrt(8.0**2 - 4.5**2)
    t_neck = math.atan2(32.0 - head_c, 4.5)
    segs = [
        line(0, (0, 0), (14, 0)),  # underside
        line(1, (14, 0), (14, 3)),  # base rim
        arc(2, (14, 6), 3.0, -math.pi / 2, -math.pi),  # concave cove (solid on the left)
        line(3, (11, 6), (6.5, 12)),  # shoulder
        line(4, (6.5, 12), (5.0, 25)),  # stem
        line(5, (5.0, 25), (9.0, 26.5)),  # collar underside
        arc(6, (9.0, 27.5), 1.0, -math.pi / 2, math.pi / 2),  # collar lip
        line(7, (9.0, 28.5), (4.5, 30)),  # collar top
        line(8, (4.5, 30), (4.5, 32)),  # neck
        arc(9, (0, head_c), 8.0, t_neck, math.pi / 2),  # head
    ]
    h = _h({"clean": 0.45, "scan": 0.45, "cad": 0.05}, variant)
    return _revolved(segs, 9, (8.0, 0.0, head_c), variant, h)


def mug(variant: str = "clean") -> Shape:
    """A mug (outer radius 40, height 80, wall 4, rounded rim) with a ring handle.

    Truth: the outer side wall, less what the handle covers.
    """
    ro, wall, z0, z1, base = 40.0, 4.0, -40.0, 40.0, 6.0
    ri = ro - wall
    segs = [
        line(0, (0, z0), (ro, z0)),  # underside
        line(1, (ro, z0), (ro, z1)),  # outer wall
        arc(2, (ro - wall / 2, z1), wall / 2, 0.0, math.pi),  # rounded rim
        line(3, (ri, z1), (ri, z0 + base)),  # inner wall
        line(4, (ri, z0 + base), (0, z0 + base)),  # inner bottom
    ]
    h = _h({"clean": 1.6, "scan": 1.4, "cad": 0.25}, variant)
    h_ring, h_profile, mode = _spacing(variant, h)
    v, f, lab = revolve(segs, closed=False, h_ring=h_ring, h_profile=h_profile, mode=mode)
    body = to_manifold(v, f, lab)
    # the handle: a torus (tube 4.5, ring 15) in the xz plane whose inner side ends
    # inside the wall
    tube, ring = 4.5, 15.0
    cx = ro - 2.5 + ring + tube  # innermost point at x = ro - 2.5, inside the wall
    if mode == "strips":
        nseg_ring = nseg_tube = round(360.0 / CAD_ANGLE)
    else:
        nseg_ring = max(24, round(2 * math.pi * ring / (h_ring * 1.5)))
        nseg_tube = max(12, round(2 * math.pi * tube / (h * 0.9)))
    torus = m3d.Manifold.revolve(
        m3d.CrossSection.circle(tube, nseg_tube).translate((ring, 0.0)), nseg_ring
    )
    torus = torus.rotate((90.0, 0.0, 0.0)).translate((cx, 0.0, 0.0))
    tm = torus.to_mesh64()
    handle = to_manifold(
        np.asarray(tm.vert_properties[:, :3]),
        np.asarray(tm.tri_verts, dtype=np.int64),
        np.full(len(tm.tri_verts), 10),
    )
    v, f, lab = from_manifold(body + handle)
    mesh, lab = finish(v, f, lab, noise=NOISE if variant == "scan" else 0.0)
    mesh.metadata["labels"] = lab  # every profile segment / part, for extra regions
    return mesh, lab == 1, np.array([-ro, 0.0, 5.0])


def sphere_on_stand(variant: str = "clean") -> Shape:
    """A ball (radius 15) on a post (radius 4) on a round base; truth: the ball."""
    h = _h({"clean": 0.8, "scan": 0.8, "cad": 0.3}, variant)
    h_ring, h_profile, mode = _spacing(variant, h)
    R, zc = 15.0, 10.0
    ball = [arc(0, (0.0, zc), R, -math.pi / 2, math.pi / 2)]
    v, f, lab = revolve(ball, closed=False, h_ring=h_ring, h_profile=h_profile, mode=mode)
    ball_m = to_manifold(v, f, lab)
    stand = [
        line(1, (0, -25), (18, -25)),
        line(2, (18, -25), (18, -21)),
        line(3, (18, -21), (4, -21)),
        line(4, (4, -21), (4, 0)),
        line(5, (4, 0), (0, 0)),
    ]
    v, f, lab = revolve(stand, closed=False, h_ring=h_ring, h_profile=h_profile, mode=mode)
    stand_m = to_manifold(v, f, lab)
    v, f, lab = from_manifold(ball_m + stand_m)
    mesh, lab = finish(v, f, lab, noise=NOISE if variant == "scan" else 0.0)
    mesh.metadata["labels"] = lab  # every profile segment / part, for extra regions
    return mesh, lab == 0, np.array([R, 0.0, zc + 3.0])


def _box_grid(axes: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Welded grid surface of a box; labels: face index ``2 * axis + (side > 0)``."""
    vs, fs, ls = [], [], []
    offset = 0
    for a in range(3):
        u, w = (a + 1) % 3, (a + 2) % 3
        cu, cw = axes[u], axes[w]
        gu, gw = np.meshgrid(cu, cw, indexing="ij")
        nu, nw = len(cu) - 1, len(cw) - 1
        gi, gj = np.meshgrid(np.arange(nu), np.arange(nw), indexing="ij")
        i, j = gi.ravel(), gj.ravel()
        p00 = i * (nw + 1) + j
        p10, p01 = p00 + nw + 1, p00 + 1
        p11 = p10 + 1
        even = ((i + j) % 2 == 0)[:, None]
        t1 = np.where(even, np.c_[p00, p10, p11], np.c_[p00, p10, p01])
        t2 = np.where(even, np.c_[p00, p11, p01], np.c_[p10, p11, p01])
        base = np.stack([t1, t2], 1).reshape(-1, 3)
        for side, value in ((1, axes[a][-1]), (-1, axes[a][0])):
            pts = np.empty((gu.size, 3))
            pts[:, a], pts[:, u], pts[:, w] = value, gu.ravel(), gw.ravel()
            vs.append(pts)
            fs.append((base if side > 0 else base[:, ::-1]) + offset)
            ls.append(np.full(len(base), 2 * a + (side > 0)))
            offset += len(pts)
    v = np.concatenate(vs)
    uniq, inverse = np.unique(v, axis=0, return_inverse=True)
    return uniq, inverse.reshape(-1)[np.concatenate(fs)], np.concatenate(ls)


def _fillet_axis(half: float, r: float, h: float | None) -> np.ndarray:
    """Grid coordinates on ``[-half, half]``: even on the flat, even arcs on the fillet.

    ``h=None`` (CAD-like): one step across the flat, 3.75 degree steps on the fillet.
    """
    if half - r <= 1e-9:
        flat = np.zeros(1)  # no flat: the fillet spans the whole side
    else:
        n_flat = 1 if h is None else max(1, math.ceil((half - r) / h))
        flat = np.linspace(0.0, half - r, n_flat + 1)
    n = 12 if h is None else max(2, math.ceil(r * math.pi / 4 / h))
    band = (half - r) + r * np.tan(np.linspace(0.0, math.pi / 4, n + 1)[1:])
    band[-1] = half
    pos = np.r_[flat, band]
    return np.r_[-pos[:0:-1], pos]


def _rounded_slab(
    half: np.ndarray, r: float, steps: tuple[float | None, ...], noise: float
) -> tuple[trimesh.Trimesh, np.ndarray]:
    """A box of half extents ``half`` with every edge rounded to radius ``r``.

    Built as a grid box surface mapped radially onto the offset of its inner box, so
    each face knows whether it is on the flat part of a side before mapping.

    Returns
    -------
    mesh : trimesh.Trimesh
    flat_top : (m,) bool
        The faces of the flat part of the top (``+z``) side.
    """
    axes = [_fillet_axis(half[k], r, steps[k]) for k in range(3)]
    grid, faces, side = _box_grid(axes)
    # flat top: the +z grid face inside the fillet tangent lines (decided before mapping)
    inner = np.all(np.abs(grid[:, :2]) <= half[:2] - r + 1e-9, axis=1)
    truth_faces = (side == 5) & inner[faces].all(axis=1)
    core = half - r
    q = np.clip(grid, -core, core)
    d = grid - q
    mapped = q + r * d / np.linalg.norm(d, axis=1, keepdims=True)
    mesh, lab = finish(mapped, faces, truth_faces.astype(int), noise)
    return mesh, lab == 1


def _steps(table: dict[str, tuple[float, float, float]], variant: str) -> tuple[float | None, ...]:
    """Grid steps of a rounded slab per axis; ``None`` is the CAD-like strip grid."""
    if variant in ("cad", "strips"):
        return (None,) * 3
    if variant == "remeshed":
        return tuple(REMESH_FACTOR * x for x in table["clean"])
    return table[variant]


def rounded_box(variant: str = "clean") -> Shape:
    """A 40 x 30 x 20 box with 4 mm fillets; truth: the flat top, fillets excluded."""
    half = np.array([20.0, 15.0, 10.0])
    steps = _steps({"clean": (0.6, 0.6, 0.6), "scan": (0.25, 1.6, 0.6)}, variant)
    mesh, top = _rounded_slab(half, 4.0, steps, NOISE if variant == "scan" else 0.0)
    return mesh, top, np.array([3.0, -2.0, half[2]])


def phone_rim(variant: str = "clean") -> Shape:
    """A 70 x 140 x 9 slab whose edges are fully rounded (radius 4.5), like a phone case.

    Truth: the rounded rim all around (a band 14 mm wide and 400 mm long, where a grip
    texture goes), not the flat front and back.
    """
    half = np.array([35.0, 70.0, 4.5])
    steps = _steps({"clean": (1.0, 1.0, 0.5), "scan": (0.4, 2.0, 0.5)}, variant)
    mesh, _ = _rounded_slab(half, 4.5, steps, NOISE if variant == "scan" else 0.0)
    normals = np.asarray(mesh.face_normals)
    tri = np.asarray(mesh.triangles)
    flat = np.all(np.abs(np.abs(tri[:, :, 2]) - half[2]) < 1e-9, axis=1) & (
        np.abs(normals[:, 2]) > 1 - 1e-9
    )
    if variant == "scan":  # noise moved the vertices: decide on the clean twin
        clean, _ = _rounded_slab(half, 4.5, steps, 0.0)
        ctri = np.asarray(clean.triangles)
        flat = np.all(np.abs(np.abs(ctri[:, :, 2]) - half[2]) < 1e-9, axis=1)
    back = flat & (np.asarray(mesh.triangles_center)[:, 2] < 0)
    mesh.metadata["labels"] = np.where(back, 1, np.where(flat, 2, 0))  # rim, back, front
    return mesh, ~flat, np.array([35.0, 0.0, 0.0])


def boss_box_regions(variant: str = "clean") -> Labelled:
    """A 60 x 40 x 20 box with a cylindrical boss (radius 8, 15 tall) on its top.

    The issue's CAD part. Two labelled regions: the boss's side, and the box's top
    around the boss. ``"strips"``: the box is two triangles a side and the boss 48
    facets, and manifold3d's union re-triangulates the top around the boss with long
    thin triangles, as CAD exporters do.
    """
    h = _h({"clean": 1.0}, variant)
    h_ring, h_profile, mode = _spacing(variant, h)
    half = (30.0, 20.0, 10.0)
    if mode == "strips":
        axes = [np.array([-x, x]) for x in half]
    else:
        axes = [np.linspace(-x, x, max(2, math.ceil(2 * x / h_ring)) + 1) for x in half]
    v, f, lab = _box_grid(axes)
    keep = mode != "strips"
    box = to_manifold(v, f, lab, keep)  # labels 0..5: 2 * axis + (side > 0); the top is 5
    segs = [line(10, (0, 9), (8, 9)), line(11, (8, 9), (8, 25)), line(12, (8, 25), (0, 25))]
    v, f, lab = revolve(segs, closed=False, h_ring=h_ring, h_profile=h_profile, mode=mode)
    boss = to_manifold(v + np.array([10.0, 0.0, 0.0]), f, lab, keep)
    v, f, lab = from_manifold(box + boss, keep)
    mesh, lab = finish(v, f, lab)
    return mesh, [
        (lab == 11, np.array([18.0, 0.0, 17.0])),
        (lab == 5, np.array([-15.0, 5.0, 10.0])),
    ]


def boss_box(variant: str = "clean") -> Shape:
    """:func:`boss_box_regions` with its first region (the boss's side)."""
    mesh, regions = boss_box_regions(variant)
    return mesh, regions[0][0], regions[0][1]


#: Generators by name.
SHAPES: dict[str, Callable[[str], Shape]] = {
    "capped_cylinder": capped_cylinder,
    "cone": cone,
    "rounded_box": rounded_box,
    "mug": mug,
    "lampshade": lampshade,
    "sphere_on_stand": sphere_on_stand,
    "chess_piece": chess_piece,
    "phone_rim": phone_rim,
    "boss_box": boss_box,
}

#: The labelled test set: (shape, variant) pairs.
CASES: list[tuple[str, str]] = [
    ("capped_cylinder", "clean"),
    ("capped_cylinder", "scan"),
    ("capped_cylinder", "cad"),
    ("cone", "clean"),
    ("cone", "cad"),
    ("rounded_box", "clean"),
    ("rounded_box", "scan"),
    ("rounded_box", "cad"),
    ("mug", "clean"),
    ("mug", "scan"),
    ("lampshade", "clean"),
    ("lampshade", "scan"),
    ("sphere_on_stand", "clean"),
    ("sphere_on_stand", "scan"),
    ("chess_piece", "clean"),
    ("chess_piece", "scan"),
    ("phone_rim", "clean"),
    ("phone_rim", "cad"),
]

#: Known hard cases, reported with the set but held to a lower bar: a curved region next
#: to a flatter one on a noisy mesh, where the quadric-fit ball blurs the curvature
#: across the border and the region runs about a millimetre onto the flat.
HARD_CASES: list[tuple[str, str]] = [("phone_rim", "scan")]


def make(name: str, variant: str = "clean") -> Shape:
    """``(mesh, truth, seed)`` of a named shape and variant."""
    return SHAPES[name](variant)


# --------------------------------------------------------------------- re-triangulations

#: The same solids triangulated four ways (region inference must not care):
#:
#: ``"clean"``       near-equilateral triangles (the generator's clean variant);
#: ``"strips"``      a CAD export: straight profile segments and flat sides spanned by
#:                   one strip or fan of long thin triangles, arcs and circles cut every
#:                   :data:`CAD_ANGLE` degrees (booleans re-triangulated by manifold3d);
#: ``"subdivided"``  the strips variant after ``trimesh.remesh.subdivide_to_size`` to a
#:                   maximum edge of :data:`SUBDIVIDE_FRACTION` of the bounding box
#:                   diagonal, or :data:`SUBDIVIDE_EDGE` (bisected long edges: fans of slivers);
#: ``"remeshed"``    an isotropic triangulation at another resolution: the generator's
#:                   clean triangulation at :data:`REMESH_FACTOR` times its spacing, with
#:                   rings and grid lines in other places (no isotropic remesher, such
#:                   as pymeshlab's, is available here).
#:
#: Labels come from the generator (by profile segment, grid face or ``face_id``) and
#: follow subdivision through ``subdivide_to_size``'s face index.
RETRIANGULATIONS = ("clean", "strips", "subdivided", "remeshed")
#: Maximum edge of the subdivided variants, as a fraction of the bounding box diagonal.
SUBDIVIDE_FRACTION = 0.05
#: ...or in mm: the box with a boss at the edge where the issue saw the boss's side
#: come out as a few faces.
SUBDIVIDE_EDGE = {"boss_box": 2.0}

#: Shapes with more than one labelled region.
_MULTI: dict[str, Callable[[str], Labelled]] = {"boss_box": boss_box_regions}
#: More labelled regions of the other shapes: ``(label, seed)``, the label of the
#: profile segment (or part) a designer means by a drop at the seed.
EXTRA_REGIONS: dict[str, list[tuple[int, tuple[float, float, float]]]] = {
    "capped_cylinder": [(2, (3.0, 2.0, 25.0))],  # the top cap
    "cone": [(0, (5.0, 3.0, -20.0))],  # the base
    "lampshade": [(3, (-30.83, 0.0, 0.0))],  # the inner wall
    "mug": [(3, (-36.0, 0.0, 0.0)), (0, (5.0, 5.0, -40.0))],  # inner wall, underside
    "sphere_on_stand": [(3, (-10.0, 0.0, -21.0))],  # the top of the base
    "chess_piece": [(0, (3.0, 3.0, 0.0))],  # the underside
    "phone_rim": [(1, (0.0, 0.0, -4.5))],  # the flat back
}
#: Number of labelled regions of each shape (what :func:`labelled` returns).
REGION_COUNT: dict[str, int] = {
    name: 2 if name == "boss_box" else 1 + len(EXTRA_REGIONS.get(name, [])) for name in SHAPES
}


def labelled(name: str, variant: str = "clean") -> Labelled:
    """The mesh of a shape in a variant (any of :data:`RETRIANGULATIONS` or ``scan``,
    ``cad``) and every labelled region on it."""
    if variant == "subdivided":
        mesh, regions = labelled(name, "strips")
        edge = SUBDIVIDE_EDGE.get(name, SUBDIVIDE_FRACTION * float(np.linalg.norm(mesh.extents)))
        v, f, index = trimesh.remesh.subdivide_to_size(
            mesh.vertices, mesh.faces, edge, return_index=True
        )
        sub, _ = finish(v, f, np.zeros(len(f)))
        return sub, [(truth[index], seed) for truth, seed in regions]
    if name in _MULTI:
        return _MULTI[name](variant)
    mesh, truth, seed = make(name, variant)
    labels = np.asarray(mesh.metadata.get("labels"))
    extra = [
        (np.asarray(labels == lab), np.asarray(at, dtype=np.float64))
        for lab, at in EXTRA_REGIONS.get(name, [])
    ]
    return mesh, [(truth, seed), *extra]


def closest_faces(source: trimesh.Trimesh, target: trimesh.Trimesh) -> np.ndarray:
    """``(len(target.faces),) int``: the face of ``source`` (another triangulation of the
    same solid) closest to each face centroid of ``target``."""
    _, face, _ = igl.point_mesh_squared_distance(
        np.asarray(target.triangles_center), np.asarray(source.vertices), np.asarray(source.faces)
    )
    return np.asarray(face, dtype=np.int64)


def transfer(mask: np.ndarray, source: trimesh.Trimesh, target: trimesh.Trimesh) -> np.ndarray:
    """``(len(target.faces),) bool``: a per-face ``mask`` of ``source`` carried over to
    ``target`` by :func:`closest_faces`."""
    return np.asarray(mask)[closest_faces(source, target)]
