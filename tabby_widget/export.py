"""Writing solids as STL / 3MF / OBJ, and the exact check that a written file is a solid.

Encoding is vectorised (numpy records for binary STL; for the text of 3MF and OBJ,
rows of 4-byte words holding markup and digits, a chunk of records at a time, see
:func:`_record_buffer`), deterministic (equal meshes give equal bytes; 3MF parts carry fixed
timestamps) and exact: every format stores the float32 values of the coordinates (the
text with 9 significant digits, as ``'%.9G'`` writes them), and built solids have
float32 coordinates (:func:`tabby_widget.build.build_solid` snaps them).

:func:`write_solid` does not trust the encoder: it reads back what it is about to write
and compares it exactly with the mesh's arrays (binary STL: the corner records; 3MF and
OBJ: every chunk's buffer of words, whose NUL-free bytes are the text, read at fixed
places by a decoder of its own, see :func:`_record_problem`), and checks the mesh with
:func:`solid_problem` (distinct vertices, every directed edge once and its reverse once,
positive volume), which is what a slicer needs and is exact, instead of a second full
mesh-processing pass. Each chunk of 3MF or OBJ text is checked as soon as it is made;
:func:`solid_problem` runs in another thread meanwhile and, for 3MF, the text is deflated
in a third. :func:`decode` still parses whole files (tests and callers). Files are
written atomically, with the permissions the user's umask gives new files.
"""

from __future__ import annotations

import io
import os
import queue
import re
import struct
import tempfile
import threading
import warnings
import zipfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, Generic, Literal, NamedTuple, TypeVar

import numpy as np
import trimesh
from isal import isal_zlib

from . import progress
from .errors import ExportError

#: File types :func:`write_solid` writes, by suffix.
EXPORT_SUFFIXES = (".stl", ".3mf", ".obj")

#: Deflate level of the 3MF parts. Measured on a 327k-face solid (24 MB of XML), CPU:
#: ISA-L (python-isal) level 1 0.05 s to 5.5 MB; zlib level 1 0.17 s to 5.8 MB, zlib's
#: default 6 1.1 s to 4.7 MB.
ZIP_LEVEL = 1

_STL_RECORD = np.dtype(
    [("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")], align=False
)
_STL_HEADER = b"binary STL written by tabby_widget".ljust(80, b" ")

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
def _export_arrays(
    mesh: trimesh.Trimesh, suffix: str, name: str = "the file"
) -> tuple[str, np.ndarray, np.ndarray]:
    """The lower-case suffix (checked), ``vertices (n, 3) float32`` and ``faces (m, 3)
    int64`` that every format writes (every face's vertices checked to exist)."""
    suffix = suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ExportError(f"cannot export {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")
    v = np.asarray(mesh.vertices, dtype=np.float32)
    f = np.asarray(mesh.faces, dtype=np.int64)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        bad = int(f.min()) if f.min() < 0 else int(f.max())
        raise ExportError(
            f"{name} was not written: a triangle refers to vertex {bad}, "
            f"and the mesh has {len(v)} vertices (0..{len(v) - 1})"
        )
    return suffix, v, f


def encode(mesh: trimesh.Trimesh, suffix: str) -> bytes:
    """Deterministic file bytes of a mesh for ``suffix`` (.stl, .3mf, .obj).

    Coordinates are written as float32 values in every format (9 significant digits in
    the text formats, which give every float32 value back exactly).
    """
    suffix, v, f = _export_arrays(mesh, suffix)
    if suffix == ".stl":
        return _encode_stl(v, f)
    pieces = (text for text, _, _ in _text_pieces(v, f, suffix))
    if suffix == ".obj":
        return b"".join(pieces)
    return _package(pieces, _model_may_exceed_zip32(v, f))


def _encode_stl(v: np.ndarray, f: np.ndarray) -> bytes:
    """Binary STL: float32 corners and unit normals, one 50-byte record per face.

    Parameters
    ----------
    v : (n, 3) float32
    f : (m, 3) int
    """
    records = np.zeros(len(f), dtype=_STL_RECORD)
    corners = records["corners"]
    np.take(v, f, axis=0, out=corners)
    c = corners.astype(np.float64)  # normals in double precision, rounded once
    n = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    records["normal"] = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    return _STL_HEADER + np.uint32(len(f)).tobytes() + records.tobytes()


# The text formats are written with numpy, not a formatter per value: each record (a
# vertex, a triangle) is a row of little-endian 4-byte words, constant markup and the
# digits of its numbers, with NUL bytes wherever a character is not written (leading
# zeros, trailing zeros, a point or sign that is not there); ``bytes.translate`` then
# drops the NULs. Markup is padded with NULs to whole 8-byte lanes and every number
# takes whole lanes, so each number starts on a lane and the check reads the fields as
# uint64 lanes (:func:`_record_problem`). Rows are made a chunk at a time, so the
# temporaries stay small and cache-resident and each chunk can be deflated and checked
# while the next is made.
_WORD = np.dtype("<u4")
_LANE = np.dtype("<u8")

#: Records per chunk of text.
_CHUNK = 16384


def _words(text: bytes, size: int = 4) -> np.ndarray:
    """(k,) words of ``text``, NUL-padded to a whole number of ``size`` bytes."""
    return np.frombuffer(text.ljust(-(-len(text) // size) * size, b"\0"), dtype=_WORD)


def _quad_table(strip: Literal["", "lead", "trail"], keep_one: bool = False) -> np.ndarray:
    """The 4-digit text of 0..9999 ("0420"), one word each, with NUL for its leading
    zeros ("\\0420") or trailing zeros ("042\\0") as ``strip`` says; ``keep_one`` keeps
    the last digit of 0 ("\\0\\0\\00")."""
    texts = []
    for i in range(10_000):
        t = b"%04d" % i
        if strip == "lead":
            t = (t.lstrip(b"0") or (b"0" if keep_one else b"")).rjust(4, b"\0")
        elif strip == "trail":
            t = t.rstrip(b"0").ljust(4, b"\0")
        texts.append(t)
    return np.frombuffer(b"".join(texts), dtype=_WORD)


_QUADS = _quad_table("")
_QUADS_LEAD = _quad_table("lead")  # 0 -> nothing
_QUADS_UNITS = _quad_table("lead", keep_one=True)  # 0 -> "0"
_QUADS_TRAIL = _quad_table("trail")  # 0 -> nothing
_DOT, _MINUS = _words(b".")[0], _words(b"-")[0]
#: Values written with a point: decimal exponents LOW..HIGH (1e-4 <= |x| < 1e6); others
#: (zero, tiny, huge, non-finite) with ``%.9G``, a few at most in a real part.
_LOW, _HIGH = -4, 5
_POW10 = 10.0 ** np.arange(13)  # exact in float64
_POW10_INT = 10 ** np.arange(19, dtype=np.int64)
_LOG10_2 = float(np.log10(2.0))


def _decimal_words(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Each float32 value with 9 significant digits (exact for float32), as words.

    The text is what ``'%.9G' % value`` gives (bar ``-0``, written ``0``): trailing
    zeros and a bare point dropped, exponents only outside 1e-4 <= |x| < 1e9.

    Parameters
    ----------
    x : (k,) float32
    out : (k, 6) words to write into, or None

    Returns
    -------
    (k, 6) words
        Sign and 8 integer digits, point, 12 fraction digits, NUL where nothing is
        written.
    """
    x = np.asarray(x, dtype=np.float32).reshape(-1) + np.float32(0.0)  # -0.0 -> 0.0
    a = x.astype(np.float64)
    np.abs(a, out=a)
    # floor(log10 a) is the binary exponent's estimate or one more
    e = np.floor((np.frexp(a)[1] - 1) * _LOG10_2).astype(np.int64)
    np.clip(e, _LOW, _HIGH, out=e)
    # the 9 significant digits: a float32 times 10**p (p <= 12) is exact in float64, so
    # rint rounds the true value (half to even)
    m = np.rint(a * _POW10[8 - e])
    over = np.flatnonzero(m >= 1e9)  # the estimate was one short
    e[over] += 1
    m[over] = np.rint(a[over] * _POW10[8 - e[over]])
    ok = (m >= 1e8) & (m < 1e9) & (e <= _HIGH)
    ok |= a == 0  # m = 0: "0" at the units place
    e[~ok], m[~ok] = 0, 1e8
    # the value on a fixed grid of 20 digits, 10**7 .. 10**-12 (< 1e18: fits int64)
    grid = m.astype(np.int64) * _POW10_INT[4 + e]
    quads = []  # 10**-9.., 10**-5.., 10**-1.., 10**3.., 10**7..
    for _ in range(4):
        rest = grid // 10_000
        quads.append(grid - rest * 10_000)
        grid = rest
    quads.append(grid)
    f2, f1, f0, i1, i0 = quads
    if out is None:
        out = np.empty((len(x), 6), dtype=_WORD)
    # sign and integer digits without leading zeros (but "0" for 0: i0 < 100 leaves the
    # first character for the sign); fraction digits without trailing zeros, and a
    # point only before some
    out[:, 0] = _QUADS_LEAD[i0] | _MINUS * (x < 0)
    out[:, 1] = np.where(i0 > 0, _QUADS[i1], _QUADS_UNITS[i1])
    out[:, 5] = _QUADS_TRAIL[f2]
    later = f2 > 0
    out[:, 4] = np.where(later, _QUADS[f1], _QUADS_TRAIL[f1])
    later |= f1 > 0
    out[:, 3] = np.where(later, _QUADS[f0], _QUADS_TRAIL[f0])
    later |= f0 > 0
    out[:, 2] = _DOT * later
    odd = np.flatnonzero(~ok)
    if len(odd):
        text = b"".join((b"%.9G" % value).ljust(24, b"\0") for value in x[odd].tolist())
        out[odd] = np.frombuffer(text, dtype=_WORD).reshape(-1, 6)
    return out


def _index_lanes(largest: int) -> int:
    """Lanes (8 digits each) of the vertex numbers up to ``largest``."""
    return max(1, -(-len(str(largest)) // 8))


def _index_words(first: int, count: int) -> np.ndarray:
    """The decimal text of ``first, first + 1, ..., first + count - 1`` as words.

    Returns
    -------
    (count, w) words
        Right-aligned digits, NUL where a leading zero would be; w is even (whole
        lanes of 8 digits).
    """
    width = 2 * _index_lanes(first + count - 1)  # words
    rest = np.arange(first, first + count, dtype=np.int64)
    quads = []  # least significant first
    for _ in range(width - 1):
        quads.append(rest % 10_000)
        rest //= 10_000
    quads.append(rest)
    out = np.empty((count, width), dtype=_WORD)
    earlier = np.zeros(count, dtype=bool)  # a digit is written before this word
    for col, q in enumerate(reversed(quads)):
        if col == width - 1:
            out[:, col] = np.where(earlier, _QUADS[q], _QUADS_UNITS[q])
        else:
            out[:, col] = np.where(earlier, _QUADS[q], _QUADS_LEAD[q])
            earlier |= q > 0
    return out


class _Row(NamedTuple):
    """Where the lanes of a record go: its markup lanes and the first lane of each of
    its three number fields."""

    lanes: int  # per record
    markup: list[tuple[int, np.uint64, int]]  # (lane, its constant value, which piece)
    fields: list[int]


def _row(markup: tuple[bytes, bytes, bytes, bytes], width: int) -> _Row:
    """The lanes of a record ``markup[0] field markup[1] field markup[2] field
    markup[3]``, each field ``width`` lanes, each piece of markup NUL-padded to lanes."""
    consts: list[tuple[int, np.uint64, int]] = []
    fields = []
    lane = 0
    for j, text in enumerate(markup):
        for value in _words(text, _LANE.itemsize).view(_LANE):
            consts.append((lane, value, j))
            lane += 1
        if j < 3:
            fields.append(lane)
            lane += width
    return _Row(lane, consts, fields)


def _record_buffer(row: _Row, width: int, rows: int) -> tuple[bytearray, list[np.ndarray]]:
    """A buffer of ``rows`` records with their markup written, and a (rows, 2 * width)
    view of each field's words, for the caller to write the numbers into."""
    buf = bytearray(rows * row.lanes * _LANE.itemsize)
    lanes = np.frombuffer(buf, dtype=_LANE).reshape(rows, row.lanes)
    for lane, value, _ in row.markup:
        lanes[:, lane] = value
    words = lanes.view(_WORD)
    return buf, [words[:, 2 * c : 2 * (c + width)] for c in row.fields]


def _text(words: bytearray) -> bytes:
    """The text of a buffer of words: its bytes with the NULs dropped."""
    return bytes(words.translate(None, b"\0"))


class _Layout(NamedTuple):
    """How a text format writes its vertex and triangle records."""

    head: bytes
    vertex: tuple[bytes, bytes, bytes, bytes]  # before x, y, z and after
    mid: bytes
    triangle: tuple[bytes, bytes, bytes, bytes]  # before v1, v2, v3 and after
    tail: bytes
    base: int  # number of the first vertex
    named: bool  # the triangle markup holds digits (3MF's v1, v2, v3)
    blank_vertex: bytes  # byte tables that blank out the markup of a section
    blank_triangle: bytes


_LAYOUTS = {
    ".3mf": _Layout(
        _MODEL_HEAD.encode("ascii"),
        (b'<vertex x="', b'" y="', b'" z="', b'"/>'),
        _MODEL_MID.encode("ascii"),
        (b'<triangle v1="', b'" v2="', b'" v3="', b'"/>'),
        _MODEL_TAIL.encode("ascii"),
        0,
        True,
        bytes.maketrans(b'<vertxyz="/>', b" " * 12),
        bytes.maketrans(b'<trianglev="/>', b" " * 14),
    ),
    ".obj": _Layout(
        b"",
        (b"v ", b" ", b" ", b"\n"),
        b"",
        (b"f ", b" ", b" ", b"\n"),
        b"",
        1,
        False,
        bytes.maketrans(b"v\n", b"  "),
        bytes.maketrans(b"f\n", b"  "),
    ),
}


def _text_pieces(
    v: np.ndarray,
    f: np.ndarray,
    suffix: str,
    reuse: bool = False,
    names: np.ndarray | None = None,
) -> Iterator[tuple[bytes, bytearray | None, tuple[str, int, int] | None]]:
    """The text of a 3MF model part or an OBJ file, a chunk of records at a time.

    Parameters
    ----------
    v : (n, 3) float32
    f : (m, 3) int
    reuse : write every whole chunk of a section into the same buffer (no allocation,
        and it stays in cache), so a piece's ``words`` hold only until the next piece
    names : the vertex numbers' words (:func:`_vertex_names`), or None to make them

    Yields
    ------
    text : bytes
    words : the buffer of words ``text`` was made from (:func:`_record_buffer`), or None
        for markup around the records
    rows : ("vertex" or "triangle", first, stop), or None for markup around the records
    """
    lay = _LAYOUTS[suffix]
    spare: dict[str, tuple[bytearray, list[np.ndarray]]] = {}

    def buffer(kind: str, row: _Row, width: int, rows: int) -> tuple[bytearray, list[np.ndarray]]:
        if not reuse or rows < _CHUNK:
            return _record_buffer(row, width, rows)
        if kind not in spare:  # its markup stays; every field is written again
            spare[kind] = _record_buffer(row, width, rows)
        return spare[kind]

    yield lay.head, None, None
    row = _row(lay.vertex, 3)
    column = np.empty((min(_CHUNK, len(v)), 6), dtype=_WORD)  # written whole into the buffer
    for lo in range(0, len(v), _CHUNK):
        hi = min(lo + _CHUNK, len(v))
        words, fields = buffer("vertex", row, 3, hi - lo)
        for k, out in enumerate(fields):
            out[...] = _decimal_words(v[lo:hi, k], column[: hi - lo])
        yield _text(words), words, ("vertex", lo, hi)
    yield lay.mid, None, None
    if names is None:
        names = _vertex_names(lay.base, len(v))
    width = names.shape[1]
    row = _row(lay.triangle, width)
    for lo in range(0, len(f), _CHUNK):
        hi = min(lo + _CHUNK, len(f))
        words, fields = buffer("triangle", row, width, hi - lo)
        for k, out in enumerate(fields):
            out.view(_LANE)[...] = np.take(names, f[lo:hi, k], axis=0)
        yield _text(words), words, ("triangle", lo, hi)
    yield lay.tail, None, None


def _model_may_exceed_zip32(v: np.ndarray, f: np.ndarray) -> bool:
    """Whether the model part could pass the 2 GiB of a plain (not ZIP64) zip entry."""
    return 100 * (len(v) + len(f)) > zipfile.ZIP64_LIMIT


def _package(model: Iterable[bytes], zip64: bool = False) -> bytes:
    """The 3MF zip package around a model part given in pieces (deflated as they come).

    The parts are deflated with ISA-L (python-isal: the same raw deflate format, about 3x
    zlib's speed at level 1, and it releases the interpreter lock), so the zip container
    is written here (:func:`_zip`): :mod:`zipfile` can only deflate with zlib itself. A
    model part that could pass the 4 GiB of a plain zip entry goes through
    :mod:`zipfile` with ZIP64 (:func:`_package_zip64`).
    """
    if zip64:
        return _package_zip64(model)
    return _zip(
        [
            ("[Content_Types].xml", [_CONTENT_TYPES.encode("ascii")]),
            ("_rels/.rels", [_RELS.encode("ascii")]),
            (_MODEL_PART, model),
        ]
    )


#: DOS time and date of every zip entry: 1980-01-01 00:00:00 (zipfile's default), so the
#: bytes of a package depend on its contents alone.
_DOS_TIME, _DOS_DATE = 0, (1 << 5) | 1


#: Bytes handed to the deflater at a time, whatever the pieces: the package's bytes
#: depend on its contents alone, not on how the text was chunked.
_DEFLATE_BLOCK = 1 << 20


def _zip(members: Iterable[tuple[str, Iterable[bytes]]]) -> bytes:
    """A zip archive (PKWARE APPNOTE 4.3: local headers, deflated data, central
    directory, end record) of ``(name, pieces)`` members, each deflated as its pieces
    come, without ZIP64 (every size and offset under 4 GiB)."""
    out: list[bytes] = []
    central: list[bytes] = []
    offset = 0
    for name, pieces in members:
        deflate = isal_zlib.compressobj(ZIP_LEVEL, isal_zlib.DEFLATED, -15)
        crc = size = 0
        data: list[bytes] = []
        held = bytearray()  # ISA-L's output depends on how its input is cut: cut it alike
        for piece in pieces:
            crc = isal_zlib.crc32(piece, crc)  # 25 MB: 0.9 ms, zlib.crc32 14 ms
            size += len(piece)
            held += piece
            if len(held) >= _DEFLATE_BLOCK:
                view, whole = memoryview(held), len(held) - len(held) % _DEFLATE_BLOCK
                for lo in range(0, whole, _DEFLATE_BLOCK):
                    data.append(deflate.compress(view[lo : lo + _DEFLATE_BLOCK]))
                view.release()
                del held[:whole]
        data.append(deflate.compress(held))
        data.append(deflate.flush())
        packed = sum(map(len, data))
        if max(size, packed, offset) >= 0xFFFFFFFF:
            raise ExportError(f"the 3MF part {name} is over 4 GiB")  # guarded by the caller
        fname = name.encode("ascii")
        common = (0, 8, _DOS_TIME, _DOS_DATE, crc, packed, size, len(fname))
        # local header: version needed 2.0, no flags, deflate
        out += [struct.pack("<I5H3I2H", 0x04034B50, 20, *common, 0), fname, *data]
        # central header: made by and needed 2.0 (MS-DOS), no extra/comment/attributes
        central.append(
            struct.pack("<I6H3I5H2I", 0x02014B50, 20, 20, *common, 0, 0, 0, 0, 0, offset) + fname
        )
        offset += 30 + len(fname) + packed
    directory = b"".join(central)
    end = struct.pack(
        "<I4H2IH", 0x06054B50, 0, 0, len(central), len(central), len(directory), offset, 0
    )
    return b"".join([*out, directory, end])


def _package_zip64(model: Iterable[bytes]) -> bytes:
    """:func:`_package` through :mod:`zipfile` and zlib, the model part as ZIP64."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=ZIP_LEVEL) as z:
        for arcname, data in (
            ("[Content_Types].xml", _CONTENT_TYPES),
            ("_rels/.rels", _RELS),
        ):
            info = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data.encode("ascii"), compresslevel=ZIP_LEVEL)
        # a name (not a ZipInfo) takes the archive's compression and level; its time
        # is ZipInfo's default, 1980-01-01 00:00:00
        with z.open(_MODEL_PART, "w", force_zip64=True) as part:
            for piece in model:
                part.write(piece)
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


def _numbers(text: bytes, table: bytes, count: int, cols: int, dtype: type) -> np.ndarray:
    """(count, cols) numbers of ``text`` once ``table`` has blanked out its markup."""
    with warnings.catch_warnings():  # a parse stopping early warns; the count check says it
        warnings.simplefilter("ignore", DeprecationWarning)
        out: np.ndarray = np.fromstring(text.translate(table), dtype=dtype, sep=" ")
    if out.size != cols * count:
        raise ValueError(f"expected {cols * count} numbers, found {out.size}")
    return out.reshape(count, cols)


def _count(text: bytes, byte: int) -> int:
    """How many times ``byte`` occurs in ``text`` (a record's first byte: its count)."""
    return int(np.count_nonzero(np.frombuffer(text, dtype=np.uint8) == byte))


def _vertex_rows(text: bytes, lay: _Layout) -> np.ndarray:
    """(k, 3) float64 coordinates of vertex records (a section or a chunk of one)."""
    return _numbers(text, lay.blank_vertex, _count(text, lay.vertex[0][0]), 3, np.float64)


def _triangle_rows(text: bytes, lay: _Layout) -> np.ndarray:
    """(k, 3) int64 vertex numbers (from 0) of triangle records."""
    count = _count(text, lay.triangle[0][0])
    if lay.named:  # the attribute names' digits come along: 1 a 2 b 3 c per triangle
        t = _numbers(text, lay.blank_triangle, count, 6, np.int64)
        if not np.all(t[:, 0::2] == (1, 2, 3)):
            raise ValueError("the triangles' attributes are not v1, v2, v3")
        t = t[:, 1::2]
    else:
        t = _numbers(text, lay.blank_triangle, count, 3, np.int64)
    return np.ascontiguousarray(t) - lay.base


def _obj_arrays(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    cut = data.find(b"\nf ") + 1
    if cut <= 0:
        raise ValueError("no faces")
    lay = _LAYOUTS[".obj"]
    return _vertex_rows(data[:cut], lay), _triangle_rows(data[cut:], lay)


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
    lay = _LAYOUTS[".3mf"]
    return _vertex_rows(model[a:b], lay), _triangle_rows(model[c:d], lay)


# ---------------------------------------------------------------------- the word check
# The text of a chunk of records is its buffer of words with the NUL bytes deleted
# (:func:`_text`), so the bytes written are fixed by the buffer, and the check reads the
# buffer: it does not parse the variable-length text (the slow part of a read-back), it
# reads each field at its fixed place, with a decoder of its own (byte arithmetic on
# 8-byte lanes, not the encoder's digit tables).
_HIGH_BITS = np.uint64(0x8080808080808080)  # the top bit of every byte
_TENS = np.uint64(0x0A0A0A0A0A0A0A0A)
_ZEROS = np.uint64(0x3030303030303030)  # "0" in every byte
_LAST = np.uint64(1 << 63)  # the flag of a lane's last byte
_FIRST_BYTE = np.uint64(0xFF)
_FRACTION_PAIRS = np.uint64(0x0080808000000000)  # flags of a point lane's bytes 4..6
_POINT_PADDING = np.uint64(0x0000000080808000)  # flags of a point lane's bytes 1..3
_MINUS_BYTE, _DOT_BYTE = ord("-"), ord(".")
_EXACT = 1 << 53  # integers below are exact in float64
#: What a field the positional grammar refuses may still hold: ``'%.9G'``'s own text
#: (exponents, and the odd values :func:`_decimal_words` writes that way), checked by
#: Python's ``float``.
_FALLBACK = re.compile(rb"-?[0-9]+(?:\.[0-9]+)?(?:E[-+][0-9]+)?")


def _digit_flags(x: np.ndarray) -> np.ndarray:
    """0x80 in each byte of the uint64 lanes ``x`` that is an ASCII digit, 0 elsewhere.

    Per byte b (no borrow crosses a byte: ``b | 0x80 >= 0x80 > 10``): with y = b ^ 0x30
    (a digit gives 0..9), ``((y | 0x80) - 10) | y`` has its top bit clear iff y < 10.
    """
    y = x ^ _ZEROS
    t = y | _HIGH_BITS
    t -= _TENS
    t |= y
    np.invert(t, out=t)
    t &= _HIGH_BITS
    return t


def _digits_or_nul(x: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """Whether every byte of each lane is a digit (flagged in ``flags``) or NUL."""
    keep = flags >> np.uint64(7)
    keep *= _FIRST_BYTE  # 0xFF over each digit byte
    keep &= x
    return keep == x


def _suffix(flags: np.ndarray) -> np.ndarray:
    """Whether the flagged bytes of each lane are its last ones (none, or bytes k..7)."""
    return ((flags << np.uint64(8)) | flags) == flags


def _lane_value(x: np.ndarray) -> np.ndarray:
    """The 8 digit bytes of each lane as one number, most significant first, NUL as 0.

    The low nibble of each byte is its digit; multiplying by 1 + 10 * 2**8, 1 + 100 *
    2**16 and 1 + 10**4 * 2**32 adds neighbouring pairs, quads and halves with weights
    10, 100 and 10**4 (each sum fits its byte, 16-bit and 32-bit slot: no carries).
    """
    v = x & np.uint64(0x0F0F0F0F0F0F0F0F)
    v *= np.uint64(1 + 10 * (1 << 8))
    v >>= np.uint64(8)
    v &= np.uint64(0x00FF00FF00FF00FF)
    v *= np.uint64(1 + 100 * (1 << 16))
    v >>= np.uint64(16)
    v &= np.uint64(0x0000FFFF0000FFFF)
    v *= np.uint64(1 + 10_000 * (1 << 32))
    v >>= np.uint64(32)
    return v


def _float_fields(a: np.ndarray, p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which coordinate fields follow the positional grammar, and their values.

    A field is three lanes (24 bytes): ``a`` the sign byte (NUL or "-") and 7 integer
    digit places; ``p`` the point byte (NUL or "."), 3 NULs and fraction places 1-4;
    ``q`` fraction places 5-12. The grammar: the integer places are NULs then one or
    more digits, the fraction places digits then NULs (a NUL between digits would be
    deleted and move the later digits a place: refused), a point iff a fraction digit
    follows it (so no NUL deletion glues integer and fraction digits), every other byte
    NUL. Then the text is
    ``[-]<integer digits>[.<fraction digits>]`` and its value is the positional one,
    N / 10**12 with N = I * 10**12 + F < 10**19 (I and F the places' digits).

    The value is one correctly rounded division of exact float64 operands, which is
    what ``strtod`` returns for the text: N / 10**12 when N < 2**53, else (M = N / 10**7:
    9 significant digits with 4 or more integer digits leave the last 7 fraction places
    empty, which is checked) M / 10**5. The caller rounds it to float32, as the text
    parse did (text -> float64 -> float32); for 9 significant digits of a float32 value
    the decimal is within 5e-9 of it (relative), far from where one rounding to float32
    and two could differ (half a float32 step is 3e-8 or more).

    Parameters
    ----------
    a, p, q : (k,) uint64

    Returns
    -------
    ok : (k,) bool
    value : (k,) float64, meaningful where ``ok``
    """
    sign, point = a & _FIRST_BYTE, p & _FIRST_BYTE
    neg = sign == _MINUS_BYTE
    ok = neg | (sign == 0)
    dot = point == _DOT_BYTE
    ok &= dot | (point == 0)
    whole, part = a ^ sign, p ^ point  # the digit places alone
    fw, fp, fq = _digit_flags(whole), _digit_flags(part), _digit_flags(q)
    ok &= _digits_or_nul(whole, fw)
    ok &= _digits_or_nul(part, fp)
    ok &= _digits_or_nul(q, fq)
    ok &= (fw >= _LAST) & _suffix(fw)  # one or more integer digits, NULs before them
    ok &= (fp & _POINT_PADDING) == 0
    # fraction digits, NULs after them: within q, within p's bytes 4..7, across
    ok &= ((fq >> np.uint64(8)) | fq) == fq
    ok &= (((fp >> np.uint64(8)) & _FRACTION_PAIRS) | fp) == fp
    ok &= ((fq << np.uint64(56)) | fp) == fp
    ok &= dot == (fp >> np.uint64(39) & np.uint64(1)).astype(bool)
    n = _lane_value(whole)
    n *= np.uint64(10**12)
    n += _lane_value(part) * np.uint64(10**8)
    n += _lane_value(q)
    value = n.astype(np.float64)
    value /= 1e12
    big = np.flatnonzero(n >= _EXACT)
    if len(big):
        m, rest = np.divmod(n[big], np.uint64(10**7))
        ok[big] &= rest == 0
        value[big] = m.astype(np.float64) / 1e5
    np.negative(value, out=value, where=neg)
    return ok, value


def _index_fields(lanes: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Which vertex-number fields are NULs then one or more digits, and their values.

    Parameters
    ----------
    lanes : K arrays (k,) uint64, the field's lanes in order (K <= 2: 16 digits)

    Returns
    -------
    ok : (k,) bool
    value : (k,) uint64
    """
    ok = np.ones(len(lanes[0]), dtype=bool)
    value = np.zeros(len(lanes[0]), dtype=np.uint64)
    earlier = np.zeros(len(lanes[0]), dtype=bool)  # a digit in an earlier lane
    for x in lanes:
        flags = _digit_flags(x)
        ok &= _digits_or_nul(x, flags) & _suffix(flags)
        ok &= ~earlier | (flags == _HIGH_BITS)  # after a digit, every place a digit
        earlier |= flags != 0
        value *= np.uint64(10**8)
        value += _lane_value(x)
    ok &= earlier & (flags >= _LAST)
    return ok, value


def _vertex_names(base: int, count: int) -> np.ndarray:
    """(count, K) lanes: the words of the vertex numbers ``base .. base + count - 1``
    (:func:`_index_words`), what triangle records are made of."""
    return _index_words(base, count).view(_LANE)


def _names_problem(names: np.ndarray, base: int) -> str | None:
    """Which vertex number's words (``names``, (n, K) lanes) do not read back as the
    number itself (:func:`_index_fields`), or None."""
    ok, value = _index_fields([np.ascontiguousarray(names[:, i]) for i in range(names.shape[1])])
    bad = np.flatnonzero(~ok | (value != np.arange(base, base + len(names), dtype=np.uint64)))
    if len(bad) == 0:
        return None
    shown = names[bad[0]].tobytes().replace(b"\0", b"").decode("ascii", "replace")
    return f"the vertex number {base + bad[0]} would be written {shown!r}"


def _record_problem(
    words: bytearray,
    rows: tuple[str, int, int],
    v: np.ndarray,
    f: np.ndarray,
    lay: _Layout,
    names: np.ndarray | None = None,
) -> str | None:
    """Why a chunk of records (its buffer of words) does not hold the rows it was made
    from, or None.

    Exact: every markup lane is the layout's constant; every coordinate field follows
    the positional grammar (:func:`_float_fields`) and decodes to the very float32
    value, or, failing the grammar, is NUL-free text then NULs that ``'%.9G'`` could
    write and Python's ``float`` reads as the value; every vertex-number field is,
    lane for lane, the words of its number in ``names``, which :func:`_names_problem`
    reads back (once per export). Markup separates every two fields by a quote or
    space, which no field holds.

    Parameters
    ----------
    words : the chunk's buffer (:func:`_record_buffer`)
    rows : ("vertex" or "triangle", first, stop)
    v : (n, 3) float32
    f : (m, 3) int64
    names : (n, K) lanes (:func:`_vertex_names`) already read back, or None to make
        and read them here
    """
    kind, lo, hi = rows
    count = hi - lo
    where = f"the {kind} records {lo}..{hi - 1}"
    width = 3 if kind == "vertex" else _index_lanes(lay.base + len(v) - 1)
    markup = lay.vertex if kind == "vertex" else lay.triangle
    row = _row(markup, width)
    if len(words) != count * row.lanes * _LANE.itemsize:
        return f"{where} do not parse back (the buffer holds {len(words)} bytes)"
    lanes = np.frombuffer(words, dtype=_LANE).reshape(count, row.lanes)
    for lane, const, piece in row.markup:
        if not np.all(lanes[:, lane] == const):
            return f"{where} do not parse back (their markup is not {markup[piece]!r})"
    if kind == "triangle":
        return _triangle_problem(lanes, row, f[lo:hi], lay.base, len(v), names, where)
    # the fields' lanes side by side, lane by lane (each 3 fields x count records)
    gathered = np.empty((width, 3, count), dtype=_LANE)
    for field, first in enumerate(row.fields):
        for i in range(width):
            gathered[i, field] = lanes[:, first + i]
    ok, value = _float_fields(*(g.reshape(-1) for g in gathered))
    want = v[lo:hi]
    same = value.reshape(3, count).astype(np.float32) == want.T
    for i in np.flatnonzero(~(ok & same.reshape(-1))).tolist():
        field, record = divmod(i, count)
        start = (record * row.lanes + row.fields[field]) * _LANE.itemsize
        raw = words[start : start + width * _LANE.itemsize]
        if ok[i]:
            shown = raw.replace(b"\0", b"").decode("ascii", "replace")
            return f"{where} read back as other numbers (record {lo + record} holds {shown})"
        text = bytes(raw.rstrip(b"\0"))  # a text '%.9G' wrote, then NULs
        if b"\0" in text or not _FALLBACK.fullmatch(text):
            return f"{where} do not parse back (record {lo + record} holds {bytes(raw)!r})"
        if np.float32(float(text)) != want[record, field]:
            shown = text.decode("ascii")
            return f"{where} read back as other numbers (record {lo + record} holds {shown})"
    return None


def _triangle_problem(
    lanes: np.ndarray,
    row: _Row,
    f: np.ndarray,
    base: int,
    n: int,
    names: np.ndarray | None,
    where: str,
) -> str | None:
    """Why the vertex-number fields of triangle records (``lanes``, markup already
    checked) are not the words of ``f + base``, or None.

    Parameters
    ----------
    lanes : (k, row.lanes) uint64
    f : (k, 3) int64
    names : (n, K) lanes (:func:`_vertex_names`) already read back, or None
    """
    if names is None:
        names = _vertex_names(base, n)
        problem = _names_problem(names, base)
        if problem is not None:
            return f"{where} do not parse back ({problem})"
    width = names.shape[1]
    want = np.take(names, f, axis=0)  # (k, 3, K)
    same = np.ones((3, len(f)), dtype=bool)
    for field, first in enumerate(row.fields):
        for i in range(width):
            same[field] &= lanes[:, first + i] == want[:, field, i]
    for i in np.flatnonzero(~same.reshape(-1)).tolist():
        field, record = divmod(i, len(f))
        first = row.fields[field]
        ok, value = _index_fields([lanes[record : record + 1, first + j] for j in range(width)])
        raw = lanes[record, first : first + width].tobytes()
        if not ok[0]:
            return f"{where} do not parse back (a vertex number is written {raw!r})"
        return f"{where} read back as other numbers (one holds {value[0]}, not {f[record, field] + base})"
    return None


_Piece = tuple[bytes, bytearray | None, tuple[str, int, int] | None]
_KINDS = ("vertex", "triangle")


def _pieces_problem(
    pieces: Iterable[_Piece],
    v: np.ndarray,
    f: np.ndarray,
    lay: _Layout,
    names: np.ndarray | None = None,
) -> str | None:
    """Why the pieces of a text (as :func:`_text_pieces` yields them) do not hold the
    mesh, or None.

    The markup around the records is the layout's head, middle and tail, in order; the
    vertex records and then the triangle records come in order, each once, all of them;
    each chunk holds its rows (:func:`_record_problem`). ``names``: the vertex numbers'
    words the triangles were made of (:func:`_vertex_names`; made here when None), read
    back before the first triangle.
    """
    markup = (lay.head, lay.mid, lay.tail)
    stops = {"vertex": len(v), "triangle": len(f)}
    section = at = 0  # markup pieces seen; the next record of the section
    for text, words, rows in pieces:
        if words is None or rows is None:
            if section == 3 or text != markup[section]:
                return "the text's markup is out of place"
            if section > 0 and at != stops[_KINDS[section - 1]]:
                return (
                    f"the {_KINDS[section - 1]} records end at {at} of {stops[_KINDS[section - 1]]}"
                )
            section, at = section + 1, 0
            if section == 2:  # the triangles next: their vertex numbers' words, read once
                if names is None:
                    names = _vertex_names(lay.base, len(v))
                problem = _names_problem(names, lay.base)
                if problem is not None:
                    return f"the triangle records do not parse back ({problem})"
            continue
        kind, lo, hi = rows
        if (
            section not in (1, 2)
            or kind != _KINDS[section - 1]
            or lo != at
            or not lo < hi <= stops[kind]
        ):
            return f"the {kind} records {lo}..{hi - 1} are out of place"
        problem = _record_problem(words, rows, v, f, lay, names)
        if problem is not None:
            return problem
        at = hi
    return None if section == 3 else "the text ends early"


# ---------------------------------------------------------------------- checking
def solid_problem(vertices: np.ndarray, faces: np.ndarray) -> str | None:
    """What keeps an indexed mesh from being a closed, outward-wound solid, or None.

    Exact and cheap (two sorts): every vertex distinct (so merging by coordinates, as an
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
    keys = _edge_keys(f, n)
    if keys is None:
        return "some triangles repeat a corner"
    if not _distinct_rows(v + 0.0):  # + 0.0: -0.0 equals 0.0
        return "two vertices have the same coordinates (their edges would merge)"
    # each edge once per direction: sorted, the keys pair up as (edge, 0), (edge, 1); a
    # key met twice is an edge used twice in one direction
    keys.sort()
    if np.any(keys[1:] == keys[:-1]):
        return "some edges are used twice in the same direction (inconsistent winding or more than two triangles)"
    if len(keys) % 2 or np.any(keys[0::2] & 1) or np.any(keys[1::2] - keys[0::2] != 1):
        return "some edges are open (a triangle has no neighbour across them)"
    if not _volume(v, f) > 0:
        return "it encloses no positive volume (inside out or flat)"
    return None


def _edge_keys(f: np.ndarray, n: int) -> np.ndarray | None:
    """A key for each directed edge of the triangles, or None if one repeats a corner.

    Returns
    -------
    (3 m,) int64
        ``(low * n + high) * 2 + direction`` of the edge from corner j to corner j + 1
        (direction 1 when it runs from high to low), a chunk of triangles at a time.
    """
    keys = np.empty(3 * len(f), dtype=np.int64)
    for lo in range(0, len(f), _CHUNK):
        a = f[lo : lo + _CHUNK]
        b = np.empty_like(a)  # corner j + 1 (np.roll, without its concatenation)
        b[:, :2], b[:, 2] = a[:, 1:], a[:, 0]
        if np.any(a == b):
            return None
        k = np.minimum(a, b)
        k *= n
        k += np.maximum(a, b)
        k *= 2
        k += a > b
        keys[3 * lo : 3 * lo + k.size] = k.reshape(-1)
    return keys


def _distinct_rows(v: np.ndarray) -> bool:
    """Whether the (n, 3) float64 rows are pairwise different (bitwise).

    A 64-bit hash of each row settles it when all hashes differ (the usual case: one
    sort of n integers); only equal hashes fall back to comparing whole rows.
    """
    bits = np.ascontiguousarray(v).view(np.uint64)
    h = np.zeros(len(v), dtype=np.uint64)
    for k in range(3):
        h ^= bits[:, k]
        _mix(h)
    h.sort()
    if not np.any(h[1:] == h[:-1]):
        return True
    keys = np.ascontiguousarray(v).view(np.dtype((np.void, 24))).ravel()
    return len(np.unique(keys)) == len(v)


def _mix(h: np.ndarray) -> None:
    """Scramble 64-bit words in place (the finaliser of splitmix64: a bijection)."""
    h ^= h >> np.uint64(30)
    h *= np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(27)
    h *= np.uint64(0x94D049BB133111EB)
    h ^= h >> np.uint64(31)


def _volume(v: np.ndarray, f: np.ndarray) -> float:
    """The signed volume enclosed by triangles ``f`` of ``v`` (positive when outward).

    Summed a chunk of triangles at a time: small temporaries stay in cache.
    """
    columns = [np.ascontiguousarray(v[:, k]) for k in range(3)]
    six = 0.0
    for lo in range(0, len(f), _CHUNK):
        corners = np.ascontiguousarray(f[lo : lo + _CHUNK].T)  # (3, k)
        x, y, z = (np.take(c, corners) for c in columns)  # (3, k) each
        part = x[0] * (y[1] * z[2] - z[1] * y[2])
        part += y[0] * (z[1] * x[2] - x[1] * z[2])
        part += z[0] * (x[1] * y[2] - y[1] * x[2])
        six += float(part.sum())
    return six / 6.0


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
    suffix, v, f = _export_arrays(mesh, suffix, name)
    if suffix == ".stl":
        progress.step("encode", 0, 1)
        data = _encode_stl(v, f)
        progress.step("check", 0, 1)
        # the corners are the float32 vertices' own: when those are distinct (checked
        # here), merging corners by coordinates, as a reader does, gives (v, f) back
        problem = solid_problem(v, f)
        if problem is None and not np.array_equal(_stl_corners(data), np.take(v, f, axis=0)):
            raise ExportError("the STL bytes do not hold the mesh's corners (an encoder bug)")
    else:  # encode and check run together
        progress.step("encode and check", 0, 1)
        data, problem = _checked_text(v, f, suffix)
    progress.step("check", 1, 1)
    if problem is not None:
        raise ExportError(
            f"{name} was not written: the {suffix[1:].upper()} file would not read back "
            f"as a watertight solid ({problem})"
        )
    return data


def _checked_text(v: np.ndarray, f: np.ndarray, suffix: str) -> tuple[bytes, str | None]:
    """The bytes of a 3MF or OBJ file, and what keeps them from holding a solid (or None).

    This thread writes the text a chunk at a time and checks each chunk's words as soon
    as they are made, in the same buffer while it is in cache (:func:`_pieces_problem`);
    a thread runs :func:`solid_problem` on the indexed mesh meanwhile, and for 3MF a
    packer deflates the text as it comes (numpy and ISA-L release the interpreter lock;
    deflate is lossless and readers verify its CRC).

    Parameters
    ----------
    v : (n, 3) float32
    f : (m, 3) int64
    """
    lay = _LAYOUTS[suffix]
    solid: _Worker[None, str | None] = _Worker(lambda _: solid_problem(v, f), "solid")
    packer: _Worker[bytes, bytes] | None = None
    if suffix == ".3mf":
        zip64 = _model_may_exceed_zip32(v, f)
        packer = _Worker(lambda model: _package(model, zip64), "deflate")
    text_parts: list[bytes] = []
    give = text_parts.append if packer is None else packer.put

    def written(pieces: Iterator[_Piece]) -> Iterator[_Piece]:
        for piece in pieces:
            give(piece[0])
            yield piece

    names = _vertex_names(lay.base, len(v))  # made once: written, and read back
    try:
        pieces = written(_text_pieces(v, f, suffix, True, names))
        text_problem = _pieces_problem(pieces, v, f, lay, names)
    except BaseException:
        solid.abandon()
        if packer is not None:
            packer.abandon()
        raise
    try:
        problem = solid.close()
    finally:  # the packer ends too when solid_problem raised
        data = b"".join(text_parts) if packer is None else packer.close()
    return data, problem or text_problem  # a fault of the mesh says more than the text's


_In = TypeVar("_In")
_Out = TypeVar("_Out")


class _Worker(Generic[_In, _Out]):
    """A thread that hands what is put to it, in order, to ``consume(items)``.

    :meth:`close` ends the items and returns what ``consume`` returned (or raises what
    it raised); :meth:`abandon` ends them and drops the result.
    """

    _END = object()

    def __init__(self, consume: Callable[[Iterator[_In]], _Out], name: str) -> None:
        self._items: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._result: list[_Out] = []
        self._error: list[BaseException] = []
        self._thread = threading.Thread(target=self._run, args=(consume,), name=name, daemon=True)
        self._thread.start()

    def _run(self, consume: Callable[[Iterator[_In]], _Out]) -> None:
        items = iter(self._items.get, self._END)
        try:
            self._result.append(consume(items))
        except BaseException as exc:  # raised again by close(), in the caller's thread
            self._error.append(exc)
        for _ in items:  # what consume left: the producer may still be putting
            pass

    def put(self, item: _In) -> None:
        self._items.put(item)

    def close(self) -> _Out:
        self.abandon()
        if self._error:
            raise self._error[0]
        return self._result[0]

    def abandon(self) -> None:
        self._items.put(self._END)
        self._thread.join()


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


def _umask() -> int:
    """The process umask (reading it means setting it; it is restored at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


__all__ = ["EXPORT_SUFFIXES", "checked_bytes", "decode", "encode", "solid_problem", "write_solid"]
