"""The design: the single source of truth for one textured part.

A :class:`Design` holds an immutable :class:`DesignState` (placements, selection,
texture settings). Every operation validates its input, computes the new state, and only
then commits it: pushes the old state for undo, appends one JSON record to
:attr:`Design.log` and tells subscribers (the widget). An operation that raises a
:class:`~tabby_widget.TabbyError` changes nothing.

The widget and the headless API run these very same operations, which is what makes
``save`` / ``load`` replay and ``to_code`` exact.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import trimesh

from . import log as oplog
from . import suggest
from ._checks import number
from .build import Texture, build_solid
from .elements import Element
from .errors import LogError, PlacementError, TabbyError
from .geodesic import Patch, map_patch
from .io import write_solid
from .patterns import Pattern, Spec
from .regions import Region, selector
from .surface import Surface, SurfacePoint

Listener = Callable[[dict[str, Any]], None]

#: Footprint patches kept in memory beyond those of the current placements.
_PATCH_CACHE = 20_000


@dataclass(frozen=True)
class Placement:
    """One element placed on the surface.

    Attributes
    ----------
    id : int
      Stable within a design (ids are never reused).
    element : Element
    at : SurfacePoint
      Where its centre is.
    rotation : float
      Degrees, counter-clockwise seen from outside, from the surface's "up" convention
      (:meth:`Surface.tangent_frame`).
    scale : float
    xyz, nxyz : tuple of float
      Position and outward normal at ``at`` (see :attr:`point`, :attr:`normal`).
    """

    id: int
    element: Element
    at: SurfacePoint
    rotation: float = 0.0
    scale: float = 1.0
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    nxyz: tuple[float, float, float] = (0.0, 0.0, 1.0)

    @property
    def point(self) -> np.ndarray:
        """(3,) float: the centre on the surface."""
        return np.array(self.xyz)

    @property
    def normal(self) -> np.ndarray:
        """(3,) float: the outward unit normal at the centre."""
        return np.array(self.nxyz)

    @property
    def size(self) -> float:
        """The placed element's larger extent."""
        return self.element.size * self.scale

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "element": self.element.to_dict(),
            "at": self.at.to_dict(),
            "rotation": self.rotation,
            "scale": self.scale,
        }


@dataclass(frozen=True)
class DesignState:
    """Everything undo/redo restores."""

    placements: tuple[Placement, ...] = ()
    selected: int | None = None
    texture: Texture = field(default_factory=Texture.make)
    next_id: int = 1
    #: The faces the current work fills: set by the first placement, adjustable.
    region: Region | None = None
    #: Keys of suggestions the designer turned down (not offered again).
    rejected: frozenset[str] = frozenset()
    #: Patterns accepted so far, each with the ids of the placements it generated.
    patterns: tuple[AcceptedPattern, ...] = ()


@dataclass(frozen=True)
class AcceptedPattern:
    """A pattern the designer accepted, the region it fills, and the placements it made."""

    pattern: Pattern
    region: Region
    ids: tuple[int, ...]


class Design:
    """A textured part being designed: placements, texture settings, undo and the log.

    Parameters
    ----------
    surface : Surface or trimesh.Trimesh
    """

    def __init__(self, surface: Surface | trimesh.Trimesh) -> None:
        if isinstance(surface, trimesh.Trimesh):
            surface = Surface(surface)
        if not isinstance(surface, Surface):
            raise TypeError(
                f"Design needs a Surface or trimesh.Trimesh, got {type(surface).__name__}"
            )
        self.surface = surface
        self._state = DesignState()
        self._undo: list[DesignState] = []
        self._redo: list[DesignState] = []
        self._log: list[dict[str, Any]] = []
        self._listeners: list[Listener] = []
        self._patches: dict[tuple[Any, ...], Patch] = {}
        self._built: tuple[tuple[Any, ...], trimesh.Trimesh] | None = None
        self._suggested: tuple[tuple[Any, ...], list[suggest.Suggestion]] | None = None

    def __repr__(self) -> str:
        return (
            f"<Design on {self.surface.name!r}: {len(self.placements)} placements, "
            f"{self.texture_settings.kind}>"
        )

    # ------------------------------------------------------------------ state
    @property
    def state(self) -> DesignState:
        return self._state

    @property
    def placements(self) -> list[Placement]:
        return list(self._state.placements)

    @property
    def selected(self) -> Placement | None:
        sel = self._state.selected
        return None if sel is None else self._find(sel)

    @property
    def texture_settings(self) -> Texture:
        return self._state.texture

    @property
    def log(self) -> list[dict[str, Any]]:
        """The operations so far, as JSON-able records (schema :data:`log.VERSION`)."""
        return [dict(r) for r in self._log]

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Call ``listener(record)`` after every committed operation; returns an unsubscribe."""
        self._listeners.append(listener)

        def unsubscribe() -> None:
            if listener in self._listeners:
                self._listeners.remove(listener)

        return unsubscribe

    def _commit(self, record: dict[str, Any], state: DesignState, *, undoable: bool = True) -> None:
        if undoable:
            self._undo.append(self._state)
            self._redo.clear()
        self._state = state
        self._log.append(oplog.record(**record))
        for listener in list(self._listeners):
            try:
                listener(self._log[-1])
            except Exception as exc:  # a broken view must not break the design
                warnings.warn(f"design listener failed: {exc!r}", stacklevel=2)

    def _find(self, ref: Placement | int) -> Placement:
        pid = ref.id if isinstance(ref, Placement) else ref
        if isinstance(pid, bool) or not isinstance(pid, (int, np.integer)):
            raise PlacementError(f"refer to a placement by the Placement or its id, got {ref!r}")
        for p in self._state.placements:
            if p.id == pid:
                return p
        raise PlacementError(f"there is no placement #{pid} in this design")

    # ------------------------------------------------------------------ geometry
    def patch(self, placement: Placement) -> Patch:
        """The placement's footprint bent onto the surface (cached)."""
        key = (placement.element, placement.at, placement.rotation, placement.scale)
        patch = self._patches.get(key)
        if patch is None:
            x, y, _ = self.surface.tangent_frame(placement.at, placement.rotation)
            geom = placement.element.geometry
            if placement.scale != 1.0:
                geom = shapely.affinity.scale(geom, placement.scale, placement.scale, origin=(0, 0))
            patch = map_patch(self.surface, placement.at, x, y, geom)
            if len(self._patches) > _PATCH_CACHE:  # suggestions come and go: stay bounded
                keep = {(p.element, p.at, p.rotation, p.scale) for p in self._state.placements}
                self._patches = {k: v for k, v in self._patches.items() if k in keep}
            self._patches[key] = patch
        return patch

    def shadow(self, placement: Placement | int) -> tuple[np.ndarray, np.ndarray]:
        """The footprint lifted slightly off the surface, for drawing.

        Returns
        -------
        vertices : (k, 3) float
        faces : (j, 3) int
        """
        patch = self.patch(self._find(placement))
        lift = 2e-3 * self.surface.scale
        return patch.points + lift * patch.normals, patch.triangles.copy()

    def _make(self, pid: int, element: Element, at: Any, rotation: Any, scale: Any) -> Placement:
        """A validated placement (its footprint mapped, so it is known to fit)."""
        if not isinstance(element, Element):
            raise PlacementError(f"place needs a tw.Element, got {type(element).__name__}")
        rot = number(rotation, "rotation", PlacementError, positive=False)
        sc = number(scale, "scale", PlacementError)
        p = self._placement(pid, element, self.surface.snap(at), rot, sc)
        self.patch(p)
        return p

    def _placement(
        self, pid: int, element: Element, sp: SurfacePoint, rotation: float, scale: float
    ) -> Placement:
        """A Placement with its position and normal filled in (no validation, no mapping)."""
        xyz = self.surface.point(sp)
        n = self.surface.normal(sp)
        return Placement(
            pid,
            element,
            sp,
            float(rotation),
            float(scale),
            tuple(xyz.tolist()),
            tuple(n.tolist()),  # type: ignore[arg-type]
        )

    # ------------------------------------------------------------------ operations
    def place(
        self, element: Element, at: Any, *, rotation: float = 0.0, scale: float = 1.0
    ) -> Placement:
        """Place ``element`` with its centre at ``at`` (a 3D point, snapped, or a SurfacePoint).

        The new placement becomes the selection.
        """
        s = self._state
        p = self._make(s.next_id, element, at, rotation, scale)
        region = s.region
        if region is None or not region.mask[p.at.face]:
            try:
                region = self._infer_region(p.at)
            except TabbyError:  # placing must not fail on inference: take the whole part
                region = selector(self.surface).whole(p.at.face)
        self._commit(
            {
                "op": "place",
                "element": element.to_dict(),
                "at": p.at.to_dict(),
                "rotation": p.rotation,
                "scale": p.scale,
            },
            replace(
                s,
                placements=(*s.placements, p),
                selected=p.id,
                next_id=s.next_id + 1,
                region=region,
            ),
        )
        return p

    def paste(
        self, at: Any, *, rotation: float | None = None, scale: float | None = None
    ) -> Placement:
        """Place a copy of the selected placement's element (same rotation and scale unless given)."""
        src = self.selected
        if src is None:
            raise PlacementError("nothing is selected to paste: place or select an element first")
        s = self._state
        rot = src.rotation if rotation is None else rotation
        sc = src.scale if scale is None else scale
        p = self._make(s.next_id, src.element, at, rot, sc)
        self._commit(
            {"op": "paste", "at": p.at.to_dict(), "rotation": p.rotation, "scale": p.scale},
            replace(s, placements=(*s.placements, p), selected=p.id, next_id=s.next_id + 1),
        )
        return p

    def move(
        self,
        placement: Placement | int,
        to: Any,
        *,
        rotation: float | None = None,
        scale: float | None = None,
    ) -> Placement:
        """Move a placement (and optionally turn or scale it)."""
        old = self._find(placement)
        rot = old.rotation if rotation is None else rotation
        sc = old.scale if scale is None else scale
        p = self._make(old.id, old.element, to, rot, sc)
        s = self._state
        self._commit(
            {
                "op": "move",
                "id": old.id,
                "to": p.at.to_dict(),
                "rotation": p.rotation,
                "scale": p.scale,
            },
            replace(s, placements=tuple(p if q.id == old.id else q for q in s.placements)),
        )
        return p

    def remove(self, placement: Placement | int) -> None:
        """Remove a placement (the selection is cleared if it was selected)."""
        old = self._find(placement)
        s = self._state
        self._commit(
            {"op": "remove", "id": old.id},
            replace(
                s,
                placements=tuple(q for q in s.placements if q.id != old.id),
                selected=None if s.selected == old.id else s.selected,
            ),
        )

    def select(self, placement: Placement | int | None) -> Placement | None:
        """Select a placement (or None to clear the selection)."""
        pid = None if placement is None else self._find(placement).id
        self._commit({"op": "select", "id": pid}, replace(self._state, selected=pid))
        return self.selected

    def texture(
        self, kind: str = "bump", *, min_gap: float | None = None, **params: Any
    ) -> Texture:
        """Set how elements become geometry: ``'bump'`` (height=), ``'deboss'`` (depth=),
        ``'hole'`` (depth=: the thickest wall it may cut), ``'hollow'`` (thickness=, depth=)."""
        gap = self._state.texture.min_gap if min_gap is None else min_gap
        tex = Texture.make(kind, min_gap=gap, **params)
        self._commit({"op": "texture", **tex.to_dict()}, replace(self._state, texture=tex))
        return tex

    def undo(self) -> None:
        """Go back one operation."""
        if not self._undo:
            raise TabbyError("nothing to undo")
        self._redo.append(self._state)
        state = self._undo.pop()
        self._commit({"op": "undo"}, state, undoable=False)

    def redo(self) -> None:
        """Redo the last undone operation."""
        if not self._redo:
            raise TabbyError("nothing to redo")
        self._undo.append(self._state)
        state = self._redo.pop()
        self._commit({"op": "redo"}, state, undoable=False)

    # ------------------------------------------------------------------ regions
    @property
    def region(self) -> Region | None:
        """The faces the current work fills (set by the first placement), or None."""
        return self._state.region

    @property
    def segment_labels(self) -> np.ndarray:
        """(m,) int: the candidate region of every face, computed once per surface."""
        return selector(self.surface).labels

    def _infer_region(self, at: SurfacePoint, method: str | None = None) -> Region:
        sel = selector(self.surface)
        return sel.infer(at) if method is None else sel.infer(at, method=method)

    def _need_region(self) -> Region:
        if self._state.region is None:
            raise TabbyError("there is no region yet: place an element or select a region first")
        return self._state.region

    def select_region(self, at: Any, *, method: str | None = None) -> Region:
        """Make the region under ``at`` (a 3D point or SurfacePoint) the current one."""
        sp = self.surface.snap(at)
        region = self._infer_region(sp, method)
        rec: dict[str, Any] = {"op": "select_region", "at": sp.to_dict(), "method": method}
        self._commit(rec, replace(self._state, region=region))
        return region

    def grow_region(self, rings: int = 1) -> Region:
        """Grow the region by ``rings`` rings of faces."""
        region = selector(self.surface).grow(self._need_region(), _rings(rings))
        self._commit({"op": "grow_region", "rings": rings}, replace(self._state, region=region))
        return region

    def shrink_region(self, rings: int = 1) -> Region:
        """Shrink the region by ``rings`` rings of faces."""
        region = selector(self.surface).shrink(self._need_region(), _rings(rings))
        self._commit({"op": "shrink_region", "rings": rings}, replace(self._state, region=region))
        return region

    def paint_region(self, faces: Any, *, erase: bool = False) -> Region:
        """Add faces to the region (a brush stroke), or remove them with ``erase=True``."""
        idx = _face_list(faces, len(self.surface.faces))
        sel = selector(self.surface)
        current = self._state.region
        if current is None:
            if erase:
                raise TabbyError("there is no region to erase from")
            current = Region(np.zeros(0, dtype=np.int64), len(self.surface.faces))
        region = sel.remove(current, idx) if erase else sel.add(current, idx)
        self._commit(
            {"op": "paint_region", "faces": idx.tolist(), "erase": bool(erase)},
            replace(self._state, region=region),
        )
        return region

    # ------------------------------------------------------------------ suggestions
    def _free_placements(self) -> list[Placement]:
        """Placements not generated by an accepted pattern (where demonstrations live)."""
        taken = {i for ap in self._state.patterns for i in ap.ids}
        return [p for p in self._state.placements if p.id not in taken]

    @property
    def suggestions(self) -> list[suggest.Suggestion]:
        """Ranked pattern suggestions for the current demonstration (may be empty)."""
        s = self._state
        demos = suggest.demonstration(self._free_placements())
        if s.region is None or len(demos) < 2:
            return []
        key = (tuple(demos), s.region, s.rejected)
        cached = self._suggested
        if cached is None or cached[0] != key:
            try:
                found = suggest.infer(self.surface, demos, s.region.mask, s.rejected)
            except TabbyError:  # a demonstration that suggests nothing is not an error
                found = []
            self._suggested = (key, found)
            cached = self._suggested
        return list(cached[1])

    @property
    def suggestion(self) -> suggest.Suggestion | None:
        """The best suggestion, or None."""
        found = self.suggestions
        return found[0] if found else None

    def suggestion_shadow(self, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Footprints of suggestion ``index`` bent onto the surface, for drawing.

        Returns ``vertices (k, 3)``, ``faces (j, 3)``; elements that do not fit are left out.
        """
        found = self.suggestions
        if not 0 <= index < len(found):
            raise TabbyError(f"there is no suggestion {index} (there are {len(found)})")
        sug = found[index]
        parts_v, parts_f, count = [], [], 0
        for spec in sug.specs:
            try:
                patch = self.patch(
                    self._placement(0, sug.pattern.element, spec.at, spec.rotation, spec.scale)
                )
            except TabbyError:
                continue
            lift = 2e-3 * self.surface.scale
            parts_v.append(patch.points + lift * patch.normals)
            parts_f.append(patch.triangles + count)
            count += len(patch.points)
        if not parts_v:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        return np.concatenate(parts_v), np.concatenate(parts_f)

    def _realise(
        self, pattern: Pattern, specs: list[Spec], first_id: int
    ) -> tuple[list[Placement], int]:
        """Placements for a pattern's specs (those that fit); returns them and the next id."""
        out: list[Placement] = []
        pid = first_id
        for spec in specs:
            p = self._placement(pid, pattern.element, spec.at, spec.rotation, spec.scale)
            try:
                self.patch(p)
            except TabbyError:  # an element that does not fit there is dropped, not an error
                continue
            out.append(p)
            pid += 1
        return out, pid

    def accept(self, index: int = 0) -> list[Placement]:
        """Accept suggestion ``index`` (the best by default): its placements replace the
        demonstration and become a pattern, adjustable through :attr:`pattern`."""
        found = self.suggestions
        if not found:
            raise TabbyError(
                "there is no suggestion to accept: place an element and paste a copy or two"
            )
        if (
            isinstance(index, bool)
            or not isinstance(index, (int, np.integer))
            or not (0 <= index < len(found))
        ):
            raise TabbyError(f"there is no suggestion {index!r} (there are {len(found)})")
        sug = found[int(index)]
        s = self._state
        demo_ids = {p.id for p in suggest.demonstration(self._free_placements())}
        made, next_id = self._realise(sug.pattern, list(sug.specs), s.next_id)
        region = self._need_region()
        self._commit(
            {"op": "accept", "index": int(index), "key": sug.key},
            replace(
                s,
                placements=tuple(p for p in s.placements if p.id not in demo_ids) + tuple(made),
                selected=None,
                next_id=next_id,
                patterns=(
                    *s.patterns,
                    AcceptedPattern(sug.pattern, region, tuple(p.id for p in made)),
                ),
            ),
        )
        return made

    def reject(self, index: int = 0) -> None:
        """Turn down suggestion ``index`` (the best by default); it is not offered again."""
        found = self.suggestions
        if not found:
            raise TabbyError("there is no suggestion to reject")
        if (
            isinstance(index, bool)
            or not isinstance(index, (int, np.integer))
            or not (0 <= index < len(found))
        ):
            raise TabbyError(f"there is no suggestion {index!r} (there are {len(found)})")
        key = found[int(index)].key
        s = self._state
        self._commit(
            {"op": "reject", "index": int(index), "key": key},
            replace(s, rejected=s.rejected | {key}),
        )

    @property
    def pattern(self) -> PatternHandle | None:
        """The most recently accepted pattern, to adjust with ``.update(...)``; or None."""
        return PatternHandle(self, len(self._state.patterns) - 1) if self._state.patterns else None

    @property
    def patterns(self) -> list[PatternHandle]:
        return [PatternHandle(self, i) for i in range(len(self._state.patterns))]

    def update_pattern(self, index: int = -1, **changes: Any) -> list[Placement]:
        """Change an accepted pattern (spacing, count, rotation, scale, element, region,
        fill, ...): its placements are regenerated, all other placements stay."""
        s = self._state
        if not s.patterns:
            raise TabbyError("there is no accepted pattern to update")
        if not -len(s.patterns) <= index < len(s.patterns):
            raise TabbyError(f"there is no pattern {index} (there are {len(s.patterns)})")
        k = index % len(s.patterns)
        ap = s.patterns[k]
        region = changes.pop("region", ap.region)
        if not isinstance(region, Region):
            raise TabbyError(f"region must be a tw.Region, got {type(region).__name__}")
        pattern = ap.pattern.update(**changes) if changes else ap.pattern
        made, next_id = self._realise(
            pattern, pattern.generate(self.surface, region.mask), s.next_id
        )
        old = set(ap.ids)
        rec_changes = {
            key: (v.to_dict() if hasattr(v, "to_dict") else v) for key, v in changes.items()
        }
        if region is not ap.region:
            rec_changes["region"] = region.to_dict()
        patterns = list(s.patterns)
        patterns[k] = AcceptedPattern(pattern, region, tuple(p.id for p in made))
        self._commit(
            {"op": "update_pattern", "index": k, "changes": rec_changes},
            replace(
                s,
                placements=tuple(p for p in s.placements if p.id not in old) + tuple(made),
                selected=None if s.selected in old else s.selected,
                next_id=next_id,
                patterns=tuple(patterns),
            ),
        )
        return made

    # ------------------------------------------------------------------ output
    def build(self) -> trimesh.Trimesh:
        """The textured solid: watertight and a volume, or :class:`BuildError`."""
        s = self._state
        # placements of a fill='clip' pattern are clipped to its region at build time
        clipped = tuple((ap.region, ap.ids) for ap in s.patterns if ap.pattern.fill == "clip")
        key = (s.placements, s.texture, clipped)
        if self._built is None or self._built[0] != key:
            patches = [self.patch(p) for p in s.placements]
            clip_to = {pid: region.mask for region, ids in clipped for pid in ids}
            clip = [clip_to.get(p.id) for p in s.placements] if clip_to else None
            mesh = build_solid(self.surface, s.placements, patches, s.texture, clip)
            self._built = (key, mesh)
        return self._built[1].copy()

    def export(self, path: str | Path, *, check: bool = True) -> Path:
        """Build and write ``path`` (.stl, .3mf or .obj by suffix).

        The file is written atomically and only after its bytes read back as a watertight
        solid; ``check=False`` skips that read-back (your choice, not the default).
        """
        return write_solid(self.build(), path, check=check)

    # ------------------------------------------------------------------ log, replay
    def apply(self, record: dict[str, Any]) -> Any:
        """Run one log record as an operation (what replay does)."""
        return oplog.apply(self, record)

    def save(self, path: str | Path) -> Path:
        """Write the design (surface reference + log) as JSON."""
        p = Path(path)
        doc = oplog.document(self.surface, self._log, base=p.parent)
        tmp = p.with_name(f".{p.name}.tmp")
        tmp.write_text(json.dumps(doc, indent=1))
        tmp.replace(p)
        return p

    @classmethod
    def load(cls, path: str | Path) -> Design:
        """Read a saved design and replay its log."""
        p = Path(path)
        try:
            doc = json.loads(p.read_text())
        except FileNotFoundError:
            raise LogError(f"no such design file: {p}") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise LogError(f"{p.name} is not a saved design (not JSON: {exc})") from None
        return cls.from_document(doc, base=p.parent)

    @classmethod
    def from_document(cls, doc: Any, base: Path | None = None) -> Design:
        """Replay a design document (the JSON of :meth:`save`)."""
        surface, records = oplog.read_document(doc, base=base)
        design = cls(surface)
        for i, rec in enumerate(records):
            try:
                design.apply(rec)
            except TabbyError as exc:
                raise LogError(
                    f"operation {i + 1} ({rec.get('op')!r}) could not be replayed: {exc}"
                ) from exc
        return design

    def to_code(self) -> str:
        """Python source that rebuilds this design step by step."""
        return oplog.to_code(self.surface, self._log)


class PatternHandle:
    """An accepted pattern of a design; ``update`` changes it as one logged operation."""

    def __init__(self, design: Design, index: int) -> None:
        self._design = design
        self._index = index

    @property
    def pattern(self) -> Pattern:
        return self._design.state.patterns[self._index].pattern

    @property
    def region(self) -> Region:
        return self._design.state.patterns[self._index].region

    @property
    def placements(self) -> list[Placement]:
        ids = set(self._design.state.patterns[self._index].ids)
        return [p for p in self._design.placements if p.id in ids]

    @property
    def kind(self) -> str:
        return self.pattern.kind

    def label(self) -> str:
        return self.pattern.label()

    def update(self, **changes: Any) -> list[Placement]:
        """Change the pattern (see :meth:`Design.update_pattern`)."""
        return self._design.update_pattern(self._index, **changes)

    def __repr__(self) -> str:
        return f"<Pattern {self.label()}: {len(self.placements)} placements>"


def _rings(rings: Any) -> int:
    if (
        isinstance(rings, bool)
        or not isinstance(rings, (int, np.integer))
        or not 0 < rings <= 10_000
    ):
        raise TabbyError(f"rings must be a whole number from 1 to 10000, got {rings!r}")
    return int(rings)


def _face_list(faces: Any, count: int) -> np.ndarray:
    try:
        idx = np.asarray(faces)
    except (TypeError, ValueError):
        idx = np.asarray([None])
    if idx.ndim != 1 or (len(idx) and not np.issubdtype(idx.dtype, np.integer)):
        raise TabbyError(f"faces must be a list of face indices, got {faces!r:.60}")
    idx = idx.astype(np.int64)
    if len(idx) and (idx.min() < 0 or idx.max() >= count):
        raise TabbyError(f"face indices must be in 0..{count - 1}")
    return np.unique(idx)
