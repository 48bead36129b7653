"""The operation registry: one definition per :class:`~tabby_widget.Design` operation.

Each :class:`Op` lists the arguments its log record carries, each with a :class:`Field`
that says how a value is normalised to plain JSON (``np.int64`` to ``int``, numpy floats
to ``float``, arrays to lists) and validated, how it is decoded for the call, and how it
prints as Python. The Design logs through :func:`record`, :func:`tabby_widget.log.apply`
replays through :func:`replay` and :func:`tabby_widget.log.to_code` prints through
:func:`code`, so the three cannot drift apart, and no value reaches a log, a saved design
or generated code without passing through a field here.

Generated code is built only from normalised values: numbers as ``repr(float(v))`` /
``repr(int(v))``, strings as ``repr(str)``, names from fixed tables, and data
(elements, regions) as plain-JSON literals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ._checks import shown
from .errors import LogError, TabbyError
from .limits import limits

if TYPE_CHECKING:
    from .design import Design

#: Schema version of records (and of design documents).
VERSION = 1

#: A field with no default: the record must carry it.
REQUIRED = object()

Error = type[TabbyError]


def _fail(error: Error, where: str, what: str, value: Any) -> TabbyError:
    return error(f"{where} must be {what}, got {shown(value)[:80]}")


def plain(value: Any, where: str, error: Error, depth: int = 0) -> Any:
    """``value`` as plain JSON data (dict / list / str / int / float / bool / None).

    numpy scalars and arrays become Python numbers and lists, tuples become lists;
    non-finite numbers, non-string keys, other types and nesting deeper than
    ``limits.max_json_depth`` raise ``error``.
    """
    if depth > limits.max_json_depth:
        raise error(f"{where} is nested deeper than {limits.max_json_depth} levels")
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            raise error(f"{where} holds a number that is not finite ({v!r})")
        return v
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v, f"{where}[{i}]", error, depth + 1) for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise error(f"{where} has a key that is not a string ({shown(k)[:40]})")
            out[k] = plain(v, f"{where}.{k}", error, depth + 1)
        return out
    raise error(f"{where} must be plain data (numbers, strings, lists), got {type(value).__name__}")


# ---------------------------------------------------------------------- fields
class Field:
    """One argument of an operation record.

    Parameters
    ----------
    default : Any
      The value when the record leaves the key out; :data:`REQUIRED` if it must be there.
    nullable : bool
      Whether ``None`` (JSON ``null``) is a valid value.
    """

    def __init__(self, *, default: Any = REQUIRED, nullable: bool = False) -> None:
        self.default = default
        self.nullable = nullable

    def norm(self, value: Any, where: str, error: Error) -> Any:
        """The value as plain JSON, validated; ``error`` naming ``where`` if it is not valid."""
        if value is None and self.nullable:
            return None
        return self._norm(value, where, error)

    def _norm(self, value: Any, where: str, error: Error) -> Any:
        raise NotImplementedError

    def decode(self, value: Any) -> Any:
        """The normalised value as the Design method takes it."""
        return value

    def code(self, value: Any) -> str:
        """Python source for a normalised value."""
        if value is None:
            return "None"
        return self._code(value)

    def _code(self, value: Any) -> str:
        raise NotImplementedError


class Real(Field):
    """A finite number (optionally > 0, or >= 0)."""

    def __init__(self, *, positive: bool = False, allow_zero: bool = False, **kw: Any) -> None:
        super().__init__(**kw)
        self.positive, self.allow_zero = positive, allow_zero

    def _norm(self, value: Any, where: str, error: Error) -> float:
        from ._checks import number

        return number(value, where, error, positive=self.positive, allow_zero=self.allow_zero)

    def _code(self, value: Any) -> str:
        return repr(float(value))


class Whole(Field):
    """An integer in ``lo..hi`` (``hi`` may be a callable read at check time)."""

    def __init__(
        self, lo: int | None = None, hi: int | Callable[[], int] | None = None, **kw: Any
    ) -> None:
        super().__init__(**kw)
        self.lo, self.hi = lo, hi

    def _norm(self, value: Any, where: str, error: Error) -> int:
        hi = self.hi() if callable(self.hi) else self.hi
        whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
        if whole and (self.lo is None or value >= self.lo) and (hi is None or value <= hi):
            return int(value)
        if self.lo is not None and hi is not None:
            what = f"a whole number from {self.lo:,} to {hi:,}"
        elif self.lo is not None:
            what = f"a whole number >= {self.lo:,}"
        else:
            what = "a whole number"
        if self.nullable:
            what += " or None"
        raise _fail(error, where, what, value)

    def _code(self, value: Any) -> str:
        return repr(int(value))


class Flag(Field):
    """True or False."""

    def _norm(self, value: Any, where: str, error: Error) -> bool:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise _fail(error, where, "True or False", value)

    def _code(self, value: Any) -> str:
        return repr(bool(value))


class Choice(Field):
    """One of a fixed set of strings (``options`` may be a callable)."""

    def __init__(self, options: tuple[str, ...] | Callable[[], tuple[str, ...]], **kw: Any):
        super().__init__(**kw)
        self.options = options

    def _norm(self, value: Any, where: str, error: Error) -> str:
        options = self.options() if callable(self.options) else self.options
        if isinstance(value, str) and value in options:
            return value
        raise _fail(error, where, f"one of {', '.join(map(repr, options))}", value)

    def _code(self, value: Any) -> str:
        return repr(str(value))


class Text(Field):
    """Any string up to ``max_len`` characters (printed only as a repr)."""

    def __init__(self, max_len: int = 10_000, **kw: Any) -> None:
        super().__init__(**kw)
        self.max_len = max_len

    def _norm(self, value: Any, where: str, error: Error) -> str:
        if isinstance(value, str) and len(value) <= self.max_len:
            return value
        raise _fail(error, where, f"a string of at most {self.max_len} characters", value)

    def _code(self, value: Any) -> str:
        return repr(str(value))


class Point(Field):
    """A :class:`~tabby_widget.SurfacePoint`: ``{"face": int, "bary": [b0, b1, b2]}``."""

    def _norm(self, value: Any, where: str, error: Error) -> dict[str, Any]:
        from .surface import SurfacePoint

        if isinstance(value, SurfacePoint):
            return value.to_dict()
        if not isinstance(value, Mapping) or set(value) != {"face", "bary"}:
            raise _fail(error, where, "{'face': int, 'bary': [b0, b1, b2]}", value)
        face = Whole(0).norm(value["face"], f"{where}.face", error)
        bary = value["bary"]
        if not isinstance(bary, (list, tuple, np.ndarray)) or len(bary) != 3:
            raise _fail(error, f"{where}.bary", "three numbers", bary)
        b = [Real().norm(x, f"{where}.bary[{i}]", error) for i, x in enumerate(bary)]
        try:
            return SurfacePoint(face, (b[0], b[1], b[2])).to_dict()
        except TabbyError as exc:
            raise error(f"{where}: {exc}") from None

    def decode(self, value: Any) -> Any:
        from .surface import SurfacePoint

        return None if value is None else SurfacePoint.from_dict(value)

    def _code(self, value: Any) -> str:
        b = ", ".join(repr(float(x)) for x in value["bary"])
        return f"tw.SurfacePoint({int(value['face'])!r}, ({b}))"


class ElementRecord(Field):
    """An :class:`~tabby_widget.Element` as its exact ``to_dict`` record."""

    def _norm(self, value: Any, where: str, error: Error) -> dict[str, Any]:
        from .elements import Element

        if isinstance(value, Element):
            return value.to_dict()
        data = plain(value, where, error)
        try:
            return Element.from_dict(data).to_dict()
        except TabbyError as exc:
            raise error(f"{where}: {exc}") from None

    def decode(self, value: Any) -> Any:
        from .elements import Element

        return None if value is None else Element.from_dict(value)

    def _code(self, value: Any) -> str:
        from .elements import PRESETS

        kind = value.get("kind")
        if kind in PRESETS and set(value) <= {"kind", *PRESETS[kind]}:
            args = ", ".join(f"{k}={_number_code(value[k])}" for k in PRESETS[kind] if k in value)
            return f"tw.Element.{kind}({args})"
        return f"tw.Element.from_dict({_literal(value)})"


class RegionRecord(Field):
    """A :class:`~tabby_widget.Region` as its ``to_dict`` record."""

    def _norm(self, value: Any, where: str, error: Error) -> dict[str, Any]:
        from .regions import Region

        if isinstance(value, Region):
            return value.to_dict()
        data = plain(value, where, error)
        try:
            return Region.from_dict(data).to_dict()
        except TabbyError as exc:
            raise error(f"{where}: {exc}") from None

    def decode(self, value: Any) -> Any:
        from .regions import Region

        return None if value is None else Region.from_dict(value)

    def _code(self, value: Any) -> str:
        return f"tw.Region.from_dict({_literal(value)})"


class Faces(Field):
    """A list of face indices (>= 0; the surface checks the upper bound)."""

    def _norm(self, value: Any, where: str, error: Error) -> list[int]:
        try:
            a = np.asarray(value)
        except (TypeError, ValueError):
            a = np.asarray([None])
        ok = a.ndim == 1 and (len(a) == 0 or np.issubdtype(a.dtype, np.integer))
        if not ok or (len(a) and a.min() < 0) or isinstance(value, (str, bytes, Mapping)):
            raise _fail(error, where, "a list of face indices (whole numbers >= 0)", value)
        limits.check("max_faces", len(a), error, f"{where} lists {len(a):,} faces")
        return [int(x) for x in a.tolist()]

    def _code(self, value: Any) -> str:
        return repr([int(x) for x in value])


class Pair(Field):
    """Two finite numbers (a step in a surface frame)."""

    def _norm(self, value: Any, where: str, error: Error) -> list[float]:
        if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
            raise _fail(error, where, "two numbers", value)
        return [Real().norm(x, f"{where}[{i}]", error) for i, x in enumerate(value)]

    def decode(self, value: Any) -> Any:
        return None if value is None else tuple(value)

    def _code(self, value: Any) -> str:
        return f"({float(value[0])!r}, {float(value[1])!r})"


class Points(Field):
    """A list of surface points (a curve's control points)."""

    def _norm(self, value: Any, where: str, error: Error) -> list[dict[str, Any]]:
        if not isinstance(value, (list, tuple)):
            raise _fail(error, where, "a list of surface points", value)
        limits.check("max_elements", len(value), error, f"{where} has {len(value):,} points")
        return [Point().norm(p, f"{where}[{i}]", error) for i, p in enumerate(value)]

    def decode(self, value: Any) -> Any:
        return tuple(Point().decode(p) for p in value)

    def _code(self, value: Any) -> str:
        return "(" + "".join(Point().code(p) + ", " for p in value) + ")"


class Stroke(Points):
    """A line drawn on the surface: 2 to ``limits.max_stroke_points`` surface points."""

    def _norm(self, value: Any, where: str, error: Error) -> list[dict[str, Any]]:
        if isinstance(value, (list, tuple)):
            limits.check(
                "max_stroke_points", len(value), error, f"{where} has {len(value):,} points"
            )
        return super()._norm(value, where, error)

    def _code(self, value: Any) -> str:
        return "[" + ", ".join(Point().code(p) for p in value) + "]"


class Target(Field):
    """What a texture applies to: a list of placement ids or ``{"pattern": index}``.

    ``None`` (the default) is every placement. The Design resolves "selection" and a
    :class:`~tabby_widget.design.PatternHandle` to these before logging, so replay is exact.
    """

    def _norm(self, value: Any, where: str, error: Error) -> Any:
        if isinstance(value, Mapping):
            if set(value) != {"pattern"}:
                raise _fail(error, where, "a list of placement ids or {'pattern': index}", value)
            return {"pattern": Whole(0).norm(value["pattern"], f"{where}.pattern", error)}
        if not isinstance(value, (list, tuple, np.ndarray)) or len(value) == 0:
            raise _fail(
                error, where, "a non-empty list of placement ids or {'pattern': index}", value
            )
        limits.check("max_elements", len(value), error, f"{where} lists {len(value):,} placements")
        ids = [Whole(0).norm(v, f"{where}[{i}]", error) for i, v in enumerate(value)]
        return sorted(set(ids))

    def decode(self, value: Any) -> Any:
        if isinstance(value, Mapping):
            return int(value["pattern"])
        return value

    def _code(self, value: Any) -> str:
        if isinstance(value, Mapping):
            return f"design.patterns[{int(value['pattern'])!r}]"
        return repr([int(v) for v in value])


class Data(Field):
    """Any plain JSON value (for pattern parameters this registry does not know yet)."""

    def _norm(self, value: Any, where: str, error: Error) -> Any:
        return plain(value, where, error)

    def _code(self, value: Any) -> str:
        return _literal(value)


def _number_code(v: Any) -> str:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise LogError(f"not a number: {v!r:.40}")
    return repr(int(v)) if isinstance(v, int) else repr(float(v))


def _literal(value: Any) -> str:
    """Python source of plain JSON data (a literal: no names, no calls)."""
    return repr(plain(value, "value", LogError))


# ---------------------------------------------------------------------- open key sets
def _count_cap() -> int:
    return limits.max_elements


#: What ``update_pattern`` may change, and how each value is checked.
PATTERN_CHANGES: dict[str, Field] = {
    "element": ElementRecord(),
    "region": RegionRecord(),
    "at": Point(),
    "points": Points(),
    "rotation": Real(),
    "scale": Real(positive=True),
    "step_u": Pair(),
    "step_v": Pair(nullable=True),
    "spacing": Real(positive=True, nullable=True),
    "spacing_v": Real(positive=True),
    "rotation_step": Real(),
    "scale_step": Real(),
    "loop": Flag(),
    "fill": Choice(("drop", "clip")),
    "min_gap": Real(positive=True, allow_zero=True),
    "count": Whole(1, _count_cap, nullable=True),
    "count_u": Whole(1, _count_cap, nullable=True),
    "count_v": Whole(1, _count_cap, nullable=True),
}


def pattern_change_names() -> list[str]:
    """The keys ``update_pattern`` takes: the Pattern's fields, its shorthands and the
    region it fills."""
    from .patterns import Pattern

    names = [n for n in Pattern.__dataclass_fields__ if n not in ("kind", "_extra")]
    return [*names, *(k for k in ("spacing_v", "count", "region") if k not in names)]


class Changes(Field):
    """``update_pattern``'s changes: a JSON object of pattern parameters."""

    def _norm(self, value: Any, where: str, error: Error) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise _fail(error, where, "an object of pattern parameters", value)
        allowed = pattern_change_names()
        out = {}
        for key, v in value.items():
            if not isinstance(key, str) or key not in allowed:
                raise error(
                    f"cannot change {shown(key)[:40]} of a pattern; choose from "
                    f"{', '.join(sorted(set(allowed) - {'at', 'points'}))}"
                )
            out[key] = PATTERN_CHANGES.get(key, Data()).norm(v, f"{where}.{key}", error)
        return out

    def decode(self, value: Any) -> dict[str, Any]:
        return {k: PATTERN_CHANGES.get(k, Data()).decode(v) for k, v in value.items()}

    def _code(self, value: Any) -> str:  # printed as keywords by the op, never alone
        raise NotImplementedError


def _texture_extra(rec: Mapping[str, Any], error: Error) -> dict[str, Any]:
    """A texture record's kind-specific parameters (``height=``, ``depth=``, ...)."""
    from .build import PARAMETERS

    kind = rec.get("kind")
    allowed = PARAMETERS.get(kind, {}) if isinstance(kind, str) else {}
    out = {}
    for key, value in rec.items():
        if key in ("v", "op", "kind", "min_gap", "target"):
            continue
        if key not in allowed:
            raise error(
                f"{shown(key)[:40]} does not apply to a {shown(kind)[:20]} texture; "
                f"it takes {', '.join(allowed) or 'nothing'}"
            )
        nullable = allowed[key] is None
        out[key] = Real(positive=True, nullable=nullable).norm(value, key, error)
    return out


# ---------------------------------------------------------------------- operations
@dataclass(frozen=True)
class Arg:
    """One argument: its record key, field, and how the Design method takes it."""

    key: str
    field: Field
    #: 'pos' (positional), 'kw' (keyword), 'comment' (logged and printed, not passed)
    passed: str = "kw"
    #: Left out of the record when None, so records without it read as older versions wrote
    #: them (and older versions still read them).
    omit_none: bool = False


@dataclass(frozen=True)
class Op:
    """One operation: its arguments, and optionally how it replays or prints differently.

    Attributes
    ----------
    name : str
      The Design method and the record's ``op``.
    args : tuple of Arg
    extra : callable or None
      For open key sets (a texture's parameters): ``(record, error) -> dict``.
    replay : callable or None
      ``(design, record) -> result`` when the generic call is not enough.
    """

    name: str
    args: tuple[Arg, ...] = ()
    extra: Callable[[Mapping[str, Any], Error], dict[str, Any]] | None = None
    replay: Callable[[Design, dict[str, Any]], Any] | None = None

    def normalise(self, values: Mapping[str, Any], error: Error) -> dict[str, Any]:
        """Normalise and validate the arguments (not ``v`` / ``op``) of a record."""
        out: dict[str, Any] = {}
        for a in self.args:
            if a.key in values:
                out[a.key] = a.field.norm(values[a.key], a.key, error)
            elif a.field.default is REQUIRED:
                raise error(f"the {self.name!r} record lacks {a.key!r}")
            else:
                out[a.key] = a.field.default
            if a.omit_none and out[a.key] is None:
                del out[a.key]
        known = {a.key for a in self.args} | {"v", "op"}
        if self.extra is not None:
            out.update(self.extra(values, error))
        else:
            unknown = sorted(str(k) for k in values if k not in known)
            if unknown:
                raise error(f"the {self.name!r} record has unknown keys {unknown}")
        return out

    def call(self, rec: Mapping[str, Any]) -> tuple[list[Any], dict[str, Any]]:
        """The positional and keyword arguments of the Design call for a normalised record."""
        fields = {a.key: a for a in self.args}
        pos = [a.field.decode(rec[a.key]) for a in self.args if a.passed == "pos"]
        kw = {
            a.key: a.field.decode(rec[a.key])
            for a in self.args
            if a.passed == "kw" and a.key in rec
        }
        for key, value in rec.items():
            if key not in fields and key not in ("v", "op"):
                kw[key] = value  # open keys (texture parameters): plain numbers
        return pos, kw

    def code(self, rec: Mapping[str, Any]) -> str:
        """One line of Python that runs this record on ``design``."""
        fields = {a.key: a for a in self.args}
        parts = [a.field.code(rec[a.key]) for a in self.args if a.passed == "pos"]
        for a in self.args:
            if (
                a.passed == "kw"
                and a.key in rec
                and not (a.field.default is None and rec[a.key] is None)
            ):
                parts.append(f"{a.key}={a.field.code(rec[a.key])}")
        for key, value in rec.items():
            if key not in fields and key not in ("v", "op"):
                parts.append(f"{_identifier(key)}={Real(nullable=True).code(value)}")
        comments = [a.field.code(rec[a.key]) for a in self.args if a.passed == "comment"]
        line = f"design.{self.name}({', '.join(parts)})"
        return line + (f"  # {', '.join(comments)}" if comments else "")


def _identifier(key: str) -> str:
    if not key.isidentifier():
        raise LogError(f"{key!r} is not a parameter name")
    return key


def _replay_choice(design: Design, rec: dict[str, Any]) -> Any:
    """accept / reject: the suggestion at ``index`` must be the one chosen then."""
    found = design.suggestions
    i = rec["index"]
    if not i < len(found) or found[i].key != rec["key"]:
        verb = "accepted" if rec["op"] == "accept" else "rejected"
        raise LogError(
            f"the suggestion {verb} then ({rec['key']!r}) is not offered now; "
            "the design was saved by a different version"
        )
    return getattr(design, rec["op"])(i)


def _replay_update(design: Design, rec: dict[str, Any]) -> Any:
    return design.update_pattern(rec["index"], **Changes().decode(rec["changes"]))


def _code_update(rec: Mapping[str, Any]) -> str:
    args = "".join(
        f", {_identifier(k)}={PATTERN_CHANGES.get(k, Data()).code(v)}"
        for k, v in rec["changes"].items()
    )
    return f"design.update_pattern({int(rec['index'])!r}{args})"


def _method_options() -> tuple[str, ...]:
    from .regions import METHODS

    return tuple(METHODS)


def _texture_kinds() -> tuple[str, ...]:
    from .build import KINDS

    return tuple(KINDS)


def _where() -> tuple[Arg, Arg]:
    return Arg("rotation", Real()), Arg("scale", Real(positive=True))


_ID = Whole(0)
OPS: dict[str, Op] = {
    op.name: op
    for op in (
        Op("place", (Arg("element", ElementRecord(), "pos"), Arg("at", Point()), *_where())),
        Op("paste", (Arg("at", Point()), *_where())),
        Op(
            "move",
            (
                Arg("id", _ID, "pos"),
                Arg("to", Point()),
                *_where(),
                Arg("element", ElementRecord(nullable=True, default=None), omit_none=True),
            ),
        ),
        Op("remove", (Arg("id", _ID, "pos"),)),
        Op("select", (Arg("id", Whole(0, nullable=True), "pos"),)),
        Op(
            "texture",
            (
                Arg("kind", Choice(_texture_kinds), "pos"),
                Arg("min_gap", Real(positive=True, allow_zero=True, default=None)),
                Arg("target", Target(nullable=True, default=None), omit_none=True),
            ),
            extra=_texture_extra,
        ),
        Op(
            "suggest_stroke",
            (
                Arg("points", Stroke(), "pos"),
                Arg("spacing", Real(positive=True, nullable=True, default=None)),
            ),
        ),
        Op("undo"),
        Op("redo"),
        Op(
            "select_region",
            (
                Arg("at", Point(), "pos"),
                Arg("method", Choice(_method_options, nullable=True, default=None)),
            ),
        ),
        Op("grow_region", (Arg("rings", Whole(1, 10_000), "pos"),)),
        Op("shrink_region", (Arg("rings", Whole(1, 10_000), "pos"),)),
        Op("paint_region", (Arg("faces", Faces(), "pos"), Arg("erase", Flag(default=False)))),
        Op(
            "accept",
            (Arg("index", Whole(0), "pos"), Arg("key", Text(), "comment")),
            replay=_replay_choice,
        ),
        Op(
            "reject",
            (Arg("index", Whole(0, default=0), "pos"), Arg("key", Text(), "comment")),
            replay=_replay_choice,
        ),
        Op(
            "update_pattern",
            (Arg("index", Whole(), "pos"), Arg("changes", Changes())),
            replay=_replay_update,
        ),
    )
}

#: Operations whose Python is not the generic ``design.op(args)`` line.
_CODE: dict[str, Callable[[Mapping[str, Any]], str]] = {"update_pattern": _code_update}


def spec(op: Any, error: Error = LogError) -> Op:
    """The :class:`Op` called ``op``, or ``error`` naming the known ones."""
    if not isinstance(op, str) or op not in OPS:
        raise error(f"unknown operation {shown(op)[:40]} in the log; known: {', '.join(OPS)}")
    return OPS[op]


def record(op: str, error: Error = TabbyError, **args: Any) -> dict[str, Any]:
    """A normalised log record ``{"v": VERSION, "op": op, **args}``.

    Raises ``error`` (the calling operation's error class) if an argument cannot be made
    plain, valid JSON: nothing unnormalised is ever logged.
    """
    return {"v": VERSION, "op": op, **spec(op, error).normalise(args, error)}


def check(rec: Any, error: Error = LogError) -> dict[str, Any]:
    """A record read from a file or a message, validated and normalised."""
    if not isinstance(rec, Mapping):
        raise error(f"a log record must be a JSON object, got {type(rec).__name__}")
    v = rec.get("v", VERSION)
    if isinstance(v, bool) or v != VERSION:
        raise error(f"log record version {shown(v)[:20]} is not supported (this is {VERSION})")
    op = spec(rec.get("op"), error)
    return {"v": VERSION, "op": op.name, **op.normalise(rec, error)}


def replay(design: Design, rec: Any) -> Any:
    """Run one record (validated first) on a design."""
    checked = check(rec)
    op = OPS[checked["op"]]
    if op.replay is not None:
        return op.replay(design, checked)
    pos, kw = op.call(checked)
    return getattr(design, op.name)(*pos, **kw)


def code(rec: Any) -> str:
    """One line of Python that replays a record on ``design``."""
    checked = check(rec)
    printer = _CODE.get(checked["op"])
    return printer(checked) if printer else OPS[checked["op"]].code(checked)
