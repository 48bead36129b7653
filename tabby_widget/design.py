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
from ._checks import number
from .build import Texture, build_solid
from .elements import Element
from .errors import LogError, PlacementError, TabbyError
from .geodesic import Patch, map_patch
from .io import write_solid
from .surface import Surface, SurfacePoint

Listener = Callable[[dict[str, Any]], None]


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
        sp = self.surface.snap(at)
        xyz = self.surface.point(sp)
        n = self.surface.normal(sp)
        p = Placement(pid, element, sp, rot, sc, tuple(xyz.tolist()), tuple(n.tolist()))  # type: ignore[arg-type]
        self.patch(p)
        return p

    # ------------------------------------------------------------------ operations
    def place(
        self, element: Element, at: Any, *, rotation: float = 0.0, scale: float = 1.0
    ) -> Placement:
        """Place ``element`` with its centre at ``at`` (a 3D point, snapped, or a SurfacePoint).

        The new placement becomes the selection.
        """
        s = self._state
        p = self._make(s.next_id, element, at, rotation, scale)
        self._commit(
            {
                "op": "place",
                "element": element.to_dict(),
                "at": p.at.to_dict(),
                "rotation": p.rotation,
                "scale": p.scale,
            },
            replace(s, placements=(*s.placements, p), selected=p.id, next_id=s.next_id + 1),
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

    # ------------------------------------------------------------------ output
    def build(self) -> trimesh.Trimesh:
        """The textured solid: watertight and a volume, or :class:`BuildError`."""
        s = self._state
        key = (s.placements, s.texture)
        if self._built is None or self._built[0] != key:
            patches = [self.patch(p) for p in s.placements]
            mesh = build_solid(self.surface, s.placements, patches, s.texture)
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
