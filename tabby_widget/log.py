"""The operation log: versioned JSON records, saved designs, replay and code generation.

A record is a flat JSON object ``{"v": VERSION, "op": name, ...arguments}`` whose
arguments are already resolved (surface points as face + barycentric coordinates, elements
as their exact ``to_dict``), so replaying it runs the very same operation with the very
same numbers. A saved design is ``{"format": "tabby-design", "version": VERSION,
"surface": <where the mesh comes from>, "log": [records]}``.
"""

from __future__ import annotations

import ast
import base64
import binascii
import json
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import trimesh

from . import ops
from .decimate import target_faces
from .errors import LogError, TabbyError
from .limits import limits
from .ops import OPS as _OPS
from .ops import VERSION
from .provenance import file_sha256, sample_params
from .surface import Surface

if TYPE_CHECKING:
    from .design import Design

__all__ = ["FORMAT", "VERSION", "apply", "document", "read_document", "record", "to_code"]

FORMAT = "tabby-design"

#: op name -> the argument keys its record carries (read from the registry)
OPS: dict[str, tuple[str, ...]] = {name: tuple(a.key for a in op.args) for name, op in _OPS.items()}


def record(op: str, **args: Any) -> dict[str, Any]:
    """A normalised log record for ``op`` (see :func:`tabby_widget.ops.record`)."""
    return ops.record(op, **args)


def apply(design: Design, rec: Any) -> Any:
    """Run one record on a design (validating and normalising it first)."""
    return ops.replay(design, rec)


# ------------------------------------------------------------------ surfaces
#: dtypes an embedded mesh array may have
_DTYPES = {"vertices": ("<f8", "<f4"), "faces": ("<i8", "<i4", "<u4")}


def _pack(a: np.ndarray) -> dict[str, Any]:
    a = np.ascontiguousarray(a)
    return {
        "dtype": a.dtype.str,
        "shape": list(a.shape),
        "data": base64.b64encode(zlib.compress(a.tobytes(), 6)).decode("ascii"),
    }


def _unpack(d: Any, what: str) -> np.ndarray:
    """An embedded array, checked (dtype, shape, size) before it is inflated."""
    where = f"the embedded mesh's {what}"
    if not isinstance(d, dict) or not {"dtype", "shape", "data"} <= set(d):
        raise LogError(f"{where} must be an object with 'dtype', 'shape' and 'data'")
    dtype, shape, data = d["dtype"], d["shape"], d["data"]
    if not isinstance(dtype, str) or dtype not in _DTYPES[what]:
        raise LogError(f"{where} must have dtype {' or '.join(_DTYPES[what])}, got {dtype!r:.20}")
    ok = isinstance(shape, list) and len(shape) == 2 and shape[1:] == [3]
    if not ok or isinstance(shape[0], bool) or not isinstance(shape[0], int) or shape[0] < 1:
        raise LogError(f"{where} must have shape [n, 3], got {shape!r:.40}")
    if what == "faces":
        limits.check("max_faces", shape[0], LogError, f"the embedded mesh has {shape[0]:,} faces")
    size = shape[0] * 3 * np.dtype(dtype).itemsize
    limits.check(
        "max_inflated_bytes", size, LogError, f"the embedded mesh's {what} take {size:,} bytes"
    )
    if not isinstance(data, str):
        raise LogError(f"{where} must be base64 text")
    try:
        raw = zlib.decompressobj().decompress(base64.b64decode(data, validate=True), size + 1)
    except (binascii.Error, ValueError, zlib.error) as exc:
        raise LogError(f"{where} are corrupt ({exc})") from None
    if len(raw) != size:
        raise LogError(f"{where} hold {len(raw):,} bytes, not the {size:,} their shape needs")
    return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape[0], 3).copy()


def surface_record(surface: Surface, base: Path | None = None) -> dict[str, Any]:
    """Where a surface comes from: a sample by name, a file by path and hash, or the mesh.

    A file is named only while it still holds the bytes the surface was read from;
    otherwise (and for any mesh not made by :mod:`tabby_widget.samples` unchanged) the
    mesh itself is embedded, so a saved design always replays on the surface it was made on.
    """
    src = surface.source
    if "sample" in src:
        return {"sample": src["sample"], "params": dict(src.get("params", {}))}
    path = src.get("path")
    if path is not None and Path(path).is_file() and file_sha256(Path(path)) == src.get("sha256"):
        p = Path(path).resolve()
        shown = str(p)
        if base is not None and p.is_relative_to(Path(base).resolve()):
            shown = p.relative_to(Path(base).resolve()).as_posix()
        rec = {"path": shown, "sha256": src["sha256"]}
        if src.get("decimate") is not None:  # simplified as it loaded: replayed the same way
            rec["decimate"] = int(src["decimate"])
        return rec
    return {
        "mesh": {
            "vertices": _pack(surface.vertices.astype(np.float64)),
            "faces": _pack(surface.faces.astype(np.int64)),
        },
        "name": surface.name,
    }


def surface_from_record(d: Any, base: Path | None = None) -> Surface:
    """The surface a design document names (every entry checked; :class:`LogError`)."""
    from . import samples

    if not isinstance(d, dict):
        raise LogError("the design's 'surface' entry must be an object")
    try:
        if "sample" in d:
            name, params = sample_params(d["sample"], d.get("params", {}))
            return Surface(samples.get(name, **params))
        if "path" in d:
            return _surface_file(d, base)
        if "mesh" in d:
            mesh = d["mesh"]
            if not isinstance(mesh, dict):
                raise LogError("the design's embedded 'mesh' must be an object")
            missing = [k for k in ("vertices", "faces") if k not in mesh]
            if missing:
                raise LogError(f"the design's embedded mesh lacks {', '.join(missing)}")
            v, f = _unpack(mesh["vertices"], "vertices"), _unpack(mesh["faces"], "faces")
            name = d.get("name", "mesh")
            name = name if isinstance(name, str) else "mesh"
            return Surface(trimesh.Trimesh(v, f, process=False), name=name[:200])
    except LogError:
        raise
    except TabbyError as exc:
        raise LogError(f"the design's surface cannot be made: {exc}") from None
    raise LogError("the design's 'surface' entry names no sample, file or mesh")


def _surface_file(d: dict[str, Any], base: Path | None) -> Surface:
    path, sha = d["path"], d.get("sha256")
    if not isinstance(path, str) or not path:
        raise LogError(f"the design's surface path must be a file name, got {path!r:.40}")
    if sha is not None and not isinstance(sha, str):
        raise LogError("the design's surface sha256 must be a hex string")
    p = Path(path)
    if not p.is_absolute() and base is not None:
        p = Path(base) / p
    if p.is_dir():
        raise LogError(f"the design's mesh file {p} is a folder, not a mesh file")
    if not p.is_file():
        raise LogError(f"the design's mesh file {p} is missing")
    if sha is not None and file_sha256(p) != sha:
        raise LogError(f"the design's mesh file {p} has changed since the design was saved")
    return Surface.load(p, decimate=d.get("decimate"))


# ------------------------------------------------------------------ documents
def document(
    surface: Surface, records: list[dict[str, Any]], base: Path | None = None
) -> dict[str, Any]:
    """A saved-design document."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "surface": surface_record(surface, base),
        "log": [dict(r) for r in records],
    }


def parse(text: str | bytes, name: str = "the design") -> Any:
    """JSON text as data, within ``limits.max_file_bytes`` and ``limits.max_json_depth``."""
    limits.check("max_file_bytes", len(text), LogError, f"{name} is {len(text):,} bytes")
    try:
        doc = json.loads(text)
    except RecursionError:
        raise LogError(
            f"{name} is nested too deeply to read (over {limits.max_json_depth} levels)"
        ) from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise LogError(f"{name} is not a saved design (not JSON: {exc})") from None
    depth = _depth(doc)
    if depth > limits.max_json_depth:
        raise LogError(
            f"{name} is nested {depth} levels deep, over the limit of {limits.max_json_depth} "
            "(raise it with tabby_widget.limits.max_json_depth = N)"
        )
    return doc


def _depth(doc: Any) -> int:
    """How deeply JSON data nests (iteratively: no recursion limit)."""
    deepest, stack = 0, [(doc, 0)]
    while stack:
        value, d = stack.pop()
        deepest = max(deepest, d)
        if d > limits.max_json_depth:
            break
        if isinstance(value, dict):
            stack.extend((v, d + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, d + 1) for v in value)
    return deepest


def read_document(doc: Any, base: Path | None = None) -> tuple[Surface, list[dict[str, Any]]]:
    """Validate a design document; returns its surface and records."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise LogError("this is not a tabby design (no 'format': 'tabby-design')")
    version = doc.get("version")
    if isinstance(version, bool) or version != VERSION:
        raise LogError(
            f"this design has schema version {version!r:.20}; this tabby_widget reads {VERSION}"
        )
    records = doc.get("log")
    if not isinstance(records, list):
        raise LogError("the design has no 'log' list")
    limits.check(
        "max_log_records", len(records), LogError, f"the design has {len(records):,} operations"
    )
    for i, rec in enumerate(records):
        if not isinstance(rec, dict):
            raise LogError(
                f"operation {i + 1} of the log is not a JSON object (got {type(rec).__name__})"
            )
    return surface_from_record(doc.get("surface"), base), records


# ------------------------------------------------------------------ code
#: Names generated code may use: the package and the two variables it defines.
NAMES = frozenset({"tw", "design", "surface"})


def _surface_code(rec: dict[str, Any]) -> str:
    if "sample" in rec:
        name, params = sample_params(rec["sample"], rec.get("params", {}))
        args = "".join(f", {k}={v!r}" for k, v in params.items())  # names from the signature
        return f"tw.Surface(tw.samples.get({name!r}{args}))"
    if "path" in rec:
        if rec.get("decimate") is not None:
            n = target_faces(rec["decimate"])  # a checked int, printed as one
            return f"tw.Surface.load({str(rec['path'])!r}, decimate={n!r})"
        return f"tw.Surface.load({str(rec['path'])!r})"
    literal = ops.plain(rec, "the surface", LogError)
    return f"tw.log.surface_from_record({literal!r})"


def to_code(surface: Surface, records: list[dict[str, Any]]) -> str:
    """Python source that replays ``records`` on ``surface``.

    Every line is built from validated values (see :mod:`tabby_widget.ops`), and the
    result is checked to parse and to use no name but ``tw``, ``design`` and ``surface``.
    A mesh that is neither a sample nor an unchanged file is embedded as data.
    """
    lines = [
        "import tabby_widget as tw",
        "",
        f"surface = {_surface_code(surface_record(surface))}",
        "design = tw.Design(surface)",
    ]
    lines += [ops.code(rec) for rec in records]
    source = "\n".join(lines) + "\n"
    check_code(source)
    return source


def check_code(source: str) -> None:
    """Raise :class:`LogError` unless ``source`` parses and names nothing but :data:`NAMES`.

    A last guard behind the field printers: imports other than ``tabby_widget as tw``,
    and any other name (``os``, ``exec``, ``__import__``), are refused.
    """
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        raise LogError(f"generated code does not parse: {exc}") from None
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [(a.name, a.asname) for a in node.names]
            if isinstance(node, ast.ImportFrom) or names != [("tabby_widget", "tw")]:
                raise LogError("generated code may import only tabby_widget as tw")
        elif isinstance(node, ast.Name) and node.id not in NAMES:
            raise LogError(f"generated code uses the name {node.id!r}")
        elif isinstance(node, ast.Attribute) and node.attr.startswith("_"):
            raise LogError(f"generated code uses the private name {node.attr!r}")
