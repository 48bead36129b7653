"""Design sweeps: build every combination of a few changes to a design and compare them.

Each variant is the design's saved document (surface reference + log, the JSON of
:meth:`Design.save`) with ONE change appended to its log: a ``texture`` record (the
design's current texture with the swept parameters changed) and/or an ``update_pattern``
record on the last accepted pattern (spacing, rotation, scale, element). A worker needs
only that JSON, replays it with :func:`log.apply` and exports the solid, so a variant is
exact and reproducible: the same variant gives the same file, byte for byte, on any
worker. Variants run on a local process pool (spawn) by default, or on Dask with
``client=dask.distributed.Client(...)`` (``client.map`` + ``client.gather`` of the same
pure worker function), so the same call scales to a cluster.

The local pool is made on the first sweep that needs it and kept for the next ones (a
spawned worker takes seconds to import the toolkit, and keeps the last surface it loaded),
then shut down when the interpreter exits (or by :func:`shutdown_pool`). A forked child
never uses its parent's pool, a pool a crashed worker broke is replaced, and the workers
exit with the process that started them (a killed kernel leaves no orphans).
"""

from __future__ import annotations

import atexit
import base64
import html
import itertools
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import tempfile
import threading
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import log as oplog
from .elements import Element
from .errors import LogError, TabbyError
from .ops import Changes

if TYPE_CHECKING:
    from .design import Design
    from .surface import Surface

__all__ = ["AXES", "SweepTable", "run_variant", "shutdown_pool", "sweep", "variant_documents"]

#: Texture parameters a sweep may vary (with ``kind``).
TEXTURE_AXES = ("kind", "height", "depth", "thickness")
#: Pattern parameters a sweep may vary (on the last accepted pattern).
PATTERN_AXES = ("spacing", "spacing_v", "rotation", "scale", "element")
AXES = TEXTURE_AXES + PATTERN_AXES
#: Most variants one sweep may build.
MAX_VARIANTS = 1000
#: Default local worker count.
DEFAULT_PROCESSES = 2
#: Thumbnail size, pixels.
THUMBNAIL_SIZE = (160, 120)

#: Surfaces already loaded in this process, by their JSON record (a worker reuses them).
_SURFACES: dict[str, Surface] = {}


# ------------------------------------------------------------------ the local pool
class _Pool:
    """The process pool sweeps share: one per process, made lazily, kept between sweeps."""

    lock = threading.Lock()
    executor: ProcessPoolExecutor | None = None
    workers = 0
    #: The process that made ``executor`` (a forked child must not use its parent's).
    owner = 0


def _exit_with_parent() -> None:
    """Worker initializer: exit as soon as the process that spawned this worker is gone.

    A worker otherwise outlives a kernel that was killed (it holds both ends of the task
    queue, so it never sees the pipe close).
    """
    parent = multiprocessing.parent_process()
    if parent is None:
        return
    # Drop the cached surface before the worker's interpreter finalises: with the watch
    # thread still running, its native objects would outlive nanobind's leak check (which
    # then prints "leaked instances" at every exit).
    atexit.register(_SURFACES.clear)

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(0)

    threading.Thread(target=watch, name="tabby-sweep-parent-watch", daemon=True).start()


def _forget_pool() -> None:
    """After a fork, in the child: drop the parent's pool without touching it."""
    _Pool.lock = threading.Lock()
    _Pool.executor, _Pool.workers, _Pool.owner = None, 0, 0


def _pool(workers: int) -> ProcessPoolExecutor:
    """The shared pool of ``workers`` spawned processes (made, or remade at another size)."""
    with _Pool.lock:
        old = _Pool.executor
        if old is not None and _Pool.owner == os.getpid() and _Pool.workers == workers:
            return old
        if old is not None and _Pool.owner == os.getpid():
            old.shutdown(wait=True)  # another size was asked for: a sweep still using it ends first
        _Pool.executor = ProcessPoolExecutor(
            workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_exit_with_parent,
        )
        _Pool.workers, _Pool.owner = workers, os.getpid()
        return _Pool.executor


def shutdown_pool() -> None:
    """Stop the local worker processes sweeps share (the next sweep starts new ones).

    Registered with :mod:`atexit`; call it to free the workers' memory sooner.
    """
    with _Pool.lock:
        executor, owner = _Pool.executor, _Pool.owner
        _Pool.executor, _Pool.workers, _Pool.owner = None, 0, 0
    if executor is not None and owner == os.getpid():
        executor.shutdown(wait=True, cancel_futures=True)


def _discard_pool(executor: ProcessPoolExecutor) -> None:
    """Forget ``executor`` if it is still the shared pool (it broke: a worker died)."""
    with _Pool.lock:
        if _Pool.executor is executor:
            _Pool.executor, _Pool.workers, _Pool.owner = None, 0, 0
    executor.shutdown(wait=False, cancel_futures=True)


atexit.register(shutdown_pool)
os.register_at_fork(after_in_child=_forget_pool)


class SweepTable(list[dict[str, Any]]):
    """The rows of a sweep: one dict per variant (a list, with a readable display).

    Each row has the swept axes' values and ``volume`` (mm^3), ``elements`` (placements),
    ``faces``, ``watertight``, ``file`` (the exported path), ``thumbnail`` (PNG bytes or
    None), ``seconds`` (worker time) and ``error`` (None, or the message of the
    :class:`TabbyError` that stopped the variant).
    """

    def __init__(self, rows: Iterable[dict[str, Any]], axes: Sequence[str]) -> None:
        super().__init__(rows)
        self.axes = tuple(axes)

    @property
    def columns(self) -> list[str]:
        """Column names in display order (thumbnails and timing left out)."""
        return [*self.axes, "volume", "elements", "watertight", "file", "error"]

    @staticmethod
    def _cell(key: str, value: Any) -> str:
        if isinstance(value, Element):
            return value.name
        if key == "volume" and isinstance(value, float):
            return f"{value:.1f}"
        if key == "file" and value:
            return Path(value).name
        return "" if value is None else str(value)

    def __repr__(self) -> str:
        cols = self.columns
        cells = [[self._cell(c, row.get(c)) for c in cols] for row in self]
        widths = [max([len(c)] + [len(r[i]) for r in cells]) for i, c in enumerate(cols)]
        lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True))]
        lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
        return f"<SweepTable {len(self)} variants>\n" + "\n".join(s.rstrip() for s in lines)

    def _repr_html_(self) -> str:
        cols = self.columns
        thumbs = any(row.get("thumbnail") for row in self)
        head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
        head += "<th>picture</th>" if thumbs else ""
        body = []
        for row in self:
            tds = "".join(f"<td>{html.escape(self._cell(c, row.get(c)))}</td>" for c in cols)
            if thumbs:
                png = row.get("thumbnail")
                src = base64.b64encode(png).decode("ascii") if png else ""
                tds += f'<td><img src="data:image/png;base64,{src}"/></td>' if png else "<td></td>"
            body.append(f"<tr>{tds}</tr>")
        return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


# ------------------------------------------------------------------ variants
def _axis_values(axes: dict[str, Any]) -> dict[str, list[Any]]:
    """Validated axes: known names, each a non-empty list of values."""
    unknown = sorted(set(axes) - set(AXES))
    if unknown:
        raise TabbyError(f"cannot sweep {', '.join(unknown)}; sweepable: {', '.join(AXES)}")
    if not axes:
        raise TabbyError(
            f"give at least one axis to sweep, e.g. height=[0.4, 0.8] ({', '.join(AXES)})"
        )
    out: dict[str, list[Any]] = {}
    for name in AXES:  # a fixed order, so the rows come out the same however they were passed
        if name not in axes:
            continue
        values = axes[name]
        if isinstance(values, (str, bytes, Element)) or not isinstance(values, Iterable):
            values = [values]
        values = list(values)
        if not values:
            raise TabbyError(f"the {name} axis has no values")
        if name == "element" and not all(isinstance(v, Element) for v in values):
            raise TabbyError("the element axis takes tw.Element objects")
        out[name] = values
    count = math.prod(len(v) for v in out.values())
    if count > MAX_VARIANTS:
        raise TabbyError(
            f"the sweep has {count} variants; at most {MAX_VARIANTS} (sweep fewer values)"
        )
    return out


def _plain(value: Any) -> Any:
    """A JSON value for a swept number or kind (numpy scalars to Python)."""
    if isinstance(value, Element):
        return value.to_dict()
    if hasattr(value, "item") and callable(value.item):
        return value.item()
    return value


def _variant_records(design: Design, change: dict[str, Any]) -> list[dict[str, Any]]:
    """The records appended to the design's log for one variant."""
    records: list[dict[str, Any]] = []
    texture = {k: v for k, v in change.items() if k in TEXTURE_AXES}
    if texture:
        current = design.texture_settings
        kind = texture.pop("kind", current.kind)
        params = dict(current.params) if kind == current.kind else {}
        params = {k: v for k, v in params.items() if v is not None}
        params.update({k: _plain(v) for k, v in texture.items()})
        records.append(
            oplog.record("texture", kind=_plain(kind), **params, min_gap=current.min_gap)
        )
    pattern = {k: _plain(v) for k, v in change.items() if k in PATTERN_AXES}
    if pattern:
        index = len(design.patterns) - 1
        records.append(oplog.record("update_pattern", index=index, changes=pattern))
    return records


def variant_documents(design: Design, **axes: Any) -> tuple[list[dict[str, Any]], list[str | None]]:
    """Every combination of the axes, as a change and the saved document that builds it.

    Parameters
    ----------
    design : Design
        The design to vary (left unchanged).
    **axes : list
        Values per axis, see :data:`AXES`.

    Returns
    -------
    changes : list of dict
        For each variant, the axis values it uses.
    documents : list of str or None
        For each variant, the JSON of its design document (the design's log plus the
        change), or None where the change itself is refused.
    """
    values = _axis_values(axes)
    if any(k in PATTERN_AXES for k in values) and not design.patterns:
        names = ", ".join(k for k in values if k in PATTERN_AXES)
        raise TabbyError(f"sweeping {names} needs an accepted pattern; accept a suggestion first")
    base = oplog.document(design.surface, design.log)
    changes: list[dict[str, Any]] = []
    documents: list[str | None] = []
    for combo in itertools.product(*values.values()):
        change = dict(zip(values, combo, strict=True))
        changes.append(change)
        try:
            records = _variant_records(design, change)
        except TabbyError:  # refused as a record: that variant's row says why (_problem)
            documents.append(None)
            continue
        doc = dict(base, log=[*base["log"], *records])
        documents.append(json.dumps(doc, sort_keys=True))
    return changes, documents


def _problem(design: Design, change: dict[str, Any]) -> str | None:
    """Why a variant's change is refused before building (None if it is well formed)."""
    from .build import Texture

    try:
        for rec in _variant_records(design, change):
            if rec["op"] == "texture":
                Texture.make(**{k: v for k, v in rec.items() if k not in ("v", "op")})
            else:
                changes = Changes().decode(rec["changes"])
                design.patterns[rec["index"]].pattern.update(**changes)
    except TabbyError as exc:
        return str(exc)
    return None


# ------------------------------------------------------------------ the worker
def _design_from(document: str) -> Design:
    """Replay a design document, reusing this process's copy of its surface."""
    from .design import Design

    doc = json.loads(document)
    key = json.dumps(doc.get("surface") if isinstance(doc, dict) else None, sort_keys=True)
    if key in _SURFACES:
        records = doc.get("log")
        if doc.get("format") != oplog.FORMAT or doc.get("version") != oplog.VERSION:
            raise LogError("this is not a tabby design of this schema version")
        if not isinstance(records, list):
            raise LogError("the design has no 'log' list")
    else:
        surface, records = oplog.read_document(doc)
        _SURFACES.clear()  # one surface per sweep: keep at most one in memory
        _SURFACES[key] = surface
    design = Design(_SURFACES[key])
    for i, rec in enumerate(records):
        try:
            design.apply(rec)
        except TabbyError as exc:
            raise TabbyError(
                f"operation {i + 1} ({rec.get('op')!r}) could not be replayed: {exc}"
            ) from exc
    return design


def run_variant(document: str | None, path: str, thumbnail: bool = False) -> dict[str, Any]:
    """Build one variant and export it; a pure function of its arguments.

    Parameters
    ----------
    document : str
        JSON of a design document (:func:`tabby_widget.log.document`).
    path : str
        Where to write the solid (.3mf, .stl or .obj by suffix).
    thumbnail : bool
        Also render a small PNG of the solid.

    Returns
    -------
    row : dict
        ``volume``, ``elements``, ``faces``, ``watertight``, ``file``, ``thumbnail``,
        ``seconds``, ``error`` (the TabbyError message, or None).
    """
    t0 = time.perf_counter()
    row: dict[str, Any] = {
        "volume": None,
        "elements": None,
        "faces": None,
        "watertight": None,
        "file": None,
        "thumbnail": None,
        "error": None,
    }
    if document is None:  # refused before it was sent (see sweep's error column)
        return {**row, "seconds": 0.0}
    try:
        design = _design_from(document)
        row["elements"] = len(design.placements)
        solid = design.build()
        row.update(
            volume=float(solid.volume),
            faces=len(solid.faces),
            watertight=bool(solid.is_watertight and solid.is_volume),
        )
        row["file"] = str(design.export(path))
        if thumbnail:
            from .interop import render_png

            row["thumbnail"] = render_png(solid, size=THUMBNAIL_SIZE)
    except TabbyError as exc:
        row["error"] = str(exc)
    row["seconds"] = time.perf_counter() - t0
    return row


def _run_on_pool(
    workers: int, documents: list[str | None], paths: list[str], flags: list[bool]
) -> list[dict[str, Any]]:
    """``run_variant`` over the shared pool, in order; once more on new workers if it broke.

    A pool breaks when a worker dies (killed while idle, out of memory, a crash in native
    code); a variant that crashes its worker every time breaks the second pool too.
    """
    for attempt in range(2):
        pool = _pool(workers)
        try:
            return list(pool.map(run_variant, documents, paths, flags))
        except BrokenProcessPool as exc:
            _discard_pool(pool)
            if attempt == 1:
                raise TabbyError(
                    "a worker process died while building a variant, twice (a crash in "
                    "native code, or out of memory); run fewer or smaller variants"
                ) from exc
    raise AssertionError("unreachable")


# ------------------------------------------------------------------ the sweep
def sweep(
    design: Design,
    *,
    client: Any = None,
    out_dir: str | Path | None = None,
    processes: int | None = None,
    thumbnails: bool = False,
    suffix: str = ".3mf",
    **axes: Any,
) -> SweepTable:
    """Build every combination of the given values and tabulate the results.

    Parameters
    ----------
    design : Design
        The design to vary; it is not changed.
    client : dask.distributed.Client, optional
        Run the variants on this Dask cluster; default a local process pool.
    out_dir : str or Path, optional
        Where the variants' files go (``variant-000.3mf``, ...); default a new temporary
        directory (kept, since the table points at it). The workers write there, so on a
        multi-machine Dask cluster give a directory every worker shares.
    processes : int, optional
        Local worker processes (default :data:`DEFAULT_PROCESSES`); ``0`` runs in this
        process. The pool is kept for the next sweep with as many processes (see
        :func:`shutdown_pool`). Ignored with a ``client``.
    thumbnails : bool
        Render a small PNG of every variant (``row["thumbnail"]``).
    suffix : str
        File type of the exported solids.
    **axes : list
        ``kind``, ``height``, ``depth``, ``thickness`` (the texture) and ``spacing``,
        ``spacing_v``, ``rotation``, ``scale``, ``element`` (the last accepted pattern),
        each a list of values.

    Returns
    -------
    table : SweepTable
        One row per variant in ``itertools.product`` order of the axes (in :data:`AXES`
        order). A variant that fails is a row with its ``error`` message.

    Raises
    ------
    TabbyError
        If an axis is unknown or empty, a pattern axis is swept without a pattern, or
        there are too many variants.
    """
    from .io import EXPORT_SUFFIXES

    if suffix not in EXPORT_SUFFIXES:
        raise TabbyError(f"suffix must be one of {', '.join(EXPORT_SUFFIXES)}, got {suffix!r}")
    changes, documents = variant_documents(design, **axes)
    out = Path(tempfile.mkdtemp(prefix="tabby-sweep-") if out_dir is None else out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [str(out / f"variant-{i:03d}{suffix}") for i in range(len(documents))]
    problems = [_problem(design, change) for change in changes]
    sent = [None if p else d for d, p in zip(documents, problems, strict=True)]
    flags = [bool(thumbnails)] * len(documents)
    if client is not None:
        futures = client.map(run_variant, sent, paths, flags, pure=True)
        results = client.gather(futures)
    else:
        workers = DEFAULT_PROCESSES if processes is None else int(processes)
        if workers < 0:
            raise TabbyError(f"processes must be 0 or more, got {processes!r}")
        if workers == 0 or sum(d is not None for d in sent) <= 1:
            results = [run_variant(d, p, t) for d, p, t in zip(sent, paths, flags, strict=True)]
        else:
            results = _run_on_pool(workers, sent, paths, flags)
    names = list(changes[0]) if changes else []
    rows = [{**change, **result} for change, result in zip(changes, results, strict=True)]
    for row, problem in zip(rows, problems, strict=True):
        if problem is not None:
            row.update(error=problem, file=None)
    return SweepTable(rows, names)
