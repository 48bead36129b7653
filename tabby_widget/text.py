"""Text elements: labels from a font outline, for embossed or debossed lettering.

The glyph outlines come from matplotlib's :class:`~matplotlib.textpath.TextPath` (the
DejaVu Sans font ships with matplotlib, so a label renders the same everywhere). Curves
are flattened by matplotlib; the filled region of the outlines is taken with the even-odd
rule (a counter inside a glyph, as in ``o``, ``A``, ``B`` or ``8``, becomes a hole), and
the result is one :class:`~tabby_widget.Element` whose parts are the glyphs.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ._checks import number
from .elements import Element, _drop_tiny, _fill_region, _normalize
from .errors import ElementError

__all__ = ["DEFAULT_FONT", "MAX_CHARACTERS", "text_element"]

#: The font family used when none is given (bundled with matplotlib).
DEFAULT_FONT = "DejaVu Sans"
#: Longest label accepted (a label is one element; very long texts belong in several).
MAX_CHARACTERS = 200
#: Glyphs are laid out at this size (font units) before scaling to the requested height.
_LAYOUT_SIZE = 100.0


def _font(font: Any) -> Any:
    """A matplotlib ``FontProperties`` for ``font`` (None, a .ttf/.otf path or a family)."""
    from matplotlib.font_manager import FontProperties, findfont

    if font is None:
        font = DEFAULT_FONT
    if isinstance(font, FontProperties):
        prop = font
    elif isinstance(font, PathLike) or (
        isinstance(font, str) and font.lower().endswith((".ttf", ".otf"))
    ):
        path = Path(font)
        if not path.is_file():
            raise ElementError(f"there is no font file {str(path)!r}")
        prop = FontProperties(fname=str(path))
    elif isinstance(font, str) and font.strip():
        prop = FontProperties(family=font)
    else:
        raise ElementError(
            f"font must be a font file path, a font family name or None, got {font!r}"
        )
    if prop.get_file() is None:
        try:
            findfont(prop, fallback_to_default=False)
        except ValueError:
            raise ElementError(
                f"there is no font {font!r} on this machine; use a .ttf path or a "
                f"family such as {DEFAULT_FONT!r}"
            ) from None
    return prop


def text_element(text: str, height: float = 5.0, font: Any = None) -> Element:
    """A label as an element: the filled outlines of ``text``.

    Parameters
    ----------
    text : str
        One line of text (at most :data:`MAX_CHARACTERS` characters, not only spaces).
    height : float
        Height of the label's ink (its bounding box along y), mesh units (mm): ``"ABC"``
        with ``height=5`` is 5 mm tall from the bottom of ``C`` to its top.
    font : str, os.PathLike, matplotlib FontProperties or None
        A ``.ttf``/``.otf`` file, a font family name matplotlib can find, or None for
        :data:`DEFAULT_FONT`.

    Returns
    -------
    element : Element
        Named ``text:<text>``; one part per glyph piece, counters as holes.

    Raises
    ------
    ElementError
        If the text is empty or too long, the height is not a positive finite number, the
        font cannot be found, or the text draws nothing (only spaces or unknown glyphs).
    """
    from matplotlib.textpath import TextPath

    if not isinstance(text, str):
        raise ElementError(f"text must be a string, got {type(text).__name__}")
    if "\n" in text:
        raise ElementError("a text element is one line; make one element per line")
    if not text.strip():
        raise ElementError("the text is empty; give at least one visible character")
    if len(text) > MAX_CHARACTERS:
        raise ElementError(
            f"the text has {len(text)} characters; at most {MAX_CHARACTERS} make one element"
        )
    height = number(height, "the text height", ElementError)
    prop = _font(font)
    try:
        path = TextPath((0.0, 0.0), text, size=_LAYOUT_SIZE, prop=prop)
    except (RuntimeError, ValueError, OSError) as exc:
        raise ElementError(f"the font could not draw {text!r}: {exc}") from None
    closed = [np.asarray(r, dtype=np.float64) for r in path.to_polygons(closed_only=True)]
    rings = [r[:-1] for r in closed if len(r) >= 4]
    if not rings:
        raise ElementError(f"{text!r} draws nothing in this font")
    region = _fill_region(rings, "evenodd")
    if region.is_empty or not region.area > 0:
        raise ElementError(f"{text!r} draws nothing in this font")
    geometry, notes = _drop_tiny(_normalize(region))
    x0, y0, x1, y1 = shapely.bounds(geometry)
    scale = height / (y1 - y0)
    centre = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    geometry = shapely.transform(geometry, lambda xy: (xy - centre) * scale)
    if not math.isfinite(geometry.area) or not geometry.area > 0:
        raise ElementError(f"{text!r} at height {height:g} has no area")
    return Element(geometry, name=f"text:{text}", warnings=notes)
