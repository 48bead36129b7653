"""Meshes for other tools: pythreejs scenes, and still pictures that survive a static viewer.

:func:`to_pythreejs` turns a design's built solid (or its surface with the element shadows)
into a ``pythreejs.Mesh`` with an indexed ``BufferGeometry`` (float32 positions and
normals, uint32 index) for users who compose their own pythreejs scenes.

:func:`render_png` draws a mesh off-screen with matplotlib's Agg backend: an orthographic
view, back faces culled, the rest painted far to near (the painter's algorithm that
``mpl_toolkits.mplot3d`` uses, without its per-polygon overhead) with Lambert shading from
the face normals. The bytes are a PNG a notebook shows with ``IPython.display.Image``.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import trimesh

from .errors import TabbyError

if TYPE_CHECKING:
    from .design import Design

__all__ = ["DEFAULT_VIEW", "mesh_arrays", "render_png", "to_pythreejs"]

#: Default camera: (elevation, azimuth) in degrees, as in ``mpl_toolkits.mplot3d``.
DEFAULT_VIEW = (25.0, -60.0)
#: Largest picture side accepted, pixels.
MAX_PIXELS = 4096
_SOLID_COLOR = "#c9b79c"
_SHADOW_COLOR = "#2b6cb0"


#: Faces meeting at more than this are shaded apart (a box's edges stay sharp).
CREASE_DEGREES = 30.0


def _buffer_mesh(mesh: trimesh.Trimesh, **material: Any) -> Any:
    """A pythreejs Mesh of ``mesh``, its vertices split at creases for the normals.

    Normals are libigl's per-corner normals (faces meeting at more than
    :data:`CREASE_DEGREES` are not averaged), and a vertex is shared by the corners that
    agree on position and normal: a flat face is shaded flat instead of with normals
    averaged over the faces round a corner. Faces keep their order.
    """
    import igl
    import pythreejs as three

    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    corner_normals = igl.per_corner_normals(v, f, CREASE_DEGREES)
    corners = np.c_[f.reshape(-1, 1), np.round(corner_normals, 6)]
    _, first, index = np.unique(corners, axis=0, return_index=True, return_inverse=True)
    positions = v[f.reshape(-1)[first]]
    normals = corner_normals[first]
    faces = index.reshape(-1, 3)
    geometry = three.BufferGeometry(
        attributes={
            "position": three.BufferAttribute(
                array=np.ascontiguousarray(positions, dtype=np.float32), normalized=False
            ),
            "normal": three.BufferAttribute(
                array=np.ascontiguousarray(normals, dtype=np.float32),
                normalized=False,
            ),
            "index": three.BufferAttribute(
                array=np.ascontiguousarray(faces, dtype=np.uint32).ravel(),
                normalized=False,
            ),
        }
    )
    return three.Mesh(geometry=geometry, material=three.MeshLambertMaterial(**material))


def to_pythreejs(design: Design, what: str = "solid") -> Any:
    """A pythreejs ``Mesh`` of the design.

    Parameters
    ----------
    design : Design
        The design to show.
    what : {'solid', 'design'}
        ``'solid'``: the built, textured solid (:meth:`Design.build`). ``'design'``: the
        untextured surface, with the footprints of every placement as a second mesh in its
        ``children`` (the shadows the view draws).

    Returns
    -------
    mesh : pythreejs.Mesh
        ``geometry.attributes``: ``position`` (n, 3) float32, ``normal`` (n, 3) float32
        (area-weighted vertex normals), ``index`` (3 m,) uint32.

    Raises
    ------
    TabbyError
        If ``what`` is unknown, or :class:`BuildError` if the solid cannot be built.
    """
    if what == "solid":
        solid = design.build()
        return _buffer_mesh(solid, color=_SOLID_COLOR)
    if what != "design":
        raise TabbyError(f"what must be 'solid' or 'design', got {what!r}")
    surface = design.surface
    mesh = _buffer_mesh(surface.mesh, color=_SOLID_COLOR)
    parts = [design.shadow(p) for p in design.placements]
    if parts:
        offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
        v = np.concatenate([v for v, _ in parts])
        f = np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=True)])
        shadow = trimesh.Trimesh(v, f, process=False)
        mesh.children = (_buffer_mesh(shadow, color=_SHADOW_COLOR),)
    return mesh


def mesh_arrays(source: Any) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a mesh-like object.

    Parameters
    ----------
    source : Design, trimesh.Trimesh, pythreejs.Mesh or (vertices, faces)
        A design is built first.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    """
    from .design import Design

    if isinstance(source, Design):
        source = source.build()
    if isinstance(source, trimesh.Trimesh):
        return np.asarray(source.vertices, dtype=np.float64), np.asarray(
            source.faces, dtype=np.int64
        )
    attributes = getattr(getattr(source, "geometry", None), "attributes", None)
    if attributes is not None and "position" in attributes:
        v = np.asarray(attributes["position"].array, dtype=np.float64).reshape(-1, 3)
        if "index" in attributes:
            f = np.asarray(attributes["index"].array, dtype=np.int64).reshape(-1, 3)
        else:
            f = np.arange(len(v), dtype=np.int64).reshape(-1, 3)
        return v, f
    if isinstance(source, Sequence) and len(source) == 2:
        v = np.asarray(source[0], dtype=np.float64)
        f = np.asarray(source[1], dtype=np.int64)
        if v.ndim == 2 and v.shape[1] == 3 and f.ndim == 2 and f.shape[1] == 3:
            return v, f
    raise TabbyError(
        f"cannot draw a {type(source).__name__}: give a Design, a trimesh.Trimesh, a "
        "pythreejs Mesh or (vertices, faces)"
    )


def _view_basis(view: Sequence[float]) -> np.ndarray:
    """Rows: screen right, screen up, towards the viewer, for (elevation, azimuth) degrees."""
    elev, azim = (math.radians(float(a)) for a in view)
    toward = np.array(
        [math.cos(elev) * math.cos(azim), math.cos(elev) * math.sin(azim), math.sin(elev)]
    )
    right = np.array([-math.sin(azim), math.cos(azim), 0.0])
    up = np.cross(toward, right)
    return np.stack([right, up, toward])


def _triangles_artist() -> type:
    """An artist that paints flat-coloured triangles in order in one Agg call."""
    from matplotlib.artist import Artist

    class Triangles(Artist):
        def __init__(self, xy: np.ndarray, rgb: np.ndarray, transform: Any) -> None:
            super().__init__()
            self._xy = xy
            self._rgba = np.concatenate([rgb, np.ones((*rgb.shape[:2], 1))], axis=2)
            self.set_transform(transform)

        def draw(self, renderer: Any) -> None:
            gc = renderer.new_gc()
            renderer.draw_gouraud_triangles(gc, self._xy, self._rgba, self.get_transform().frozen())
            gc.restore()

    return Triangles


def render_png(
    source: Any,
    path: str | Path | None = None,
    size: tuple[int, int] = (640, 480),
    view: Sequence[float] = DEFAULT_VIEW,
    color: str = _SOLID_COLOR,
) -> bytes:
    """An off-screen picture of a mesh, as PNG bytes.

    Parameters
    ----------
    source : Design, trimesh.Trimesh, pythreejs.Mesh or (vertices, faces)
        What to draw (a design is built first).
    path : str or Path, optional
        Also write the PNG there.
    size : (int, int)
        Width and height, pixels.
    view : (float, float)
        Camera elevation and azimuth, degrees (``mpl_toolkits.mplot3d`` convention).
    color : str
        Base colour of the surface (any matplotlib colour).

    Returns
    -------
    png : bytes
        The picture, exactly ``size`` pixels.

    Raises
    ------
    TabbyError
        If the size or view is invalid or the source is not a mesh with faces.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgb
    from matplotlib.figure import Figure

    try:
        width, height = (int(s) for s in size)
    except (TypeError, ValueError):
        raise TabbyError(f"size must be (width, height) in pixels, got {size!r}") from None
    if not (1 <= width <= MAX_PIXELS and 1 <= height <= MAX_PIXELS):
        raise TabbyError(f"size must be between 1 and {MAX_PIXELS} pixels a side, got {size!r}")
    try:
        basis = _view_basis(view)
    except (TypeError, ValueError):
        raise TabbyError(f"view must be (elevation, azimuth) in degrees, got {view!r}") from None
    if not np.isfinite(basis).all():
        raise TabbyError(f"view must be finite angles, got {view!r}")
    vertices, faces = mesh_arrays(source)
    if not len(faces):
        raise TabbyError("the mesh has no faces to draw")

    tri = vertices[faces]  # (m, 3, 3)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normals, axis=1)
    keep = length > 0
    normals[keep] /= length[keep, None]
    facing = normals @ basis[2]
    keep &= facing > 0  # cull back faces (a closed solid shows only its front)
    tri, normals, facing = tri[keep], normals[keep], facing[keep]
    screen = tri @ basis.T  # (k, 3, 3): x right, y up, z towards the viewer
    order = np.argsort(screen[:, :, 2].mean(axis=1), kind="stable")  # far first
    light = basis.T @ (np.array([-0.35, 0.45, 1.0]) / np.linalg.norm([-0.35, 0.45, 1.0]))
    lambert = np.clip(normals @ light, 0.0, 1.0)
    shade = (0.3 + 0.7 * lambert)[order, None] * np.asarray(to_rgb(color))[None, :]

    dpi = 100.0
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    _Triangles = _triangles_artist()
    xy = screen[order, :, :2]
    ax.add_artist(_Triangles(xy, np.repeat(shade[:, None, :], 3, axis=1), ax.transData))
    lo, hi = xy.reshape(-1, 2).min(axis=0), xy.reshape(-1, 2).max(axis=0)
    centre, extent = (lo + hi) / 2.0, np.maximum(hi - lo, 1e-12) * 1.08
    scale = max(extent[0] / width, extent[1] / height)  # mm per pixel, aspect kept
    ax.set_xlim(centre[0] - scale * width / 2.0, centre[0] + scale * width / 2.0)
    ax.set_ylim(centre[1] - scale * height / 2.0, centre[1] + scale * height / 2.0)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white")
    png = buffer.getvalue()
    if path is not None:
        Path(path).write_bytes(png)
    return png
