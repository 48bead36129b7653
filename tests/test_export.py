"""Export: exact round trips, deterministic bytes, the indexed-mesh check, file modes."""

from __future__ import annotations

import io
import os
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.export import decode, encode, solid_problem, write_solid

SUFFIXES = [".stl", ".3mf", ".obj"]


def float32_sphere() -> trimesh.Trimesh:
    """An icosphere with float32 coordinates (as built solids have), off the origin."""
    s = trimesh.creation.icosphere(subdivisions=3, radius=7.3)
    s.apply_translation((11.1, -3.7, 0.0))
    return trimesh.Trimesh(s.vertices.astype(np.float32).astype(np.float64), s.faces)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_decode_gives_back_the_float32_mesh_exactly(suffix: str) -> None:
    mesh = float32_sphere()
    v, f = decode(encode(mesh, suffix), suffix)
    assert len(v) == len(mesh.vertices) and len(f) == len(mesh.faces)
    # same triangles, corner for corner, in float32 (STL renumbers vertices)
    assert np.array_equal(v[f].astype(np.float32), mesh.vertices[mesh.faces].astype(np.float32))
    if suffix != ".stl":
        assert np.array_equal(f, mesh.faces)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_trimesh_reads_the_same_solid(suffix: str) -> None:
    mesh = float32_sphere()
    loaded = trimesh.load(io.BytesIO(encode(mesh, suffix)), file_type=suffix[1:], force="mesh")
    assert isinstance(loaded, trimesh.Trimesh)
    loaded.merge_vertices()
    assert loaded.is_watertight and loaded.is_winding_consistent
    assert loaded.volume == pytest.approx(mesh.volume, rel=1e-9)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_encoding_is_deterministic(suffix: str) -> None:
    a, b = float32_sphere(), float32_sphere()
    assert encode(a, suffix) == encode(b, suffix)


def test_3mf_parts_have_fixed_timestamps() -> None:
    with zipfile.ZipFile(io.BytesIO(encode(float32_sphere(), ".3mf"))) as z:
        infos = z.infolist()
    assert [i.filename for i in infos] == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
    assert {i.date_time for i in infos} == {(1980, 1, 1, 0, 0, 0)}


def test_solid_problem_accepts_a_closed_solid() -> None:
    mesh = float32_sphere()
    assert solid_problem(mesh.vertices, mesh.faces) is None


def test_solid_problem_names_each_defect() -> None:
    mesh = float32_sphere()
    v, f = mesh.vertices, mesh.faces
    assert "open" in str(solid_problem(v, f[1:]))
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    assert "same direction" in str(solid_problem(v, flipped))
    assert "positive volume" in str(solid_problem(v, f[:, ::-1]))
    twin = np.vstack([v, v[:1]])  # a second vertex at the first one's place
    f2 = f.copy()
    f2[f2 == 0] = len(v)
    f2[0] = f[0]  # one face keeps the original: the two must merge in an STL
    assert "same coordinates" in str(solid_problem(twin, f2))
    assert "repeat a corner" in str(solid_problem(v, np.vstack([f, [[0, 0, 1]]])))
    assert "missing vertices" in str(solid_problem(v, f + 1))
    nan = v.copy()
    nan[0, 0] = np.nan
    assert "non-finite" in str(solid_problem(nan, f))
    assert "no triangles" in str(solid_problem(v, f[:0]))


def test_minus_zero_and_zero_are_the_same_vertex() -> None:
    mesh = float32_sphere()
    v = np.vstack([mesh.vertices, mesh.vertices[:1]])
    v[0, 2], v[-1, 2] = 0.0, -0.0
    f = mesh.faces.copy()
    f[0] = np.where(f[0] == 0, len(v) - 1, f[0])
    assert "same coordinates" in str(solid_problem(v, f))


def test_a_truncated_file_does_not_decode() -> None:
    data = encode(float32_sphere(), ".stl")
    with pytest.raises(tw.ExportError, match="do not parse back"):
        decode(data[:-10], ".stl")


@pytest.fixture
def umask() -> Iterator[None]:
    old = os.umask(0o022)
    os.umask(old)
    yield
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077])
def test_exported_file_mode_follows_the_umask(
    tmp_path: Path, umask: None, mask: int, suffix: str = ".stl"
) -> None:
    os.umask(mask)
    out = write_solid(float32_sphere(), tmp_path / f"part{suffix}")
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temporary file left


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_write_solid_refuses_an_open_mesh_in_every_format(tmp_path: Path, suffix: str) -> None:
    mesh = float32_sphere()
    broken = trimesh.Trimesh(mesh.vertices, mesh.faces[3:], process=False)
    with pytest.raises(tw.ExportError, match="would not read back as a watertight solid"):
        write_solid(broken, tmp_path / f"broken{suffix}")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("scale", [1e-6, 1e9])
def test_exponents_round_trip(suffix: str, scale: float) -> None:
    s = float32_sphere()
    mesh = trimesh.Trimesh((s.vertices * scale).astype(np.float32).astype(np.float64), s.faces)
    data = encode(mesh, suffix)
    if suffix == ".obj":
        assert b"E-0" in data or b"E+0" in data  # written with exponents
    v, f = decode(data, suffix)
    assert np.array_equal(v[f].astype(np.float32), mesh.vertices[mesh.faces].astype(np.float32))
    loaded = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh")
    assert isinstance(loaded, trimesh.Trimesh)
    assert loaded.volume == pytest.approx(mesh.volume, rel=1e-6)


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("corner", [642, -1])
def test_a_triangle_on_a_missing_vertex_is_refused_in_every_format(
    tmp_path: Path, suffix: str, corner: int
) -> None:
    """Was an IndexError from numpy (not a TabbyError) in every format."""
    mesh = float32_sphere()
    faces = mesh.faces.copy()
    faces[7, 1] = corner
    broken = trimesh.Trimesh(mesh.vertices, faces, process=False)
    assert len(broken.vertices) == 642
    with pytest.raises(tw.ExportError, match=rf"refers to vertex {corner}, .* 642 vertices"):
        write_solid(broken, tmp_path / f"part{suffix}")
    with pytest.raises(tw.ExportError, match="refers to vertex"):
        encode(broken, suffix)
    assert list(tmp_path.iterdir()) == []
