"""What :class:`~tabby_widget.widget.TabbyWidget` publishes, as plain values: binary arrays,
the palette's presets and element shapes, summaries of suggestions, the accepted pattern
and the texture, and the checked file bytes of a download. No widget state lives here.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .build import Texture
from .design import Design
from .elements import Element
from .errors import TabbyError

logger = logging.getLogger("tabby_widget.widget")


def nice(x: float) -> float:
    """``x`` rounded to two significant figures (a default size that reads well in logs)."""
    if x <= 0 or not math.isfinite(x):
        return 1.0
    digits = 1 - math.floor(math.log10(x))
    return round(x, digits)


def f32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<f4").tobytes()


def u32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<u4").tobytes()


def i32(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<i4").tobytes()


def u8(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="u1").tobytes()


def optional(design: Design, name: str) -> Any:
    """``design.<name>``, or None if this design does not have it (or it failed)."""
    try:
        return getattr(design, name, None)
    except TabbyError:
        logger.debug("tabby_widget: design.%s is not available", name, exc_info=True)
    except Exception:  # a view must not fail because an optional piece of the core did
        logger.warning("tabby_widget: design.%s failed", name, exc_info=True)
    return None


def suggestion_summary(index: int, suggestion: Any) -> dict[str, Any]:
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


def presets(size: float) -> dict[str, Element]:
    """The palette's built-in elements, sized for a part of this size (``Surface.scale``)."""
    r = nice(0.02 * size)
    return {
        "circle": Element.circle(radius=r),
        "square": Element.rectangle(width=1.8 * r, height=1.8 * r),
        "hexagon": Element.polygon(n=6, radius=r),
        "star": Element.star(points=5, outer=1.2 * r, inner=0.55 * r),
    }


def element_shape(element: Element) -> dict[str, Any]:
    """What the view needs to bend an element onto the surface while it is dragged.

    ``uv`` (float32 pairs) and ``faces`` (uint32 triples) are its triangulation, refined to
    edges of about a sixth of its size so that it bends with the surface; ``outline`` is
    its rings (float32 pairs, ``rings`` their lengths), for the palette's icons.
    """
    uv, faces = element.triangulate(max_edge=element.size / 6)
    rings = element.outline()
    return {
        "name": element.name,
        "size": float(element.size),
        "uv": f32(uv),
        "faces": u32(faces),
        "outline": f32(np.concatenate(rings) if rings else np.empty((0, 2))),
        "rings": [len(r) for r in rings],
    }


#: The one amount each texture kind takes from the panel.
AMOUNT = {"bump": "height", "deboss": "depth", "hole": "depth", "hollow": "thickness"}
MIME = {"stl": "model/stl", "3mf": "model/3mf"}


def pattern_summary(handle: Any, name_of: Callable[[Element], str]) -> dict[str, Any]:
    """The accepted pattern (a ``PatternHandle``) as the panel shows it; {} for none."""
    pattern = getattr(handle, "pattern", None)
    if handle is None or pattern is None:
        return {}
    try:
        spacings = pattern.spacings
        return {
            "label": str(handle.label() if callable(handle.label) else handle.label),
            "kind": str(pattern.kind),
            "spacing": float(spacings[0]),
            "spacing_v": float(spacings[1]) if len(spacings) > 1 else None,
            "count": pattern.count_u,
            "rotation": float(pattern.rotation),
            "scale": float(pattern.scale),
            "fill": str(pattern.fill),
            "element": name_of(pattern.element),
            "placements": len(handle.placements),
        }
    except (AttributeError, TypeError, IndexError, TabbyError):
        logger.warning("tabby_widget: could not summarise the accepted pattern", exc_info=True)
        return {}


def texture_summary(texture: Texture) -> dict[str, Any]:
    """The texture as the panel shows it: its kind and its one amount (mm)."""
    name = AMOUNT.get(texture.kind, "height")
    amount = texture.params.get(name)
    return {
        "kind": texture.kind,
        "amount_name": name,
        "amount": float(amount) if isinstance(amount, (int, float)) else None,
    }


def texture_state(design: Design) -> dict[str, Any]:
    """The panel's texture rows: the texture that applies to what is selected, and where it
    comes from, so that the panel shows and edits that one (the ``texture`` trait).

    ``target`` is what an edit in the panel applies to (its "Applies to"): ``"selection"``
    when the selected placement has a texture of its own (a layer on it, or on an older
    pattern it belongs to), ``"pattern"`` when it gets its texture from a layer on the
    accepted pattern (the one the panel adjusts; with nothing selected, when that pattern
    has a layer), else ``"all"``. ``kind``, ``amount_name`` and ``amount`` are that
    target's texture (:func:`texture_summary`); ``targets`` holds each target's texture,
    for the panel to show when "Applies to" is changed by hand: ``all`` the texture of
    every placement no layer covers, ``selection`` the selected placement's (None with
    nothing selected), ``pattern`` the accepted pattern's layer, or the texture of all
    when it has none (None with no accepted pattern).
    """
    state = design.state
    layers = design.texture_layers
    last = len(state.patterns) - 1
    pattern_layer = None
    if last >= 0:
        pattern_layer = next((x for x in reversed(layers) if x.pattern == last), None)
    selected = design.selected
    target = "all"
    if selected is not None:
        covering = next((x for x in reversed(layers) if x.covers(selected, state)), None)
        if covering is not None:
            target = "pattern" if covering is pattern_layer else "selection"
    elif pattern_layer is not None:
        target = "pattern"
    targets: dict[str, dict[str, Any] | None] = {
        "all": texture_summary(state.texture),
        "selection": None if selected is None else texture_summary(design.texture_of(selected)),
        "pattern": None
        if last < 0
        else texture_summary(state.texture if pattern_layer is None else pattern_layer.texture),
    }
    shown = targets[target]
    assert shown is not None  # the target is one that exists
    return {**shown, "target": target, "targets": targets}
