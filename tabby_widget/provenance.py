"""Where a surface's mesh came from, as recorded by the code that made it.

Saved designs and generated code name a surface by where it comes from (a built-in
sample and its parameters, or a file and its hash) so that they stay small and replay
exactly. That claim must be one a file cannot forge: trimesh fills ``mesh.metadata``
from a glTF file's ``extras``, so nothing here ever reads metadata. Instead
:mod:`tabby_widget.samples` registers every mesh it makes under a digest of its
vertices and faces, and a :class:`~tabby_widget.Surface` looks its mesh up by the same
digest: a mesh changed after it was made (``apply_scale``) no longer matches, and is
embedded in saved designs instead.
"""

from __future__ import annotations

import hashlib
import inspect
import math
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from .errors import MeshError

#: How many sample meshes are remembered (most recent first out when full).
_REMEMBERED = 256
_samples: OrderedDict[str, tuple[str, dict[str, float]]] = OrderedDict()


def digest(vertices: np.ndarray, faces: np.ndarray) -> str:
    """SHA-256 of a mesh's arrays: ``vertices (n, 3)`` as float64, ``faces (m, 3)`` as int64."""
    h = hashlib.sha256()
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    h.update(repr((v.shape, f.shape)).encode())
    h.update(v.tobytes())
    h.update(f.tobytes())
    return h.hexdigest()


def mesh_digest(mesh: trimesh.Trimesh) -> str:
    """:func:`digest` of a trimesh's vertices and faces."""
    return digest(np.asarray(mesh.vertices), np.asarray(mesh.faces))


def register_sample(mesh: trimesh.Trimesh, name: str, params: dict[str, float]) -> None:
    """Remember that ``mesh`` is ``samples.get(name, **params)`` (called by samples)."""
    key = mesh_digest(mesh)
    _samples[key] = (str(name), {str(k): float(v) for k, v in params.items()})
    _samples.move_to_end(key)
    while len(_samples) > _REMEMBERED:
        _samples.popitem(last=False)


def sample_of(mesh: trimesh.Trimesh) -> tuple[str, dict[str, float]] | None:
    """``(name, params)`` if ``mesh`` is, array for array, a sample made in this process."""
    found = _samples.get(mesh_digest(mesh))
    return None if found is None else (found[0], dict(found[1]))


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes (read in chunks)."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def sample_params(name: Any, params: Any) -> tuple[str, dict[str, float]]:
    """Validate a sample's name and parameters against the sample function's signature.

    Returns the name and the parameters as plain floats; raises :class:`MeshError` naming
    what is wrong (an unknown sample, a parameter it does not take, a value that is not a
    finite number).
    """
    from . import samples

    if not isinstance(name, str) or name not in samples.names():
        raise MeshError(f"unknown sample {name!r}; known: {', '.join(samples.names())}")
    if not isinstance(params, dict):
        raise MeshError(f"the parameters of sample {name!r} must be an object of numbers")
    takes = inspect.signature(samples.SAMPLES[name]).parameters
    out: dict[str, float] = {}
    for key, value in params.items():
        if not isinstance(key, str) or key not in takes:
            raise MeshError(
                f"sample {name!r} takes no parameter {key!r}; it takes {', '.join(takes)}"
            )
        ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
            value, (bool, np.bool_)
        )
        if not ok or not math.isfinite(float(value)):
            raise MeshError(f"parameter {key} of sample {name!r} must be a finite number")
        out[key] = float(value)
    return name, out


def surface_source(mesh: trimesh.Trimesh, claimed: dict[str, Any] | None) -> dict[str, Any]:
    """The source a Surface records for ``mesh``.

    Parameters
    ----------
    mesh : trimesh.Trimesh
      The mesh as given to the Surface (before repair).
    claimed : dict or None
      What the caller says: ``{"path": str}`` or ``{"path": str, "decimate": int}`` (from
      :meth:`Surface.load`, the second for a file simplified as it loaded), ``{"sample":
      name, ...}`` (checked against the registry), or None (looked up in the registry).

    Returns
    -------
    dict
      ``{"sample": name, "params": {...}}``, ``{"path": absolute, "sha256": hex}`` (with
      ``"decimate": int`` if it was simplified) or ``{"inline": True}``.
    """
    if claimed is not None and not isinstance(claimed, dict):
        raise MeshError(f"a surface's source must be a dict, got {type(claimed).__name__}")
    if claimed == {"inline": True}:  # what a Surface records for a mesh of no known origin
        claimed = None
    if claimed and "path" in claimed:
        path = claimed["path"]
        if not isinstance(path, (str, Path)) or not str(path):
            raise MeshError(f"a surface's source path must be a file name, got {path!r}")
        p = Path(path).resolve()
        if not p.is_file():
            raise MeshError(f"the surface's source file {p} does not exist")
        out: dict[str, Any] = {"path": str(p), "sha256": file_sha256(p)}
        if claimed.get("decimate") is not None:  # the file, simplified as it loaded
            from .decimate import target_faces

            out["decimate"] = target_faces(claimed["decimate"])
        return out
    found = sample_of(mesh)
    if claimed and "sample" in claimed:
        if found is None or found[0] != claimed["sample"]:
            raise MeshError(
                f"this mesh is not the sample {claimed['sample']!r} (changed after it was made, "
                "or not made by tabby_widget.samples): leave out source= to embed it"
            )
    elif claimed:
        raise MeshError(f"a surface's source names a path or a sample, got keys {sorted(claimed)}")
    if found is None:
        return {"inline": True}
    return {"sample": found[0], "params": found[1]}
