"""Export: the numpy text writer (digits, chunks, threads) and what its check catches."""

from __future__ import annotations

import io
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from lxml import etree

import tabby_widget as tw
from tabby_widget import export
from tabby_widget.export import decode, encode, solid_problem, write_solid


def float32_sphere(subdivisions: int = 3) -> trimesh.Trimesh:
    """An icosphere with float32 coordinates (as built solids have), off the origin."""
    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=7.3)
    s.apply_translation((11.1, -3.7, 0.0))
    return trimesh.Trimesh(s.vertices.astype(np.float32).astype(np.float64), s.faces)


def text_of(words: np.ndarray) -> list[bytes]:
    """The text of each row of words, NULs dropped."""
    return [row.tobytes().replace(b"\0", b"") for row in words]


def awkward_floats() -> np.ndarray:
    """float32 values over every decade, with the edges where the digits roll over."""
    rng = np.random.default_rng(7)
    spread = rng.standard_normal(20_000) * 10.0 ** rng.integers(-12, 12, 20_000)
    edges = []
    for p in range(-6, 11):  # 10**p and its float32 neighbours on both sides
        x = np.float32(10.0**p)
        edges += [x, np.nextafter(x, np.float32(0)), np.nextafter(x, np.float32(np.inf))]
        edges += [np.float32(10.0**p * 0.99999999), np.float32(10.0**p * 9.9999999)]
    special = [0.0, -0.0, 0.5, -0.5, 1.25, 0.1, 1e-45, 3.4e38, 999999.97, 99999.9961]
    x = np.concatenate([spread, edges, special]).astype(np.float32)
    return np.concatenate([x, -x])


def test_decimal_words_write_what_percent_9g_writes() -> None:
    x = awkward_floats()
    got = text_of(export._decimal_words(x))
    want = [b"%.9G" % v for v in (x + np.float32(0.0)).tolist()]  # -0.0 is written 0
    assert got == want


def test_decimal_words_give_every_float32_back() -> None:
    x = awkward_floats()
    back = np.array([float(t) for t in text_of(export._decimal_words(x))])
    assert np.array_equal(back.astype(np.float32), x)


@pytest.mark.parametrize(("first", "count"), [(0, 12_345), (1, 20), (99_999_990, 20)])
def test_index_words_write_decimal_numbers(first: int, count: int) -> None:
    got = text_of(export._index_words(first, count))
    assert got == [b"%d" % i for i in range(first, first + count)]


@pytest.mark.parametrize("suffix", [".3mf", ".obj"])
def test_chunks_do_not_change_the_bytes(monkeypatch: pytest.MonkeyPatch, suffix: str) -> None:
    mesh = float32_sphere()
    whole = encode(mesh, suffix)
    monkeypatch.setattr(export, "_CHUNK", 7)  # 642 vertices and 1280 faces in many chunks
    assert encode(mesh, suffix) == whole
    assert export.checked_bytes(mesh, suffix) == whole
    v, f = decode(whole, suffix)
    assert np.array_equal(v.astype(np.float32), mesh.vertices.astype(np.float32))
    assert np.array_equal(f, mesh.faces)


def test_the_3mf_bytes_do_not_depend_on_how_the_text_was_cut(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """ISA-L's output depends on how its input is cut; the packer cuts it in fixed
    blocks, so chunking the text differently (~5 MB of model: several blocks) gives the
    same file, which zipfile reads with every CRC right."""
    mesh = float32_sphere(6)
    whole = encode(mesh, ".3mf")
    for chunk in (333, 100_000):
        monkeypatch.setattr(export, "_CHUNK", chunk)
        assert encode(mesh, ".3mf") == whole
    with zipfile.ZipFile(io.BytesIO(whole)) as z:
        assert z.namelist() == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        assert z.testzip() is None
        assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in z.infolist())
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in z.infolist())
        assert z.getinfo("3D/3dmodel.model").file_size > 4 * export._DEFLATE_BLOCK
    v, f = decode(whole, ".3mf")
    assert np.array_equal(v.astype(np.float32), mesh.vertices.astype(np.float32))
    assert np.array_equal(f, mesh.faces)


def test_a_model_that_could_pass_4_gib_goes_through_zipfile_as_zip64(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    mesh = float32_sphere()
    plain = export.checked_bytes(mesh, ".3mf")
    monkeypatch.setattr(export, "_model_may_exceed_zip32", lambda v, f: True)
    big = export.checked_bytes(mesh, ".3mf")
    assert big != plain
    with zipfile.ZipFile(io.BytesIO(big)) as z:
        assert z.testzip() is None
        local = z.getinfo("3D/3dmodel.model").header_offset
    assert big[local + 4 : local + 6] == b"\x2d\x00"  # version needed 4.5: ZIP64
    for data in (plain, big):
        v, f = decode(data, ".3mf")
        assert np.array_equal(v.astype(np.float32), mesh.vertices.astype(np.float32))
        assert np.array_equal(f, mesh.faces)


def test_the_3mf_model_is_the_3mf_core_spec_shape() -> None:
    mesh = float32_sphere()
    with zipfile.ZipFile(io.BytesIO(encode(mesh, ".3mf"))) as z:
        assert z.testzip() is None  # every CRC matches
        root = etree.fromstring(z.read("3D/3dmodel.model"))
        rels = etree.fromstring(z.read("_rels/.rels"))
    core = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"
    assert root.tag == f"{core}model" and root.get("unit") == "millimeter"
    assert len(root.findall(f"{core}resources/{core}object/{core}mesh/{core}vertices/*")) == len(
        mesh.vertices
    )
    triangles = root.findall(f"{core}resources/{core}object/{core}mesh/{core}triangles/*")
    assert [[int(t.get(k)) for k in ("v1", "v2", "v3")] for t in triangles] == mesh.faces.tolist()
    assert root.find(f"{core}build/{core}item").get("objectid") == "1"
    assert rels[0].get("Target") == "/3D/3dmodel.model"


@pytest.mark.parametrize("suffix", [".3mf", ".obj"])
def test_a_wrong_coordinate_in_the_text_is_caught(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, suffix: str
) -> None:
    def wrong(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        words = real(x, out)
        words[5] = real(np.asarray(x[5:6]) * np.float32(1.5))[0]  # one coordinate off
        return words

    real = export._decimal_words
    monkeypatch.setattr(export, "_decimal_words", wrong)
    with pytest.raises(tw.ExportError, match=r"vertex records 0\.\.[0-9]+ read back as other"):
        write_solid(float32_sphere(), tmp_path / f"part{suffix}")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".3mf", ".obj"])
def test_a_wrong_vertex_number_in_the_text_is_caught(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, suffix: str
) -> None:
    def wrong(first: int, count: int) -> np.ndarray:
        out = real(first, count).copy()
        out[3] = out[4]  # vertex 3 is written as 4
        return out

    real = export._index_words
    monkeypatch.setattr(export, "_index_words", wrong)
    with pytest.raises(tw.ExportError, match=r"the vertex number [34] would be written .[45]."):
        write_solid(float32_sphere(), tmp_path / f"part{suffix}")
    assert list(tmp_path.iterdir()) == []


def test_a_stray_byte_in_the_words_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    real = export._text

    def with_a_stray_byte(words: bytearray) -> bytes:
        words[40] = ord("#")  # the text is made from the words, and they are checked
        return real(words)

    monkeypatch.setattr(export, "_text", with_a_stray_byte)
    with pytest.raises(tw.ExportError, match="do not parse back"):
        export.checked_bytes(float32_sphere(), ".3mf")


def test_an_interrupted_3mf_export_stops_its_threads(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    real = export._text
    calls: list[int] = []

    def interrupted(words: bytearray) -> bytes:
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(words)

    monkeypatch.setattr(export, "_CHUNK", 100)
    monkeypatch.setattr(export, "_text", interrupted)
    before = threading.active_count()
    target = tmp_path / "part.3mf"
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        write_solid(float32_sphere(), target)
    assert threading.active_count() == before
    assert [p.name for p in tmp_path.iterdir()] == ["part.3mf"] and target.read_bytes() == b"old"


def test_a_failing_packer_thread_raises_in_the_caller(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_memory(model: object, zip64: bool = False) -> bytes:
        raise MemoryError("no room for the package")

    monkeypatch.setattr(export, "_package", no_memory)
    before = threading.active_count()
    with pytest.raises(MemoryError, match="no room"):
        export.checked_bytes(float32_sphere(), ".3mf")
    assert threading.active_count() == before


def test_a_failing_checker_thread_still_ends_the_packer(monkeypatch: pytest.MonkeyPatch) -> None:
    """The checker's error was raised before the packer was closed, leaving the deflate
    thread waiting on its queue for good."""

    def no_memory(*args: object) -> str | None:
        raise MemoryError("no room to decode")

    monkeypatch.setattr(export, "_record_problem", no_memory)
    before = threading.active_count()
    with pytest.raises(MemoryError, match="no room to decode"):
        export.checked_bytes(float32_sphere(), ".3mf")
    assert threading.active_count() == before
    assert not [t for t in threading.enumerate() if t.name in ("check", "deflate")]


def test_equal_hashes_fall_back_to_comparing_rows(monkeypatch: pytest.MonkeyPatch) -> None:
    mesh = float32_sphere()
    monkeypatch.setattr(export, "_mix", lambda h: h.fill(0))  # every row hashes alike
    assert solid_problem(mesh.vertices, mesh.faces) is None
    twin = np.vstack([mesh.vertices, mesh.vertices[:1]])
    faces = mesh.faces.copy()
    faces[faces == 0] = len(mesh.vertices)
    faces[0] = mesh.faces[0]
    assert "same coordinates" in str(solid_problem(twin, faces))


def test_an_odd_number_of_edges_is_open() -> None:
    mesh = float32_sphere()
    assert "open" in str(solid_problem(mesh.vertices, mesh.faces[:-1]))


@pytest.mark.parametrize("suffix", [".stl", ".3mf", ".obj"])
def test_a_non_finite_coordinate_is_named_as_such(tmp_path: Path, suffix: str) -> None:
    mesh = float32_sphere()
    v = mesh.vertices.copy()
    v[4, 1] = np.nan
    broken = trimesh.Trimesh(v, mesh.faces, process=False)
    with pytest.raises(tw.ExportError, match="non-finite coordinates"):
        write_solid(broken, tmp_path / f"part{suffix}")
    assert list(tmp_path.iterdir()) == []
