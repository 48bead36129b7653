"""Writing solids as STL / 3MF / OBJ, and the exact check that a written file is a solid.

Encoding is vectorised (numpy records for binary STL, one ``%``-format over all values
for the text of 3MF and OBJ), deterministic (equal meshes give equal bytes; 3MF parts
carry fixed timestamps) and exact for meshes whose coordinates are float32 values, as
built solids are (:func:`tabby_widget.build.build_solid` snaps them): every format then
stores the very same coordinates.

:func:`write_solid` does not trust the encoder: it decodes the bytes it is about to write
back into arrays and checks them with :func:`solid_problem` (distinct vertices, every
directed edge once and its reverse once, positive volume), which is what a slicer needs
and is exact, instead of a second full mesh-processing pass. Files are written
atomically, with the permissions the user's umask gives new files.
"""

from __future__ import annotations

import io
import os
import tempfile
import threading
import warnings
import zipfile
from pathlib import Path

import numpy as np
import trimesh

from . import progress
from .errors import ExportError

#: File types :func:`write_solid` writes, by suffix.
EXPORT_SUFFIXES = (".stl", ".3mf", ".obj")

#: zlib level of the 3MF model part. Measured on the 874-bump grip (349k faces, 31 MB of
#: XML): level 1 deflates in 0.19-0.28 s to 5.8 MB, the default 6 in 1.1 s to 4.7 MB.
ZIP_LEVEL = 1

_STL_RECORD = np.dtype(
    [("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")], align=False
)
_STL_HEADER = b"binary STL written by tabby_widget".ljust(80, b" ")

# 9 significant digits hold any float32 exactly; 'E' exponents keep the letters of the
# markup (lower case) apart from the numbers, so decoding is one byte translation.
_VERTEX = '<vertex x="%.9G" y="%.9G" z="%.9G"/>'
_TRIANGLE = '<triangle v1="%d" v2="%d" v3="%d"/>'
_MODEL_HEAD = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<model unit="millimeter" xml:lang="en-US" '
    'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
    '<metadata name="Application">tabby_widget</metadata>'
    '<resources><object id="1" type="model"><mesh><vertices>'
)
_MODEL_MID = "</vertices><triangles>"
_MODEL_TAIL = '</triangles></mesh></object></resources><build><item objectid="1"/></build></model>'
_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>"
)
_MODEL_PART = "3D/3dmodel.model"


# ---------------------------------------------------------------------- encoding
def encode(mesh: trimesh.Trimesh, suffix: str) -> bytes:
    """Deterministic file bytes of a mesh for ``suffix`` (.stl, .3mf, .obj)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    suffix = suffix.lower()
    if suffix == ".stl":
        return _encode_stl(v, f)
    if suffix == ".obj":
        return _encode_obj(v, f)
    if suffix == ".3mf":
        return _encode_3mf(v, f)
    raise ExportError(f"cannot export {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")


def _encode_stl(v: np.ndarray, f: np.ndarray) -> bytes:
    """Binary STL: float32 corners and unit normals, one 50-byte record per face."""
    corners = v[f]
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    records = np.zeros(len(f), dtype=_STL_RECORD)
    records["normal"] = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    records["corners"] = corners
    return _STL_HEADER + np.uint32(len(f)).tobytes() + records.tobytes()


def _values(fmt: str, a: np.ndarray) -> str:
    """``fmt`` applied to every row of ``a`` (one C-level ``%`` over all the values)."""
    return (fmt * len(a)) % tuple(a.ravel().tolist())


def _encode_obj(v: np.ndarray, f: np.ndarray) -> bytes:
    text = _values("v %.9G %.9G %.9G\n", v) + _values("f %d %d %d\n", f + 1)
    return text.encode("ascii")


def _encode_3mf(v: np.ndarray, f: np.ndarray) -> bytes:
    """A minimal 3MF package with fixed timestamps, so equal meshes give equal bytes."""
    return _package(_model(v, f))


def _model(v: np.ndarray, f: np.ndarray) -> bytes:
    """The 3MF model part (XML) of a mesh."""
    text = _MODEL_HEAD + _values(_VERTEX, v) + _MODEL_MID + _values(_TRIANGLE, f) + _MODEL_TAIL
    return text.encode("ascii")


def _package(model: bytes) -> bytes:
    """The 3MF zip package around a model part (deflate releases the GIL)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for arcname, data in (
            ("[Content_Types].xml", _CONTENT_TYPES.encode("ascii")),
            ("_rels/.rels", _RELS.encode("ascii")),
            (_MODEL_PART, model),
        ):
            info = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data, compresslevel=ZIP_LEVEL)
    return buf.getvalue()


# ---------------------------------------------------------------------- decoding
def decode(data: bytes, suffix: str) -> tuple[np.ndarray, np.ndarray]:
    """Arrays back from file bytes this module wrote.

    Returns
    -------
    vertices : (n, 3) float
      For STL, the distinct corner positions (float32 values): vertices are merged by
      exact coordinates, as a slicer does.
    faces : (m, 3) int64

    Raises
    ------
    ExportError
      If the bytes do not parse as the format (an encoder bug).
    """
    suffix = suffix.lower()
    try:
        if suffix == ".stl":
            corners = _stl_corners(data).reshape(-1, 3) + np.float32(0.0)  # no -0.0
            keys = corners.view(np.dtype((np.void, 12))).ravel()
            _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
            return corners[first].astype(np.float64), inverse.reshape(-1, 3).astype(np.int64)
        if suffix == ".obj":
            return _obj_arrays(data)
        if suffix == ".3mf":
            return _3mf_arrays(data)
    except (ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise ExportError(f"the {suffix[1:].upper()} bytes do not parse back: {exc}") from exc
    raise ExportError(f"cannot read {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")


def _stl_corners(data: bytes) -> np.ndarray:
    """(m, 3, 3) float32 corners of a binary STL."""
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if len(data) != 84 + count * _STL_RECORD.itemsize:
        raise ValueError(f"{len(data)} bytes do not hold the {count} faces the header counts")
    return np.frombuffer(data, dtype=_STL_RECORD, offset=84)["corners"]


#: Byte tables that blank out the markup around the numbers of each text section.
_BLANK_VERTEX = bytes.maketrans(b'<vertxyz="/>', b" " * 12)
_BLANK_TRIANGLE = bytes.maketrans(b'<trianglev="/>', b" " * 14)
_BLANK_OBJ_V = bytes.maketrans(b"v\n", b"  ")
_BLANK_OBJ_F = bytes.maketrans(b"f\n", b"  ")


def _numbers(text: bytes, table: bytes, count: int, cols: int, dtype: type) -> np.ndarray:
    """(count, cols) numbers of ``text`` once ``table`` has blanked out its markup."""
    with warnings.catch_warnings():  # a parse stopping early warns; the count check says it
        warnings.simplefilter("ignore", DeprecationWarning)
        out: np.ndarray = np.fromstring(text.translate(table), dtype=dtype, sep=" ")
    if out.size != cols * count:
        raise ValueError(f"expected {cols * count} numbers, found {out.size}")
    return out.reshape(count, cols)


def _obj_arrays(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    cut = data.find(b"\nf ") + 1
    if cut <= 0:
        raise ValueError("no faces")
    head, tail = data[:cut], data[cut:]
    v = _numbers(head, _BLANK_OBJ_V, head.count(b"v "), 3, np.float64)
    f = _numbers(tail, _BLANK_OBJ_F, tail.count(b"f "), 3, np.int64) - 1
    return v, f


def _3mf_arrays(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        model = z.read(_MODEL_PART)
    return _model_arrays(model)


def _model_arrays(model: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a 3MF model part this module wrote."""
    a = model.index(b"<vertices>") + len(b"<vertices>")
    b = model.index(b"</vertices>")
    c = model.index(b"<triangles>") + len(b"<triangles>")
    d = model.index(b"</triangles>")
    vs, ts = model[a:b], model[c:d]
    v = _numbers(vs, _BLANK_VERTEX, vs.count(b"<v"), 3, np.float64)
    # the attribute names' digits come along: 1 a 2 b 3 c per triangle
    t = _numbers(ts, _BLANK_TRIANGLE, ts.count(b"<t"), 6, np.int64)
    if not np.all(t[:, 0::2] == (1, 2, 3)):
        raise ValueError("the triangles' attributes are not v1, v2, v3")
    return v, np.ascontiguousarray(t[:, 1::2])


# ---------------------------------------------------------------------- checking
def solid_problem(vertices: np.ndarray, faces: np.ndarray) -> str | None:
    """What keeps an indexed mesh from being a closed, outward-wound solid, or None.

    Exact and cheap (three sorts): every vertex distinct (so merging by coordinates, as an
    STL reader does, gives this very mesh), every directed edge used once and its
    reverse once (closed, manifold at edges, consistently wound), positive volume.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        return "it holds no triangles"
    if not np.isfinite(v).all():
        return "it has non-finite coordinates"
    n = len(v)
    if f.min() < 0 or f.max() >= n:
        return "faces refer to missing vertices"
    if np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])):
        return "some triangles repeat a corner"
    keys = (v + 0.0).view(np.dtype((np.void, 24))).ravel()  # + 0.0: -0.0 equals 0.0
    if len(np.unique(keys)) != n:
        return "two vertices have the same coordinates (their edges would merge)"
    a = f.reshape(-1)
    b = f[:, [1, 2, 0]].reshape(-1)
    edges = np.sort(a * n + b)
    if np.any(edges[1:] == edges[:-1]):
        return "some edges are used twice in the same direction (inconsistent winding or more than two triangles)"
    # every directed edge once and its reverse once: the sets of both directions agree
    if not np.array_equal(edges, np.sort(b * n + a)):
        return "some edges are open (a triangle has no neighbour across them)"
    c = v[f]
    volume = float(np.einsum("ij,ij->i", c[:, 0], np.cross(c[:, 1], c[:, 2])).sum()) / 6.0
    if not volume > 0:
        return "it encloses no positive volume (inside out or flat)"
    return None


# ---------------------------------------------------------------------- writing
def checked_bytes(mesh: trimesh.Trimesh, suffix: str, name: str = "the file") -> bytes:
    """The bytes of ``mesh`` as a ``suffix`` file, after checking they decode as a solid.

    What :func:`write_solid` writes, and what the view's Download sends: encoded in
    memory, decoded again and checked with :func:`solid_problem`.

    Raises
    ------
    ExportError
        If the file would not read back as a closed, outward-wound solid.
    """
    if suffix == ".3mf":  # encode and check run together
        progress.step("encode and check", 0, 1)
        data, problem = _checked_3mf(mesh, True)
    else:
        progress.step("encode", 0, 1)
        data = encode(mesh, suffix)
        progress.step("check", 0, 1)
        problem = solid_problem(*_written(mesh, data, suffix))
    progress.step("check", 1, 1)
    if problem is not None:
        raise ExportError(
            f"{name} was not written: the {suffix[1:].upper()} file would not read back "
            f"as a watertight solid ({problem})"
        )
    return data


def write_solid(mesh: trimesh.Trimesh, path: str | os.PathLike[str], *, check: bool = True) -> Path:
    """Write a solid atomically, after checking its file decodes as a closed solid.

    The bytes are encoded in memory, decoded again and checked (:func:`solid_problem`)
    before anything touches the disk; then they go to a temporary file in the target
    folder, get the mode the umask gives new files, and are renamed over ``path``. With
    ``check=False`` (a deliberate choice by the caller) an unchecked file is written.

    Progress goes to :mod:`tabby_widget.progress` (stages ``"encode"``, ``"check"``,
    ``"write"``). Whatever stops the work (an error, ``KeyboardInterrupt``, an exception
    from a progress callback) leaves ``path`` as it was and no temporary file behind.
    """
    with progress.task("export"):
        return _write_solid(mesh, path, check)


def _write_solid(mesh: trimesh.Trimesh, path: str | os.PathLike[str], check: bool) -> Path:
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ExportError(
            f"cannot export {p.name}: unknown type {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(EXPORT_SUFFIXES)}"
        )
    if check:
        data = checked_bytes(mesh, suffix, p.name)
    else:
        progress.step("encode", 0, 1)
        data = encode(mesh, suffix)
    if not p.parent.is_dir():
        raise ExportError(f"cannot write {p}: the folder {p.parent} does not exist")
    progress.step("write", 0, 1)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        progress.step("write", 1, 1)  # the last point where a cancel still keeps the old file
        os.replace(tmp, p)
    except BaseException as exc:  # KeyboardInterrupt too: no .tmp left behind
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise ExportError(f"cannot write {p}: {exc.strerror}") from exc
        raise
    return p


def _checked_3mf(mesh: trimesh.Trimesh, check: bool) -> tuple[bytes, str | None]:
    """3MF bytes and the check of their model part, the deflate running meanwhile.

    The model part is decoded and checked from the very bytes that go into the zip
    (deflate is lossless and readers verify its CRC), while another thread compresses it.
    """
    model = _model(np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64))
    packed: list[bytes] = []
    worker = threading.Thread(target=lambda: packed.append(_package(model)))
    worker.start()
    try:
        problem = solid_problem(*_model_arrays(model)) if check else None
    except ValueError as exc:
        problem = f"the model part does not parse back ({exc})"
    finally:
        worker.join()
    return packed[0], problem


def _written(mesh: trimesh.Trimesh, data: bytes, suffix: str) -> tuple[np.ndarray, np.ndarray]:
    """The indexed mesh a reader gets from ``data``.

    For STL the decoded corners are compared with the mesh's own float32 corners (one
    memory comparison instead of merging a million corners): when they are equal and the
    float32 vertices are distinct (:func:`solid_problem` checks it), merging the corners by
    coordinates gives exactly ``(float32 vertices, faces)``.
    """
    if suffix != ".stl":
        return decode(data, suffix)
    v32 = np.asarray(mesh.vertices, dtype=np.float32)
    f = np.asarray(mesh.faces, dtype=np.int64)
    if not np.array_equal(_stl_corners(data), v32[f]):
        raise ExportError("the STL bytes do not hold the mesh's corners (an encoder bug)")
    return v32.astype(np.float64), f


def _umask() -> int:
    """The process umask (reading it means setting it; it is restored at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


__all__ = ["EXPORT_SUFFIXES", "checked_bytes", "decode", "encode", "solid_problem", "write_solid"]
