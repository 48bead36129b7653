"""pythreejs meshes of a design and off-screen PNG pictures."""

from __future__ import annotations

import io
import struct

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.interop import mesh_arrays, render_png, to_pythreejs


@pytest.fixture(scope="module")
def design() -> tw.Design:
    d = tw.Design(tw.Surface(tw.samples.plate(width=20.0, depth=16.0, resolution=2.0)))
    for x in (-4.0, 0.0, 4.0):
        d.place(tw.Element.circle(radius=1.2), at=(x, 0.0, 1.5))
    d.texture(kind="bump", height=0.8)
    return d


def test_solid_mesh_is_an_indexed_float32_buffer(design: tw.Design) -> None:
    solid = design.build()
    mesh = to_pythreejs(design)
    attrs = mesh.geometry.attributes
    index, position, normal = attrs["index"].array, attrs["position"].array, attrs["normal"].array
    assert index.dtype == np.uint32 and index.shape == (3 * len(solid.faces),)
    assert position.dtype == np.float32 and normal.dtype == np.float32
    corners = position[index.reshape(-1, 3)]  # the solid's triangles, in order
    np.testing.assert_array_equal(corners, solid.vertices[solid.faces].astype(np.float32))
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-5)
    # split at creases: no corner's normal is far from its face's (flat faces shade flat)
    along = np.einsum("fcj,fj->fc", normal[index.reshape(-1, 3)], solid.face_normals)
    assert np.degrees(np.arccos(np.clip(along, -1, 1))).max() < 45.0


def test_design_mesh_has_the_shadows_as_a_child(design: tw.Design) -> None:
    mesh = to_pythreejs(design, what="design")
    surface = design.surface
    assert len(mesh.geometry.attributes["index"].array) == 3 * len(surface.faces)
    (shadow,) = mesh.children
    expected = sum(len(design.shadow(p)[1]) for p in design.placements)
    assert len(shadow.geometry.attributes["index"].array) == 3 * expected
    with pytest.raises(tw.TabbyError, match="'solid' or 'design'"):
        to_pythreejs(design, what="wireframe")


def _png_size(png: bytes) -> tuple[int, int]:
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    return width, height


def test_png_has_the_requested_size_and_shows_something(design: tw.Design, tmp_path) -> None:
    from PIL import Image

    out = tmp_path / "d.png"
    png = render_png(design, out, size=(200, 150))
    assert _png_size(png) == (200, 150)
    assert out.read_bytes() == png
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=np.float64)
    assert pixels.shape == (150, 200)
    assert pixels.var() > 0
    drawn = (pixels < 250).mean()  # the part covers a good share of the frame
    assert 0.1 < drawn < 0.95


def test_png_of_a_pythreejs_mesh_equals_that_of_its_solid(design: tw.Design) -> None:
    solid = design.build()
    a = render_png(to_pythreejs(design), size=(64, 48))
    b = render_png(trimesh.Trimesh(solid.vertices.astype(np.float32), solid.faces), size=(64, 48))
    assert a == b
    v, f = mesh_arrays(to_pythreejs(design))
    assert len(f) == len(solid.faces) and len(v) >= len(solid.vertices)  # split at creases


def test_view_changes_the_picture(design: tw.Design) -> None:
    top = render_png(design, size=(64, 48), view=(90.0, 0.0))
    side = render_png(design, size=(64, 48), view=(10.0, 30.0))
    assert top != side


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"size": (0, 10)}, "between"), ({"size": "big"}, "size"), ({"view": (np.nan, 0)}, "finite")],
)
def test_bad_arguments(design: tw.Design, kwargs: dict, message: str) -> None:
    with pytest.raises(tw.TabbyError, match=message):
        render_png(design, **kwargs)
    with pytest.raises(tw.TabbyError, match="cannot draw"):
        render_png("not a mesh")
