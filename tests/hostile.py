"""A deterministic corpus of hostile input files (meshes and SVGs) for the loaders.

Each :class:`Hostile` case writes one small file (or directory, or link) into a folder
and says which :class:`~tabby_widget.TabbyError` subclass the loader must raise and what
its message must name (a regular expression). A few cases lower a limit (``limits``) so
that a small file stands in for a huge one: the check is the same, the file is not.
Cases with ``error=None`` are hostile-looking but valid and must load.

``python tests/hostile.py DIR`` writes the corpus into ``DIR`` for a look by hand;
``python tests/hostile.py --fuzz N [SEED]`` loads ``N`` damaged copies of every valid file
of every format (a longer run of the mutation test) and counts what escapes.
"""

from __future__ import annotations

import io
import json
import os
import struct
import sys
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

import tabby_widget as tw


@dataclass(frozen=True)
class Hostile:
    """One hostile input: how to make it and how the loader must refuse it."""

    name: str
    filename: str
    make: Callable[[Path], object]  # writes ``filename`` (a file, a directory or a link)
    match: str  # regular expression the message must match (re.search, case-insensitive)
    error: type[tw.TabbyError] | None = tw.MeshError
    limits: dict[str, int] = field(default_factory=dict)

    @property
    def kind(self) -> str:
        return "svg" if self.filename.endswith(".svg") else "mesh"

    def build(self, folder: Path) -> Path:
        """Write the input into ``folder``; returns its path."""
        self.make(folder / self.filename)
        return folder / self.filename

    def load(self, path: Path) -> Any:
        """Run the loader the case targets (under its limits)."""
        with tw.limits.override(**self.limits):
            if self.kind == "svg":
                return tw.Element.from_svg(path, size=10.0)
            return tw.Surface.load(path)


# ---------------------------------------------------------------------- building blocks
def _box() -> trimesh.Trimesh:
    return trimesh.creation.box((10.0, 10.0, 10.0))


def _bytes(data: bytes) -> Callable[[Path], object]:
    return lambda p: p.write_bytes(data)


def _text(text: str) -> Callable[[Path], object]:
    return lambda p: p.write_text(text, encoding="utf-8")


def _binary_stl(count: int, triangles: int, fill: bytes | None = None) -> bytes:
    """A binary STL whose header says ``count`` triangles and which holds ``triangles``."""
    box = _box()
    tris = np.resize(box.triangles.astype("<f4"), (triangles, 3, 3))
    body = b"".join(
        struct.pack("<3f", 0, 0, 0) + t.tobytes() + b"\x00\x00" for t in tris.reshape(-1, 3, 3)
    )
    if fill is not None:
        body = b"".join(
            struct.pack("<3f", 0, 0, 0) + fill * 9 + b"\x00\x00" for _ in range(triangles)
        )
    return b"tabby hostile".ljust(80, b" ") + struct.pack("<I", count) + body


def _ascii_stl(triangles: np.ndarray, tail: str = "endsolid x\n") -> str:
    rows = ["solid x"]
    for t in triangles:
        rows += ["facet normal 0 0 0", "outer loop"]
        rows += [f"vertex {x} {y} {z}" for x, y, z in t]
        rows += ["endloop", "endfacet"]
    return "\n".join(rows) + "\n" + tail


def _obj(vertices: list[str], faces: list[str]) -> str:
    return "".join(f"v {v}\n" for v in vertices) + "".join(f"f {f}\n" for f in faces)


_CUBE_V = ["0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 1", "1 0 1", "1 1 1", "0 1 1"]
_CUBE_F = [
    [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
    [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
]  # fmt: skip


def _ply(n_vertices: int, n_faces: int, faces: list[list[int]] | None = None) -> str:
    faces = _CUBE_F if faces is None else faces
    head = (
        "ply\nformat ascii 1.0\n"
        f"element vertex {n_vertices}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {n_faces}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    return (
        head + "".join(v + "\n" for v in _CUBE_V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)
    )


def _off(n_vertices: int, n_faces: int, faces: list[list[int]] | None = None) -> str:
    faces = _CUBE_F if faces is None else faces
    return (
        f"OFF\n{n_vertices} {n_faces} 0\n"
        + "".join(v + "\n" for v in _CUBE_V)
        + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)
    )


_MODEL_HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n'
_MODEL_NS = 'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02"'


def _model_xml(entity: str = "", name: str = "part") -> str:
    verts = "".join(f'<vertex x="{x}" y="{y}" z="{z}"/>' for x, y, z in _box().vertices)
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in _box().faces)
    return (
        _MODEL_HEAD + entity + f'<model unit="millimeter" {_MODEL_NS}>'
        f'<metadata name="Title">{name}</metadata>'
        f'<resources><object id="1" type="model"><mesh><vertices>{verts}</vertices>'
        f"<triangles>{tris}</triangles></mesh></object></resources>"
        '<build><item objectid="1"/></build></model>'
    )


_RELS = (
    _MODEL_HEAD + '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/'
    'relationships"><Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>'
)


def _zip(members: dict[str, bytes | str]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for arcname, data in members.items():
            info = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return buf.getvalue()


def _3mf(model: str | bytes, extra: dict[str, bytes | str] | None = None) -> bytes:
    return _zip({"_rels/.rels": _RELS, "3D/3dmodel.model": model, **(extra or {})})


def _lying_3mf(real: int, declared: int) -> bytes:
    """A 3MF whose model member inflates to ``real`` bytes but declares ``declared``."""
    payload = _model_xml().encode() + b" " * (real - len(_model_xml()))
    data = bytearray(_3mf(payload))
    size = struct.pack("<I", real)
    lie = struct.pack("<I", declared)
    # the uncompressed size sits in the local header (offset 22) and the central
    # directory entry (offset 24) of the member; replace every copy of it
    count = data.count(size)
    assert count >= 2, "the member's size must appear in both headers"
    return bytes(data.replace(size, lie))


def _corrupt_member(archive: bytes) -> bytes:
    """``archive`` with the compressed bytes of its model member overwritten."""
    data = bytearray(archive)
    with zipfile.ZipFile(io.BytesIO(archive)) as z:
        info = z.getinfo("3D/3dmodel.model")
    start = info.header_offset + 30 + len(info.filename.encode())
    data[start : start + 16] = b"\xff" * 16
    return bytes(data)


def _glb(json_chunk: bytes, bin_chunk: bytes = b"", json_length: int | None = None) -> bytes:
    length = len(json_chunk) if json_length is None else json_length
    chunks = struct.pack("<I4s", length, b"JSON") + json_chunk
    if bin_chunk:
        chunks += struct.pack("<I4s", len(bin_chunk), b"BIN\x00") + bin_chunk
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _gltf(p: Path, uri: str | None = None, write_buffers: bool = True) -> None:
    """A glTF of the box beside its buffers; ``uri`` replaces the first buffer's name."""
    files = trimesh.exchange.gltf.export_gltf(_box())
    doc = json.loads(files.pop("model.gltf"))
    if uri is not None:
        doc["buffers"][0]["uri"] = uri
    p.write_text(json.dumps(doc))
    if write_buffers:
        for name, data in files.items():
            (p.parent / name).write_bytes(data)


def _gltf_dir_buffer(p: Path) -> None:
    _gltf(p, uri="buffers")
    (p.parent / "buffers").mkdir()


def _binary_ply_header(vertices: int) -> bytes:
    return (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 12\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode() + b"\x00" * 400


def _fuzzed(seed: int, per_file: int, index: int, suffix: str) -> bytes:
    """Input ``index`` of :func:`mutations` (a crash the fuzzer found, kept as a case)."""
    found, data = mutations(seed, per_file)[index]
    assert found == suffix
    return data


def _directory(p: Path) -> None:
    p.mkdir()
    (p / "inside.txt").write_text("not a mesh")


def _symlink_loop(p: Path) -> None:
    other = p.with_name("loop_b" + p.suffix)
    other.symlink_to(p.name)
    p.symlink_to(other.name)


def _svg(body: str, head: str = "", view: str = 'viewBox="0 0 20 20"') -> str:
    return f'{head}<svg xmlns="http://www.w3.org/2000/svg" {view}>{body}</svg>'


_LAUGHS = (
    '<?xml version="1.0"?>\n<!DOCTYPE svg [\n<!ENTITY lol "lol">\n'
    + "".join(
        f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">\n'
        for i in range(1, 10)
    )
    + "]>\n"
)
_XXE = '<?xml version="1.0"?>\n<!DOCTYPE svg [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n'


def _long_path(commands: int) -> str:
    steps = " ".join(f"l 1 {1 if i % 2 else -1}" for i in range(commands))
    return _svg(f'<path d="M0 0 {steps} z"/>', view="")


# ---------------------------------------------------------------------- the corpus
def corpus() -> list[Hostile]:
    """Every hostile case, in a fixed order."""
    box = _box()
    tri = box.triangles
    nan_tri = tri.copy()
    nan_tri[3, 1, 2] = np.nan
    cases = [
        # ---- STL
        Hostile("stl-zero-bytes", "zero.stl", _bytes(b""), r"is empty \(0 bytes\)"),
        Hostile(
            "stl-ascii-truncated",
            "cut.stl",
            _text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n"),
            r"ASCII STL.*(truncated|vertex|malformed)",
        ),
        Hostile("stl-ascii-no-facets", "words.stl", _text("solid x\nhello world\n"), r"ASCII STL"),
        Hostile(
            "stl-ascii-nan",
            "nan_ascii.stl",
            _text(_ascii_stl(nan_tri)),
            r"NaN or infinite",
        ),
        Hostile(
            "stl-binary-truncated",
            "truncated.stl",
            _bytes(_binary_stl(1000, 1000)[:20_000]),
            r"truncated: its header promises 1,000 triangles \(50,084 bytes\) but the file "
            r"has 20,000 bytes",
        ),
        Hostile(
            "stl-binary-count-too-high",
            "lies_high.stl",
            _bytes(_binary_stl(4_000_000_000, 12)),
            r"header promises 4,000,000,000 triangles",
        ),
        Hostile(
            "stl-binary-count-too-low",
            "lies_low.stl",
            _bytes(_binary_stl(2, 12)),
            r"header says 2 triangles \(184 bytes\) but the file has 684 bytes",
        ),
        Hostile(
            "stl-binary-header-only",
            "header_only.stl",
            _bytes(_binary_stl(0, 0)),
            r"no triangles \(its header count is 0\)",
        ),
        Hostile(
            "stl-binary-short-header", "short.stl", _bytes(b"\x00" * 40), r"(shorter|too short)"
        ),
        Hostile(
            "stl-binary-nan",
            "nan.stl",
            _bytes(_binary_stl(12, 12, fill=b"\x00\x00\xc0\x7f")),
            r"NaN or infinite",
        ),
        Hostile(
            "stl-binary-garbage",
            "garbage.stl",
            _bytes(
                bytes(np.random.default_rng(7).integers(0, 256, 684, dtype=np.uint8)[:80])
                + struct.pack("<I", 12)
                + bytes(np.random.default_rng(8).integers(0, 256, 600, dtype=np.uint8))
            ),
            r"NaN or infinite|coordinates as large as",
        ),
        Hostile(
            "stl-over-face-limit",
            "many.stl",
            _bytes(_binary_stl(12, 12)),
            r"12 triangles, over the limit of 10 .*max_faces",
            limits={"max_faces": 10},
        ),
        Hostile(
            "stl-ascii-over-face-limit",
            "many_ascii.stl",
            _text(_ascii_stl(tri)),
            r"12 triangles, over the limit of 10 .*max_faces",
            limits={"max_faces": 10},
        ),
        Hostile(
            "stl-over-file-limit",
            "big.stl",
            _bytes(_binary_stl(12, 12)),
            r"684 bytes, over the limit of 100 .*max_file_bytes",
            limits={"max_file_bytes": 100},
        ),
        # ---- OBJ
        Hostile(
            "obj-index-out-of-range",
            "range.obj",
            _text(_obj(_CUBE_V[:3], ["1 2 9"])),
            r"vertex 9.*(only|has) 3 vertices|missing vertices",
        ),
        Hostile(
            "obj-negative-index-out-of-range",
            "negative.obj",
            _text(_obj(_CUBE_V[:3], ["-1 -2 -9"])),
            r"vertex -9.*(only|has) 3 vertices|missing vertices",
        ),
        Hostile(
            "obj-nan-index",
            "nan_index.obj",
            _text(_obj(_CUBE_V[:3], ["nan nan nan"])),
            r"face index|not a whole number|could not be read",
        ),
        Hostile(
            "obj-nan-vertex",
            "nan_vertex.obj",
            _text(
                _obj(["nan 0 0", *_CUBE_V[1:]], [" ".join(str(i + 1) for i in f) for f in _CUBE_F])
            ),
            r"NaN or infinite",
        ),
        Hostile(
            "obj-2d-vertices",
            "flat.obj",
            _text(
                _obj(
                    [" ".join(v.split()[:2]) for v in _CUBE_V],
                    [" ".join(str(i + 1) for i in f) for f in _CUBE_F],
                )
            ),
            r"not a triangle mesh in 3D: its vertices have shape \(8, 2\)",
        ),
        Hostile("obj-no-faces", "points.obj", _text(_obj(_CUBE_V, [])), r"no triangles"),
        Hostile(
            "obj-over-face-limit",
            "many.obj",
            _text(_obj(_CUBE_V, [" ".join(str(i + 1) for i in f) for f in _CUBE_F])),
            r"12 triangles, over the limit of 10 .*max_faces",
            limits={"max_faces": 10},
        ),
        # ---- PLY
        Hostile(
            "ply-vertex-count-too-high",
            "vcount.ply",
            _text(_ply(100, 12)),
            r"PLY.*(header|promises).*100 vertices",
        ),
        Hostile(
            "ply-face-count-too-high",
            "fcount.ply",
            _text(_ply(8, 500)),
            r"PLY.*(header|promises).*500 faces",
        ),
        Hostile(
            "ply-face-index-out-of-range",
            "findex.ply",
            _text(_ply(8, 12, [*_CUBE_F[:-1], [3, 4, 70]])),
            r"vertex 70.*8 vertices|missing vertices",
        ),
        Hostile(
            "ply-binary-truncated",
            "bin.ply",
            lambda p: p.write_bytes(trimesh.exchange.ply.export_ply(box, encoding="binary")[:-50]),
            r"PLY.*(truncated|ends early|promises)",
        ),
        Hostile(
            "ply-binary-count-huge",
            "huge.ply",
            _bytes(_binary_ply_header(4_000_000_000)),
            r"the binary PLY is truncated: its header promises 4,000,000,000 vertices, 12 "
            r"faces \(at least 48,000,000,156 bytes\) but 400 bytes follow it",
        ),
        # ---- OFF
        Hostile(
            "off-vertex-count-too-high",
            "vcount.off",
            _text(_off(100, 12)),
            r"OFF.*(header|promises).*100 vertices",
        ),
        Hostile(
            "off-face-index-out-of-range",
            "findex.off",
            _text(_off(8, 12, [*_CUBE_F[:-1], [3, 4, 70]])),
            r"vertex 70.*8 vertices|face index outside the range of its vertices",
        ),
        Hostile(
            "off-damaged-leaves-shared-edges",  # found by the fuzzer: seed 8, input 1589
            "damaged.off",
            lambda p: p.write_bytes(_fuzzed(8, 300, 1589, ".off")),
            r"1 edges are still shared by more than two triangles after splitting its bodies "
            r"apart, at \(2\.73, -2\.73, 0\.00\)",
        ),
        Hostile("off-bad-header", "header.off", _text("OFX\n8 12 0\n"), r"OFF"),
        # ---- 3MF
        Hostile(
            "3mf-zip-bomb",
            "bomb.3mf",
            _bytes(_3mf(_model_xml().encode() + b" " * 3_000_000)),
            r"inflates? to 3,00\d,\d{3} bytes.*over the limit of 1,000,000 .*max_inflated_bytes",
            limits={"max_inflated_bytes": 1_000_000},
        ),
        Hostile(
            "3mf-lying-member-size",
            "lying.3mf",
            _bytes(_lying_3mf(real=3_000_000, declared=10_000)),
            r"3MF.*(declares|larger than|corrupt|CRC)",
            limits={"max_inflated_bytes": 1_000_000},
        ),
        Hostile(
            "3mf-missing-model",
            "nomodel.3mf",
            _bytes(_zip({"_rels/.rels": _RELS, "readme.txt": "hello"})),
            r"no 3D model",
        ),
        Hostile(
            "3mf-corrupt-deflate-stream",
            "deflate.3mf",
            _bytes(_corrupt_member(_3mf(_model_xml()))),
            r"the 3MF archive is corrupt: its part '3D/3dmodel\.model'",
        ),
        Hostile("3mf-not-a-zip", "notzip.3mf", _bytes(b"PK\x03\x04garbage" * 10), r"not a zip"),
        Hostile(
            "3mf-entity-expansion",
            "laughs.3mf",
            _bytes(_3mf(_model_xml(entity=_LAUGHS.split("\n", 1)[1].replace("svg", "model")))),
            r"entit",
        ),
        Hostile(
            "3mf-members-add-up-over-limit",
            "members.3mf",
            _bytes(_3mf(_model_xml(), {f"Metadata/{i}.txt": "x" * 100 for i in range(60)})),
            r"inflates? to \d,\d{3} bytes.*over the limit of 5,000 .*max_inflated_bytes",
            limits={"max_inflated_bytes": 5_000},
        ),
        Hostile(
            "3mf-over-face-limit",
            "many.3mf",
            _bytes(_3mf(_model_xml())),
            r"12 triangles, over the limit of 10 .*max_faces",
            limits={"max_faces": 10},
        ),
        # ---- GLB, glTF
        Hostile(
            "glb-over-face-limit",
            "many.glb",
            lambda p: p.write_bytes(trimesh.exchange.gltf.export_glb(_box())),
            r"12 triangles, over the limit of 10 .*max_faces",
            limits={"max_faces": 10},
        ),
        Hostile(
            "gltf-buffer-outside-its-folder",
            "escape.gltf",
            lambda p: _gltf(p, uri="../../outside.bin"),
            r"refers to '\.\./\.\./outside\.bin', which is not in its folder",
        ),
        Hostile(
            "gltf-buffer-missing",
            "missing.gltf",
            lambda p: _gltf(p, write_buffers=False),
            r"refers to 'gltf_buffer_0\.bin', which is not in its folder",
        ),
        Hostile(
            "gltf-buffer-is-a-directory",
            "dirbuffer.gltf",
            _gltf_dir_buffer,
            r"part 'buffers' is a directory",
        ),
        Hostile("glb-bad-magic", "magic.glb", _bytes(b"glTX" + b"\x00" * 40), r"GLB"),
        Hostile(
            "glb-chunk-length-lies",
            "chunk.glb",
            _bytes(_glb(b'{"asset":{"version":"2.0"}}  ', json_length=2**31)),
            r"GLB",
        ),
        Hostile("glb-json-garbage", "json.glb", _bytes(_glb(b"{not json at all!!!}")), r"GLB"),
        Hostile(
            "glb-accessor-out-of-range",
            "accessor.glb",
            _bytes(
                _glb(
                    b'{"asset":{"version":"2.0"},"buffers":[{"byteLength":12}],'
                    b'"bufferViews":[{"buffer":0,"byteLength":12}],'
                    b'"accessors":[{"bufferView":0,"componentType":5126,"count":100000,'
                    b'"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":'
                    b'{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}',
                    b"\x00" * 12,
                )
            ),
            r"GLB",
        ),
        # ---- paths that are not files
        Hostile("mesh-is-directory", "folder.stl", _directory, r"is a directory"),
        Hostile("mesh-symlink-loop", "loop.stl", _symlink_loop, r"symbolic link.*loop|loop"),
        Hostile("mesh-missing", "missing.stl", lambda p: None, r"no such file"),
        # ---- SVG
        Hostile(
            "svg-billion-laughs",
            "laughs.svg",
            _text(_svg("<text>&lol9;</text>", head=_LAUGHS)),
            r"entit",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-external-entity",
            "xxe.svg",
            _text(_svg('<rect width="4" height="4"/><text>&xxe;</text>', head=_XXE)),
            r"entit",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-enormous-path",
            "long.svg",
            _text(_long_path(5_000)),
            r"1,001\+ path segments, over the limit of 1,000 .*max_svg_segments",
            error=tw.ElementError,
            limits={"max_svg_segments": 1_000},
        ),
        Hostile(
            "svg-many-vertices",
            "vertices.svg",
            _text(_long_path(300)),
            r"outlines have 101\+ vertices, over the limit of 100 .*max_element_vertices",
            error=tw.ElementError,
            limits={"max_element_vertices": 100},
        ),
        Hostile(
            "svg-zero-viewbox",
            "zero_view.svg",
            _text(_svg('<rect width="4" height="4"/>', view='viewBox="0 0 0 0"')),
            r"viewBox|no area|not finite|empty",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-nan-coordinates",
            "nan.svg",
            _text(_svg('<path d="M0 0 L NaN 0 L 1 1 Z"/><polygon points="0,0 nan,1 1,1"/>')),
            r"has a coordinate that is not a number \('NaN'\) in its path data: 'M0 0 L NaN",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-zero-area-self-intersecting",
            "flat.svg",
            _text(_svg('<path d="M0 0 L10 0 L0 0 Z"/>')),
            r"no area|no closed shapes",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-bowtie-is-valid",
            "bowtie.svg",
            _text(_svg('<path d="M0 0 L10 10 L10 0 L0 10 Z"/>')),
            r"",
            error=None,
        ),
        Hostile(
            "svg-invalid-xml",
            "broken.svg",
            _text('<svg xmlns="http://www.w3.org/2000/svg">\n<rect width="1">\n</svg>'),
            r"line 3",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-not-svg",
            "page.svg",
            _text("<html><body>hi</body></html>"),
            r"not an SVG",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-zero-bytes", "empty.svg", _bytes(b""), r"empty|not valid", error=tw.ElementError
        ),
        Hostile(
            "svg-binary-garbage",
            "garbage.svg",
            _bytes(bytes(np.random.default_rng(3).integers(0, 256, 2000, dtype=np.uint8))),
            r"not valid SVG|not an SVG|could not be read",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-deep-nesting",
            "deep.svg",
            _text(_svg("<g>" * 3000 + '<rect width="1" height="1"/>' + "</g>" * 3000)),
            r"nest",
            error=tw.ElementError,
        ),
        Hostile(
            "svg-over-file-limit",
            "big.svg",
            _text(_svg('<rect width="4" height="4"/>' + " " * 500)),
            r"over the limit of 100 .*max_file_bytes",
            error=tw.ElementError,
            limits={"max_file_bytes": 100},
        ),
        Hostile("svg-is-directory", "folder.svg", _directory, r"is a directory", tw.ElementError),
    ]
    names = [c.name for c in cases]
    assert len(names) == len(set(names)), "case names must be unique"
    return cases


# ---------------------------------------------------------------------- mutations
def valid_files() -> list[tuple[str, bytes]]:
    """One small valid file per format and encoding (a ring, 12 sections)."""
    ring = trimesh.creation.annulus(r_min=2.0, r_max=4.0, height=3.0, sections=12)
    ex = trimesh.exchange
    return [
        (".stl", ex.stl.export_stl(ring)),
        (".stl", ex.stl.export_stl_ascii(ring).encode()),
        (".obj", ex.obj.export_obj(ring).encode()),
        (".ply", ex.ply.export_ply(ring, encoding="ascii")),
        (".ply", ex.ply.export_ply(ring, encoding="binary")),
        (".off", ex.off.export_off(ring).encode()),
        (".glb", ex.gltf.export_glb(ring)),
        (".3mf", ex.threemf.export_3MF(ring)),
    ]


def valid_svgs() -> list[bytes]:
    """Small valid drawings using transforms, curves, arcs, holes and units."""
    return [
        _svg(
            '<g transform="rotate(30 50 50)"><rect x="10" y="10" width="40" height="20" rx="3"/>'
            '<circle cx="70" cy="70" r="15"/></g>'
            '<path d="M10 90 C 20 60, 40 60, 50 90 S 80 120, 90 90 Z" fill-rule="evenodd"/>'
            '<polygon points="60,10 90,10 75,40"/>'
            '<ellipse cx="30" cy="60" rx="10" ry="5" transform="matrix(1 0.3 0 1 0 0)"/>',
            view='viewBox="0 0 100 100"',
        ).encode(),
        _svg(
            '<path d="M1 1 h8 v8 h-8 z M3 3 v4 h4 v-4 z"/><path d="M5 0 A 5 5 0 0 1 10 5 L5 5 Z"/>',
            head='<?xml version="1.0"?>',
            view='width="10mm" height="10mm" viewBox="0 0 10 10"',
        ).encode(),
    ]


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    """A damaged copy of ``data``: truncated, bytes flipped, garbage inserted or a cut."""
    d = bytearray(data)
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return bytes(d[: int(rng.integers(0, len(d)))])
    if kind == 1:
        for _ in range(int(rng.integers(1, 8))):
            d[int(rng.integers(0, len(d)))] = int(rng.integers(0, 256))
        return bytes(d)
    i = int(rng.integers(0, len(d)))
    if kind == 2:
        junk = bytes(rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8))
        return bytes(d[:i] + junk + d[i:])
    j = int(rng.integers(i, len(d)))
    return bytes(d[:i] + d[j:])


def mutations(seed: int, per_file: int) -> list[tuple[str, bytes]]:
    """``per_file`` damaged copies of every valid mesh and SVG file, deterministically."""
    rng = np.random.default_rng(seed)
    files = valid_files() + [(".svg", data) for data in valid_svgs()]
    return [(suffix, mutate(data, rng)) for suffix, data in files for _ in range(per_file)]


def fuzz(seed: int, per_file: int, folder: Path) -> dict[str, int]:
    """Load ``per_file`` damaged copies of every valid file; count the outcomes.

    Any exception that is not a TabbyError is a bug: the input is kept in ``folder``
    (``crash-<n><suffix>``) and its message printed.
    """
    counts = {"inputs": 0, "loaded": 0, "refused": 0, "crashed": 0}
    folder.mkdir(parents=True, exist_ok=True)
    for i, (suffix, data) in enumerate(mutations(seed, per_file)):
        path = folder / f"input{suffix}"
        path.write_bytes(data)
        counts["inputs"] += 1
        try:
            tw.Element.from_svg(path) if suffix == ".svg" else tw.Surface.load(path)
            counts["loaded"] += 1
        except tw.TabbyError:
            counts["refused"] += 1
        except Exception as exc:  # counting what escapes is the point
            counts["crashed"] += 1
            (folder / f"crash-{i}{suffix}").write_bytes(data)
            print(f"crash-{i}{suffix}: {type(exc).__name__}: {exc}")
    return counts


def main(argv: list[str]) -> None:
    """``hostile.py DIR`` writes the corpus; ``hostile.py --fuzz N [SEED]`` fuzzes."""
    if argv[:1] == ["--fuzz"]:
        per_file = int(argv[1]) if len(argv) > 1 else 100
        seed = int(argv[2]) if len(argv) > 2 else 0
        print(fuzz(seed, per_file, Path("hostile_fuzz")))
        return
    folder = Path(argv[0] if argv else "hostile_corpus")
    folder.mkdir(parents=True, exist_ok=True)
    for case in corpus():
        target = folder / case.filename
        if target.exists() or target.is_symlink():
            continue
        case.build(folder)
    print(f"wrote {len(corpus())} inputs to {folder}{os.sep}")


if __name__ == "__main__":
    main(sys.argv[1:])
