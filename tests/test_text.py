"""Text elements: glyph outlines from a font, counters as holes, scaled to a height in mm."""

from __future__ import annotations

import math

import pytest
from matplotlib import get_data_path

import tabby_widget as tw
from tabby_widget.text import braille_element, text_element


def _holes(element: tw.Element) -> int:
    geoms = getattr(element.geometry, "geoms", [element.geometry])
    return sum(len(p.interiors) for p in geoms)


def _parts(element: tw.Element) -> int:
    return len(getattr(element.geometry, "geoms", [element.geometry]))


def test_o_has_one_hole() -> None:
    o = text_element("O", height=5.0)
    assert _parts(o) == 1
    assert _holes(o) == 1
    assert o.area > 0


def test_counters_of_a_b_8() -> None:
    assert _holes(text_element("A")) == 1
    assert _holes(text_element("B")) == 2
    assert _holes(text_element("8")) == 2
    assert _holes(text_element("T")) == 0


@pytest.mark.parametrize("height", [2.0, 5.0, 12.5])
def test_height_is_the_ink_height(height: float) -> None:
    abc = text_element("ABC", height=height)
    x0, y0, x1, y1 = abc.geometry.bounds
    assert (y1 - y0) == pytest.approx(height, rel=0.01)
    assert abc.area > 0
    assert abs(x0 + x1) < 1e-9 and abs(y0 + y1) < 1e-9  # centred like every element


def test_area_scales_with_height_squared() -> None:
    a, b = text_element("ABC", height=2.0), text_element("ABC", height=6.0)
    assert b.area / a.area == pytest.approx(9.0, rel=1e-6)


def test_several_glyphs_are_one_element_with_parts() -> None:
    abc = text_element("ABC")
    assert _parts(abc) == 3
    assert _holes(abc) == 3  # A one, B two, C none
    assert abc.geometry.is_valid
    assert abc.name == "text:ABC"


def test_round_trips_through_its_record() -> None:
    el = text_element("Tabby 8")
    assert tw.Element.from_dict(el.to_dict()) == el


def test_font_by_file_and_by_family() -> None:
    ttf = f"{get_data_path()}/fonts/ttf/DejaVuSerif.ttf"
    serif = text_element("A", font=ttf)
    sans = text_element("A", font="DejaVu Sans")
    assert _holes(serif) == 1
    assert not math.isclose(serif.area, sans.area, rel_tol=1e-3)  # a different outline
    assert sans == text_element("A")  # the default is DejaVu Sans


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"text": ""}, "empty"),
        ({"text": "   "}, "empty"),
        ({"text": "A\nB"}, "one line"),
        ({"text": "A", "height": math.nan}, "height"),
        ({"text": "A", "height": -1.0}, "height"),
        ({"text": "A", "height": 0.0}, "height"),
        ({"text": "A", "font": "No Such Font Family"}, "no font"),
        ({"text": "A", "font": "/nonexistent/font.ttf"}, "no font file"),
        ({"text": 12}, "string"),
    ],
)
def test_bad_input_raises_element_error(kwargs: dict, message: str) -> None:
    with pytest.raises(tw.ElementError, match=message):
        text_element(**kwargs)


def test_braille_dots_count_and_spacing() -> None:
    # "ab": a = dot 1, b = dots 1 2 -> three dots; U+283F is all six dots
    el = braille_element("ab", dot_diameter=1.4, dot_spacing=2.5, cell_spacing=6.0)
    dots = list(el.geometry.geoms)
    assert len(dots) == 3
    centres = sorted((round(p.centroid.x, 6), round(p.centroid.y, 6)) for p in dots)
    xs = sorted({x for x, _ in centres})
    assert xs[1] - xs[0] == pytest.approx(6.0)  # cell spacing
    ys = sorted({y for _, y in centres})
    assert ys[1] - ys[0] == pytest.approx(2.5)  # dot spacing
    assert len(braille_element("\u283f").geometry.geoms) == 6
    assert all(p.area == pytest.approx(dots[0].area) for p in dots)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"text": "a1"}, "no braille cell"),
        ({"text": "   "}, "no raised dots"),
        ({"text": "a", "dot_diameter": 3.0}, "would touch"),
    ],
)
def test_bad_braille(kwargs: dict, message: str) -> None:
    with pytest.raises(tw.ElementError, match=message):
        braille_element(**kwargs)


def test_a_debossed_label_builds_a_watertight_solid() -> None:
    surface = tw.Surface(tw.samples.plate(width=30.0, depth=16.0, resolution=1.0))
    design = tw.Design(surface)
    label = text_element("A8", height=6.0)
    design.place(label, at=(0.0, 0.0, 1.5))
    design.texture(kind="deboss", depth=0.4)
    solid = design.build()
    assert solid.is_watertight and solid.is_volume
    plate = 30.0 * 16.0 * 3.0
    # the cut removes about area x depth (the counters of A and 8 stay standing)
    assert plate - solid.volume == pytest.approx(label.area * 0.4, rel=0.1)
