"""Export: the word check (each chunk's buffer of words read at fixed places) catches
every way the words can differ from the rows, and accepts what the encoder writes."""

from __future__ import annotations

import numpy as np
import pytest

from tabby_widget import export
from tests.test_export_text import awkward_floats

SUFFIXES = [".3mf", ".obj"]
NO_FACES = np.zeros((0, 3), dtype=np.int64)


def pad(markup: bytes) -> int:
    """Bytes a piece of markup takes in a row: whole 8-byte lanes."""
    return -(-len(markup) // 8) * 8


def field_at(suffix: str, kind: str, record: int, field: int, width: int) -> int:
    """Where field ``field`` of record ``record`` starts in a chunk's buffer."""
    lay = export._LAYOUTS[suffix]
    marks = lay.vertex if kind == "vertex" else lay.triangle
    row = sum(pad(m) for m in marks) + 3 * width
    return record * row + sum(pad(m) for m in marks[: field + 1]) + field * width


def chunks(
    v: np.ndarray, f: np.ndarray, suffix: str
) -> list[tuple[bytearray, tuple[str, int, int]]]:
    """The record chunks the encoder writes for ``v`` and ``f``: (words, rows)."""
    return [(w, r) for _, w, r in export._text_pieces(v, f, suffix) if w is not None and r]


def vertex_problem(
    words: bytearray, v: np.ndarray, suffix: str, want: np.ndarray | None = None
) -> str | None:
    """The word check of one chunk of vertex records against ``want`` (default ``v``)."""
    rows = ("vertex", 0, len(v))
    return export._record_problem(
        words, rows, v if want is None else want, NO_FACES, export._LAYOUTS[suffix]
    )


def one_vertex(x: float, suffix: str) -> tuple[bytearray, np.ndarray]:
    """The words of one vertex record (x, 1, 2) and its float32 row."""
    v = np.array([[x, 1.0, 2.0]], dtype=np.float32)
    [(words, _)] = chunks(v, NO_FACES, suffix)
    return words, v


def positional(text: str) -> bytes:
    """A float field laid out by hand at the grammar's places: sign, 7 integer places
    (right-aligned), point, 3 NULs, 12 fraction places (left-aligned)."""
    sign = b"-" if text.startswith("-") else b"\0"
    whole, _, part = text.lstrip("-").partition(".")
    point = b"." if part else b"\0"
    return (
        sign + whole.encode().rjust(7, b"\0") + point + b"\0" * 3 + part.encode().ljust(12, b"\0")
    )


def with_field(words: bytearray, suffix: str, field: bytes) -> bytearray:
    """``words`` with the first vertex's x field replaced."""
    out = bytearray(words)
    at = field_at(suffix, "vertex", 0, 0, 24)
    out[at : at + 24] = field
    return out


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_it_accepts_everything_the_encoder_writes_over_every_decade(suffix: str) -> None:
    x = awkward_floats()  # 40k values: every decade 1e-12..1e12, digit roll-overs, -0, tiny, huge
    v = x[: len(x) // 3 * 3].reshape(-1, 3)
    got = chunks(v, NO_FACES, suffix)
    assert len(got) >= 1 and sum(r[2] - r[1] for _, r in got) == len(v)
    lay = export._LAYOUTS[suffix]
    assert [export._record_problem(w, r, v, NO_FACES, lay) for w, r in got] == [None] * len(got)


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("lanes", [1, 2])
def test_it_accepts_the_vertex_numbers_the_encoder_writes(
    monkeypatch: pytest.MonkeyPatch, suffix: str, lanes: int
) -> None:
    """Vertex numbers of one lane (8 digits) and, as more than 10**8 vertices would
    need, of two (the first all NUL here)."""
    monkeypatch.setattr(export, "_index_lanes", lambda largest: lanes)
    v = np.zeros((12_345, 3), dtype=np.float32)
    f = np.arange(3 * 12_345).reshape(-1, 3) % len(v)
    lay = export._LAYOUTS[suffix]
    for words, rows in chunks(v, f, suffix)[1:]:
        assert len(words) == (rows[2] - rows[1]) * (sum(pad(m) for m in lay.triangle) + 24 * lanes)
        assert export._record_problem(words, rows, v, f, lay) is None


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize(
    "x", [1e-5, -3.0e-7, 9.99999975e-05, 1.0e7, -2.5e12, 3.4e38, np.float32(1e-45)], ids=repr
)
def test_the_rows_written_with_percent_9g_are_read_by_float(suffix: str, x: float) -> None:
    """Tiny and huge values are written as ``'%.9G'`` writes them, one text then NULs;
    the check reads them with Python's float."""
    words, v = one_vertex(x, suffix)
    at = field_at(suffix, "vertex", 0, 0, 24)
    assert bytes(words[at : at + 24]) == (b"%.9G" % v[0, 0]).ljust(24, b"\0")
    assert vertex_problem(words, v, suffix) is None
    other = v.copy()
    other[0, 0] = 7.0
    assert "read back as other numbers" in str(vertex_problem(words, v, suffix, want=other))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("x", [0.0, -0.0])
def test_zero_is_written_at_the_units_place(suffix: str, x: float) -> None:
    words, v = one_vertex(x, suffix)
    at = field_at(suffix, "vertex", 0, 0, 24)
    assert bytes(words[at : at + 24]) == b"0".rjust(8, b"\0").ljust(24, b"\0")
    assert vertex_problem(words, v, suffix) is None
    # written as %.9G writes it, it reads back too
    assert vertex_problem(with_field(words, suffix, b"0".ljust(24, b"\0")), v, suffix) is None
    other = v.copy()
    other[0, 0] = np.float32(1e-45)
    assert "read back as other numbers" in str(vertex_problem(words, v, suffix, want=other))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize(
    "text", ["1.5E-06 ", "1.5X-05", "1.5\0E-05", "E-05", "-", "1.5E", "INF", "NAN", "1.5e-05x"]
)
def test_a_percent_9g_row_that_is_not_a_number_as_written_is_refused(
    suffix: str, text: str
) -> None:
    words, v = one_vertex(1.5e-5, suffix)
    bad = with_field(words, suffix, text.encode().ljust(24, b"\0"))
    assert "do not parse back" in str(vertex_problem(bad, v, suffix))


def test_a_non_finite_value_is_refused() -> None:
    words, v = one_vertex(np.nan, ".3mf")
    assert "do not parse back" in str(vertex_problem(words, v, ".3mf"))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize(
    ("x", "byte", "value", "why"),
    [
        (123.25, 6, 0, "a NUL between integer digits ('1\\03' reads as 13)"),
        (123.25, 12, 0, "a NUL before a fraction digit ('.\\05')"),
        (1.2345, 13, 0, "a NUL between fraction places 1-4 ('.2\\045')"),
        (1.23456, 15, 0, "a NUL between fraction places 4 and 5 (across lanes)"),
        (1.23456789, 17, ord(":"), "a byte after '9' in fraction places 5-12"),
        (123.25, 8, 0, "no point before the fraction digits (glued: '12325')"),
        (123.0, 8, ord("."), "a point and no fraction digit"),
        (123.25, 0, ord("+"), "a sign other than '-'"),
        (123.25, 9, ord("0"), "a digit in the point lane's padding"),
        (123.25, 6, ord(":"), "a byte after '9' in a digit place"),
        (123.25, 13, ord("/"), "a byte before '0' in a digit place"),
        (123.25, 2, ord(" "), "a space in front of the digits"),
        (123.25, 23, ord("1"), "a digit after NULs in the last fraction place"),
        (0.5, 7, 0, "no integer digit ('.5')"),
    ],
)
def test_a_field_that_breaks_the_grammar_is_refused(
    suffix: str, x: float, byte: int, value: int, why: str
) -> None:
    words, v = one_vertex(x, suffix)
    bad = bytearray(words)
    at = field_at(suffix, "vertex", 0, 0, 24) + byte
    assert bad[at] != value
    bad[at] = value
    assert "do not parse back" in str(vertex_problem(bad, v, suffix)), why


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_a_flipped_digit_reads_back_as_another_number(suffix: str) -> None:
    words, v = one_vertex(123.25, suffix)
    bad = bytearray(words)
    at = field_at(suffix, "vertex", 0, 0, 24)
    assert bytes(bad[at : at + 24]).replace(b"\0", b"") == b"123.25"
    bad[at + 13] = ord("6")  # 123.26
    assert "read back as other numbers (record 0 holds 123.26)" in str(
        vertex_problem(bad, v, suffix)
    )


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("x", [123.25, 0.000123456789, 123456.789, -9007.19922, 999999.938, 1.0])
def test_a_value_one_ulp_off_is_caught(suffix: str, x: float) -> None:
    """The rows to compare with are one float32 step away (either side) from what the
    words hold: from 4 integer digits on, N >= 2**53 takes the M / 10**5 path."""
    words, v = one_vertex(x, suffix)
    assert vertex_problem(words, v, suffix) is None
    for toward in (-np.inf, np.inf):
        near = v.copy()
        near[0, 0] = np.nextafter(v[0, 0], np.float32(toward))
        assert "read back as other numbers" in str(vertex_problem(words, v, suffix, want=near))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize(
    ("text", "value"),
    [("007.5", 7.5), ("-0", 0.0), ("-0.000123456789", -0.000123456789), ("9999999.5", 9999999.5)],
)
def test_hand_made_fields_that_follow_the_grammar_read_as_their_text(
    suffix: str, text: str, value: float
) -> None:
    """Leading zeros and "-0" are numbers as written; the check reads them at their
    places, whatever wrote them."""
    words, _ = one_vertex(1.0, suffix)
    v = np.array([[value, 1.0, 2.0]], dtype=np.float32)
    assert vertex_problem(with_field(words, suffix, positional(text)), v, suffix) is None
    assert np.float32(float(text)) == v[0, 0]


def test_more_than_9_significant_digits_from_4_integer_digits_on_are_refused() -> None:
    """The encoder writes 9 significant digits; past 2**53 the check needs the last 7
    fraction places empty to divide exactly, so it refuses the longer text."""
    words, _ = one_vertex(1.0, ".3mf")
    v = np.array([[123456.789, 1.0, 2.0]], dtype=np.float32)
    assert vertex_problem(with_field(words, ".3mf", positional("123456.789")), v, ".3mf") is None
    bad = with_field(words, ".3mf", positional("123456.7890001"))
    assert "do not parse back" in str(vertex_problem(bad, v, ".3mf"))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize("at", [0, 3, 16 + 24 + 2, -1], ids=["first", "padding", "between", "last"])
def test_a_wrong_markup_byte_is_caught(suffix: str, at: int) -> None:
    v = np.array([[1.5, 2.5, 3.5], [4.5, 5.5, 6.5]], dtype=np.float32)
    [(words, _)] = chunks(v, NO_FACES, suffix)
    lay = export._LAYOUTS[suffix]
    row = sum(pad(m) for m in lay.vertex) + 72
    if at == 16 + 24 + 2:  # inside the markup between x and y
        at = field_at(suffix, "vertex", 1, 1, 24) - pad(lay.vertex[1]) + 1
    elif at == -1:
        at = 2 * row - 1  # the last record's closing markup (its padding)
    bad = bytearray(words)
    bad[at] = ord("q") if bad[at] != ord("q") else ord("r")
    assert "their markup is not" in str(vertex_problem(bad, v, suffix))


@pytest.mark.parametrize("suffix", SUFFIXES)
@pytest.mark.parametrize(
    ("byte", "value", "message"),
    [
        (5, 0, "do not parse back"),  # a NUL between digits
        (1, ord("9"), "read back as other numbers"),  # another leading digit
        (7, ord("9"), "read back as other numbers"),  # a flipped last digit
        (7, 0, "do not parse back"),  # no last digit
        (4, ord("-"), "do not parse back"),
    ],
)
def test_a_wrong_vertex_number_field_is_caught(
    suffix: str, byte: int, value: int, message: str
) -> None:
    v = np.zeros((123_456, 3), dtype=np.float32)
    f = np.array([[123_455, 7, 65_432]])
    words, rows = chunks(v, f, suffix)[-1]
    assert rows == ("triangle", 0, 1)
    at = field_at(suffix, "triangle", 0, 0, 8)
    assert bytes(words[at : at + 8]).replace(b"\0", b"") == b"%d" % (
        123_455 + export._LAYOUTS[suffix].base
    )
    assert export._record_problem(words, rows, v, f, export._LAYOUTS[suffix]) is None
    bad = bytearray(words)
    assert bad[at + byte] != value
    bad[at + byte] = value
    assert message in str(export._record_problem(bad, rows, v, f, export._LAYOUTS[suffix]))


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_an_empty_vertex_number_field_is_refused(suffix: str) -> None:
    """All NULs would read as 0 at the places, but the text would hold no number."""
    v = np.zeros((3, 3), dtype=np.float32)
    f = np.array([[0, 1, 2]])
    words, rows = chunks(v, f, suffix)[-1]
    at = field_at(suffix, "triangle", 0, 0, 8)
    bad = bytearray(words)
    bad[at : at + 8] = bytes(8)
    lay = export._LAYOUTS[suffix]
    assert "do not parse back" in str(export._record_problem(bad, rows, v, f - lay.base, lay))


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_a_digit_in_the_first_of_two_lanes_needs_digits_in_all_of_the_second(
    monkeypatch: pytest.MonkeyPatch, suffix: str
) -> None:
    monkeypatch.setattr(export, "_index_lanes", lambda largest: 2)
    v = np.zeros((6, 3), dtype=np.float32)
    f = np.array([[5, 1, 2]])
    lay = export._LAYOUTS[suffix]
    words, rows = chunks(v, f, suffix)[-1]
    at = field_at(suffix, "triangle", 0, 0, 16)
    assert bytes(words[at : at + 16]) == (b"%d" % (5 + lay.base)).rjust(16, b"\0")
    bad = bytearray(words)
    bad[at + 7] = ord("1")  # "1" NUL*7 "5" (or "6") at the places, "15" as text
    assert "do not parse back" in str(export._record_problem(bad, rows, v, f, lay))


def test_a_chunk_of_the_wrong_size_is_caught() -> None:
    words, v = one_vertex(1.0, ".3mf")
    assert "the buffer holds" in str(vertex_problem(words + b"\0" * 8, v, ".3mf"))


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_pieces_out_of_place_are_caught(monkeypatch: pytest.MonkeyPatch, suffix: str) -> None:
    """Every record once, in order, between the layout's own head, middle and tail."""
    monkeypatch.setattr(export, "_CHUNK", 5)
    v = np.arange(36, dtype=np.float32).reshape(12, 3) + np.float32(0.5)
    f = np.arange(36).reshape(12, 3) % 12
    lay = export._LAYOUTS[suffix]
    pieces = list(export._text_pieces(v, f, suffix))
    assert [r for _, _, r in pieces][1:4] == [
        ("vertex", 0, 5),
        ("vertex", 5, 10),
        ("vertex", 10, 12),
    ]
    assert export._pieces_problem(pieces, v, f, lay) is None
    head, mid, tail = 0, 4, len(pieces) - 1
    cases = {
        "a vertex chunk left out": pieces[:2] + pieces[3:],
        "a vertex chunk twice": pieces[:3] + pieces[2:],
        "two chunks swapped": [pieces[0], pieces[2], pieces[1], *pieces[3:]],
        "the triangles left out": pieces[: mid + 1] + pieces[tail:],
        "the last triangles left out": pieces[: tail - 1] + pieces[tail:],
        "no tail": pieces[:tail],
        "no head": pieces[1:],
        "another head": [(lay.head + b" ", None, None), *pieces[1:]],
        "a middle among the vertices": [*pieces[:2], pieces[mid], *pieces[2:]],
        "the tail twice": [*pieces, pieces[tail]],
    }
    assert pieces[head][2] is None and pieces[mid][2] is None and pieces[tail][2] is None
    for why, case in cases.items():
        assert export._pieces_problem(case, v, f, lay) is not None, why


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_the_check_does_not_read_with_the_encoders_digit_tables(
    monkeypatch: pytest.MonkeyPatch, suffix: str
) -> None:
    """With the encoder's table of whole 4-digit words wrong (every "1" written "7"),
    the words it writes are wrong and the check, which decodes bytes by place, says so."""
    wrong = export._QUADS.copy()
    as_bytes = wrong.view(np.uint8)
    as_bytes[as_bytes == ord("1")] = ord("7")
    monkeypatch.setattr(export, "_QUADS", wrong)
    v = np.array([[11.1111, 2.5, 3.25], [12.0, 4.5, 5.125]], dtype=np.float32)
    words, rows = chunks(v, NO_FACES, suffix)[0]
    assert b"11.7777002" in bytes(words).replace(b"\0", b"")  # 11.1111002: its fraction
    problem = export._record_problem(words, rows, v, NO_FACES, export._LAYOUTS[suffix])
    assert "read back as other numbers (record 0 holds 11.7777002)" in str(problem)
    # and the vertex numbers made with that table do not read back either
    names = export._vertex_names(0, 20_000)
    assert export._names_problem(names, 0) == "the vertex number 10001 would be written '10007'"
