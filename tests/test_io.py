"""Loading, repair and export: clear errors for bad files, nothing unwatertight written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from real_parts import joined

import tabby_widget as tw
from tabby_widget.io import write_solid

SUFFIXES = [".stl", ".obj", ".ply", ".off", ".glb", ".3mf"]


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_every_format_loads_to_the_same_solid(tmp_path: Path, suffix: str) -> None:
    src = trimesh.creation.annulus(r_min=5.0, r_max=8.0, height=10.0, sections=48)
    path = tmp_path / f"part{suffix}"
    src.export(path)
    s = tw.Surface.load(path)
    assert s.mesh.is_watertight and s.mesh.is_volume
    assert s.mesh.volume == pytest.approx(src.volume, rel=1e-5)
    assert s.mesh.euler_number == 0
    assert s.source["path"] == str(path)


def test_gltf_with_its_buffers_beside_it_loads(tmp_path: Path) -> None:
    src = trimesh.creation.box((3.0, 4.0, 5.0))
    for name, data in trimesh.exchange.gltf.export_gltf(src).items():
        (tmp_path / name).write_bytes(data)
    s = tw.Surface.load(tmp_path / "model.gltf")
    assert s.mesh.volume == pytest.approx(60.0)


def test_stl_triangle_soup_is_merged(tmp_path: Path) -> None:
    path = tmp_path / "soup.stl"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    s = tw.Surface.load(path)
    assert len(s.vertices) == 162
    assert any("merged" in line for line in s.report)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "is empty"),
        (
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n",
            r"the ASCII STL is truncated or malformed: 0 complete facets were read from 1 "
            r"'vertex' lines",
        ),
        (
            b"\x00" * 84 + b"\x01\x02",
            r"header says 0 triangles \(84 bytes\) but the file has 86 bytes",
        ),
        (
            b"\x00" * 80 + b"\xe8\x03\x00\x00" + b"\x00" * (20_000 - 84),
            r"the binary STL is truncated: its header promises 1,000 triangles \(50,084 bytes\) "
            r"but the file has 20,000 bytes",
        ),
    ],
)
def test_corrupt_files_raise_mesh_errors(tmp_path: Path, data: bytes, message: str) -> None:
    path = tmp_path / "bad.stl"
    path.write_bytes(data)
    with pytest.raises(tw.MeshError, match=message):
        tw.Surface.load(path)


def test_missing_and_unknown_files(tmp_path: Path) -> None:
    with pytest.raises(tw.MeshError, match="no such file"):
        tw.Surface.load(tmp_path / "nope.stl")
    (tmp_path / "folder.stl").mkdir()
    with pytest.raises(tw.MeshError, match=r"folder\.stl is a directory, not a file"):
        tw.Surface.load(tmp_path / "folder.stl")
    (tmp_path / "x.step").write_text("ISO-10303-21;")
    with pytest.raises(tw.MeshError, match=r"unknown mesh type '\.step'"):
        tw.Surface.load(tmp_path / "x.step")


def test_open_mesh_is_refused_with_its_hole_size() -> None:
    box = trimesh.creation.box((10, 10, 10)).subdivide().subdivide()
    top = np.flatnonzero(box.triangles_center[:, 2] > 4.99)
    open_box = trimesh.Trimesh(box.vertices, np.delete(box.faces, top, axis=0))
    with pytest.raises(tw.MeshError, match=r"is not closed: \d+ edges border a hole"):
        tw.Surface(open_box)


def test_a_single_missing_triangle_is_repaired() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=3)
    holed = trimesh.Trimesh(sphere.vertices, sphere.faces[1:])
    s = tw.Surface(holed)
    assert s.mesh.is_watertight
    assert any("closed small holes" in line for line in s.report)


def test_inverted_winding_is_fixed() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=3)
    inverted = trimesh.Trimesh(sphere.vertices, sphere.faces[:, ::-1])
    assert inverted.volume < 0
    assert tw.Surface(inverted).mesh.volume == pytest.approx(sphere.volume)


def test_fin_is_refused_with_its_place() -> None:
    a = trimesh.creation.box((2, 2, 2))
    fin = trimesh.Trimesh(
        np.r_[a.vertices, [[5.0, 5.0, 5.0]]], np.r_[a.faces, [[0, 1, len(a.vertices)]]]
    )
    edge = a.vertices[[0, 1]].mean(axis=0)
    with pytest.raises(tw.MeshError, match=r"1 triangle with no volume on either side") as info:
        tw.Surface(fin)
    where = re.search(r"at \(([-\d.]+), ([-\d.]+), ([-\d.]+)\)", str(info.value))
    assert where is not None
    assert np.allclose([float(c) for c in where.groups()], edge, atol=1e-2)


def test_overlapping_bodies_are_united_and_slivers_dropped() -> None:
    a = trimesh.creation.box((10, 10, 10))
    b = trimesh.creation.box((10, 10, 10))
    b.apply_translation((5, 0, 0))
    sliver = trimesh.creation.box((1e-2, 1e-2, 1e-2))
    sliver.apply_translation((40, 0, 0))
    s = tw.Surface(joined([a, b, sliver]))
    assert s.mesh.volume == pytest.approx(1500.0)
    assert len(s.mesh.split(only_watertight=False)) == 1
    assert any("sliver" in line for line in s.report)
    assert any("united" in line for line in s.report)


def test_nan_vertices_are_refused() -> None:
    box = trimesh.creation.box()
    v = box.vertices.copy()
    v[3, 1] = np.nan
    with pytest.raises(tw.MeshError, match="NaN"):
        tw.Surface(trimesh.Trimesh(v, box.faces, process=False))


def test_export_reads_back_or_writes_nothing(tmp_path: Path) -> None:
    sphere = trimesh.creation.icosphere(subdivisions=2)
    broken = trimesh.Trimesh(sphere.vertices, sphere.faces[5:], process=False)
    target = tmp_path / "broken.stl"
    with pytest.raises(tw.ExportError, match="would not read back as a watertight solid"):
        write_solid(broken, target)
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []  # no temp file left either
    write_solid(broken, target, check=False)  # the user's explicit choice
    assert target.exists()


@pytest.mark.parametrize("suffix", [".stl", ".3mf", ".obj"])
def test_exported_files_read_back_watertight(tmp_path: Path, suffix: str, grip: tw.Surface) -> None:
    d = tw.Design(grip)
    d.place(tw.Element.star(), at=(20.0, 0.0, 0.0))
    out = d.export(tmp_path / f"grip{suffix}")
    back = trimesh.load_mesh(out)
    back.merge_vertices()
    assert back.is_watertight
    assert back.volume == pytest.approx(d.build().volume, rel=1e-4)


def test_export_errors(tmp_path: Path, grip: tw.Surface) -> None:
    d = tw.Design(grip)
    with pytest.raises(tw.ExportError, match=r"unknown type '\.step'"):
        d.export(tmp_path / "x.step")
    with pytest.raises(tw.ExportError, match="does not exist"):
        d.export(tmp_path / "missing" / "x.stl")


def test_binary_stl_whose_header_starts_with_solid_loads(tmp_path: Path) -> None:
    """Some CAD tools write 'solid <name>' into a binary STL's 80-byte header."""
    data = bytearray(trimesh.exchange.stl.export_stl(trimesh.creation.box((2.0, 3.0, 4.0))))
    data[:80] = b"solid part exported by a CAD tool".ljust(80)
    path = tmp_path / "cad.stl"
    path.write_bytes(bytes(data))
    assert tw.Surface.load(path).mesh.volume == pytest.approx(24.0)
    path.write_bytes(bytes(data[:-30]))  # and truncated, it is still read as binary
    with pytest.raises(tw.MeshError, match=r"the binary STL is truncated: its header promises 12"):
        tw.Surface.load(path)


def test_a_mesh_in_memory_over_the_face_limit_is_refused_before_repair() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=2)  # 320 faces
    with (
        tw.limits.override(max_faces=100),
        pytest.raises(tw.MeshError, match=r"mesh has 320 triangles, over the limit of 100 "),
    ):
        tw.Surface(sphere)
