"""Untrusted input files: path checks, size limits and per-format sanity checks.

A design tool opens files from strangers. Before a parser sees a file, :func:`check_file`
makes sure the path is a regular file (not a directory, a device or a symbolic-link loop)
within :attr:`tabby_widget.limits.max_file_bytes`; :func:`read_mesh_file` then checks
what each mesh format's header promises against what the file holds (a binary STL's
triangle count, a PLY's or OFF's element counts, a GLB's chunk lengths, a 3MF's zip
directory) and the face count against :attr:`~tabby_widget.limits.max_faces`, so a
broken or hostile file is refused with a message that names its problem instead of
whatever a parser says when it trips over it.
"""

from __future__ import annotations

import errno
import io
import json
import re
import stat
import struct
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import trimesh

from .errors import MeshError, TabbyError
from .limits import limits

#: Bytes read at a time while inflating a 3MF member (so a lying member stops early).
INFLATE_CHUNK = 1 << 20
#: Largest header of a PLY file (anything longer is not a PLY header).
MAX_PLY_HEADER = 1 << 16

_ENTITY = re.compile(rb"<!ENTITY", re.IGNORECASE)


def check_file(path: Path, error: type[TabbyError], label: str) -> int:
    """Size in bytes of the regular file ``path``, or raise ``error`` saying what it is.

    Refuses a missing path, a broken symbolic link, a link loop, a directory, anything
    that is not a regular file (a device or pipe would never end), and a file over
    ``limits.max_file_bytes``.
    """
    try:
        st = path.stat()
    except FileNotFoundError:
        if path.is_symlink():
            raise error(f"{label} is a broken symbolic link (to {path.readlink()})") from None
        raise error(f"{label}: no such file ({path})") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise error(f"{label} is a symbolic link loop (it never reaches a file)") from None
        raise error(f"cannot read {label}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{label} is a directory, not a file ({path})")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{label} is not a regular file (a device, pipe or socket)")
    limits.check("max_file_bytes", st.st_size, error, f"{label} is {st.st_size:,} bytes")
    return int(st.st_size)


def read_bytes(path: Path, error: type[TabbyError], label: str) -> bytes:
    """The bytes of ``path`` after :func:`check_file`; OS errors become ``error``."""
    check_file(path, error, label)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise error(f"cannot read {label}: {exc.strerror or exc}") from None


def read_mesh_file(
    path: Path, suffix: str, name: str, *, decimating: bool = False
) -> trimesh.Trimesh:
    """Check and parse one mesh file into an unprocessed trimesh.

    Parameters
    ----------
    path : pathlib.Path
    suffix : str
      Lower-case suffix with the dot (``".stl"``), already known to be supported.
    name : str
      The file's name, for messages.
    decimating : bool
      The mesh will be simplified after reading: its triangle count is checked against
      ``limits.max_faces_to_decimate`` instead of ``limits.max_faces``.
    """
    cap = FaceCap(decimating)
    data = read_bytes(path, MeshError, name)
    if not data:
        raise MeshError(f"{name} is empty (0 bytes)")
    kind = suffix[1:]
    ascii_stl = False
    if kind == "stl":
        ascii_stl = _check_stl(data, name, cap)
    elif kind == "ply":
        _check_ply(data, name, cap)
    elif kind == "off":
        _check_off(data, name, cap)
    elif kind == "obj":
        faces = data.count(b"\nf ") + data.count(b"\nf\t") + data.startswith((b"f ", b"f\t"))
        cap.check(faces, name)
    elif kind == "glb":
        _check_glb(data, name, cap)
    elif kind == "3mf":
        data = _inflate_3mf(data, name, cap)
    resolver = _CheckedResolver(str(path)) if kind == "gltf" else None
    mesh = _parse(data, kind, name, resolver)
    if len(mesh.faces) == 0:
        if ascii_stl:
            raise MeshError(_ascii_stl_problem(data, name))
        raise MeshError(f"{name} holds no triangles")
    if ascii_stl and data.count(b"vertex") != 3 * len(mesh.faces):
        raise MeshError(_ascii_stl_problem(data, name, len(mesh.faces)))
    cap.check(len(mesh.faces), name)
    return mesh


class _CheckedResolver(trimesh.resolvers.FilePathResolver):
    """trimesh's folder resolver (which refuses paths out of the folder), plus the
    path and size checks of :func:`check_file` on every file a glTF refers to."""

    def get(self, name: str) -> bytes:
        for candidate in (name.strip(), name.strip().lstrip("/"), Path(name).name):
            try:
                path = self.absolute(candidate)
            except ValueError:
                continue
            if path.exists() or path.is_symlink():
                return read_bytes(path, MeshError, f"{self.file_name}'s part {name!r}")
        raise MeshError(f"{self.file_name} refers to {name!r}, which is not in its folder")


@dataclass(frozen=True)
class FaceCap:
    """The triangle limit a file is read under.

    ``max_faces`` for a mesh used as it is; ``max_faces_to_decimate`` (the hard ceiling
    on what simplification may read) when it is to be simplified on loading.
    """

    decimating: bool = False

    def check(self, count: int, name: str) -> None:
        """Raise :class:`MeshError` if a file declaring ``count`` triangles is over the cap."""
        what = f"{name} has {count:,} triangles"
        if self.decimating:
            limits.check("max_faces_to_decimate", count, MeshError, f"{what}, too many to simplify")
            return
        if count <= limits.max_faces:
            return
        ceiling = limits.max_faces_to_decimate
        hint = (
            f"; or simplify it to N triangles (at most {limits.max_faces:,}) as it loads: "
            f"tw.Surface.load(path, decimate=N), tw.open(path, decimate=N) or "
            f"tabby-widget check --decimate N"
            if count <= ceiling
            else f" (too many to simplify on loading too: over max_faces_to_decimate = {ceiling:,})"
        )
        try:
            limits.check("max_faces", count, MeshError, what)
        except MeshError as exc:
            raise MeshError(f"{exc}{hint}") from None


def _parse(
    data: bytes, kind: str, name: str, resolver: trimesh.resolvers.Resolver | None = None
) -> trimesh.Trimesh:
    """``trimesh.load`` of checked bytes; parser errors become :class:`MeshError`."""
    try:
        loaded = trimesh.load(
            io.BytesIO(data), file_type=kind, process=False, force="mesh", resolver=resolver
        )
    except MeshError:
        raise
    except IndexError as exc:  # a face index past the vertex list (numpy's message)
        raise MeshError(_index_problem(str(exc), kind, name)) from None
    except Exception as exc:  # trimesh raises many types for corrupt input
        raise MeshError(f"{name} could not be read as {kind.upper()}: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"{name} holds no triangles")
    return loaded


def _index_problem(message: str, kind: str, name: str) -> str:
    found = re.search(r"index (-?\d+) is out of bounds for axis 0 with size (\d+)", message)
    if not found:
        return f"{name} could not be read as {kind.upper()}: {message}"
    index, size = int(found[1]), int(found[2])
    shown = index + 1 if kind == "obj" and index >= 0 else index  # OBJ counts from 1
    return (
        f"{name} has a face that refers to vertex {shown}, but the file has only {size:,} vertices"
    )


# ---------------------------------------------------------------------- STL
def _check_stl(data: bytes, name: str, cap: FaceCap) -> bool:
    """Check an STL's size against its header; returns whether it is ASCII."""
    n = len(data)
    if n >= 84:
        (count,) = struct.unpack("<I", data[80:84])
        expected = 84 + 50 * count
        if expected == n:
            if count == 0:
                raise MeshError(f"{name} has no triangles (its header count is 0)")
            cap.check(count, name)
            return False
    head = data[:1024]
    if head.lstrip()[:5].lower() == b"solid" and _is_text(head):
        cap.check(data.count(b"vertex") // 3, name)
        return True
    if n < 84:
        raise MeshError(
            f"{name} is too short to be an STL ({n} bytes; a binary STL starts with an "
            f"84-byte header and an ASCII STL with 'solid')"
        )
    if n < expected:
        raise MeshError(
            f"{name}: the binary STL is truncated: its header promises {count:,} triangles "
            f"({expected:,} bytes) but the file has {n:,} bytes"
        )
    raise MeshError(
        f"{name}: the binary STL's header says {count:,} triangles ({expected:,} bytes) but "
        f"the file has {n:,} bytes (the count is wrong, or other data follows the triangles)"
    )


def _is_text(head: bytes) -> bool:
    return b"\x00" not in head and all(b < 128 for b in head)


def _ascii_stl_problem(data: bytes, name: str, facets: int = 0) -> str:
    vertices = data.count(b"vertex")
    if vertices == 0:
        return f"{name}: the ASCII STL holds no facets (no 'vertex' lines)"
    return (
        f"{name}: the ASCII STL is truncated or malformed: {facets:,} complete facets were "
        f"read from {vertices:,} 'vertex' lines (each facet needs three, with x y z)"
    )


# ---------------------------------------------------------------------- PLY, OFF
def _check_ply(data: bytes, name: str, cap: FaceCap) -> None:
    end = data.find(b"end_header", 0, MAX_PLY_HEADER)
    if not data.startswith(b"ply") or end < 0:
        raise MeshError(f"{name} is not a PLY file (no 'ply' ... 'end_header' header)")
    header = data[:end].decode("ascii", errors="replace").splitlines()
    counts: dict[str, int] = {}
    fmt = "ascii"
    for line in header:
        words = line.split()
        if len(words) >= 2 and words[0] == "format":
            fmt = words[1]
        if len(words) == 3 and words[0] == "element":
            try:
                counts[words[1]] = int(words[2])
            except ValueError:
                raise MeshError(
                    f"{name}: the PLY header has a bad element count: {line!r}"
                ) from None
    cap.check(counts.get("face", 0), name)
    if fmt != "ascii":
        least = _ply_least_bytes(header)
        have = len(data) - end - len(b"end_header\n")
        if least > have:
            raise MeshError(
                f"{name}: the binary PLY is truncated: its header promises {_promised(counts)} "
                f"(at least {least:,} bytes) but {have:,} bytes follow it"
            )
    promised = _promised(counts)
    if fmt != "ascii":
        try:
            trimesh.load(io.BytesIO(data), file_type="ply", process=False, force="mesh")
        except Exception:
            raise MeshError(
                f"{name}: the binary PLY is truncated or its header counts are wrong (its "
                f"header promises {promised})"
            ) from None
        return
    newline = data.find(b"\n", end)
    lines = _data_lines(data[newline + 1 :]) if newline >= 0 else 0
    expected = sum(counts.values())
    if lines != expected:
        raise MeshError(
            f"{name}: the PLY header promises {promised} ({expected:,} lines) but the file "
            f"has {lines:,} data lines"
        )


def _promised(counts: dict[str, int]) -> str:
    return ", ".join(f"{v:,} {k.replace('vertex', 'vertice')}s" for k, v in counts.items())


_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
    "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip


def _ply_least_bytes(header: list[str]) -> int:
    """Fewest body bytes a binary PLY header allows (lists counted as empty)."""
    least = 0
    count = 0
    for line in header:
        words = line.split()
        if len(words) == 3 and words[0] == "element":
            count = int(words[2])
        elif len(words) >= 3 and words[0] == "property":
            if words[1] == "list" and len(words) >= 5:
                # a face lists at least three vertex indices
                items = 3 if words[4].startswith("vertex_ind") else 0
                least += count * (_PLY_SIZES.get(words[2], 1) + items * _PLY_SIZES.get(words[3], 1))
            else:
                least += count * _PLY_SIZES.get(words[1], 1)
    return least


_BLANK_LINE = re.compile(rb"\n[ \t\r]*(?:#[^\n]*)?(?=\n)")
_HEAD_LINE = re.compile(rb"[ \t\r]*([^#\n]*?)[ \t\r]*(?:#[^\n]*)?(?:\n|$)")


def _data_lines(body: bytes) -> int:
    """Lines of ``body`` with content (blank and ``#`` comment lines not counted).

    Counts newlines rather than splitting, so a large file costs no extra memory.
    """
    text = body.strip()
    if not text:
        return 0
    return text.count(b"\n") + 1 - len(_BLANK_LINE.findall(b"\n" + text + b"\n"))


def _check_off(data: bytes, name: str, cap: FaceCap) -> None:
    head: list[bytes] = []
    pos = 0
    while len(head) < 2 and pos < len(data):  # the first two lines with content
        line = _HEAD_LINE.match(data, pos)
        if line is None or line.end() == pos:
            break
        pos = line.end()
        if line[1]:
            head.append(line[1])
            if len(head) == 1 and line[1][3:].split():
                break  # the counts follow "OFF" on the same line
    if not head or not head[0].upper().startswith(b"OFF"):
        first = head[0][:20].decode("ascii", errors="replace") if head else ""
        raise MeshError(f"{name} is not an OFF file: its first line is {first!r}, not 'OFF'")
    counts_line = head[0][3:].split() or (head[1].split() if len(head) > 1 else [])
    try:
        nv, nf = int(counts_line[0]), int(counts_line[1])
    except (IndexError, ValueError):
        raise MeshError(f"{name}: the OFF header has no vertex and face counts") from None
    cap.check(nf, name)
    lines = _data_lines(data[pos:])
    if lines != nv + nf:
        raise MeshError(
            f"{name}: the OFF header promises {nv:,} vertices and {nf:,} faces "
            f"({nv + nf:,} lines) but the file has {lines:,} data lines"
        )


# ---------------------------------------------------------------------- GLB
def _check_glb(data: bytes, name: str, cap: FaceCap) -> None:
    if len(data) < 20 or data[:4] != b"glTF":
        raise MeshError(f"{name} is not a GLB file (it does not start with 'glTF')")
    _, length = struct.unpack("<II", data[4:12])
    if length > len(data):
        raise MeshError(
            f"{name}: the GLB header says {length:,} bytes but the file has {len(data):,}"
        )
    offset = 12
    while offset + 8 <= length:
        size, tag = struct.unpack("<I4s", data[offset : offset + 8])
        if offset + 8 + size > length:
            raise MeshError(
                f"{name}: a GLB chunk ({tag.decode('ascii', 'replace')!r}) claims {size:,} "
                f"bytes but only {length - offset - 8:,} follow"
            )
        if tag == b"JSON":
            try:
                doc = json.loads(data[offset + 8 : offset + 8 + size])
            except (ValueError, RecursionError) as exc:
                raise MeshError(f"{name}: the GLB's JSON chunk is not valid JSON ({exc})") from None
            cap.check(_gltf_triangles(doc), name)
        offset += 8 + size


def _gltf_triangles(doc: object) -> int:
    """Triangles a glTF document's meshes declare (index or position counts / 3)."""

    def items(value: object) -> list[dict[str, Any]]:
        return [x for x in value if isinstance(x, dict)] if isinstance(value, list) else []

    if not isinstance(doc, dict):
        return 0
    accessors = items(doc.get("accessors"))
    total = 0
    for mesh in items(doc.get("meshes")):
        for prim in items(mesh.get("primitives")):
            attrs = prim.get("attributes")
            index = prim.get("indices", attrs.get("POSITION") if isinstance(attrs, dict) else None)
            if isinstance(index, int) and 0 <= index < len(accessors):
                count = accessors[index].get("count", 0)
                total += count // 3 if isinstance(count, int) else 0
    return total


# ---------------------------------------------------------------------- 3MF
#: What zipfile and zlib raise on a corrupt archive.
_ZIP_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    OSError,
    EOFError,
    ValueError,
    NotImplementedError,
    struct.error,
)


def _inflate_3mf(data: bytes, name: str, cap: FaceCap) -> bytes:
    """A stored (uncompressed) copy of a 3MF zip, inflated within the limits.

    The total the zip directory declares is checked against ``max_inflated_bytes``
    before anything is inflated; each member is then inflated in chunks and stopped as
    soon as it passes its declared size (a lying directory) or the limit.
    """
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
    except _ZIP_ERRORS as exc:
        raise MeshError(f"{name} is not a zip archive, so not a 3MF file ({exc})") from None
    declared = sum(i.file_size for i in infos)
    limits.check(
        "max_inflated_bytes",
        declared,
        MeshError,
        f"{name} would inflate to {declared:,} bytes (refused before inflating)",
    )
    if not any(i.filename.lower().endswith(".model") for i in infos):
        raise MeshError(
            f"{name} has no 3D model part (a 3MF keeps its mesh in 3D/3dmodel.model; "
            f"this archive has {', '.join(i.filename for i in infos[:5]) or 'nothing'})"
        )
    out = io.BytesIO()
    total = triangles = 0
    with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED) as stored:
        for info in infos:
            if info.is_dir():
                continue
            chunks = []
            size = 0
            try:
                with archive.open(info) as fh:
                    while chunk := fh.read(INFLATE_CHUNK):
                        size += len(chunk)
                        total += len(chunk)
                        if size > info.file_size:
                            raise MeshError(
                                f"{name}: the 3MF part {info.filename!r} inflates past the "
                                f"{info.file_size:,} bytes it declares"
                            )
                        limits.check(
                            "max_inflated_bytes",
                            total,
                            MeshError,
                            f"{name} inflates to {total:,} bytes",
                        )
                        chunks.append(chunk)
            except _ZIP_ERRORS as exc:
                raise MeshError(
                    f"{name}: the 3MF archive is corrupt: its part {info.filename!r} does not "
                    f"match its declared size or checksum ({exc})"
                ) from None
            member = b"".join(chunks)
            if info.filename.lower().endswith((".model", ".rels", ".xml")) and _ENTITY.search(
                member
            ):
                raise MeshError(
                    f"{name}: the 3MF part {info.filename!r} declares XML entities "
                    f"(<!ENTITY>), which are refused: they can expand to gigabytes or read "
                    f"other files"
                )
            if info.filename.lower().endswith(".model"):
                triangles += member.count(b"<triangle ")
                cap.check(triangles, name)
            stored.writestr(info.filename, member)
    return out.getvalue()
