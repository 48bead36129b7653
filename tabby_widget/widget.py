"""The notebook view of a :class:`~tabby_widget.Design`: a three.js scene in an anywidget.

Data flows one way::

    browser gesture -> intent -> one Design operation -> design state
        -> traits (mesh, shadows, placements, palette, pattern, texture, error) -> the view

The view owns no design state. Each gesture becomes one *intent* (see
:mod:`tabby_widget.intents`), sent as an anywidget command (``experimental.invoke``):
:meth:`TabbyWidget.intent` validates it, runs exactly one Design operation and answers
``{"type": "ack" | "error", "id", "message"}`` (a download also returns the file's bytes as
a binary buffer). ``cycle`` and ``choose`` change view state only (which suggestion is
shown, what a click places); ``build`` runs in a background thread, so the kernel keeps
answering while the solid is made, and publishes it when done. The widget subscribes to the
design, so operations run from Python cells refresh the view just the same. A refused
intent leaves the design as it was and puts a readable message in
:attr:`TabbyWidget.error`; nothing raises out of the message handler.
"""

from __future__ import annotations

import difflib
import logging
import threading
from collections.abc import Callable, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import anywidget
import numpy as np
import traitlets
import trimesh
from anywidget.experimental import command

from . import progress, regions
from .design import Design, Placement
from .elements import Element
from .errors import BuildError, ProtocolError, TabbyError
from .export import checked_bytes
from .intents import INTENT_FIELDS, MAX_ID_LENGTH, Intent, parse_intent
from .surface import Surface, SurfacePoint
from .view_state import (
    AMOUNT,
    MIME,
    element_shape,
    f32,
    i32,
    optional,
    pattern_summary,
    presets,
    suggestion_summary,
    texture_state,
    u8,
    u32,
)

__all__ = ["INTENT_FIELDS", "TabbyWidget", "parse_intent"]

logger = logging.getLogger(__name__)

_BUNDLE = Path(__file__).parent / "static" / "widget.js"
_BUILD_HINT = (
    "Build it from the repository root with `make setup` (or `cd js && npm ci && npm run build`), "
    "or install tabby-widget from a wheel, which ships it; then restart the kernel."
)


class TabbyWidget(anywidget.AnyWidget):
    """An interactive 3D view of a :class:`~tabby_widget.Design`.

    Drag an element from the palette onto the part to place it (its shadow follows the
    pointer, and the region it would fill is tinted); click the surface to place the
    chosen element, or, while a placement is selected, a copy of it; click a placement to
    select it, drag it to move it, turn or scale it with its handles (or Alt / Shift +
    wheel). Ctrl/Cmd+C and Ctrl/Cmd+V copy the selection and paste it at the cursor;
    Delete removes it; Escape clears it; Ctrl/Cmd+Z undoes, Shift+Ctrl/Cmd+Z redoes.
    Drag to orbit, scroll to zoom, right-drag to pan.

    Regions and patterns: hovering shows the candidate region under the cursor; Alt+click
    (or the Region button, then a click) makes it the design's region. Suggested patterns
    are drawn translucent; Tab accepts the one shown, Escape rejects it, ``[`` and ``]``
    show the others. The panel adjusts the selection, the accepted pattern, the region and
    the texture; Build makes the solid and shows it; STL / 3MF download it.

    Parameters
    ----------
    design : Design
        The design to show and edit; the widget and Python code act on the same object.
    element : Element, optional
        What a click places (it joins the palette). Default: the palette's circle, of
        radius 2% of the surface's size.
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
    shapes = traitlets.List(
        traitlets.Dict(),
        help="element shapes the view bends into drag shadows: {name, size, uv, faces, outline, rings}",
    ).tag(sync=True)
    palette = traitlets.List(
        traitlets.Dict(), help="the palette: {name, shape (index into shapes)}"
    ).tag(sync=True)
    element_name = traitlets.Unicode("", help="the palette element a click places").tag(sync=True)
    pattern = traitlets.Dict(help="the accepted pattern the panel adjusts ({}: none)").tag(
        sync=True
    )
    texture = traitlets.Dict(
        help="the texture of what is selected: {kind, amount (mm), amount_name, target, targets}"
    ).tag(sync=True)
    busy = traitlets.Unicode("", help="what the kernel is working on in the background").tag(
        sync=True
    )
    build_progress = traitlets.Dict(
        help="the running build's progress: {stage, done, total} ({}: none running); the "
        "busy text says the same in words"
    ).tag(sync=True)
    solid = traitlets.Dict(
        help="the built solid: {vertices: float32 xyz, faces: uint32} ({}: none); one trait, "
        "so that the build thread sets it in one message"
    ).tag(sync=True)
    solid_info = traitlets.Unicode("", help="what the last build made, in words").tag(sync=True)

    #: Traits only the kernel writes; updates of them from the browser are ignored.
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
            "shapes",
            "palette",
            "element_name",
            "pattern",
            "texture",
            "busy",
            "build_progress",
            "solid",
            "solid_info",
        }
    )
    _KEYWORDS = ("element", "height")
    _unsubscribe: Callable[[], None] | None = None
    _shown: tuple[int, Any] | None = None
    #: The background warm-up started when the widget was made (join() it to wait).
    _warm: threading.Thread | None = None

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
        if element is not None:
            self._checked_element(element)
        surface = design.surface
        super().__init__(height=height)
        self._design = design
        self._palette: dict[str, Element] = presets(surface.scale)
        self._shape_cache: dict[Element, dict[str, Any]] = {}
        self._element = self._palette["circle"]
        self._element_name = "circle"
        # An element given explicitly is what the next click places, even while a
        # placement is selected; after that, clicks paste copies of the selection.
        self._fresh_element = element is not None
        if element is not None:
            self._element_name = self._add(element, None)
            self._element = element
        self._build_lock = threading.Lock()
        #: Set by a cancel intent; the running build's next progress report stops it.
        self._cancel = threading.Event()
        self._built_state: Any = None
        #: Runs a background job (a thread; tests replace it to run jobs inline).
        self._spawn: Callable[[Callable[[], None]], None] = _thread
        self._publishes = 0
        self._labels_lock = threading.Lock()  # the labels are published once, by either thread
        # The part is about to be shown: build what the first drop needs meanwhile (from
        # here, before the mesh is encoded for the view: 0.1-0.2 s at 1M faces), and send
        # the hover segmentation when it is ready (a drop before then waits in the kernel
        # for what it needs; the view tints nothing until the labels come).
        self._warm = regions.warm(surface, on_labels=self._labels_ready)
        self.mesh_vertices = f32(surface.vertices)
        self.mesh_faces = u32(surface.faces)
        self._unsubscribe = design.subscribe(self._on_design_change)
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
        self._element_name = self._add(value, None)
        self._fresh_element = True
        self._publish_palette()

    @property
    def elements(self) -> dict[str, Element]:
        """The palette: name -> element, in the order the view shows them."""
        return dict(self._palette)

    def add_element(self, element: Element, name: str | None = None) -> str:
        """Add ``element`` to the view's palette (to drag onto the part); returns its name.

        ``name`` defaults to the element's own name; a name already in the palette gets a
        number ("logo 2"), unless it is the same element.
        """
        self._checked_element(element)
        if name is not None and (not isinstance(name, str) or not name.strip()):
            raise TypeError(f"name must be a non-empty string, got {name!r}")
        chosen = self._add(element, name)
        self._publish_palette()
        return chosen

    def _add(self, element: Element, name: str | None) -> str:
        base = (name or element.name or "element").strip()
        chosen, n = base, 1
        while chosen in self._palette and self._palette[chosen] != element:
            n += 1
            chosen = f"{base} {n}"
        self._palette[chosen] = element
        return chosen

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

    def _shapes_of(
        self, elements: Sequence[Element]
    ) -> tuple[list[dict[str, Any]], dict[Element, int]]:
        """The shapes trait for these elements (deduplicated, palette first) and their index."""
        index: dict[Element, int] = {}
        shapes: list[dict[str, Any]] = []
        for el in elements:
            if el in index:
                continue
            shape = self._shape_cache.get(el)
            if shape is None:
                shape = element_shape(el)
                if len(self._shape_cache) > 256:  # bounded: elements come and go
                    self._shape_cache.clear()
                self._shape_cache[el] = shape
            index[el] = len(shapes)
            shapes.append(shape)
        return shapes, index

    def _publish_palette(self) -> dict[Element, int]:
        """The palette, the current element and every shape; returns the shape index."""
        placed = [p.element for p in self._design.placements]
        shapes, index = self._shapes_of([*self._palette.values(), *placed])
        with self.hold_sync():
            if shapes != self.shapes:
                self.shapes = shapes
            self.palette = [{"name": k, "shape": index[el]} for k, el in self._palette.items()]
            self.element_name = self._element_name
        return index

    def _publish(self) -> None:
        """Send the design's current state to the view, in two comm messages.

        First the placements, their exact shadows, the selection and the region (what a
        drop or a move waits for), then the suggested patterns, whose inference and
        footprints take far longer (~0.4 s on a 100k-face part against ~5 ms).
        """
        design = self._design
        placements = design.placements
        vertex_parts: list[np.ndarray] = []
        face_parts: list[np.ndarray] = []
        summaries: list[dict[str, Any]] = []
        n_vertices = n_faces = 0
        with self.hold_sync():
            shape_index = self._publish_palette()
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
                        "element": self._palette_name(p.element),
                        "shape": shape_index[p.element],
                        "size": float(p.size),
                        "shadow": [n_faces, len(f)],
                    }
                )
                n_vertices += len(v)
                n_faces += len(f)
            vertices = np.concatenate(vertex_parts) if vertex_parts else np.empty((0, 3))
            faces = np.concatenate(face_parts) if face_parts else np.empty((0, 3), dtype=np.int64)
            selected = design.selected
            self._publishes += 1
            self.shadows_vertices = f32(vertices)
            self.shadows_faces = u32(faces)
            self.placements = summaries
            self.selected = -1 if selected is None else selected.id
            self.log_length = len(design.log)
            self.can_undo = design.can_undo
            self.can_redo = design.can_redo
            with self._labels_lock:  # the warm-up may publish them at this very moment
                if not self.segment_labels:
                    self.segment_labels = self._segment_labels()
            self.region_mask = self._region_mask()
            self.pattern = self._pattern_summary()
            self.texture = texture_state(self._design)
            if self._built_state is not None and self._built_state is not design.state:
                self.solid_info = "the solid shown is out of date: Build again"
            self.error = ""
        found = self._suggestion_list()
        suggestions = [suggestion_summary(i, x) for i, x in enumerate(found)]
        index = self.suggestion_index
        if suggestions != self.suggestions or not 0 <= index < len(suggestions):
            index = 0 if suggestions else -1
        with self.hold_sync():
            self.suggestions = suggestions
            self._show_suggestion(index, found[index] if index >= 0 else None)

    def _palette_name(self, element: Element) -> str:
        for name, el in self._palette.items():
            if el == element:
                return name
        return element.name

    def _pattern_summary(self) -> dict[str, Any]:
        return pattern_summary(optional(self._design, "pattern"), self._palette_name)

    # The pieces below are optional parts of the core (regions and pattern suggestions):
    # each is read with a guard, so that the view works, with less in it, without them.

    def _segment_labels(self) -> bytes:
        """The design's labels if the warm-up has built them, else b"" (never waits).

        Until then :meth:`_labels_ready` publishes them when the warm-up has them.
        """
        if regions.built_labels(self._design.surface) is None:
            return b""
        return self._labels_bytes(optional(self._design, "segment_labels"))

    def _labels_ready(self, _labels: np.ndarray) -> None:
        """The warm-up built the labels (called in its thread): publish them, one trait.

        Read from the design (which returns them at once now), so that a design with its
        own segmentation is shown as it says.
        """
        with self._labels_lock:
            if self.comm is None or self.segment_labels:  # closed, or already published
                return
            self.segment_labels = self._labels_bytes(optional(self._design, "segment_labels"))

    def _labels_bytes(self, labels: Any) -> bytes:
        if labels is None:
            return b""
        arr = np.asarray(labels).reshape(-1)
        m = len(self._design.surface.faces)
        if arr.shape != (m,) or not np.issubdtype(arr.dtype, np.integer):
            logger.warning("tabby_widget: segment_labels is not one integer per face; not shown")
            return b""
        return i32(arr)

    def _region_mask(self) -> bytes:
        region = optional(self._design, "region")
        mask = getattr(region, "mask", None) if region is not None else None
        if mask is None:
            return b""
        arr = np.asarray(mask).reshape(-1)
        if arr.shape != (len(self._design.surface.faces),):
            logger.warning("tabby_widget: the region mask is not one value per face; not shown")
            return b""
        return u8(arr.astype(bool))

    def _suggestion_list(self) -> list[Any]:
        found = optional(self._design, "suggestions")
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
            self.suggestion_vertices = f32(vertices)
            self.suggestion_faces = u32(faces)

    def set_state(self, sync_data: dict[str, Any]) -> None:
        """Apply trait updates from the browser, except to traits the kernel owns."""
        ignored = self._KERNEL_OWNED.intersection(sync_data)
        if ignored:
            logger.debug("tabby_widget: ignoring view updates of %s", sorted(ignored))
        super().set_state({k: v for k, v in sync_data.items() if k not in ignored})

    # ------------------------------------------------------------------ view -> kernel
    @command
    def intent(self, content: Any, buffers: Sequence[Any]) -> tuple[dict[str, Any], list[bytes]]:
        """Handle one intent from the view (an anywidget command). Never raises.

        Returns the reply ``{"type": "ack" | "error", "id", "message"}`` and the binary
        buffers that go with it (a download's file bytes; otherwise none).
        """
        request_id = None
        if isinstance(content, dict):
            rid = content.get("id")
            if isinstance(rid, str) and len(rid) <= MAX_ID_LENGTH:
                request_id = rid
        out: list[bytes] = []
        extra: dict[str, Any] = {}
        try:
            intent = parse_intent(
                content,
                buffers,
                face_count=len(self._design.surface.faces),
                suggestion_count=len(self.suggestions),
            )
            self.error = ""  # (a background job started below may set it again)
            if intent.type == "download":
                message, data, extra = self._download(intent.format or "stl")
                out = [data]
            else:
                message = self._apply(intent)
        except TabbyError as exc:
            self.error = str(exc)
            return {"type": "error", "id": request_id, "message": str(exc)}, []
        except Exception as exc:  # a bug, not the user's doing: say so and keep the comm alive
            logger.exception("tabby_widget: failed to handle a view message")
            message = f"internal error ({type(exc).__name__}: {exc})"
            self.error = message
            return {"type": "error", "id": request_id, "message": message}, []
        return {"type": "ack", "id": request_id, "message": message, **extra}, out

    def _placement(self, pid: int) -> Placement:
        for p in self._design.placements:
            if p.id == pid:
                return p
        raise ProtocolError(f"there is no placement #{pid}")

    def _palette_element(self, name: str) -> Element:
        el = self._palette.get(name)
        if el is None:
            known = ", ".join(self._palette)
            raise ProtocolError(f"there is no element {name!r} in the palette (it has {known})")
        return el

    def _apply(self, intent: Intent) -> str:
        """Run the one Design operation an intent asks for; returns what happened, in words."""
        design = self._design
        kind = intent.type
        if kind == "undo":
            design.undo()
            return "undone"
        if kind == "redo":
            design.redo()
            return "redone"
        if kind == "remove":
            assert intent.target is not None
            design.remove(intent.target)
            return f"removed #{intent.target}"
        if kind == "select":
            current = design.selected
            if (None if current is None else current.id) == intent.target:
                return "selection unchanged"
            design.select(intent.target)
            return "selection cleared" if intent.target is None else f"selected #{intent.target}"
        if kind in ("accept", "reject", "cycle", "region"):
            return self._apply_pattern_intent(intent)
        if kind in ("choose", "drop", "paste", "move"):
            return self._apply_element_intent(intent)
        if kind in ("pattern", "grow", "texture"):
            return self._apply_panel_intent(intent)
        if kind == "build":
            return self._start_build()
        if kind == "cancel":
            return self._cancel_build()
        if kind == "stroke":
            return self._apply_stroke(intent)
        assert kind == "pick" and intent.point is not None and intent.face is not None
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

    def _apply_element_intent(self, intent: Intent) -> str:
        """``choose`` (view state), ``drop`` (place), ``paste`` and ``move``."""
        design = self._design
        if intent.type == "choose":
            assert intent.element is not None
            self._element = self._palette_element(intent.element)
            self._element_name = intent.element
            self._fresh_element = True
            self._publish_palette()
            return f"a click places {intent.element}"
        if intent.type == "drop":
            assert (
                intent.element is not None and intent.point is not None and intent.face is not None
            )
            el = self._palette_element(intent.element)
            at = self._surface_point(np.array(intent.point), intent.face)
            p = design.place(el, at=at)
            self._element, self._element_name, self._fresh_element = el, intent.element, False
            return f"placed {intent.element} #{p.id}"
        if intent.type == "paste":
            assert (
                intent.source is not None and intent.point is not None and intent.face is not None
            )
            src = self._placement(intent.source)
            at = self._surface_point(np.array(intent.point), intent.face)
            current = design.selected
            if current is not None and current.id == src.id:
                p = design.paste(at=at)
            else:  # the copied placement is no longer selected: one place of a copy of it
                p = design.place(src.element, at=at, rotation=src.rotation, scale=src.scale)
            return f"pasted a copy of #{src.id} as #{p.id}"
        assert intent.type == "move" and intent.target is not None
        old = self._placement(intent.target)
        to: SurfacePoint = old.at
        if intent.point is not None and intent.face is not None:
            to = self._surface_point(np.array(intent.point), intent.face)
        kwargs: dict[str, Any] = {"rotation": intent.rotation, "scale": intent.scale}
        if intent.element is not None:
            kwargs["element"] = self._palette_element(intent.element)
        design.move(old.id, to, **kwargs)
        return f"moved #{old.id}"

    def _apply_panel_intent(self, intent: Intent) -> str:
        """``pattern`` (update_pattern), ``grow`` (grow/shrink_region) and ``texture``."""
        design = self._design
        if intent.type == "pattern":
            assert intent.changes is not None
            changes = dict(intent.changes)
            if "element" in changes:
                changes["element"] = self._palette_element(changes["element"])
            made = design.update_pattern(-1, **changes)
            return f"pattern updated: {len(made)} placements"
        if intent.type == "grow":
            assert intent.rings is not None
            if intent.rings > 0:
                region = design.grow_region(intent.rings)
            else:
                region = design.shrink_region(-intent.rings)
            return f"region of {len(region.faces)} faces"
        assert intent.type == "texture" and intent.kind is not None
        params = {AMOUNT[intent.kind]: intent.amount}
        what = f"{intent.kind}, {AMOUNT[intent.kind]} {intent.amount:g} mm"
        if intent.layer in (None, "all"):
            current = design.texture_settings
            if (
                current.kind == intent.kind
                and current.params.get(AMOUNT[intent.kind]) == intent.amount
                and not design.texture_layers  # "all" also replaces the per-layer textures
            ):
                return "texture unchanged"
            design.texture(kind=intent.kind, **params)
            return f"texture: {what}"
        # A texture for one layer (textures per layer: Design.texture(..., target=)).
        if intent.layer == "selection":
            selected = design.selected
            if selected is None:
                raise ProtocolError("select a placement to texture it alone")
            target: Any = [selected.id]
        else:
            target = design.pattern
            if target is None:
                raise ProtocolError("there is no accepted pattern to texture alone")
        design.texture(kind=intent.kind, target=target, **params)
        return f"texture of the {intent.layer}: {what}"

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
            region = optional(design, "region")
            faces = getattr(region, "faces", None) if region is not None else None
            message = "region selected" if faces is None else f"region of {len(faces)} faces"
        if self._publishes == before:  # the design did not tell its listeners
            self._publish()
        return message

    def _apply_stroke(self, intent: Intent) -> str:
        """A line drawn across the surface: the design offers a curve pattern along it.

        One :meth:`Design.suggest_stroke`; the curve is shown as suggestion 1 (Tab accepts).
        """
        if self._design.selected is None:
            raise ProtocolError("select the placement to repeat along the line first")
        assert intent.stroke is not None
        points = [self._surface_point(np.array(p), f) for p, f in intent.stroke]
        before = self._publishes
        self._design.suggest_stroke(points)
        if self._publishes == before:
            self._publish()
        return f"a curve along the line ({len(points)} points): Tab accepts it"

    # ------------------------------------------------------------------ build, download
    def _start_build(self) -> str:
        """Build the solid in the background; the view shows it when it is done."""
        if not self._design.placements:
            raise ProtocolError("there is nothing to build: place an element first")
        if not self._build_lock.acquire(blocking=False):
            raise ProtocolError("a build is already running")
        state = self._design.state
        self._cancel.clear()
        self.busy = "building the solid…"

        def job() -> None:
            try:
                with progress.report(self._build_step):
                    solid = self._design.build()
                self._show_solid(solid, state)
            except TabbyError as exc:
                self._build_failed(str(exc))
            except Exception as exc:
                logger.exception("tabby_widget: the build failed")
                self._build_failed(f"internal error ({type(exc).__name__}: {exc})")
            finally:
                self._build_lock.release()

        try:
            self._spawn(job)
        except RuntimeError as exc:  # no thread could be started
            self._build_lock.release()
            self.busy = ""
            raise ProtocolError(f"could not start the build: {exc}") from None
        return "building the solid"

    # These two run in the build thread. They set whole traits one at a time and never
    # hold_sync (its flag is the widget's, not the thread's: a hold here would batch the
    # main thread's messages too), so each message is complete on its own.
    def _cancel_build(self) -> str:
        """Stop the running build at its next progress report (it fails as "cancelled")."""
        if not self._build_lock.locked():
            raise ProtocolError("there is no build running to cancel")
        self._cancel.set()
        return "cancelling the build"

    def _build_step(self, stage: str, done: int, total: int) -> None:
        """A progress report of the build: the trait, and the busy text in words.

        Raises
        ------
        BuildError
            "cancelled" once a cancel intent came: the build stops, the design is as it was.
        """
        if self._cancel.is_set():
            raise BuildError("cancelled (the design is unchanged)")
        if self.build_progress == {"stage": stage, "done": done, "total": total}:
            return
        self.build_progress = {"stage": stage, "done": done, "total": total}
        self.busy = f"building: {stage} {100 * done // max(total, 1)}%"

    def _show_solid(self, solid: trimesh.Trimesh, state: Any) -> None:
        self._built_state = state
        stale = state is not self._design.state
        self.solid = {"vertices": f32(solid.vertices), "faces": u32(solid.faces)}
        self.solid_info = (
            f"solid: {len(solid.faces):,} faces, {solid.volume:,.0f} mm³, watertight"
            + (" (the design changed since: Build again)" if stale else "")
        )
        self.build_progress = {}
        self.busy = ""

    def _build_failed(self, message: str) -> None:
        self.error = f"the build failed: {message}"
        self.build_progress = {}
        self.busy = ""

    def _download(self, fmt: str) -> tuple[str, bytes, dict[str, Any]]:
        """The solid's file bytes, checked as :meth:`Design.export` checks them."""
        if not self._design.placements:
            raise ProtocolError("there is nothing to download: place an element first")
        name = self._design.surface.name or "part"
        filename = f"{name}-textured.{fmt}"
        data = checked_bytes(self._design.build(), f".{fmt}", filename)
        size = f"{len(data) / 1e6:.1f} MB" if len(data) >= 1e5 else f"{len(data) / 1e3:.0f} kB"
        return f"{filename}: {size}, watertight", data, {"filename": filename, "mime": MIME[fmt]}

    # ------------------------------------------------------------------ geometry helpers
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


def _thread(job: Callable[[], None]) -> None:
    threading.Thread(target=job, name="tabby-build", daemon=True).start()
