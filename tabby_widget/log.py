"""The operation log: versioned JSON records, saved designs, replay and code generation.

A record is a flat JSON object ``{"v": VERSION, "op": name, ...arguments}`` whose
arguments are already resolved (surface points as face + barycentric coordinates, elements
as their exact ``to_dict``), so replaying it runs the very same operation with the very
same numbers. A saved design is ``{"format": "tabby-design", "version": VERSION,
"surface": <where the mesh comes from>, "log": [records]}``.
"""

from __future__ import annotations

import base64
import hashlib
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import trimesh

from .elements import Element
from .errors import LogError
from .surface import Surface, SurfacePoint

if TYPE_CHECKING:
    from .design import Design

#: Schema version of records and design documents.
VERSION = 1
FORMAT = "tabby-design"

#: op name -> the argument keys its record carries
OPS: dict[str, tuple[str, ...]] = {
    "place": ("element", "at", "rotation", "scale"),
    "paste": ("at", "rotation", "scale"),
    "move": ("id", "to", "rotation", "scale"),
    "remove": ("id",),
    "select": ("id",),
    "texture": ("kind",),
    "undo": (),
    "redo": (),
    "select_region": ("at",),
    "grow_region": ("rings",),
    "shrink_region": ("rings",),
    "paint_region": ("faces", "erase"),
    "accept": ("index", "key"),
    "reject": ("key",),
    "update_pattern": ("index", "changes"),
}


def record(op: str, **args: Any) -> dict[str, Any]:
    """A log record for ``op`` with its resolved arguments."""
    return {"v": VERSION, "op": op, **args}


def _sp(d: Any, what: str) -> SurfacePoint:
    if not isinstance(d, dict) or "face" not in d or "bary" not in d:
        raise LogError(f"{what} must be {{'face': int, 'bary': [b0, b1, b2]}}, got {d!r}")
    return SurfacePoint.from_dict(d)


def apply(design: Design, rec: Any) -> Any:
    """Run one record on a design (validating its shape first)."""
    if not isinstance(rec, dict):
        raise LogError(f"a log record must be a JSON object, got {type(rec).__name__}")
    if rec.get("v", VERSION) != VERSION:
        raise LogError(f"log record version {rec.get('v')!r} is not supported (this is {VERSION})")
    op = rec.get("op")
    if op not in OPS:
        raise LogError(f"unknown operation {op!r} in the log; known: {', '.join(OPS)}")
    missing = [k for k in OPS[op] if k not in rec]
    if missing:
        raise LogError(f"the {op!r} record lacks {', '.join(missing)}")
    if op == "place":
        return design.place(
            Element.from_dict(rec["element"]),
            _sp(rec["at"], "at"),
            rotation=rec["rotation"],
            scale=rec["scale"],
        )
    if op == "paste":
        return design.paste(_sp(rec["at"], "at"), rotation=rec["rotation"], scale=rec["scale"])
    if op == "move":
        return design.move(
            rec["id"], _sp(rec["to"], "to"), rotation=rec["rotation"], scale=rec["scale"]
        )
    if op == "remove":
        return design.remove(rec["id"])
    if op == "select":
        return design.select(rec["id"])
    if op == "texture":
        params = {k: v for k, v in rec.items() if k not in ("v", "op", "kind", "min_gap")}
        return design.texture(rec["kind"], min_gap=rec.get("min_gap"), **params)
    if op == "undo":
        return design.undo()
    if op == "redo":
        return design.redo()
    if op == "select_region":
        return design.select_region(_sp(rec["at"], "at"), method=rec.get("method"))
    if op == "grow_region":
        return design.grow_region(rec["rings"])
    if op == "shrink_region":
        return design.shrink_region(rec["rings"])
    if op == "paint_region":
        return design.paint_region(rec["faces"], erase=rec["erase"])
    if op == "accept":
        found = design.suggestions
        i = rec["index"]
        if not (isinstance(i, int) and 0 <= i < len(found)) or found[i].key != rec["key"]:
            raise LogError(
                f"the suggestion accepted then ({rec['key']!r}) is not offered now; "
                "the design was saved by a different version"
            )
        return design.accept(i)
    if op == "reject":
        found = design.suggestions
        i = rec.get("index", 0)
        if not (isinstance(i, int) and 0 <= i < len(found)) or found[i].key != rec["key"]:
            raise LogError(f"the suggestion rejected then ({rec['key']!r}) is not offered now")
        return design.reject(i)
    return design.update_pattern(rec["index"], **decode_changes(rec["changes"]))


def decode_changes(changes: Any) -> dict[str, Any]:
    """Pattern changes from a log record (elements and regions back to objects)."""
    from .regions import Region

    if not isinstance(changes, dict):
        raise LogError("pattern changes must be a JSON object")
    out = dict(changes)
    if "element" in out:
        out["element"] = Element.from_dict(out["element"])
    if "region" in out:
        out["region"] = Region.from_dict(out["region"])
    return out


# ------------------------------------------------------------------ surfaces
def _pack(a: np.ndarray) -> dict[str, Any]:
    a = np.ascontiguousarray(a)
    return {
        "dtype": a.dtype.str,
        "shape": list(a.shape),
        "data": base64.b64encode(zlib.compress(a.tobytes(), 6)).decode("ascii"),
    }


def _unpack(d: dict[str, Any]) -> np.ndarray:
    try:
        raw = zlib.decompress(base64.b64decode(d["data"]))
        return np.frombuffer(raw, dtype=np.dtype(d["dtype"])).reshape(d["shape"]).copy()
    except Exception as exc:
        raise LogError(f"the embedded mesh is corrupt: {exc}") from exc


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def surface_record(surface: Surface, base: Path | None = None) -> dict[str, Any]:
    """Where a surface comes from: a sample by name, a file by path and hash, or the mesh."""
    src = surface.source
    if "sample" in src:
        return {"sample": src["sample"], "params": dict(src.get("params", {}))}
    if "path" in src and Path(src["path"]).is_file():
        p = Path(src["path"]).resolve()
        shown = str(p)
        if base is not None and p.is_relative_to(Path(base).resolve()):
            shown = str(p.relative_to(Path(base).resolve()))
        return {"path": shown, "sha256": _sha256(p)}
    return {
        "mesh": {
            "vertices": _pack(surface.vertices.astype(np.float64)),
            "faces": _pack(surface.faces.astype(np.int64)),
        },
        "name": surface.name,
    }


def surface_from_record(d: Any, base: Path | None = None) -> Surface:
    """The surface a design document names."""
    from . import samples

    if not isinstance(d, dict):
        raise LogError("the design's 'surface' entry must be an object")
    if "sample" in d:
        name = d["sample"]
        if name not in samples.names():
            raise LogError(f"unknown sample {name!r}; known: {', '.join(samples.names())}")
        return Surface(samples.get(name, **d.get("params", {})))
    if "path" in d:
        p = Path(d["path"])
        if not p.is_absolute() and base is not None:
            p = Path(base) / p
        if not p.is_file():
            raise LogError(f"the design's mesh file {p} is missing")
        if "sha256" in d and _sha256(p) != d["sha256"]:
            raise LogError(f"the design's mesh file {p} has changed since the design was saved")
        return Surface.load(p)
    if "mesh" in d:
        v = _unpack(d["mesh"]["vertices"])
        f = _unpack(d["mesh"]["faces"])
        return Surface(trimesh.Trimesh(v, f, process=False), name=d.get("name", "mesh"))
    raise LogError("the design's 'surface' entry names no sample, file or mesh")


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


def read_document(doc: Any, base: Path | None = None) -> tuple[Surface, list[dict[str, Any]]]:
    """Validate a design document; returns its surface and records."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise LogError("this is not a tabby design (no 'format': 'tabby-design')")
    if doc.get("version") != VERSION:
        raise LogError(
            f"this design has schema version {doc.get('version')!r}; this tabby_widget reads {VERSION}"
        )
    records = doc.get("log")
    if not isinstance(records, list):
        raise LogError("the design has no 'log' list")
    return surface_from_record(doc.get("surface"), base), records


# ------------------------------------------------------------------ code
def _element_code(d: dict[str, Any]) -> str:
    kind = d.get("kind")
    presets = {"circle", "rectangle", "polygon", "star"}
    if kind in presets:
        args = ", ".join(f"{k}={v!r}" for k, v in d.items() if k != "kind")
        return f"tw.Element.{kind}({args})"
    return f"tw.Element.from_dict({d!r})"


def _change_code(key: str, value: Any) -> str:
    if key == "element":
        return _element_code(value)
    if key == "region":
        return f"tw.Region.from_dict({value!r})"
    return repr(value)


def _sp_code(d: dict[str, Any]) -> str:
    return f"tw.SurfacePoint({d['face']}, {tuple(d['bary'])!r})"


def _surface_code(src: dict[str, Any]) -> str:
    if "sample" in src:
        params = "".join(f", {k}={v!r}" for k, v in src.get("params", {}).items())
        return f"tw.Surface(tw.samples.get({src['sample']!r}{params}))"
    if "path" in src:
        return f"tw.Surface.load({src['path']!r})"
    return "tw.Surface(mesh)  # the design's mesh: load it as `mesh` first"


def to_code(surface: Surface, records: list[dict[str, Any]]) -> str:
    """Python source that replays ``records`` on ``surface``."""
    lines = [
        "import tabby_widget as tw",
        "",
        f"surface = {_surface_code(surface.source)}",
        "design = tw.Design(surface)",
    ]
    for rec in records:
        op = rec["op"]
        if op == "place":
            lines.append(
                f"design.place({_element_code(rec['element'])}, at={_sp_code(rec['at'])}, "
                f"rotation={rec['rotation']!r}, scale={rec['scale']!r})"
            )
        elif op == "paste":
            lines.append(
                f"design.paste(at={_sp_code(rec['at'])}, rotation={rec['rotation']!r}, "
                f"scale={rec['scale']!r})"
            )
        elif op == "move":
            lines.append(
                f"design.move({rec['id']!r}, to={_sp_code(rec['to'])}, "
                f"rotation={rec['rotation']!r}, scale={rec['scale']!r})"
            )
        elif op in ("remove", "select"):
            lines.append(f"design.{op}({rec['id']!r})")
        elif op == "texture":
            params = {k: v for k, v in rec.items() if k not in ("v", "op", "kind")}
            args = "".join(f", {k}={v!r}" for k, v in params.items())
            lines.append(f"design.texture({rec['kind']!r}{args})")
        elif op in ("undo", "redo"):
            lines.append(f"design.{op}()")
        elif op == "reject":
            lines.append(f"design.reject({rec.get('index', 0)!r})  # {rec['key']}")
        elif op == "select_region":
            method = "" if rec.get("method") is None else f", method={rec['method']!r}"
            lines.append(f"design.select_region({_sp_code(rec['at'])}{method})")
        elif op in ("grow_region", "shrink_region"):
            lines.append(f"design.{op}({rec['rings']!r})")
        elif op == "paint_region":
            lines.append(f"design.paint_region({rec['faces']!r}, erase={rec['erase']!r})")
        elif op == "accept":
            lines.append(f"design.accept({rec['index']!r})  # {rec['key']}")
        elif op == "update_pattern":
            args = "".join(f", {k}={_change_code(k, v)}" for k, v in rec["changes"].items())
            lines.append(f"design.update_pattern({rec['index']!r}{args})")
    return "\n".join(lines) + "\n"
