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

__all__ = ["DEFAULT_FONT", "MAX_CHARACTERS", "braille_element", "text_element"]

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


#: Dots (1-6) of the letters of uncontracted (grade 1) braille.
BRAILLE_LETTERS = dict(
    zip(
        "abcdefghijklmnopqrstuvwxyz",
        [
            "1",
            "12",
            "14",
            "145",
            "15",
            "124",
            "1245",
            "125",
            "24",
            "245",
            "13",
            "123",
            "134",
            "1345",
            "135",
            "1234",
            "12345",
            "1235",
            "234",
            "2345",
            "136",
            "1236",
            "2456",
            "1346",
            "13456",
            "1356",
        ],
        strict=True,
    )
)
#: Where each dot number sits in a cell: (column, row), rows counted downwards.
_BRAILLE_DOTS = {
    1: (0, 0),
    2: (0, 1),
    3: (0, 2),
    4: (1, 0),
    5: (1, 1),
    6: (1, 2),
    7: (0, 3),
    8: (1, 3),
}


def _braille_cells(text: str) -> list[tuple[int, ...]]:
    """The raised dot numbers of each cell of ``text`` (letters, spaces, U+2800 patterns)."""
    cells: list[tuple[int, ...]] = []
    for ch in text:
        code = ord(ch)
        if 0x2800 <= code <= 0x28FF:
            bits = code - 0x2800
            cells.append(tuple(d for d in range(1, 9) if bits & (1 << (d - 1))))
        elif ch == " ":
            cells.append(())
        elif ch.lower() in BRAILLE_LETTERS:
            cells.append(tuple(int(d) for d in BRAILLE_LETTERS[ch.lower()]))
        else:
            raise ElementError(
                f"{ch!r} has no braille cell here; use letters a-z, spaces or Unicode "
                "braille patterns (U+2800-U+28FF)"
            )
    return cells


def braille_element(
    text: str,
    dot_diameter: float = 1.5,
    dot_spacing: float = 2.5,
    cell_spacing: float = 6.0,
    segments: int = 24,
) -> Element:
    """Braille-like dots for ``text``: one round dot per raised point, as one element.

    Parameters
    ----------
    text : str
        Letters a-z (uncontracted braille), spaces, or Unicode braille patterns.
    dot_diameter : float
        Diameter of each dot, mm (print with a bump texture of about 0.5-0.7 mm height).
    dot_spacing : float
        Distance between dot centres within a cell, mm.
    cell_spacing : float
        Distance between the first dots of neighbouring cells, mm.
    segments : int
        Outline vertices per dot.

    Returns
    -------
    element : Element
        Named ``braille:<text>``; one part per dot.

    Raises
    ------
    ElementError
        For characters without a cell, text with no raised dot, or sizes that make dots
        touch (``dot_diameter`` must be smaller than ``dot_spacing``).
    """
    if not isinstance(text, str) or len(text) > MAX_CHARACTERS:
        raise ElementError(f"braille text must be a string of at most {MAX_CHARACTERS} characters")
    d = number(dot_diameter, "the dot diameter", ElementError)
    s = number(dot_spacing, "the dot spacing", ElementError)
    c = number(cell_spacing, "the cell spacing", ElementError)
    if not d < s or not s + d < c:
        raise ElementError(
            f"dots of {d:g} mm at {s:g} mm spacing in cells {c:g} mm apart would touch; "
            "the diameter must be under the dot spacing, and spacing + diameter under the "
            "cell spacing"
        )
    centres = [
        (i * c + _BRAILLE_DOTS[dot][0] * s, -_BRAILLE_DOTS[dot][1] * s)
        for i, cell in enumerate(_braille_cells(text))
        for dot in cell
    ]
    if not centres:
        raise ElementError("the braille text has no raised dots")
    dot = Element.circle(radius=d / 2.0, segments=segments).geometry
    dots = [shapely.transform(dot, lambda xy, p=p: xy + np.asarray(p)) for p in centres]
    return Element(shapely.MultiPolygon(dots), name=f"braille:{text}")
