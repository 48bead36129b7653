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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import trimesh

from . import log as oplog
from . import suggest
from ._checks import number
from .build import Texture, build_layers, build_solid
from .elements import Element
from .errors import BuildError, ExportError, LogError, PlacementError, TabbyError
from .geodesic import Patch, map_patch, map_patches
from .io import write_solid
from .limits import limits
from .ops import Changes, Faces, Whole
from .ops import record as _record
from .patterns import Pattern, PatternError, Spec
from .regions import Region, selector
from .surface import Surface, SurfacePoint

Listener = Callable[[dict[str, Any]], None]

#: Footprint patches kept in memory beyond those of the current placements.
_PATCH_CACHE = 20_000
#: A point farther than this many part sizes from the part is not meant for it.
_FAR = 1000.0
#: The smallest element, as a fraction of the part's size (smaller cannot be built).
_TINY = 1e-4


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
    #: Textures set on some placements, in order (a later layer overrides earlier ones for
    #: the placements it covers); ``texture`` applies to every placement none covers.
    layers: tuple[TextureLayer, ...] = ()
    #: A curve offered along a drawn line (:meth:`Design.suggest_stroke`), offered while
    #: the placements are still those it was drawn over.
    stroke: LineOffer | None = None


@dataclass(frozen=True)
class TextureLayer:
    """A texture set on some placements: ``ids`` (a tuple) or the accepted pattern ``pattern``.

    A pattern layer covers whatever placements that pattern holds now (after
    :meth:`Design.update_pattern` too).
    """

    texture: Texture
    ids: frozenset[int] | None = None
    pattern: int | None = None

    def covers(self, placement: Placement, state: DesignState) -> bool:
        if self.pattern is not None:
            return placement.id in state.patterns[self.pattern].ids
        return self.ids is not None and placement.id in self.ids


@dataclass(frozen=True)
class LineOffer:
    """The curve suggestion a drawn line made, and the placements it was drawn over."""

    suggestion: suggest.Suggestion
    anchor: int
    over: tuple[Placement, ...]


@dataclass(frozen=True)
class AcceptedPattern:
    """A pattern the designer accepted, the region it fills, and the placements it made."""

    pattern: Pattern
    region: Region
    ids: tuple[int, ...]


class Design:
    """A textured part being designed: placements, texture settings, undo and the log.

    Every operation validates its input, and either applies (one record more in
    :attr:`log`, undoable) or raises a :class:`~tabby_widget.TabbyError` and changes
    nothing.

    Parameters
    ----------
    surface : Surface or trimesh.Trimesh
        A trimesh is made a :class:`Surface` (repaired where safe).

    Raises
    ------
    TypeError
        ``surface`` is neither (a programming error, as for a wrong keyword).
    MeshError
        The trimesh cannot be made a closed surface.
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
        self._suggested: tuple[tuple[Any, ...], list[suggest.Suggestion], list[str]] | None = None

    def __repr__(self) -> str:
        return (
            f"<Design on {self.surface.name!r}: {len(self.placements)} placements, "
            f"{self.texture_settings.kind}>"
        )

    # ------------------------------------------------------------------ state
    @property
    def state(self) -> DesignState:
        """The current immutable state (what undo and redo restore).

        Returns
        -------
        DesignState
        """
        return self._state

    @property
    def placements(self) -> list[Placement]:
        """The placements, in the order they were made.

        Returns
        -------
        list of Placement
        """
        return list(self._state.placements)

    @property
    def selected(self) -> Placement | None:
        """The selected placement (what :meth:`paste` copies), or None.

        Returns
        -------
        Placement or None
        """
        sel = self._state.selected
        return None if sel is None else self._find(sel)

    @property
    def texture_settings(self) -> Texture:
        """The texture of every placement no targeted texture covers (set by :meth:`texture`
        without a target).

        Returns
        -------
        Texture
        """
        return self._state.texture

    @property
    def texture_layers(self) -> list[TextureLayer]:
        """The textures set on some placements, oldest first (later ones win).

        Returns
        -------
        list of TextureLayer
        """
        return list(self._state.layers)

    def texture_of(self, placement: Placement | int) -> Texture:
        """The texture ``placement`` is built with: the last layer covering it, else
        :attr:`texture_settings`.

        Parameters
        ----------
        placement : Placement or int
            The placement or its id.

        Returns
        -------
        Texture

        Raises
        ------
        PlacementError
            If there is no such placement.
        """
        return self._texture_of(self._find(placement), self._state)

    @staticmethod
    def _texture_of(placement: Placement, state: DesignState) -> Texture:
        for layer in reversed(state.layers):
            if layer.covers(placement, state):
                return layer.texture
        return state.texture

    @property
    def log(self) -> list[dict[str, Any]]:
        """The operations so far, as plain-JSON records (schema :data:`tabby_widget.ops.VERSION`).

        Returns
        -------
        list of dict
            Copies: changing them does not change the design.
        """
        return [dict(r) for r in self._log]

    @property
    def can_undo(self) -> bool:
        """Whether :meth:`undo` has something to undo.

        Returns
        -------
        bool
        """
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether :meth:`redo` has something to redo.

        Returns
        -------
        bool
        """
        return bool(self._redo)

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Call ``listener(record)`` after every committed operation.

        Parameters
        ----------
        listener : callable
            Takes the new log record. An exception it raises is turned into a warning.

        Returns
        -------
        unsubscribe : callable
            Call it (no arguments) to stop the calls.
        """
        self._listeners.append(listener)

        def unsubscribe() -> None:
            if listener in self._listeners:
                self._listeners.remove(listener)

        return unsubscribe

    def _commit(self, record: dict[str, Any], state: DesignState, *, undoable: bool = True) -> None:
        """Make ``state`` current and log ``record`` (already normalised by :func:`ops.record`)."""
        if undoable:
            self._undo.append(self._state)
            self._redo.clear()
        self._state = state
        self._log.append(record)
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
        """The placement's footprint bent onto the surface (cached).

        Parameters
        ----------
        placement : Placement

        Returns
        -------
        Patch
            ``points (k, 3)``, ``normals (k, 3)``, ``triangles (j, 3)`` and the 2D layout.

        Raises
        ------
        PlacementError
            If the element does not fit there (it would fold or wrap over itself).
        """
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

        Parameters
        ----------
        placement : Placement or int
            The placement or its id.

        Returns
        -------
        vertices : (k, 3) float
        faces : (j, 3) int

        Raises
        ------
        PlacementError
            If there is no such placement.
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
        self._check_size(element, sc)
        p = self._placement(pid, element, self._snap(at), rot, sc)
        self.patch(p)
        return p

    def _snap(self, at: Any) -> SurfacePoint:
        """``at`` on the surface; a point implausibly far from the part is refused first."""
        if not isinstance(at, SurfacePoint):
            try:
                p = np.asarray(at, dtype=np.float64)
            except (TypeError, ValueError):
                p = None
            if p is not None and p.shape == (3,) and np.all(np.isfinite(p)):
                centre = self.surface.vertices.min(axis=0) + self.surface.extent / 2
                far = float(np.abs(p - centre).max())  # no overflow, unlike a norm
                if not far <= _FAR * self.surface.scale:
                    raise PlacementError(
                        f"the point {tuple(round(float(x), 3) for x in p)} is {far:.3g} mm "
                        f"from the part, which is only {self.surface.scale:.3g} mm across"
                    )
        return self.surface.snap(at)

    def _check_size(self, element: Element, scale: float) -> None:
        """Refuse an element far larger than the part or too small to make, before mapping."""
        size = element.size * scale
        whole = self.surface.scale
        if not size <= whole:
            raise PlacementError(
                f"the element ({size:.3g} mm across at scale {scale:g}) does not fit on the "
                f"surface: it is larger than the whole part ({whole:.3g} mm across)"
            )
        if not size >= _TINY * whole:
            raise PlacementError(
                f"the element ({size:.3g} mm across at scale {scale:g}) is too small to make "
                f"on this part (under {_TINY * whole:.3g} mm, 1/{1 / _TINY:,.0f} of its size)"
            )

    def _check_count(self, adding: int, removing: int = 0, what: str = "") -> None:
        """Refuse an operation that would leave more than ``limits.max_elements`` placements."""
        total = len(self._state.placements) - removing + adding
        limits.check(
            "max_elements",
            total,
            PlacementError,
            what or f"the design would hold {total:,} elements",
        )

    def _placement(
        self, pid: int, element: Element, sp: SurfacePoint, rotation: float, scale: float
    ) -> Placement:
        """A Placement with its position and normal filled in (no validation, no mapping)."""
        return self._placements(pid, element, [Spec(sp, rotation, scale)])[0]

    def _placements(
        self, first_id: int, element: Element, specs: Sequence[Spec]
    ) -> list[Placement]:
        """:meth:`_placement` of a pattern's specs at once (ids from ``first_id`` on)."""
        if not specs:
            return []
        faces = np.array([sp.at.face for sp in specs], dtype=np.int64)
        bary = np.array([sp.at.bary for sp in specs], dtype=np.float64)
        xyz = self.surface.points(faces, bary).tolist()
        nxyz = self.surface.normals(faces, bary).tolist()
        return [
            Placement(
                first_id + i,
                element,
                sp.at,
                float(sp.rotation),
                float(sp.scale),
                tuple(x),
                tuple(n),
            )
            for i, (sp, x, n) in enumerate(zip(specs, xyz, nxyz, strict=True))
        ]

    # ------------------------------------------------------------------ operations
    def place(
        self, element: Element, at: Any, *, rotation: float = 0.0, scale: float = 1.0
    ) -> Placement:
        """Place ``element`` with its centre at ``at``; the new placement becomes the selection.

        The first placement (or one outside the current region) also sets :attr:`region`.

        Parameters
        ----------
        element : Element
        at : (3,) float or SurfacePoint
            A 3D point (snapped to the closest point of the surface) or a surface point.
        rotation : float
            Degrees, counter-clockwise seen from outside (see :meth:`Surface.tangent_frame`).
        scale : float
            Positive; the element's size is multiplied by it.

        Returns
        -------
        Placement

        Raises
        ------
        PlacementError
            ``at`` is not three finite numbers or is far from the part; rotation or scale is not
            finite (or scale not positive); the element at this scale is larger than the part or
            too small to make, does not fit where asked, or the design would hold more than
            ``tw.limits.max_elements`` elements.
        """
        s = self._state
        self._check_count(1)
        p = self._make(s.next_id, element, at, rotation, scale)
        region = s.region
        if region is None or not region.mask[p.at.face]:
            try:
                region = self._infer_region(p.at)
            except TabbyError:  # placing must not fail on inference: take the whole part
                region = selector(self.surface).whole(p.at.face)
        self._commit(
            _record(
                "place",
                PlacementError,
                element=element,
                at=p.at,
                rotation=p.rotation,
                scale=p.scale,
            ),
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
        """Place a copy of the selected placement's element; the copy becomes the selection.

        Parameters
        ----------
        at : (3,) float or SurfacePoint
        rotation, scale : float, optional
            Default: the selected placement's.

        Returns
        -------
        Placement

        Raises
        ------
        PlacementError
            Nothing is selected, or as :meth:`place`.
        """
        src = self.selected
        if src is None:
            raise PlacementError("nothing is selected to paste: place or select an element first")
        s = self._state
        self._check_count(1)
        rot = src.rotation if rotation is None else rotation
        sc = src.scale if scale is None else scale
        p = self._make(s.next_id, src.element, at, rot, sc)
        self._commit(
            _record("paste", PlacementError, at=p.at, rotation=p.rotation, scale=p.scale),
            replace(s, placements=(*s.placements, p), selected=p.id, next_id=s.next_id + 1),
        )
        return p

    def move(
        self,
        placement: Placement | int,
        to: Any = None,
        *,
        rotation: float | None = None,
        scale: float | None = None,
        element: Element | None = None,
    ) -> Placement:
        """Move a placement, turn or scale it, or swap its element; its id stays.

        Parameters
        ----------
        placement : Placement or int
            The placement or its id.
        to : (3,) float or SurfacePoint, optional
            Default: where it is.
        rotation, scale : float, optional
            Default: the placement's own.
        element : Element, optional
            Another element for this placement (its footprint is mapped anew); default:
            the placement's own.

        Returns
        -------
        Placement
            The moved placement.

        Raises
        ------
        PlacementError
            No such placement, or as :meth:`place` (the same size checks for a new element).
        """
        old = self._find(placement)
        rot = old.rotation if rotation is None else rotation
        sc = old.scale if scale is None else scale
        el = old.element if element is None else element
        p = self._make(old.id, el, old.at if to is None else to, rot, sc)
        s = self._state
        rec = _record(
            "move",
            PlacementError,
            id=old.id,
            to=p.at,
            rotation=p.rotation,
            scale=p.scale,
            element=None if element is None else el,
        )
        self._commit(
            rec, replace(s, placements=tuple(p if q.id == old.id else q for q in s.placements))
        )
        return p

    def remove(self, placement: Placement | int) -> None:
        """Remove a placement (the selection is cleared if it was selected).

        Parameters
        ----------
        placement : Placement or int
            The placement or its id.

        Returns
        -------
        None

        Raises
        ------
        PlacementError
            If there is no such placement.
        """
        old = self._find(placement)
        s = self._state
        self._commit(
            _record("remove", PlacementError, id=old.id),
            replace(
                s,
                placements=tuple(q for q in s.placements if q.id != old.id),
                selected=None if s.selected == old.id else s.selected,
            ),
        )

    def select(self, placement: Placement | int | None) -> Placement | None:
        """Select a placement, or clear the selection with None.

        Parameters
        ----------
        placement : Placement, int or None

        Returns
        -------
        Placement or None
            The selection.

        Raises
        ------
        PlacementError
            If there is no such placement.
        """
        pid = None if placement is None else self._find(placement).id
        self._commit(_record("select", PlacementError, id=pid), replace(self._state, selected=pid))
        return self.selected

    def texture(
        self,
        kind: str = "bump",
        *,
        target: Any = None,
        min_gap: float | None = None,
        **params: Any,
    ) -> Texture:
        """Set how elements become geometry: for every placement, or for some (a layer).

        Parameters
        ----------
        kind : {'bump', 'deboss', 'hole', 'hollow'}
        target : None, list of (Placement or int), PatternHandle, int or "selection"
            None: every placement (and it replaces every layer set before). A list of
            placements or ids; an accepted pattern (its handle, or its index), which covers
            the placements it holds now and after :meth:`update_pattern`; or "selection",
            the selected placement. A later layer overrides earlier ones for the placements
            it covers; the others keep theirs (see :meth:`texture_of`).
        min_gap : float, optional
            Footprints closer than this (mm) are merged; default: keep the current one.
        **params : float
            The kind's sizes (mm): ``height`` (bump), ``depth`` (deboss; for ``hole`` the thickest
            wall it may cut), ``thickness`` and ``depth`` (hollow).

        Returns
        -------
        Texture

        Raises
        ------
        BuildError
            An unknown kind, a parameter the kind does not take, or a value that is not a
            positive finite number.
        PlacementError
            A target that names no placement of this design, or "selection" with nothing
            selected.
        TabbyError
            A target pattern that was not accepted, or a target of another kind.
        """
        if not isinstance(kind, str):
            raise BuildError(f"the texture kind must be a name such as 'bump', got {kind!r:.40}")
        s = self._state
        gap = s.texture.min_gap if min_gap is None else min_gap
        tex = Texture.make(kind, min_gap=gap, **params)
        resolved = self._resolve_target(target)
        rec = _record("texture", BuildError, **tex.to_dict(), target=resolved)
        if resolved is None:
            state = replace(s, texture=tex, layers=())
        elif isinstance(resolved, dict):
            layer = TextureLayer(tex, pattern=resolved["pattern"])
            state = replace(s, layers=(*s.layers, layer))
        else:
            state = replace(s, layers=(*s.layers, TextureLayer(tex, ids=frozenset(resolved))))
        self._commit(rec, state)
        return tex

    def _resolve_target(self, target: Any) -> list[int] | dict[str, int] | None:
        """A texture target as the log records it: None, sorted ids or {"pattern": index}."""
        s = self._state
        if target is None:
            return None
        if isinstance(target, str):
            if target != "selection":
                raise TabbyError(
                    f"a texture target is a list of placements, a pattern or 'selection', "
                    f"got {target[:40]!r}"
                )
            if s.selected is None:
                raise PlacementError("nothing is selected to texture: select a placement first")
            return [s.selected]
        if isinstance(target, PatternHandle) or (
            isinstance(target, (int, np.integer)) and not isinstance(target, (bool, np.bool_))
        ):
            if isinstance(target, PatternHandle):
                if target._design is not self:
                    raise TabbyError("the target pattern belongs to another design")
                index = target._index
            else:
                index = int(target)
            n = len(s.patterns)
            if not -n <= index < n:
                raise TabbyError(f"there is no pattern {index} to texture (there are {n} accepted)")
            return {"pattern": index % n}
        if isinstance(target, Placement):
            target = [target]
        if not isinstance(target, (list, tuple, set, frozenset, np.ndarray)):
            raise TabbyError(
                "a texture target is a list of placements, a pattern or 'selection', "
                f"got {type(target).__name__}"
            )
        ids = {self._find(p).id for p in target}
        if not ids:
            raise PlacementError("the texture target lists no placements")
        return sorted(ids)

    def undo(self) -> None:
        """Go back one operation (the undo is itself logged).

        Returns
        -------
        None

        Raises
        ------
        TabbyError
            If there is nothing to undo.
        """
        if not self._undo:
            raise TabbyError("nothing to undo")
        self._redo.append(self._state)
        state = self._undo.pop()
        self._commit(_record("undo"), state, undoable=False)

    def redo(self) -> None:
        """Redo the last undone operation (logged).

        Returns
        -------
        None

        Raises
        ------
        TabbyError
            If there is nothing to redo.
        """
        if not self._redo:
            raise TabbyError("nothing to redo")
        self._undo.append(self._state)
        state = self._redo.pop()
        self._commit(_record("redo"), state, undoable=False)

    # ------------------------------------------------------------------ regions
    @property
    def region(self) -> Region | None:
        """The faces the current work fills (set by the first placement), or None.

        Returns
        -------
        Region or None
        """
        return self._state.region

    @property
    def segment_labels(self) -> np.ndarray:
        """The candidate region of every face, computed once per surface.

        Returns
        -------
        labels : (m,) int
        """
        return selector(self.surface).labels

    def _infer_region(self, at: SurfacePoint, method: str | None = None) -> Region:
        sel = selector(self.surface)
        return sel.infer(at) if method is None else sel.infer(at, method=method)

    def _need_region(self) -> Region:
        if self._state.region is None:
            raise TabbyError("there is no region yet: place an element or select a region first")
        return self._state.region

    def select_region(self, at: Any, *, method: str | None = None) -> Region:
        """Make the region under ``at`` the current one.

        Parameters
        ----------
        at : (3,) float or SurfacePoint
        method : {'grow', 'harmonic'}, optional
            How the region is inferred; default the selector's.

        Returns
        -------
        Region

        Raises
        ------
        PlacementError
            ``at`` is not a point on or near the part.
        TabbyError
            An unknown method, or no region can be inferred there.
        """
        if method is not None and not isinstance(method, str):
            raise TabbyError(f"the region method must be a name such as 'grow', got {method!r:.40}")
        sp = self._snap(at)
        region = self._infer_region(sp, method)
        rec = _record("select_region", TabbyError, at=sp, method=method)
        self._commit(rec, replace(self._state, region=region))
        return region

    def grow_region(self, rings: int = 1) -> Region:
        """Grow the region by ``rings`` rings of faces.

        Parameters
        ----------
        rings : int
            From 1 to 10000.

        Returns
        -------
        Region

        Raises
        ------
        TabbyError
            There is no region yet, or ``rings`` is not a whole number in range.
        """
        return self._step_region("grow_region", rings)

    def shrink_region(self, rings: int = 1) -> Region:
        """Shrink the region by ``rings`` rings of faces.

        Parameters
        ----------
        rings : int
            From 1 to 10000.

        Returns
        -------
        Region

        Raises
        ------
        TabbyError
            There is no region yet, or ``rings`` is not a whole number in range.
        """
        return self._step_region("shrink_region", rings)

    def _step_region(self, op: str, rings: Any) -> Region:
        """Grow or shrink (``op``) the region by ``rings`` rings of faces: one logged op."""
        n = _rings(rings)
        sel = selector(self.surface)
        step = sel.grow if op == "grow_region" else sel.shrink
        region = step(self._need_region(), n)
        self._commit(_record(op, rings=n), replace(self._state, region=region))
        return region

    def paint_region(self, faces: Any, *, erase: bool = False) -> Region:
        """Add faces to the region (a brush stroke), or remove them with ``erase=True``.

        Parameters
        ----------
        faces : (k,) int array-like
            Face indices of the surface.
        erase : bool

        Returns
        -------
        Region

        Raises
        ------
        TabbyError
            ``faces`` are not face indices of this surface, ``erase`` is not a bool, or there is
            no region to erase from.
        """
        idx = _face_list(faces, len(self.surface.faces))
        if not isinstance(erase, (bool, np.bool_)):
            raise TabbyError(f"erase must be True or False, got {erase!r:.40}")
        sel = selector(self.surface)
        current = self._state.region
        if current is None:
            if erase:
                raise TabbyError("there is no region to erase from")
            current = Region(np.zeros(0, dtype=np.int64), len(self.surface.faces))
        region = sel.remove(current, idx) if erase else sel.add(current, idx)
        self._commit(
            _record("paint_region", faces=idx, erase=bool(erase)),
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
        """Ranked pattern suggestions for the current demonstration (may be empty).

        Returns
        -------
        list of Suggestion
            Best first; computed on demand and cached until the demonstration changes.
        """
        offer = self._stroke_offer()
        return ([offer.suggestion] if offer else []) + self._demo_suggestions()

    def _stroke_offer(self) -> LineOffer | None:
        """The curve along the drawn line, while the placements are those it was drawn over."""
        s = self._state
        return s.stroke if s.stroke is not None and s.stroke.over == s.placements else None

    def _demo_suggestions(self) -> list[suggest.Suggestion]:
        s = self._state
        demos = suggest.demonstration(self._free_placements())
        if s.region is None or len(demos) < 2:
            return []
        key = (tuple(demos), s.region, s.rejected)
        cached = self._suggested
        if cached is None or cached[0] != key:
            refused: list[str] = []
            try:
                found = suggest.infer(
                    self.surface, demos, s.region.mask, s.rejected, refused=refused
                )
            except TabbyError:  # a demonstration that suggests nothing is not an error
                found = []
            self._suggested = (key, found, refused)
            cached = self._suggested
        return list(cached[1])

    @property
    def suggestion(self) -> suggest.Suggestion | None:
        """The best suggestion, or None.

        Returns
        -------
        Suggestion or None
        """
        found = self.suggestions
        return found[0] if found else None

    def suggestion_shadow(self, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Footprints of suggestion ``index`` bent onto the surface, for drawing.

        Elements that do not fit are left out.

        Parameters
        ----------
        index : int

        Returns
        -------
        vertices : (k, 3) float
        faces : (j, 3) int

        Raises
        ------
        TabbyError
            If there is no such suggestion.
        """
        found = self.suggestions
        if not 0 <= index < len(found):
            raise TabbyError(f"there is no suggestion {index} (there are {len(found)})")
        sug = found[index]
        cands = self._placements(0, sug.pattern.element, sug.specs)
        patches = [
            self._patches[_key(p)] for p, ok in zip(cands, self._map_many(cands), strict=True) if ok
        ]
        if not patches:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        lift = 2e-3 * self.surface.scale
        sizes = np.array([len(patch.points) for patch in patches])
        offsets = np.repeat(np.r_[0, np.cumsum(sizes)[:-1]], [len(q.triangles) for q in patches])
        vertices = np.concatenate([q.points + lift * q.normals for q in patches])
        return vertices, np.concatenate([q.triangles for q in patches]) + offsets[:, None]

    def suggest_stroke(self, points: Any, *, spacing: float | None = None) -> suggest.Suggestion:
        """Offer a curve pattern of the selected placement along a line drawn on the surface.

        The curve runs through the selected placement and along the line (from its end
        nearer the placement), inside :attr:`region`; it becomes ``suggestions[0]``, so
        ``accept(0)`` makes it a pattern (replacing the selected placement) and ``reject()``
        withdraws it. It is offered until the placements change.

        Parameters
        ----------
        points : sequence of (3,) float or SurfacePoint
            The line, in order: 2 to ``tw.limits.max_stroke_points`` points (3D points are
            snapped to the surface).
        spacing : float, optional
            Arc length (mm) between elements; default the element's size plus the
            texture's ``min_gap``.

        Returns
        -------
        Suggestion
            Its ``pattern`` is a ``Pattern(kind='curve')``.

        Raises
        ------
        PlacementError
            Nothing is selected, or a point is not finite or far from the part.
        PatternError
            Fewer than 2 distinct points, more than ``tw.limits.max_stroke_points``, a
            spacing that is not a positive number, or no element fits along the line.
        """
        sel = self.selected
        if sel is None:
            raise PlacementError("select the placement to repeat along the line first")
        if isinstance(points, (str, bytes)) or not hasattr(points, "__len__"):
            raise PatternError(f"a line is a list of points, got {type(points).__name__}")
        n = len(points)
        limits.check("max_stroke_points", n, PatternError, f"the line has {n:,} points")
        snapped = [self._snap(p) for p in points]
        step = None if spacing is None else number(spacing, "spacing", PatternError)
        tex = self._texture_of(sel, self._state)
        step = sel.size + tex.min_gap if step is None else step
        region = self._need_region()
        line = _thin_line(self.surface, sel, snapped, step, region.mask)
        xyz = np.array([self.surface.point(p) for p in line])
        length = float(np.linalg.norm(np.diff(xyz, axis=0), axis=1).sum())
        limits.check(
            "max_elements",
            len(self._state.placements) + int(min(length / step, 1e18)),
            PatternError,
            f"this line would make about {length / step:,.0f} elements",
        )
        pattern = Pattern(
            "curve",
            element=sel.element,
            at=sel.at,
            rotation=sel.rotation,
            scale=sel.scale,
            points=line,
            spacing=step,
            min_gap=0.0,  # the spacing is the designer's; the build merges what nearly touches
        )
        specs = pattern.generate(self.surface, region.mask)
        limits.check(
            "max_elements",
            len(self._state.placements) - 1 + len(specs),
            PatternError,
            f"this line would make {len(specs):,} elements",
        )
        centres = np.array([self.surface.point(sp.at) for sp in specs]).reshape(-1, 3)
        if not len(centres) or np.linalg.norm(centres - sel.point, axis=1).min() > 0.25 * step:
            specs = [Spec(sel.at, sel.rotation, sel.scale), *specs]
        label = pattern.label(len(specs))
        key = f"stroke:{sel.id}:{step:.6g}:{len(line)}:{label}"
        sug = suggest.Suggestion("curve", label, 1.0, pattern, tuple(specs), key)
        s = self._state
        rec = _record("suggest_stroke", PatternError, points=snapped, spacing=spacing)
        self._commit(rec, replace(s, stroke=LineOffer(sug, sel.id, s.placements)))
        return sug

    def _realise(
        self, pattern: Pattern, specs: list[Spec], first_id: int
    ) -> tuple[list[Placement], int]:
        """Placements for a pattern's specs (those that fit); returns them and the next id."""
        out: list[Placement] = []
        pid = first_id
        cands = self._placements(first_id, pattern.element, specs)
        fits = self._map_many(cands)
        for p, ok in zip(cands, fits, strict=True):
            if not ok:  # an element that does not fit there is dropped, not an error
                continue
            out.append(p if p.id == pid else replace(p, id=pid))
            pid += 1
        return out, pid

    def _map_many(self, placements: list[Placement]) -> list[bool]:
        """Map the footprints of ``placements`` in one batch into the cache; which fit."""
        keys = [_key(p) for p in placements]
        todo: dict[tuple[Any, ...], Placement] = {}
        for k, p in zip(keys, placements, strict=True):
            if k not in self._patches and k not in todo:
                todo[k] = p
        jobs = []
        xs, ys, _ = self.surface.tangent_frames(
            np.array([p.at.face for p in todo.values()], dtype=np.int64),
            np.array([p.rotation for p in todo.values()], dtype=np.float64),
        )
        scaled: dict[tuple[Element, float], shapely.Geometry] = {}
        for p, x, y in zip(todo.values(), xs, ys, strict=True):
            geom = scaled.get((p.element, p.scale))
            if geom is None:
                geom = p.element.geometry
                if p.scale != 1.0:
                    geom = shapely.affinity.scale(geom, p.scale, p.scale, origin=(0, 0))
                scaled[(p.element, p.scale)] = geom
            jobs.append((p.at, x, y, geom))
        failed: set[tuple[Any, ...]] = set()
        if len(self._patches) + len(todo) > _PATCH_CACHE:  # suggestions come and go
            keep = {_key(p) for p in self._state.placements} | set(keys)
            self._patches = {k: v for k, v in self._patches.items() if k in keep}
        for k, res in zip(todo, map_patches(self.surface, jobs), strict=True):
            if isinstance(res, Patch):
                self._patches[k] = res
            else:
                failed.add(k)
        return [k not in failed for k in keys]

    def accept(self, index: int = 0) -> list[Placement]:
        """Accept suggestion ``index`` (the best by default).

        Its placements replace the demonstration and become a pattern, adjustable through
        :attr:`pattern`; elements that do not fit where the pattern puts them are left out.

        Parameters
        ----------
        index : int

        Returns
        -------
        list of Placement
            The placements the pattern made.

        Raises
        ------
        TabbyError
            There is no suggestion, or no suggestion ``index``.
        PlacementError
            The design would hold more than ``tw.limits.max_elements`` elements.
        """
        found = self.suggestions
        if not found:
            refused = self._suggested[2] if self._suggested is not None else []
            if refused:  # candidates were made and refused: say why, not "demonstrate"
                raise PlacementError(f"there is no suggestion to accept: {refused[0]}")
            raise TabbyError(
                "there is no suggestion to accept: place an element and paste a copy or two"
            )
        i = _suggestion_index(index, len(found))
        sug = found[i]
        s = self._state
        offer = self._stroke_offer()
        if offer is not None and i == 0:  # the curve along a drawn line replaces its anchor
            demo_ids = {offer.anchor}
        else:
            demo_ids = {p.id for p in suggest.demonstration(self._free_placements())}
        self._check_count(
            len(sug.specs),
            len(demo_ids),
            f"this pattern would make {len(sug.specs):,} elements",
        )
        made, next_id = self._realise(sug.pattern, list(sug.specs), s.next_id)
        region = self._need_region()
        self._commit(
            _record("accept", index=i, key=sug.key),
            replace(
                s,
                placements=tuple(p for p in s.placements if p.id not in demo_ids) + tuple(made),
                selected=None,
                next_id=next_id,
                stroke=None,
                patterns=(
                    *s.patterns,
                    AcceptedPattern(sug.pattern, region, tuple(p.id for p in made)),
                ),
            ),
        )
        return made

    def reject(self, index: int = 0) -> None:
        """Turn down suggestion ``index`` (the best by default); it is not offered again.

        Parameters
        ----------
        index : int

        Returns
        -------
        None

        Raises
        ------
        TabbyError
            There is no suggestion, or no suggestion ``index``.
        """
        found = self.suggestions
        if not found:
            raise TabbyError("there is no suggestion to reject")
        i = _suggestion_index(index, len(found))
        key = found[i].key
        s = self._state
        if i == 0 and self._stroke_offer() is not None:  # the drawn line's curve: withdrawn
            state = replace(s, stroke=None)
        else:
            state = replace(s, rejected=s.rejected | {key})
        self._commit(_record("reject", index=i, key=key), state)

    @property
    def pattern(self) -> PatternHandle | None:
        """The most recently accepted pattern, to adjust with ``.update(...)``; or None.

        Returns
        -------
        PatternHandle or None
        """
        return PatternHandle(self, len(self._state.patterns) - 1) if self._state.patterns else None

    @property
    def patterns(self) -> list[PatternHandle]:
        """Every accepted pattern, oldest first.

        Returns
        -------
        list of PatternHandle
        """
        return [PatternHandle(self, i) for i in range(len(self._state.patterns))]

    def update_pattern(self, index: int = -1, **changes: Any) -> list[Placement]:
        """Change an accepted pattern; its placements are regenerated, all others stay.

        Parameters
        ----------
        index : int
            Which pattern (negative counts from the last).
        **changes
            ``spacing``, ``spacing_v``, ``count`` / ``count_u``, ``count_v``, ``rotation``,
            ``scale``, ``rotation_step``, ``scale_step``, ``fill`` ('drop' | 'clip'), ``loop``,
            ``min_gap``, ``step_u``, ``step_v``, ``element`` (an Element), ``region`` (a Region).

        Returns
        -------
        list of Placement
            The placements the changed pattern made.

        Raises
        ------
        TabbyError
            No such pattern, or a region of another mesh.
        PatternError
            A change the pattern does not take or an invalid value; or the pattern would make
            more than ``tw.limits.max_elements`` elements (estimated before generating it).
        """
        s = self._state
        if not s.patterns:
            raise TabbyError("there is no accepted pattern to update")
        n = len(s.patterns)
        index = Whole().norm(index, "the pattern index", TabbyError)
        if not -n <= index < n:
            raise TabbyError(f"there is no pattern {index} (there are {n})")
        k = index % n
        ap = s.patterns[k]
        if "region" in changes and not isinstance(changes["region"], Region):
            raise TabbyError(f"region must be a tw.Region, got {type(changes['region']).__name__}")
        # normalised first, so that the live call and its replay see the very same values
        rec = _record("update_pattern", PatternError, index=k, changes=changes)
        given = Changes().decode(rec["changes"])
        region = given.pop("region", ap.region)
        m = len(self.surface.faces)
        for sp in (given.get("at"), *given.get("points", ())):
            if sp is not None and not 0 <= sp.face < m:
                raise TabbyError(f"face {sp.face} is not on this surface (it has {m} faces)")
        if region.face_count != len(self.surface.faces):
            raise TabbyError(
                f"the region is of a mesh with {region.face_count} faces; this one has "
                f"{len(self.surface.faces)}"
            )
        # a fresh copy either way: generate() writes the label's facts into the pattern it
        # runs on, and the committed one (in the state and the undo history) must keep its
        # own if this update is refused
        pattern = ap.pattern.update(**given) if given else replace(ap.pattern, _extra={})
        old = set(ap.ids)
        others = sum(1 for p in s.placements if p.id not in old)
        estimate = _estimate_count(self.surface, pattern, region)
        if estimate is not None:
            limits.check(
                "max_elements",
                others + estimate,
                PatternError,
                f"this pattern would make about {estimate:,} elements",
            )
        specs = pattern.generate(self.surface, region.mask)
        limits.check(
            "max_elements",
            others + len(specs),
            PatternError,
            f"this pattern would make {len(specs):,} elements",
        )
        made, next_id = self._realise(pattern, specs, s.next_id)
        patterns = list(s.patterns)
        patterns[k] = AcceptedPattern(pattern, region, tuple(p.id for p in made))
        self._commit(
            rec,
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
        """The textured solid (cached until the placements or the texture change).

        Returns
        -------
        trimesh.Trimesh
            Watertight and a volume.

        Raises
        ------
        BuildError
            If the texture cannot be made into a watertight solid with these settings.
        """
        return self._solid().copy()

    def _solid(self) -> trimesh.Trimesh:
        """The cached solid itself (not a copy): for readers that do not change it."""
        s = self._state
        # placements of a fill='clip' pattern are clipped to its region at build time
        clipped = tuple((ap.region, ap.ids) for ap in s.patterns if ap.pattern.fill == "clip")
        kinds = tuple(self._texture_of(p, s) for p in s.placements) if s.layers else ()
        key = (s.placements, s.texture, clipped, kinds)
        if self._built is None or self._built[0] != key:
            patches = [self.patch(p) for p in s.placements]
            clip_to = {pid: region.mask for region, ids in clipped for pid in ids}
            clip = [clip_to.get(p.id) for p in s.placements] if clip_to else None
            groups: dict[Texture, list[int]] = {}
            for i, tex in enumerate(kinds):
                groups.setdefault(tex, []).append(i)
            if len(groups) <= 1:  # one texture for all: the single-boolean build
                tex = next(iter(groups), s.texture)
                mesh = build_solid(self.surface, s.placements, patches, tex, clip)
            else:
                mesh = build_layers(
                    self.surface,
                    [
                        (
                            tex,
                            idx,
                            [s.placements[i] for i in idx],
                            [patches[i] for i in idx],
                            None if clip is None else [clip[i] for i in idx],
                        )
                        for tex, idx in groups.items()
                    ],
                )
            self._built = (key, mesh)
        return self._built[1]

    def export(self, path: str | Path, *, check: bool = True) -> Path:
        """Build and write ``path`` (.stl, .3mf or .obj by suffix).

        The file is written atomically and only after its bytes read back as a watertight
        solid; ``check=False`` skips that read-back (your choice, not the default).

        Parameters
        ----------
        path : str or Path
        check : bool

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        BuildError
            As :meth:`build`.
        ExportError
            An unknown suffix, a file that cannot be written, or one that does not read back
            as a watertight solid.
        """
        return write_solid(self._solid(), path, check=check)  # write_solid only reads it

    # ------------------------------------------------------------------ log, replay
    def apply(self, record: dict[str, Any]) -> Any:
        """Run one log record as an operation (what replay does).

        Parameters
        ----------
        record : dict
            A record of :attr:`log`; validated and normalised first.

        Returns
        -------
        Any
            What the operation returns.

        Raises
        ------
        LogError
            A malformed record.
        TabbyError
            As the operation.
        """
        return oplog.apply(self, record)

    def save(self, path: str | Path) -> Path:
        """Write the design (where its surface comes from, and the log) as JSON.

        A sample is named with its parameters, an unchanged mesh file by path and hash, and
        any other mesh is embedded. The file is written atomically.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path

        Raises
        ------
        ExportError
            The folder does not exist, ``path`` is a folder, or the file cannot be written.
        """
        p = Path(path)
        if p.is_dir():
            raise ExportError(f"cannot save the design as {p}: it is a folder")
        if not p.parent.is_dir():
            raise ExportError(f"cannot save the design in {p.parent}: no such folder")
        doc = oplog.document(self.surface, self._log, base=p.parent)
        text = json.dumps(doc, indent=1, allow_nan=False)
        tmp = p.with_name(f".{p.name}.tmp")
        try:
            tmp.write_text(text)
            tmp.replace(p)
        except OSError as exc:
            raise ExportError(f"cannot save the design as {p}: {exc.strerror or exc}") from None
        finally:
            tmp.unlink(missing_ok=True)
        return p

    @classmethod
    def load(cls, path: str | Path) -> Design:
        """Read a saved design and replay its log.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Design

        Raises
        ------
        LogError
            No such file, a folder, a file over ``tw.limits.max_file_bytes``, not JSON, nested
            deeper than ``tw.limits.max_json_depth``, not a design, or an operation that cannot
            be replayed (the message names it).
        """
        if not isinstance(path, (str, Path)):
            raise LogError(f"a design file name must be a string or Path, got {path!r:.40}")
        p = Path(path)
        if p.is_dir():
            raise LogError(f"{p} is a folder, not a saved design")
        try:
            size = p.stat().st_size
            limits.check("max_file_bytes", size, LogError, f"{p.name} is {size:,} bytes")
            data = p.read_bytes()
        except FileNotFoundError:
            raise LogError(f"no such design file: {p}") from None
        except OSError as exc:
            raise LogError(f"cannot read {p}: {exc.strerror or exc}") from None
        return cls.from_document(oplog.parse(data, p.name), base=p.parent)

    @classmethod
    def from_document(cls, doc: Any, base: Path | None = None) -> Design:
        """Replay a design document (the JSON of :meth:`save`).

        Parameters
        ----------
        doc : dict
        base : Path, optional
            The folder relative mesh paths are resolved against.

        Returns
        -------
        Design

        Raises
        ------
        LogError
            As :meth:`load`.
        """
        surface, records = oplog.read_document(doc, base=base)
        design = cls(surface)
        for i, rec in enumerate(records):
            try:
                design.apply(rec)
            except TabbyError as exc:
                op = rec.get("op")
                name = repr(op) if isinstance(op, str) else "?"
                raise LogError(
                    f"operation {i + 1} ({name[:40]}) could not be replayed: {exc}"
                ) from exc
        return design

    def to_code(self) -> str:
        """Python source that rebuilds this design step by step.

        Built only from validated values; it imports only ``tabby_widget as tw`` and uses no
        name but ``tw``, ``design`` and ``surface``.

        Returns
        -------
        str

        Raises
        ------
        LogError
            If a record cannot be printed safely (never for a log this design made).
        """
        return oplog.to_code(self.surface, self._log)

    def to_pythreejs(self, what: str = "solid") -> Any:
        """A pythreejs ``Mesh`` of the built solid, or of the surface with its shadows.

        Parameters
        ----------
        what : {'solid', 'design'}
            ``'solid'``: the textured solid (:meth:`build`); ``'design'``: the surface with
            every placement's footprint as a child mesh.

        Returns
        -------
        pythreejs.Mesh
            float32 ``position`` and ``normal``, uint32 ``index`` (needs the ``pythreejs``
            extra).

        Raises
        ------
        TabbyError
            If ``what`` is unknown; :class:`BuildError` if the solid cannot be built.
        """
        from .interop import to_pythreejs

        return to_pythreejs(self, what)


class PatternHandle:
    """An accepted pattern of a design; ``update`` changes it as one logged operation."""

    def __init__(self, design: Design, index: int) -> None:
        self._design = design
        self._index = index

    @property
    def pattern(self) -> Pattern:
        """The accepted pattern rule.

        Returns
        -------
        Pattern
        """
        return self._design.state.patterns[self._index].pattern

    @property
    def region(self) -> Region:
        """The region the pattern fills.

        Returns
        -------
        Region
        """
        return self._design.state.patterns[self._index].region

    @property
    def placements(self) -> list[Placement]:
        """The placements the pattern made (those still in the design).

        Returns
        -------
        list of Placement
        """
        ids = set(self._design.state.patterns[self._index].ids)
        return [p for p in self._design.placements if p.id in ids]

    @property
    def kind(self) -> str:
        """The pattern's kind.

        Returns
        -------
        {'row', 'grid', 'curve'}
        """
        return self.pattern.kind

    def label(self) -> str:
        """A short description, e.g. "grid 7 x 5, 4.0 mm".

        Returns
        -------
        str
        """
        return self.pattern.label()

    def update(self, **changes: Any) -> list[Placement]:
        """Change the pattern as one logged operation (see :meth:`Design.update_pattern`).

        Parameters
        ----------
        **changes
            As :meth:`Design.update_pattern`.

        Returns
        -------
        list of Placement

        Raises
        ------
        TabbyError, PatternError
            As :meth:`Design.update_pattern`.
        """
        return self._design.update_pattern(self._index, **changes)

    def __repr__(self) -> str:
        return f"<Pattern {self.label()}: {len(self.placements)} placements>"


def _key(p: Placement) -> tuple[Element, SurfacePoint, float, float]:
    """What a placement's footprint patch depends on (the patch cache's key)."""
    return (p.element, p.at, p.rotation, p.scale)


def _rings(rings: Any) -> int:
    """``rings`` as checked by the registry's field for it."""
    return int(Whole(1, 10_000).norm(rings, "rings", TabbyError))


def _face_list(faces: Any, count: int) -> np.ndarray:
    """(k,) int64 sorted unique face indices, each in ``0..count-1``."""
    idx = np.asarray(Faces().norm(faces, "faces", TabbyError), dtype=np.int64)
    if len(idx) and idx.max() >= count:
        raise TabbyError(f"face indices must be in 0..{count - 1}, got {int(idx.max())}")
    return np.unique(idx)


def _suggestion_index(index: Any, count: int) -> int:
    """A suggestion index in ``0..count-1`` (TabbyError otherwise)."""
    whole = isinstance(index, (int, np.integer)) and not isinstance(index, (bool, np.bool_))
    if not whole or not 0 <= index < count:
        raise TabbyError(f"there is no suggestion {index!r:.40} (there are {count})")
    return int(index)


def _estimate_count(surface: Surface, pattern: Pattern, region: Region) -> int | None:
    """About how many elements a lattice pattern puts in ``region`` (before generating it).

    The region's area over the lattice cell's (``|u x v|``) for grids, with the counts
    capped by ``count_u`` / ``count_v``; None for rows and curves (their generation is
    cheap and bounded, and counted exactly).
    """
    if pattern.kind != "grid" or pattern.step_v is None:
        return None
    u, v = np.array(pattern.step_u), np.array(pattern.step_v)
    cell = abs(float(u[0] * v[1] - u[1] * v[0]))
    area = float(surface.face_areas[region.faces].sum())
    n = area / max(cell, 1e-300)
    if pattern.count_u is not None and pattern.count_v is not None:
        n = min(n, float(pattern.count_u) * float(pattern.count_v))
    return int(min(n, 1e18))


def _thin_line(
    surface: Surface,
    anchor: Placement,
    points: list[SurfacePoint],
    spacing: float,
    mask: np.ndarray | None = None,
) -> tuple[SurfacePoint, ...]:
    """A drawn line's control points for a curve through ``anchor``.

    Consecutive points closer than half a ``spacing`` are dropped (a hand-drawn line has
    many, and the curve through them would wiggle); the line starts at its end nearer the
    anchor, and the anchor becomes (or is put before) its first point. With a region
    ``mask`` ((F,) bool), the line ends where it first leaves the region: a stroke that
    runs over a rim onto another wall (seen through an opening) must not join the two.

    Raises
    ------
    PatternError
        Fewer than 2 distinct points (inside the region).
    """
    xyz = np.array([surface.point(p) for p in points]).reshape(-1, 3)
    tiny = 1e-9 * surface.scale
    distinct = len(xyz) >= 2 and float(np.linalg.norm(xyz - xyz[0], axis=1).max()) > tiny
    if not distinct:
        raise PatternError(f"a line needs at least 2 distinct points, got {len(points)}")
    a = anchor.point
    if np.linalg.norm(xyz[-1] - a) < np.linalg.norm(xyz[0] - a):
        xyz, points = xyz[::-1], points[::-1]
    if mask is not None:
        outside = np.flatnonzero(~mask[[p.face for p in points]])
        if len(outside):
            end = int(outside[0])
            if end < 1 or float(np.linalg.norm(xyz[:end] - a, axis=1).max()) <= tiny:
                raise PatternError(
                    "the line leaves the region where it starts: draw it across the "
                    "region of the selected placement"
                )
            xyz, points = xyz[:end], points[:end]
    keep = [0]
    for i in range(1, len(xyz)):
        if np.linalg.norm(xyz[i] - xyz[keep[-1]]) >= spacing / 2:
            keep.append(i)
    last = len(xyz) - 1
    if keep[-1] != last:
        if len(keep) > 1 and np.linalg.norm(xyz[last] - xyz[keep[-1]]) < spacing / 4:
            keep[-1] = last
        else:
            keep.append(last)
    out = [points[i] for i in keep]
    if np.linalg.norm(xyz[0] - a) < spacing / 2:
        out[0] = anchor.at
    else:
        out.insert(0, anchor.at)
    if len(out) < 2:  # pragma: no cover - a distinct line keeps two points
        raise PatternError("a line needs at least 2 distinct points")
    return tuple(out)
