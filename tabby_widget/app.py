"""The one-call app: ``tw.open(source)`` lays the view and the element tools out together.

:func:`open` takes a built-in sample's name, a mesh file, a saved design (``.tabby.json``,
which it resumes), a ``trimesh.Trimesh``, a :class:`~tabby_widget.Surface` or a
:class:`~tabby_widget.Design`, and returns a :class:`TabbyApp`: the 3D view
(:class:`~tabby_widget.TabbyWidget`, with its palette and property panel) at full width,
a toolbar ("Code to cell", "Save") and a message line under it, and the element tools in
tabs below: the sketch pad (:class:`~tabby_widget.SketchPad`; its result is the palette's
"sketch" entry), an SVG upload (the file's stem names the palette entry) and a text label.

Replay: :meth:`TabbyApp.to_cell` puts ``design.to_code()`` into the next notebook cell with
IPython's ``set_next_input``. The toolbar button runs in a comm callback, where
``set_next_input`` would only ride on the reply to whatever cell runs next, so the button
shows the code in a text box to copy instead (no JavaScript is injected).

Autosave: after every committed operation the design is saved (:class:`Autosave`: the
document ``Design.save`` writes, compact, to a temporary file in the same folder, then
``os.replace``) to ``<name>.tabby.json`` in the working directory (next to the notebook),
or ``autosave_path``. A failed write is reported in the
message line and tried again after the next operation; it never fails the operation.
``tw.open`` of that file resumes the design. A default autosave file left by an earlier
session is never overwritten by a new design: the new one gets the next free name.
"""

from __future__ import annotations

import difflib
import html
import inspect
import json
import logging
import os
import re
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import ipywidgets as ipw
import trimesh

from . import log as oplog
from . import samples
from .design import Design
from .elements import Element
from .errors import ExportError, TabbyError
from .io import MESH_SUFFIXES
from .sketch import SketchPad
from .surface import Surface
from .view_state import nice
from .widget import TabbyWidget

__all__ = ["SUFFIX", "AppError", "Autosave", "TabbyApp", "open"]

#: Suffix of a saved design (what the autosave writes and :func:`open` resumes).
SUFFIX = ".tabby.json"
#: Name of the palette entry the sketch pad keeps up to date.
SKETCH = "sketch"
#: What :func:`open` accepts, in words (for error messages).
ACCEPTS = (
    "a sample name (tw.samples.names()), a mesh file ("
    + ", ".join(MESH_SUFFIXES)
    + f"), a saved design ({SUFFIX}), a trimesh.Trimesh, a tw.Surface or a tw.Design"
)
logger = logging.getLogger(__name__)
_UNSAFE = re.compile(r"[^\w.\- ]+")


class AppError(TabbyError):
    """:func:`open` was given something it cannot open (the message says what it accepts)."""


# ---------------------------------------------------------------------- open
# Named as the contract names it (tw.open); it shadows the builtin only in this module, which
# does not use the builtin.
def open(
    source: Any,
    *,
    decimate: int | None = None,
    autosave: bool = True,
    autosave_path: str | PathLike[str] | None = None,
    **widget_options: Any,
) -> TabbyApp:
    """Open the app on a sample, a mesh file, a saved design, a mesh, a surface or a design.

    Parameters
    ----------
    source : str, os.PathLike, trimesh.Trimesh, Surface or Design
        A name in ``tw.samples.names()`` (a ``str``; a ``Path`` is always a file); a mesh
        file (STL, OBJ, PLY, OFF, GLB, glTF, 3MF); a ``.tabby.json`` saved design, whose log
        is replayed (it is also where the autosave goes, unless ``autosave_path`` says
        otherwise); or the object itself.
    decimate : int, optional
        For a mesh file: simplify it to at most this many triangles if it has more (as
        ``Surface.load(path, decimate=N)``; needed for a file over ``limits.max_faces``).
    autosave : bool
        Save the design after every operation (False: only the Save button saves).
    autosave_path : str or os.PathLike, optional
        Where to save; default ``<name>.tabby.json`` in the current working directory,
        named after the sample or the mesh file.
    **widget_options
        Passed to :class:`~tabby_widget.TabbyWidget` (``element=``, ``height=``).

    Returns
    -------
    TabbyApp

    Raises
    ------
    AppError
        ``source`` is none of the above: the message names what was tried.
    MeshError, LogError
        The mesh file or the saved design cannot be read (as ``Surface.load``,
        ``Design.load``).
    """
    design, name, saved = _resolve(source, decimate)
    if autosave_path is None and saved is not None:
        autosave_path = saved
    return TabbyApp(
        design, name=name, autosave=autosave, autosave_path=autosave_path, **widget_options
    )


def _resolve(source: Any, decimate: int | None = None) -> tuple[Design, str, Path | None]:
    """The design ``source`` names, the name its autosave file takes and the file it came from."""
    if decimate is not None and not _is_mesh_path(source):
        raise AppError(
            "decimate= simplifies a mesh file as it loads; give tw.open a mesh file ("
            + ", ".join(MESH_SUFFIXES)
            + ") with it (a saved design replays the simplification it recorded)"
        )
    if isinstance(source, Design):
        return source, _stem(source.surface.name), None
    if isinstance(source, Surface):
        return Design(source), _stem(source.name), None
    if isinstance(source, trimesh.Trimesh):
        name = source.metadata.get("name")
        name = name if isinstance(name, str) and name.strip() else "design"
        return Design(Surface(source, name=_stem(name))), _stem(name), None
    if not isinstance(source, (str, PathLike)):
        raise AppError(f"tw.open cannot open a {type(source).__name__}; it accepts {ACCEPTS}")
    text = str(source)
    if isinstance(source, str) and source in samples.names():
        mesh = samples.get(source)
        surface = Surface(mesh, source={"sample": source, "params": {}}, name=source)
        return Design(surface), source, None
    path = Path(source).expanduser()
    if path.name.lower().endswith(SUFFIX):
        if not path.is_file():
            raise AppError(
                f"there is no saved design {text!r} (looked in {path.resolve()}); "
                f"tw.open accepts {ACCEPTS}"
            )
        return Design.load(path), _stem(path.name), path
    if path.suffix.lower() in MESH_SUFFIXES:
        if not path.is_file():
            raise AppError(
                f"there is no mesh file {text!r} (looked in {path.resolve()}); "
                f"tw.open accepts {ACCEPTS}"
            )
        return Design(Surface.load(path, decimate=decimate)), _stem(path.name), None
    tried = []
    if isinstance(source, str):  # a Path is always a file
        tried.append(f"no sample is called {text!r}")
        close = difflib.get_close_matches(text, samples.names(), n=1)
        if close:
            tried[0] += f" (did you mean {close[0]!r}?)"
    if path.is_file():
        tried.append(f"{path.name} is a file of unknown type {path.suffix or '(no suffix)'!r}")
    else:
        tried.append(f"no file {path.resolve()}")
    raise AppError(f"tw.open({text!r}): {'; '.join(tried)}; tw.open accepts {ACCEPTS}")


def _is_mesh_path(source: Any) -> bool:
    """Whether ``source`` names a mesh file by its suffix (not a sample, not a design)."""
    if not isinstance(source, (str, PathLike)):
        return False
    if isinstance(source, str) and source in samples.names():
        return False
    return Path(source).suffix.lower() in MESH_SUFFIXES


def _stem(name: str) -> str:
    """A file-name-safe stem of ``name`` (``part.stl`` -> ``part``, ``d.tabby.json`` -> ``d``)."""
    base = Path(name).name
    if base.lower().endswith(SUFFIX):
        base = base[: -len(SUFFIX)]
    else:
        base = Path(base).stem if Path(base).suffix.lower() in MESH_SUFFIXES else base
    return _UNSAFE.sub("_", base).strip(" .") or "design"


def _free_path(folder: Path, name: str) -> Path:
    """``folder/<name>.tabby.json``, or ``<name> 2.tabby.json``... if that exists already."""
    path, n = folder / f"{name}{SUFFIX}", 1
    while path.exists():
        n += 1
        path = folder / f"{name} {n}{SUFFIX}"
    return path


# ---------------------------------------------------------------------- the app
class TabbyApp(ipw.VBox):
    """The view, a toolbar, a message line and the element tools, in one widget.

    Parameters
    ----------
    design : Design
        The design the app edits (``app.design``; Python cells may act on it too).
    name : str
        Names the autosave file (``<name>.tabby.json``).
    autosave : bool
        Save after every committed operation.
    autosave_path : str or os.PathLike, optional
        Where to save; default ``<name>.tabby.json`` in the working directory (the next
        free name if that file exists already).
    **widget_options
        Passed to :class:`~tabby_widget.TabbyWidget`.

    Attributes
    ----------
    view : TabbyWidget
        The 3D view, with its palette and property panel.
    pad : SketchPad
        The sketch pad (scriptable even when ipycanvas, which draws it, is missing).
    autosave_path : Path or None
        Where the design is saved after each operation (None: autosave is off).
    """

    # Defaults for a half-made app, which ipywidgets closes when it is collected.
    _stop_autosave: Callable[[], None] | None = None
    _stop_pad: Callable[[], None] | None = None

    def __init__(
        self,
        design: Design,
        *,
        name: str = "design",
        autosave: bool = True,
        autosave_path: str | PathLike[str] | None = None,
        **widget_options: Any,
    ) -> None:
        if not isinstance(autosave, bool):
            raise TypeError(
                f"autosave must be True or False, got {autosave!r:.40}; "
                "give the file as autosave_path="
            )
        view = TabbyWidget(design, **widget_options)
        view.layout.width = "100%"
        self.view = view
        self.name = _stem(name)
        scale = design.surface.scale
        self._message = ipw.HTML()
        self._notes: list[str] = []
        code_button = ipw.Button(description="Code to cell", icon="code")
        save_button = ipw.Button(description="Save", icon="save")
        code_button.on_click(lambda _: self._code_button())
        save_button.on_click(lambda _: self._save_button())
        self._code = ipw.Textarea(layout=ipw.Layout(width="100%", height="12em", display="none"))
        toolbar = ipw.HBox([code_button, save_button], layout=ipw.Layout(flex_flow="row wrap"))

        self.pad = SketchPad()
        self._stop_pad = self.pad.on_change(self._on_sketch)
        sketch_tab = self._sketch_tab()
        self._uploader = ipw.FileUpload(accept=".svg", multiple=False, description="SVG")
        self._svg_size = ipw.BoundedFloatText(
            value=nice(0.1 * scale), min=1e-3, max=1e6, description="size (mm)"
        )
        self._uploader.observe(self._on_upload, "value")
        self._label_text = ipw.Text(placeholder="ABC", description="text")
        self._label_height = ipw.BoundedFloatText(
            value=nice(0.05 * scale), min=1e-3, max=1e6, description="height (mm)"
        )
        label_button = ipw.Button(description="Add label")
        label_button.on_click(lambda _: self.add_label(self._label_text.value))
        wrap = ipw.Layout(flex_flow="row wrap")
        tools = ipw.Tab(
            children=[
                sketch_tab,
                ipw.HBox([self._uploader, self._svg_size], layout=wrap),
                ipw.HBox([self._label_text, self._label_height, label_button], layout=wrap),
            ],
            titles=("Sketch", "SVG", "Text"),
            layout=ipw.Layout(width="100%"),
        )
        super().__init__(
            [view, toolbar, self._message, self._code, tools],
            layout=ipw.Layout(width="100%", max_width="100%"),
        )

        self.autosave_path: Path | None = None
        self._autosaver: Autosave | None = None
        if autosave:
            if autosave_path is None:
                self.autosave_path = _free_path(Path.cwd(), self.name)
                if self.autosave_path.name != f"{self.name}{SUFFIX}":
                    self._say(
                        f"{self.name}{SUFFIX} holds an earlier design (tw.open it to resume it); "
                        f"this one autosaves to {self.autosave_path.name}"
                    )
            else:
                self.autosave_path = Path(autosave_path).expanduser().resolve()
            self._autosaver = Autosave(design, self.autosave_path)
            self._stop_autosave = design.subscribe(self._autosave)

    def __repr__(self) -> str:
        where = self.autosave_path.name if self.autosave_path else "off"
        return f"<TabbyApp of {self.design!r}, autosave {where}>"

    @property
    def design(self) -> Design:
        """The design the app edits."""
        return self.view.design

    @property
    def message(self) -> str:
        """The message line, as plain text (what the last tool action did or why it failed)."""
        return " | ".join(self._notes)

    def close(self) -> None:
        """Stop autosaving and following the pad, and close the view and the tools."""
        if self._stop_autosave is not None:
            self._stop_autosave()
            self._stop_autosave = None
        if self._stop_pad is not None:
            self._stop_pad()
            self._stop_pad = None
        for child in self.children:  # the view (which stops following the design), the tools
            _close_tree(child)
        super().close()

    # ------------------------------------------------------------------ messages
    def _say(self, *notes: str) -> None:
        self._notes = list(notes)
        self._message.value = "<br>".join(html.escape(n) for n in notes)

    # ------------------------------------------------------------------ elements
    def _sketch_tab(self) -> ipw.Widget:
        try:
            return self.pad.widget
        except ImportError as exc:
            return ipw.HTML(
                html.escape(
                    f"The sketch pad needs ipycanvas ({exc}); install it with "
                    "`pip install ipycanvas` and restart the kernel. app.pad.add_stroke(points_mm) "
                    "still works, and SVG and text elements do not need it."
                )
            )

    def _put(self, element: Element, name: str, *, replace: bool = False) -> str:
        """Add ``element`` to the view's palette as ``name``; ``replace`` keeps the name."""
        if not replace:
            return self.view.add_element(element, name=name)
        if "replace" in inspect.signature(self.view.add_element).parameters:
            return self.view.add_element(element, name=name, replace=True)  # type: ignore[call-arg]
        # TabbyWidget.add_element numbers a taken name ("sketch 2"); until it can replace an
        # entry, the app updates the entry itself, as add_element does, and republishes.
        view: Any = self.view
        view._palette[name] = element
        if view._element_name == name:
            view._element = element
        view._publish_palette()
        return name

    def _on_sketch(self, element: Element | None) -> None:
        """The pad changed: its result becomes the palette's "sketch" (a cleared pad keeps it)."""
        if element is None:
            return
        self._put(element, SKETCH, replace=True)
        self._say(f"{SKETCH} ({_extent(element)}) is in the palette")

    def _on_upload(self, change: Mapping[str, Any]) -> None:
        files = change.get("new") or ()
        for file in files:
            self.upload(file)
        if files:
            self._uploader.value = ()  # so that the same file can be uploaded again

    def upload(self, file: Mapping[str, Any], size: float | None = None) -> str | None:
        """Add an uploaded SVG to the palette, as the FileUpload's handler does.

        Parameters
        ----------
        file : dict
            What ``ipywidgets.FileUpload`` gives per file: ``{"name": str, "content":
            bytes or memoryview, ...}``.
        size : float, optional
            Larger extent of the element, mm; default the size box's value.

        Returns
        -------
        str or None
            The palette name (the file's stem), or None if the file was refused; the
            message line says why, and nothing changes.
        """
        name = str(file.get("name") or "upload.svg")
        stem = Path(name).stem or "svg"
        try:
            text = bytes(file.get("content") or b"").decode("utf-8-sig")
        except UnicodeDecodeError:
            self._say(f"{name} is not an SVG file (it is not UTF-8 text)")
            return None
        # from_svg reads a string that does not start with "<" as a file path: an upload
        # must never name a file on the kernel's machine.
        if not text.lstrip().startswith("<"):
            self._say(f"{name} is not an SVG file (it does not start with '<')")
            return None
        try:
            element = Element.from_svg(text, size=self._svg_size.value if size is None else size)
        except TabbyError as exc:
            self._say(f"{name}: {exc}")
            return None
        chosen = self._put(element, stem)
        self._say(
            f"{chosen} ({_extent(element)}) is in the palette",
            *element.warnings,
        )
        return chosen

    def add_label(self, text: str, height: float | None = None) -> str | None:
        """Add a text label (``tw.Element.text``) to the palette; returns its name or None.

        A refused label (empty text, a glyph with no outline) is reported in the message
        line and changes nothing.
        """
        height = self._label_height.value if height is None else height
        try:
            element = Element.text(text, height=height)
        except TabbyError as exc:
            self._say(f"label {text!r}: {exc}")
            return None
        chosen = self._put(element, text.strip()[:24] or "label")
        self._say(f"label {chosen!r} ({_extent(element)}) is in the palette")
        return chosen

    # ------------------------------------------------------------------ replay, save
    def to_cell(self) -> str:
        """Put the design's replay code into the next notebook cell; returns the code.

        From a cell this uses IPython's ``set_next_input``; outside IPython the code is shown
        in the app's code box to copy. Running the code rebuilds the same design.
        """
        code = self.design.to_code()
        shell = _shell()
        if shell is None:
            self._show_code(code, "not in IPython: the replay code is in the box below to copy")
        else:
            shell.set_next_input(code, replace=False)
            self._say(f"the replay code ({code.count(chr(10))} lines) is in the next cell")
        return code

    def _code_button(self) -> str:
        # A button click is a comm message: set_next_input there would attach the cell to
        # the reply of whatever cell the user runs next, so show the code instead.
        code = self.design.to_code()
        self._show_code(
            code,
            "the replay code is in the box below: select it (Ctrl/Cmd+A), copy it and paste "
            "it into a cell (app.to_cell() run in a cell puts it there directly)",
        )
        return code

    def _show_code(self, code: str, note: str) -> None:
        self._code.value = code
        self._code.layout.display = None
        self._say(note)

    def save(self, path: str | PathLike[str] | None = None) -> Path:
        """Save the design now (to ``path``, the autosave file, or ``<name>.tabby.json``).

        Raises
        ------
        ExportError
            As :meth:`Design.save`.
        """
        target = Path(path) if path is not None else self.autosave_path
        if target is None:
            target = _free_path(Path.cwd(), self.name)
        saved = self.design.save(target)
        self._say(f"saved to {saved}")
        return saved

    def _save_button(self) -> None:
        try:
            self.save()
        except TabbyError as exc:
            self._say(f"not saved: {exc}")

    def _autosave(self, _record: dict[str, Any]) -> None:
        """After an operation: save; a failure is shown and retried after the next one."""
        assert self._autosaver is not None
        failed = bool(self._notes) and self._notes[0].startswith("autosave failed")
        try:
            self._autosaver.write()
        except TabbyError as exc:
            self._say(f"autosave failed: {exc}; it is tried again after the next step")
            logger.warning("tabby_widget: %s", exc)
            return
        if failed:
            self._say(f"autosaved to {self._autosaver.path} again")


class Autosave:
    """Writes a design's saved-design document atomically, encoding each log record once.

    The document is the one :meth:`Design.save` writes (``Design.load`` reads it), but
    compact: ``Design.save`` pretty-prints, which takes Python's pure-Python JSON encoder,
    and re-encodes the whole log each time (22 ms for 874 place records on this machine
    against 3.3 ms compact and 0.09 ms for one record). A design's log only grows (every
    operation, undo included, appends a record), so the records already written are kept
    as JSON text and only new ones are encoded.

    Parameters
    ----------
    design : Design
    path : Path
        The file; a temporary ``.<name>.tmp`` beside it is written first, then renamed
        over it (``os.replace``), so the file always holds a whole document.
    """

    def __init__(self, design: Design, path: Path) -> None:
        self.design = design
        self.path = path
        self._encoded: list[str] = []

    def write(self) -> Path:
        """Write the document now.

        Raises
        ------
        ExportError
            The file cannot be written (the message names it and why).
        """
        records = self.design.log
        if len(records) < len(self._encoded):  # not this design's log any more: start over
            self._encoded = []
        self._encoded += [json.dumps(r, allow_nan=False) for r in records[len(self._encoded) :]]
        doc = oplog.document(self.design.surface, [], base=self.path.parent)
        head = json.dumps(doc, allow_nan=False)
        assert head.endswith('"log": []}')  # the log is the document's last entry
        text = f"{head[:-2]}{','.join(self._encoded)}]}}"
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        try:
            tmp.write_text(text)
            os.replace(tmp, self.path)
        except OSError as exc:
            raise ExportError(
                f"cannot autosave the design to {self.path}: {exc.strerror or exc}"
            ) from None
        finally:
            tmp.unlink(missing_ok=True)
        return self.path


def _extent(element: Element) -> str:
    """``"12 x 4.5 mm"``: the element's bounding box."""
    x0, y0, x1, y1 = element.geometry.bounds
    return f"{x1 - x0:.3g} x {y1 - y0:.3g} mm"


def _shell() -> Any:
    """The running IPython shell, or None (plain Python, or IPython not installed)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    return get_ipython()


def _close_tree(widget: ipw.Widget) -> None:
    """Close ``widget`` and every widget under it (a container's close leaves its children)."""
    for child in getattr(widget, "children", ()):
        _close_tree(child)
    widget.close()
