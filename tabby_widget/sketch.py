"""The sketch pad: draw a texture element on a 2D canvas, in millimetres.

A :class:`SketchPad` holds a list of shapes, each a closed outline in pad coordinates (mm,
origin at the pad's centre, y up): a freehand *stroke* (smoothed with two Chaikin
corner-cutting passes, then simplified with shapely at a tolerance tied to the grid) or
a clicked *polygon* (used as drawn). Every shape is snapped to the grid, then repeated
by the pad's symmetry (a mirror across the y axis, then ``symmetry``-fold rotation about
the centre, so the symmetry is exact), and combined with what is there: a shape drawn inside the current result cuts
a hole, any other shape is added. The result, repaired with ``shapely.make_valid`` and
with features under ``min_feature`` dropped (and reported in :attr:`SketchPad.report`),
is :attr:`SketchPad.element`, a :class:`~tabby_widget.Element` at its real size.

Scripts and tests drive the pad without a pointer: :meth:`SketchPad.add_stroke` does
exactly what a stroke on the canvas does (the ipycanvas mouse handlers feed it).
:attr:`SketchPad.strokes` is the pad's log-able state; :meth:`SketchPad.from_strokes`
rebuilds it exactly. ipycanvas is imported only when the canvas is first shown.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ._checks import number
from .elements import Element, _parts, _polygonal
from .errors import ElementError
from .limits import limits

__all__ = ["SketchPad", "chaikin"]

#: Shape kinds a pad records.
KINDS = ("stroke", "polygon")
#: A shape counts as drawn inside the result when at least this share of it is inside.
INSIDE_SHARE = 0.99
#: Rotational symmetries that map the grid onto itself (the result stays on the grid).
GRID_SYMMETRIES = (1, 2, 4)
#: Canvas pixels per pad side.
CANVAS_PIXELS = 400

Listener = Callable[[Element | None], None]


def chaikin(points: np.ndarray, passes: int = 2) -> np.ndarray:
    """Chaikin corner cutting of a closed polyline.

    Parameters
    ----------
    points : (n, 2) float
        Open ring (the last point is not repeated).
    passes : int
        Each pass doubles the point count and rounds every corner.

    Returns
    -------
    smoothed : (n * 2**passes, 2) float
    """
    p = np.asarray(points, dtype=np.float64)
    for _ in range(passes):
        q = np.roll(p, -1, axis=0)
        p = np.stack([0.75 * p + 0.25 * q, 0.25 * p + 0.75 * q], axis=1).reshape(-1, 2)
    return p


def _outline(points: Any, what: str) -> np.ndarray:
    """A finite open ``(n, 2)`` ring without consecutive duplicates, or ElementError."""
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ElementError(f"a {what} must be an (n, 2) array of points in mm") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise ElementError(f"a {what} must be an (n, 2) array of points in mm, got shape {p.shape}")
    limits.check("max_element_vertices", len(p), ElementError, f"points in the {what}")
    if not np.isfinite(p).all():
        raise ElementError(f"a {what} has a point that is not a finite number")
    if len(p):
        keep = np.r_[True, np.any(p[1:] != p[:-1], axis=1)]
        p = p[keep]
        if len(p) > 1 and np.array_equal(p[0], p[-1]):
            p = p[:-1]
    if len(p) < 3:
        raise ElementError(f"a {what} needs at least 3 distinct points, got {len(p)}")
    return p


class SketchPad:
    """A drawing pad whose result is a texture element.

    Parameters
    ----------
    size : float
        Side of the square pad, mm (it spans ``-size/2 .. size/2`` on both axes).
    grid : float or None
        Snap every drawn vertex to a grid of this spacing, mm; None for no snapping.
        With ``symmetry`` 1, 2 or 4 (which map the grid onto itself) every vertex of the
        result is on the grid; other symmetries rotate the snapped shape off it.
    symmetry : int
        n-fold rotational symmetry about the pad's centre (1 for none).
    mirror : bool
        Also mirror every shape across the pad's vertical axis (x -> -x).
    min_feature : float or None
        Parts and holes with less area than ``min_feature**2`` are dropped (reported in
        :attr:`report`); default the grid spacing, or ``size / 100``.

    Raises
    ------
    ElementError
        If a setting is not a positive finite number (or a whole ``symmetry`` >= 1).
    """

    def __init__(
        self,
        size: float = 20.0,
        *,
        grid: float | None = 0.25,
        symmetry: int = 1,
        mirror: bool = False,
        min_feature: float | None = None,
    ) -> None:
        self.size = number(size, "the pad size", ElementError)
        self.grid = None if grid is None else number(grid, "the grid spacing", ElementError)
        if (
            isinstance(symmetry, bool)
            or not isinstance(symmetry, (int, np.integer))
            or symmetry < 1
        ):
            raise ElementError(f"symmetry must be a whole number of at least 1, got {symmetry!r}")
        self.symmetry = int(symmetry)
        self.mirror = bool(mirror)
        default = self.grid if self.grid is not None else self.size / 100.0
        self.min_feature = (
            default if min_feature is None else number(min_feature, "min_feature", ElementError)
        )
        self._shapes: list[dict[str, Any]] = []
        self._history: list[list[dict[str, Any]]] = []
        self._geometry: BaseGeometry | None = None
        self._element: Element | None = None
        self._report: list[str] = []
        self._listeners: list[Listener] = []
        self._widget: Any = None
        self._canvas: Any = None
        self._status: Any = None
        self._drawing: list[tuple[float, float]] | None = None
        self._clicks: list[tuple[float, float]] = []
        self.mode = "freehand"

    # ------------------------------------------------------------------ state
    @property
    def strokes(self) -> list[dict[str, Any]]:
        """The shapes drawn, in order: ``{"kind": "stroke"|"polygon", "points": [[x, y], ...]}``
        (mm, as drawn, before smoothing, symmetry and snapping). JSON-able."""
        return [{"kind": s["kind"], "points": [list(p) for p in s["points"]]} for s in self._shapes]

    def settings(self) -> dict[str, Any]:
        """The pad's settings, the keyword arguments of :class:`SketchPad`."""
        return {
            "size": self.size,
            "grid": self.grid,
            "symmetry": self.symmetry,
            "mirror": self.mirror,
            "min_feature": self.min_feature,
        }

    def to_dict(self) -> dict[str, Any]:
        """Settings and strokes, JSON-able; :meth:`from_dict` rebuilds the pad exactly."""
        return {"settings": self.settings(), "strokes": self.strokes}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SketchPad:
        """Rebuild a pad from :meth:`to_dict` output."""
        if not isinstance(data, Mapping) or "strokes" not in data:
            raise ElementError("a sketch record must be a dict with 'settings' and 'strokes'")
        return cls.from_strokes(data["strokes"], **dict(data.get("settings", {})))

    @classmethod
    def from_strokes(cls, strokes: Iterable[Mapping[str, Any]], **settings: Any) -> SketchPad:
        """A pad with ``strokes`` (from :attr:`strokes`) drawn again in order.

        Parameters
        ----------
        strokes : list of dict
            ``{"kind": "stroke"|"polygon", "points": (n, 2)}`` records.
        **settings
            The pad's settings (see :class:`SketchPad`); they must match the original's
            for an exact rebuild.
        """
        pad = cls(**settings)
        shapes = []
        for i, s in enumerate(strokes):
            if not isinstance(s, Mapping) or s.get("kind") not in KINDS or "points" not in s:
                raise ElementError(
                    f"sketch shape {i} must be {{'kind': 'stroke'|'polygon', 'points': [...]}}"
                )
            shapes.append({"kind": s["kind"], "points": _outline(s["points"], s["kind"])})
        pad._set(shapes, record=False)
        return pad

    @property
    def element(self) -> Element | None:
        """The current result as an element (centred, mm), or None if nothing is drawn."""
        return self._element

    @property
    def geometry(self) -> BaseGeometry | None:
        """The current result in pad coordinates (not centred), or None."""
        return self._geometry

    @property
    def report(self) -> list[str]:
        """What was changed to make the element (repairs, dropped tiny features)."""
        return list(self._report)

    def on_change(self, callback: Listener) -> Callable[[], None]:
        """Call ``callback(element)`` after every change; returns a function that stops it."""
        self._listeners.append(callback)

        def stop() -> None:
            if callback in self._listeners:
                self._listeners.remove(callback)

        return stop

    # ------------------------------------------------------------------ drawing
    def add_stroke(self, points_mm: Any) -> Element:
        """Add a freehand closed stroke, exactly as drawing it on the canvas does.

        Parameters
        ----------
        points_mm : (n, 2) float
            The pointer's path in pad coordinates (mm); it is closed automatically.

        Returns
        -------
        element : Element
            The new result.

        Raises
        ------
        ElementError
            If the stroke is malformed or encloses no area; the pad is unchanged.
        """
        return self._add("stroke", points_mm)

    def add_polygon(self, points_mm: Any) -> Element:
        """Add a polygon from its vertices (mm), used without smoothing.

        Raises
        ------
        ElementError
            If the polygon is malformed or encloses no area; the pad is unchanged.
        """
        return self._add("polygon", points_mm)

    def undo(self) -> Element | None:
        """Take back the last shape (or the last clear)."""
        if not self._history:
            raise ElementError("nothing to undo on the sketch pad")
        shapes = self._history.pop()
        self._set(shapes, record=False)
        return self._element

    def clear(self) -> None:
        """Remove every shape (undoable)."""
        if self._shapes:
            self._set([], record=True)

    def _add(self, kind: str, points: Any) -> Element:
        outline = _outline(points, kind)
        element = self._set([*self._shapes, {"kind": kind, "points": outline}], record=True)
        assert element is not None
        return element

    def _set(self, shapes: list[dict[str, Any]], *, record: bool) -> Element | None:
        """Recompute the result from ``shapes``; on failure nothing changes."""
        geometry, report = self._combine(shapes)
        element = None
        if geometry is not None:
            element = Element(geometry, name="sketch", warnings=report)
        if record:
            self._history.append(self._shapes)
        self._shapes, self._geometry, self._element, self._report = (
            shapes,
            geometry,
            element,
            report,
        )
        self._redraw()
        for listener in list(self._listeners):
            listener(element)
        return element

    # ------------------------------------------------------------------ geometry
    def _region(self, shape: dict[str, Any], index: int, report: list[str]) -> BaseGeometry:
        """One shape as a valid polygonal region, with the pad's symmetry applied."""
        points = shape["points"]
        if shape["kind"] == "stroke":
            tolerance = 0.25 * self.grid if self.grid is not None else self.size / 400.0
            ring = shapely.simplify(Polygon(chaikin(points)), tolerance)
        else:
            ring = Polygon(points)
        region = ring
        if not ring.is_valid:
            where = shapely.is_valid_reason(ring)
            region = _polygonal(shapely.make_valid(ring))
            report.append(f"shape {index + 1} crossed itself ({where}); kept the areas it encloses")
        if self.grid is not None and not region.is_empty:
            region = _polygonal(shapely.set_precision(region, self.grid))
        if region.is_empty or not region.area > 0:
            grid = f" on the {self.grid:g} mm grid" if self.grid is not None else ""
            raise ElementError(f"shape {index + 1} encloses no area{grid}; draw a closed shape")
        copies = [region]
        if self.mirror:
            copies.append(affinity.scale(region, -1.0, 1.0, origin=(0.0, 0.0)))
        if self.symmetry > 1:
            copies = [
                affinity.rotate(c, 360.0 * k / self.symmetry, origin=(0.0, 0.0))
                for k in range(self.symmetry)
                for c in copies
            ]
        return shapely.union_all(copies) if len(copies) > 1 else region

    def _combine(self, shapes: list[dict[str, Any]]) -> tuple[BaseGeometry | None, list[str]]:
        """The result of drawing ``shapes`` in order, with the notes on what was changed."""
        report: list[str] = []
        result: BaseGeometry | None = None
        for i, shape in enumerate(shapes):
            region = self._region(shape, i, report)
            if result is None:
                result = region
            elif shapely.intersection(region, result).area >= INSIDE_SHARE * region.area:
                result = shapely.difference(result, region)  # drawn inside: a hole
            else:
                result = shapely.union(result, region)
        if result is None:
            return None, report
        if self.grid is not None and self.symmetry in GRID_SYMMETRIES:
            result = shapely.set_precision(result, self.grid)  # crossings onto the grid too
        result = (
            _polygonal(shapely.make_valid(result)) if not result.is_valid else _polygonal(result)
        )
        result, dropped = self._drop_tiny(result)
        report.extend(dropped)
        if result.is_empty or not result.area > 0:
            grid = f" on the {self.grid:g} mm grid" if self.grid is not None else ""
            raise ElementError(f"the sketch has no area left{grid}; draw it larger")
        return result, report

    def _drop_tiny(self, geometry: BaseGeometry) -> tuple[BaseGeometry, list[str]]:
        floor = self.min_feature**2
        notes: list[str] = []
        kept = []
        parts = _parts(geometry) if not geometry.is_empty else []
        for polygon in parts:
            if polygon.area < floor:
                notes.append(f"dropped a part of {polygon.area:.3g} mm^2 (under {floor:.3g} mm^2)")
                continue
            holes = [r for r in polygon.interiors if Polygon(r).area >= floor]
            for r in polygon.interiors:
                if Polygon(r).area < floor:
                    notes.append(
                        f"filled a hole of {Polygon(r).area:.3g} mm^2 (under {floor:.3g} mm^2)"
                    )
            kept.append(Polygon(polygon.exterior, holes))
        if not kept:
            return Polygon(), notes
        return (kept[0] if len(kept) == 1 else MultiPolygon(kept)), notes

    # ------------------------------------------------------------------ the canvas
    def _mm(self, x: float, y: float) -> tuple[float, float]:
        """Canvas pixels -> pad mm (y up, origin at the centre)."""
        ppm = CANVAS_PIXELS / self.size
        return (x - CANVAS_PIXELS / 2.0) / ppm, (CANVAS_PIXELS / 2.0 - y) / ppm

    def _px(self, xy: np.ndarray) -> np.ndarray:
        ppm = CANVAS_PIXELS / self.size
        return np.column_stack(
            [xy[:, 0] * ppm + CANVAS_PIXELS / 2.0, CANVAS_PIXELS / 2.0 - xy[:, 1] * ppm]
        )

    def _on_down(self, x: float, y: float) -> None:
        if self.mode == "polygon":
            p = self._mm(x, y)
            close = 8.0 * self.size / CANVAS_PIXELS  # within 8 px of the first vertex
            if len(self._clicks) >= 3 and math.dist(p, self._clicks[0]) <= close:
                clicks, self._clicks = self._clicks, []
                self._guarded(self.add_polygon, clicks)
            else:
                self._clicks.append(p)
                self._redraw()
            return
        self._drawing = [self._mm(x, y)]

    def _on_move(self, x: float, y: float) -> None:
        if self._drawing is not None:
            self._drawing.append(self._mm(x, y))
            if self._canvas is not None and len(self._drawing) >= 2:
                a, b = self._px(np.asarray(self._drawing[-2:]))
                self._canvas.stroke_line(*a, *b)

    def _on_up(self, x: float, y: float) -> None:
        if self._drawing is None:
            return
        self._drawing.append(self._mm(x, y))
        points, self._drawing = self._drawing, None
        self._guarded(self.add_stroke, points)

    def _guarded(self, add: Callable[[Any], Element], points: Any) -> None:
        """Run an add from the pointer: a refused shape shows its message, never raises."""
        try:
            add(points)
        except ElementError as exc:
            self._report = [str(exc)]
            self._redraw()

    def _redraw(self) -> None:
        """Draw the grid, the mm ruler and the result at its real size."""
        canvas = self._canvas
        if canvas is None:
            return
        from ipycanvas import hold_canvas

        ppm = CANVAS_PIXELS / self.size
        with hold_canvas():
            canvas.clear()
            canvas.fill_style = "white"
            canvas.fill_rect(0, 0, CANVAS_PIXELS, CANVAS_PIXELS)
            step = self.grid if self.grid is not None and self.grid * ppm >= 6 else 1.0
            ticks = np.arange(-self.size / 2.0, self.size / 2.0 + 1e-9, step)
            canvas.stroke_style, canvas.line_width = "#e5e5e5", 1
            for t in ticks:
                p = t * ppm + CANVAS_PIXELS / 2.0
                canvas.stroke_line(p, 0, p, CANVAS_PIXELS)
                canvas.stroke_line(0, p, CANVAS_PIXELS, p)
            if self._geometry is not None:
                canvas.fill_style = "#2b6cb0"
                for polygon in _parts(self._geometry):
                    canvas.fill_polygon(self._px(np.asarray(polygon.exterior.coords)))
                    canvas.fill_style = "white"
                    for ring in polygon.interiors:
                        canvas.fill_polygon(self._px(np.asarray(ring.coords)))
                    canvas.fill_style = "#2b6cb0"
            if self._clicks:
                canvas.stroke_style = "#c53030"
                canvas.stroke_lines(self._px(np.asarray(self._clicks)))
            # ruler: 0..N mm along the bottom edge
            canvas.stroke_style, canvas.fill_style = "black", "black"
            length = max(1, int(self.size / 2))
            y0, x0 = CANVAS_PIXELS - 12, 10
            canvas.stroke_line(x0, y0, x0 + length * ppm, y0)
            for k in range(length + 1):
                canvas.stroke_line(x0 + k * ppm, y0, x0 + k * ppm, y0 - (6 if k % 5 == 0 else 3))
            canvas.fill_text(f"{length} mm", x0 + length * ppm + 4, y0 + 4)
            canvas.stroke_style = "black"
        if self._status is not None:
            self._status.value = "; ".join(self._report) or (
                f"{self._element!r}" if self._element is not None else "draw a closed shape"
            )

    @property
    def widget(self) -> Any:
        """The ipywidgets layout: tools, the canvas and a status line (made on first use)."""
        if self._widget is None:
            self._widget = self._make_widget()
            self._redraw()
        return self._widget

    def _make_widget(self) -> Any:
        import ipywidgets as ipw
        from ipycanvas import Canvas

        canvas = Canvas(width=CANVAS_PIXELS, height=CANVAS_PIXELS)
        # shown at its own size: stretched to the column it took half the app's height
        canvas.layout.width = canvas.layout.height = f"{CANVAS_PIXELS}px"
        canvas.on_mouse_down(self._on_down)
        canvas.on_mouse_move(self._on_move)
        canvas.on_mouse_up(self._on_up)
        canvas.on_mouse_out(self._on_up)  # leaving the canvas ends the stroke
        self._canvas = canvas
        mode = ipw.ToggleButtons(options=["freehand", "polygon"], value=self.mode)
        symmetry = ipw.BoundedIntText(value=self.symmetry, min=1, max=24, description="symmetry")
        mirror = ipw.Checkbox(value=self.mirror, description="mirror")
        undo, clear = ipw.Button(description="undo"), ipw.Button(description="clear")
        self._status = ipw.Label()

        def set_mode(change: dict[str, Any]) -> None:
            self.mode, self._clicks = change["new"], []

        def set_symmetry(change: dict[str, Any]) -> None:
            self.set(symmetry=change["new"])

        def set_mirror(change: dict[str, Any]) -> None:
            self.set(mirror=change["new"])

        mode.observe(set_mode, "value")
        symmetry.observe(set_symmetry, "value")
        mirror.observe(set_mirror, "value")
        undo.on_click(lambda _: self._history and self.undo())
        clear.on_click(lambda _: self.clear())
        tools = ipw.HBox([mode, symmetry, mirror, undo, clear])
        return ipw.VBox([tools, canvas, self._status])

    def set(self, **settings: Any) -> None:
        """Change settings (grid, symmetry, mirror, min_feature); the shapes are redrawn.

        Raises
        ------
        ElementError
            If a value is invalid or the shapes have no area with it; nothing changes.
        """
        unknown = sorted(set(settings) - {"grid", "symmetry", "mirror", "min_feature"})
        if unknown:
            raise ElementError(f"unknown sketch settings {unknown}")
        old = self.settings()
        trial = SketchPad(**{**old, **settings})
        trial._combine(self._shapes)  # raises before anything changes
        self.grid, self.symmetry, self.mirror, self.min_feature = (
            trial.grid,
            trial.symmetry,
            trial.mirror,
            trial.min_feature,
        )
        self._set(self._shapes, record=False)

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)

    def __repr__(self) -> str:
        return f"<SketchPad {len(self._shapes)} shapes, element={self._element!r}>"
