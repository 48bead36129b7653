"""The notebook view of a :class:`~tabby_widget.Design`: a three.js scene in an anywidget.

Data flows one way::

    browser gesture -> intent message -> one Design operation -> design state
        -> traits (mesh, shadows, placements, selection, error) -> the view draws them

The view owns no design state. It sends *intents* (``pick`` a surface point, ``undo``,
``redo``, ``remove`` or ``select`` a placement, ``region`` to make the segment at a point
the design's region, ``accept`` or ``reject`` the suggested pattern); :class:`TabbyWidget`
validates each one, runs exactly one Design operation and answers
``{"type": "ack" | "error", "id", "message"}``. ``cycle`` is the one intent that is not a
design operation: it changes which suggestion the view shows (:attr:`suggestion_index`).
The widget subscribes to the design, so operations run from Python cells refresh the view
just the same. A refused intent leaves the design as it was and puts a readable message in
:attr:`TabbyWidget.error`; nothing raises out of the message handler.
"""

from __future__ import annotations

import difflib
import itertools
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, Literal, cast

import anywidget
import numpy as np
import traitlets

from .design import Design, Placement
from .elements import Element
from .errors import ProtocolError, TabbyError
from .surface import Surface, SurfacePoint

__all__ = ["TabbyWidget", "parse_intent"]

logger = logging.getLogger(__name__)

_BUNDLE = Path(__file__).parent / "static" / "widget.js"
_BUILD_HINT = (
    "Build it from the repository root with `make setup` (or `cd js && npm ci && npm run build`), "
    "or install tabby-widget from a wheel, which ships it; then restart the kernel."
)

#: Fields each intent carries (``id`` is optional: replies to a message without one have
#: ``"id": None``).
INTENT_FIELDS: dict[str, frozenset[str]] = {
    "pick": frozenset({"type", "id", "point", "face"}),
    "undo": frozenset({"type", "id"}),
    "redo": frozenset({"type", "id"}),
    "remove": frozenset({"type", "id", "target"}),
    "select": frozenset({"type", "id", "target"}),
    "accept": frozenset({"type", "id", "index"}),
    "reject": frozenset({"type", "id"}),
    "cycle": frozenset({"type", "id", "step"}),
    "region": frozenset({"type", "id", "point", "face"}),
}
_REQUIRED: dict[str, frozenset[str]] = {
    "pick": frozenset({"type", "point", "face"}),
    "undo": frozenset({"type"}),
    "redo": frozenset({"type"}),
    "remove": frozenset({"type", "target"}),
    "select": frozenset({"type", "target"}),
    "accept": frozenset({"type", "index"}),
    "reject": frozenset({"type"}),
    "cycle": frozenset({"type", "step"}),
    "region": frozenset({"type", "point", "face"}),
}
_MAX_ID_LENGTH = 100

IntentType = Literal[
    "pick", "undo", "redo", "remove", "select", "accept", "reject", "cycle", "region"
]


@dataclass(frozen=True)
class Intent:
    """A validated message from the view."""

    type: IntentType
    id: str | None = None
    point: tuple[float, float, float] | None = None
    face: int | None = None
    target: int | None = None
    #: ``accept``: which suggestion (an index into :attr:`Design.suggestions`).
    index: int | None = None
    #: ``cycle``: -1 (previous suggestion) or 1 (next).
    step: int | None = None


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


def _integer(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError(f"{name} must be an integer, got {_describe(value)}")
    return value


def _point(kind: str, point: Any) -> tuple[float, float, float]:
    if not isinstance(point, (list, tuple)) or len(point) != 3:
        size = f"{len(point)} values" if isinstance(point, (list, tuple)) else _describe(point)
        raise ProtocolError(f"{kind} point must be three numbers (x, y, z), got {size}")
    coords: list[float] = []
    for x in point:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ProtocolError(f"{kind} point must be three numbers, got {_describe(point)}")
        try:
            value = float(x)
        except OverflowError:  # an integer beyond float range
            value = math.inf
        if not math.isfinite(value):
            raise ProtocolError(f"{kind} point must be finite, got {_describe(point)}")
        coords.append(value)
    return coords[0], coords[1], coords[2]


def parse_intent(
    content: Any, buffers: Sequence[Any] = (), *, face_count: int, suggestion_count: int = 0
) -> Intent:
    """Check one message from the view and return it as an :class:`Intent`.

    ``suggestion_count`` is how many pattern suggestions the design offers (an ``accept``
    must name one of them).

    Raises
    ------
    ProtocolError
        With a message saying what is wrong (not a dict, unknown type, a missing or
        unexpected field, a number that is not finite, a face not on the surface, ...).
    """
    if not isinstance(content, dict):
        raise ProtocolError(f"a view message must be a JSON object, got {type(content).__name__}")
    if buffers:
        raise ProtocolError("view messages carry no binary buffers")
    kind = content.get("type")
    if not isinstance(kind, str) or kind not in INTENT_FIELDS:
        known = ", ".join(sorted(INTENT_FIELDS))
        raise ProtocolError(f"unknown view message type {_describe(kind)} (known: {known})")
    intent_type = cast(IntentType, kind)
    keys = set(content)
    unexpected = keys - INTENT_FIELDS[kind]
    if unexpected:
        names = ", ".join(sorted(_describe(k) for k in itertools.islice(unexpected, 5)))
        raise ProtocolError(f"unexpected field(s) {names} in a {kind!r} message")
    missing = _REQUIRED[kind] - keys
    if missing:
        raise ProtocolError(f"a {kind!r} message needs {', '.join(sorted(missing))}")

    request_id = content.get("id")
    if request_id is not None and (
        not isinstance(request_id, str) or not 0 < len(request_id) <= _MAX_ID_LENGTH
    ):
        raise ProtocolError(f"message id must be a short string, got {_describe(request_id)}")

    if kind in ("pick", "region"):
        coords = _point(kind, content["point"])
        face = _integer(f"{kind} face", content["face"])
        if not 0 <= face < face_count:
            raise ProtocolError(
                f"{kind} face {face} is not on this surface (it has {face_count} faces)"
            )
        return Intent(intent_type, request_id, coords, face)
    if kind in ("remove", "select"):
        target = content["target"]
        if target is not None or kind == "remove":
            target = _integer(f"{kind} target", target)
            if target < 0:
                raise ProtocolError(f"{kind} target must be a placement id, got {target}")
        return Intent(intent_type, request_id, target=target)
    if kind == "accept":
        index = _integer("accept index", content["index"])
        if suggestion_count <= 0:
            raise ProtocolError("there is no suggested pattern to accept")
        if not 0 <= index < suggestion_count:
            raise ProtocolError(
                f"accept index {index} names no suggestion (there are {suggestion_count})"
            )
        return Intent(intent_type, request_id, index=index)
    if kind == "cycle":
        step = _integer("cycle step", content["step"])
        if step not in (-1, 1):
            raise ProtocolError(f"cycle step must be -1 or 1, got {step}")
        return Intent(intent_type, request_id, step=step)
    return Intent(intent_type, request_id)


def _nice(x: float) -> float:
    """``x`` rounded to two significant figures (a default size that reads well in logs)."""
    if x <= 0 or not math.isfinite(x):
        return 1.0
    digits = 1 - math.floor(math.log10(x))
    return round(x, digits)


def _f32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<f4").tobytes()


def _u32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<u4").tobytes()


def _i32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<i4").tobytes()


def _u8(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="u1").tobytes()


def _optional(design: Design, name: str) -> Any:
    """``design.<name>``, or None if this design does not have it (or it failed)."""
    try:
        return getattr(design, name, None)
    except TabbyError:
        logger.debug("tabby_widget: design.%s is not available", name, exc_info=True)
    except Exception:  # a view must not fail because an optional piece of the core did
        logger.warning("tabby_widget: design.%s failed", name, exc_info=True)
    return None


def _summary(index: int, suggestion: Any) -> dict[str, Any]:
    specs = getattr(suggestion, "specs", None)
    try:
        count = len(specs) if specs is not None else 0
    except TypeError:
        count = 0
    return {
        "index": index,
        "label": str(getattr(suggestion, "label", f"suggestion {index + 1}")),
        "kind": str(getattr(suggestion, "kind", "")),
        "count": count,
    }


class TabbyWidget(anywidget.AnyWidget):
    """An interactive 3D view of a :class:`~tabby_widget.Design`.

    Click the surface to place :attr:`element` there (or, while a placement is selected,
    a copy of it with its rotation and scale); click a placement to select it. Ctrl/Cmd+Z
    undoes, Shift+Ctrl/Cmd+Z redoes, Delete removes the selected placement, Escape clears
    the selection. Drag to orbit, scroll to zoom, right-drag to pan.

    Regions and patterns: hovering shows the candidate region under the cursor (a
    segment of the surface); Alt+click (or the Region button, then a click) makes it the
    design's region. The design's suggested patterns are drawn translucent; Tab accepts
    the one shown, Escape rejects it, ``[`` and ``]`` show the previous / next one.

    Parameters
    ----------
    design : Design
        The design to show and edit; the widget and Python code act on the same object.
    element : Element, optional
        What a click places. Default: a circle of radius 2% of the surface's size.
    height : int
        Height of the 3D view in CSS pixels.
    """

    _esm = _BUNDLE if _BUNDLE.is_file() else ""

    mesh_vertices = traitlets.Bytes(b"", help="surface vertices, float32 xyz").tag(sync=True)
    mesh_faces = traitlets.Bytes(b"", help="surface triangles, uint32").tag(sync=True)
    shadows_vertices = traitlets.Bytes(b"", help="all footprints, float32 xyz").tag(sync=True)
    shadows_faces = traitlets.Bytes(b"", help="all footprints' triangles, uint32").tag(sync=True)
    placements = traitlets.List(
        traitlets.Dict(), help="one summary per placement, in design order"
    ).tag(sync=True)
    selected = traitlets.Int(-1, help="id of the selected placement, -1 if none").tag(sync=True)
    error = traitlets.Unicode("", help="why the last view action was refused").tag(sync=True)
    log_length = traitlets.Int(0, help="number of records in the design log").tag(sync=True)
    can_undo = traitlets.Bool(False).tag(sync=True)
    can_redo = traitlets.Bool(False).tag(sync=True)
    height = traitlets.Int(480, min=120, max=4000, help="view height, CSS pixels").tag(sync=True)
    segment_labels = traitlets.Bytes(
        b"", help="candidate region label per surface face, int32 (empty: none)"
    ).tag(sync=True)
    region_mask = traitlets.Bytes(
        b"", help="1 per surface face in the design's region, uint8 (empty: no region)"
    ).tag(sync=True)
    suggestion_vertices = traitlets.Bytes(
        b"", help="footprints of the suggestion shown, float32 xyz"
    ).tag(sync=True)
    suggestion_faces = traitlets.Bytes(
        b"", help="footprints' triangles of the suggestion shown, uint32"
    ).tag(sync=True)
    suggestions = traitlets.List(
        traitlets.Dict(), help="the design's suggested patterns: {index, label, kind, count}"
    ).tag(sync=True)
    suggestion_index = traitlets.Int(-1, help="which suggestion the view shows, -1 if none").tag(
        sync=True
    )

    #: Traits that only the kernel writes; updates of them from the browser are ignored.
    _KERNEL_OWNED = frozenset(
        {
            "mesh_vertices",
            "mesh_faces",
            "shadows_vertices",
            "shadows_faces",
            "placements",
            "selected",
            "error",
            "log_length",
            "can_undo",
            "can_redo",
            "segment_labels",
            "region_mask",
            "suggestion_vertices",
            "suggestion_faces",
            "suggestions",
            "suggestion_index",
        }
    )
    _KEYWORDS = ("element", "height")
    _unsubscribe: Callable[[], None] | None = None
    _shown: tuple[int, Any] | None = None

    def __init__(
        self,
        design: Design,
        *,
        element: Element | None = None,
        height: int = 480,
        **unknown: Any,
    ) -> None:
        if unknown:
            name = next(iter(unknown))
            close = difflib.get_close_matches(name, self._KEYWORDS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise TypeError(
                f"TabbyWidget() got an unexpected keyword argument {name!r}{hint} "
                f"(it takes: design, {', '.join(self._KEYWORDS)})"
            )
        if not isinstance(design, Design):
            raise TypeError(
                f"TabbyWidget needs a tw.Design, got {type(design).__name__}; "
                "use tw.Design(surface), TabbyWidget.from_file(path) or "
                "TabbyWidget.from_sample(name)"
            )
        if not _BUNDLE.is_file() or not self._esm:
            raise FileNotFoundError(
                f"the 3D view's JavaScript bundle {_BUNDLE} is missing. {_BUILD_HINT}"
            )
        if isinstance(height, bool) or not isinstance(height, int):
            raise TypeError(f"height must be an integer number of pixels, got {height!r}")
        surface = design.surface
        chosen = self._checked_element(
            element if element is not None else Element.circle(radius=_nice(0.02 * surface.scale))
        )
        super().__init__(height=height)
        self._design = design
        self._element = chosen
        # An element given explicitly is what the next click places, even while a
        # placement is selected; after that, clicks paste copies of the selection.
        self._fresh_element = element is not None
        self.mesh_vertices = _f32(surface.vertices)
        self.mesh_faces = _u32(surface.faces)
        self._publishes = 0
        self._unsubscribe = design.subscribe(self._on_design_change)
        self.on_msg(self._on_msg)
        self._publish()

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_file(
        cls, path: str | PathLike[str], *, element: Element | None = None, height: int = 480
    ) -> TabbyWidget:
        """A widget on a new design of the mesh in ``path`` (STL, OBJ, PLY, OFF, GLB, 3MF)."""
        return cls(Design(Surface.load(Path(path))), element=element, height=height)

    @classmethod
    def from_sample(
        cls, name: str, *, element: Element | None = None, height: int = 480
    ) -> TabbyWidget:
        """A widget on a new design of a built-in sample (one of ``tw.samples.names()``)."""
        from . import samples

        mesh = samples.get(name)  # MeshError naming the samples if there is no such one
        surface = Surface(mesh, source={"sample": name, "params": {}}, name=name)
        return cls(Design(surface), element=element, height=height)

    def __repr__(self) -> str:
        return (
            f"<TabbyWidget of {self._design!r}>" if hasattr(self, "_design") else super().__repr__()
        )

    # ------------------------------------------------------------------ public state
    @property
    def design(self) -> Design:
        """The design this widget shows and edits."""
        return self._design

    @property
    def element(self) -> Element:
        """What a click on the surface places (while nothing is selected)."""
        return self._element

    @element.setter
    def element(self, value: Element) -> None:
        self._element = self._checked_element(value)
        self._fresh_element = True

    @staticmethod
    def _checked_element(value: Any) -> Element:
        if not isinstance(value, Element):
            raise TypeError(f"element must be a tw.Element, got {type(value).__name__}")
        return value

    def close(self) -> None:
        """Stop following the design and close the view."""
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        super().close()

    # ------------------------------------------------------------------ kernel -> view
    def _on_design_change(self, _record: dict[str, Any]) -> None:
        try:
            self._publish()
        except Exception:  # the design must not fail because its view did
            logger.exception("tabby_widget: could not publish the design to the view")

    def _publish(self) -> None:
        """Send the design's current state to the view (one comm message)."""
        design = self._design
        placements = design.placements
        vertex_parts: list[np.ndarray] = []
        face_parts: list[np.ndarray] = []
        summaries: list[dict[str, Any]] = []
        n_vertices = n_faces = 0
        for p in placements:
            try:
                v, f = design.shadow(p)
            except TabbyError:
                logger.warning("tabby_widget: no shadow for placement #%d", p.id, exc_info=True)
                v, f = np.empty((0, 3)), np.empty((0, 3), dtype=np.int64)
            vertex_parts.append(np.asarray(v, dtype=np.float64).reshape(-1, 3))
            face_parts.append(np.asarray(f, dtype=np.int64).reshape(-1, 3) + n_vertices)
            summaries.append(
                {
                    "id": p.id,
                    "point": [float(x) for x in p.point],
                    "normal": [float(x) for x in p.normal],
                    "rotation": float(p.rotation),
                    "scale": float(p.scale),
                    "element": p.element.name,
                    "size": float(p.size),
                    "shadow": [n_faces, len(f)],
                }
            )
            n_vertices += len(v)
            n_faces += len(f)
        vertices = np.concatenate(vertex_parts) if vertex_parts else np.empty((0, 3))
        faces = np.concatenate(face_parts) if face_parts else np.empty((0, 3), dtype=np.int64)
        selected = design.selected
        found = self._suggestion_list()
        suggestions = [_summary(i, x) for i, x in enumerate(found)]
        index = self.suggestion_index
        if suggestions != self.suggestions or not 0 <= index < len(suggestions):
            index = 0 if suggestions else -1
        self._publishes += 1
        with self.hold_sync():
            self.shadows_vertices = _f32(vertices)
            self.shadows_faces = _u32(faces)
            self.placements = summaries
            self.selected = -1 if selected is None else selected.id
            self.log_length = len(design.log)
            self.can_undo = design.can_undo
            self.can_redo = design.can_redo
            if not self.segment_labels:
                self.segment_labels = self._segment_labels()
            self.region_mask = self._region_mask()
            self.suggestions = suggestions
            self._show_suggestion(index, found[index] if index >= 0 else None)
            self.error = ""

    # The pieces below are optional parts of the core (regions and pattern suggestions):
    # each is read with a guard, so that the view works, with less in it, without them.

    def _segment_labels(self) -> bytes:
        labels = _optional(self._design, "segment_labels")
        if labels is None:
            return b""
        arr = np.asarray(labels).reshape(-1)
        m = len(self._design.surface.faces)
        if arr.shape != (m,) or not np.issubdtype(arr.dtype, np.integer):
            logger.warning("tabby_widget: segment_labels is not one integer per face; not shown")
            return b""
        return _i32(arr)

    def _region_mask(self) -> bytes:
        region = _optional(self._design, "region")
        mask = getattr(region, "mask", None) if region is not None else None
        if mask is None:
            return b""
        arr = np.asarray(mask).reshape(-1)
        if arr.shape != (len(self._design.surface.faces),):
            logger.warning("tabby_widget: the region mask is not one value per face; not shown")
            return b""
        return _u8(arr.astype(bool))

    def _suggestion_list(self) -> list[Any]:
        found = _optional(self._design, "suggestions")
        if found is None:
            return []
        try:
            return list(found)
        except TypeError:
            return []

    def _show_suggestion(self, index: int, suggestion: Any = None) -> None:
        """Show suggestion ``index`` (-1: none): its footprints go to the view.

        The footprints are computed again only when the suggestion object changed.
        """
        shown = self._shown
        same = shown is not None and shown[0] == index and shown[1] is suggestion
        if suggestion is not None and same:
            return
        self._shown = None if suggestion is None else (index, suggestion)
        vertices: np.ndarray = np.empty((0, 3))
        faces: np.ndarray = np.empty((0, 3), dtype=np.int64)
        shadow = getattr(self._design, "suggestion_shadow", None)
        if index >= 0 and callable(shadow):
            try:
                v, f = shadow(index)
                v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
                f = np.asarray(f, dtype=np.int64).reshape(-1, 3)
                if len(f) and (f.min() < 0 or f.max() >= len(v)):
                    raise ValueError("suggestion shadow faces name missing vertices")
                vertices, faces = v, f
            except Exception:
                logger.warning("tabby_widget: no shadow for suggestion %d", index, exc_info=True)
        with self.hold_sync():
            self.suggestion_index = index
            self.suggestion_vertices = _f32(vertices)
            self.suggestion_faces = _u32(faces)

    def set_state(self, sync_data: dict[str, Any]) -> None:
        """Apply trait updates from the browser, except to traits the kernel owns."""
        ignored = self._KERNEL_OWNED.intersection(sync_data)
        if ignored:
            logger.debug("tabby_widget: ignoring view updates of %s", sorted(ignored))
        super().set_state({k: v for k, v in sync_data.items() if k not in ignored})

    # ------------------------------------------------------------------ view -> kernel
    def _on_msg(self, _widget: Any, content: Any, buffers: Sequence[Any]) -> None:
        """Handle one message from the view. Never raises: failures go to :attr:`error`."""
        request_id = None
        if isinstance(content, dict):
            rid = content.get("id")
            if isinstance(rid, str) and len(rid) <= _MAX_ID_LENGTH:
                request_id = rid
        try:
            intent = parse_intent(
                content,
                buffers,
                face_count=len(self._design.surface.faces),
                suggestion_count=len(self.suggestions),
            )
            message = self._apply(intent)
        except TabbyError as exc:
            self._reply("error", request_id, str(exc))
            return
        except Exception as exc:  # a bug, not the user's doing: say so and keep the comm alive
            logger.exception("tabby_widget: failed to handle a view message")
            self._reply("error", request_id, f"internal error ({type(exc).__name__}: {exc})")
            return
        self.error = ""
        self._reply("ack", request_id, message)

    def _reply(self, kind: Literal["ack", "error"], request_id: str | None, message: str) -> None:
        if kind == "error":
            self.error = message
        try:
            self.send({"type": kind, "id": request_id, "message": message})
        except Exception:  # no comm (closed, or a test without a frontend)
            logger.debug("tabby_widget: could not send a reply", exc_info=True)

    def _apply(self, intent: Intent) -> str:
        """Run the one Design operation an intent asks for; returns what happened, in words."""
        design = self._design
        if intent.type == "undo":
            design.undo()
            return "undone"
        if intent.type == "redo":
            design.redo()
            return "redone"
        if intent.type == "remove":
            if intent.target is None:
                raise ProtocolError("remove needs the id of a placement")
            design.remove(intent.target)
            return f"removed #{intent.target}"
        if intent.type == "select":
            current = design.selected
            if (None if current is None else current.id) == intent.target:
                return "selection unchanged"
            design.select(intent.target)
            return "selection cleared" if intent.target is None else f"selected #{intent.target}"
        if intent.type in ("accept", "reject", "cycle", "region"):
            return self._apply_pattern_intent(intent)
        if intent.point is None or intent.face is None:
            raise ProtocolError("pick needs a point and a face")
        point = np.array(intent.point)
        hit = self._placement_at(point, intent.face)
        if hit is not None:
            current = design.selected
            if current is not None and current.id == hit.id:
                return f"#{hit.id} is already selected"
            design.select(hit.id)
            return f"selected #{hit.id}"
        at = self._surface_point(point, intent.face)
        source = design.selected
        if source is None or self._fresh_element:
            p = design.place(self._element, at=at)
            self._fresh_element = False
            return f"placed #{p.id}"
        p = design.paste(at=at)
        return f"pasted a copy of #{source.id} as #{p.id}"

    def _apply_pattern_intent(self, intent: Intent) -> str:
        """``accept``, ``reject`` and ``region`` (design operations) and ``cycle`` (view state)."""
        design = self._design
        if intent.type == "cycle":
            n = len(self.suggestions)
            if n == 0:
                raise ProtocolError("there are no suggested patterns to cycle through")
            step = intent.step if intent.step is not None else 1
            index = (max(self.suggestion_index, 0) + step) % n
            found = self._suggestion_list()
            self._show_suggestion(index, found[index] if index < len(found) else None)
            return f"showing suggestion {index + 1} of {n}"
        if intent.type == "reject" and not self.suggestions:
            raise ProtocolError("there is no suggested pattern to reject")
        name = {"accept": "accept", "reject": "reject", "region": "select_region"}[intent.type]
        operation = getattr(design, name, None)
        if not callable(operation):
            raise ProtocolError(
                f"this version of tabby_widget's Design has no {name}(): "
                "regions and pattern suggestions are not available"
            )
        before = self._publishes
        if intent.type == "accept":
            index = intent.index if intent.index is not None else 0
            label = (
                self.suggestions[index].get("label", "") if index < len(self.suggestions) else ""
            )
            operation(index)
            message = f"accepted {label}" if label else f"accepted suggestion {index + 1}"
        elif intent.type == "reject":
            operation(max(self.suggestion_index, 0))  # the one shown, not always the best
            message = "rejected the suggestion"
        else:
            if intent.point is None or intent.face is None:
                raise ProtocolError("region needs a point and a face")
            operation(self._surface_point(np.array(intent.point), intent.face))
            region = _optional(design, "region")
            faces = getattr(region, "faces", None) if region is not None else None
            message = "region selected" if faces is None else f"region of {len(faces)} faces"
        if self._publishes == before:  # the design did not tell its listeners
            self._publish()
        return message

    def _surface_point(self, point: np.ndarray, face: int) -> SurfacePoint:
        """The surface point the view picked: ``point`` on triangle ``face`` of the mesh."""
        surface = self._design.surface
        bary = surface.barycentric(point[None], np.array([face]))[0]
        on_face = bary @ surface.vertices[surface.faces[face]]
        # The view works in float32; anything farther than this did not come from a ray hit.
        tolerance = 1e-3 * surface.scale
        if not np.linalg.norm(on_face - point) <= tolerance:
            raise ProtocolError(
                f"the picked point {tuple(round(float(x), 4) for x in point)} is not on face {face}"
            )
        return SurfacePoint(face, (float(bary[0]), float(bary[1]), float(bary[2])))

    def _placement_at(self, point: np.ndarray, face: int) -> Placement | None:
        """The placement whose footprint a click at ``point`` (on ``face``) is on, if any.

        Nearest centre within the element's radius, on the same side of the part (so a
        click on the far wall of a thin part does not select what is on the near one).
        """
        placements = self._design.placements
        if not placements:
            return None
        normal = self._design.surface.face_normals[face]
        centres = np.array([p.point for p in placements])
        normals = np.array([p.normal for p in placements])
        radii = np.array([p.element.radius * p.scale for p in placements])
        dist = np.linalg.norm(centres - point, axis=1)
        ok = (dist <= radii) & (normals @ normal > 0.0)
        if not ok.any():
            return None
        return placements[int(np.argmin(np.where(ok, dist, np.inf)))]
