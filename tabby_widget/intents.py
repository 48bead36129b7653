"""The messages the 3D view sends (*intents*), and their validation.

Every intent is a JSON object ``{"type": ..., "id": ..., ...}``. :func:`parse_intent` checks
one against the table below (known type, no missing or unexpected field, finite numbers,
faces on the surface, ids in range) and returns an :class:`Intent` of plain Python values;
anything wrong is a :class:`~tabby_widget.errors.ProtocolError` with a readable message.
What each intent does is :class:`~tabby_widget.widget.TabbyWidget`'s business.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

from .errors import ProtocolError
from .limits import limits

__all__ = ["INTENT_FIELDS", "Intent", "IntentType", "parse_intent"]

_HIT = frozenset({"point", "face"})
#: Fields each intent may carry (``id`` is optional: the reply to a message without one
#: has ``"id": None``), and the ones it must.
INTENT_FIELDS: dict[str, frozenset[str]] = {
    "pick": _HIT,
    "region": _HIT,
    "drop": _HIT | {"element"},
    "paste": _HIT | {"source"},
    "move": _HIT | {"target", "rotation", "scale", "element"},
    "undo": frozenset(),
    "redo": frozenset(),
    "remove": frozenset({"target"}),
    "select": frozenset({"target"}),
    "accept": frozenset({"index"}),
    "reject": frozenset(),
    "cycle": frozenset({"step"}),
    "choose": frozenset({"element"}),
    "pattern": frozenset({"changes"}),
    "grow": frozenset({"rings"}),
    "texture": frozenset({"kind", "amount", "target"}),
    "build": frozenset(),
    "cancel": frozenset(),
    "download": frozenset({"format"}),
    "stroke": frozenset({"points", "faces"}),
}
_REQUIRED: dict[str, frozenset[str]] = {
    **{k: v for k, v in INTENT_FIELDS.items() if k not in ("move", "texture")},
    "move": frozenset({"target"}),
    "texture": frozenset({"kind", "amount"}),
}
#: What a texture from the panel applies to (``texture`` intents; default "all").
TEXTURE_TARGETS = ("all", "selection", "pattern")
MAX_ID_LENGTH = 100
_MAX_NAME_LENGTH = 200
_MAX_RINGS = 100
TEXTURE_KINDS = ("bump", "deboss", "hole", "hollow")
EXPORT_FORMATS = ("stl", "3mf")
#: What the panel may change of an accepted pattern (names as ``Design.update_pattern``).
PATTERN_CHANGES = ("spacing", "spacing_v", "count", "rotation", "scale", "fill", "element")

IntentType = Literal[
    "pick",
    "region",
    "drop",
    "paste",
    "move",
    "undo",
    "redo",
    "remove",
    "select",
    "accept",
    "reject",
    "cycle",
    "choose",
    "pattern",
    "grow",
    "texture",
    "build",
    "cancel",
    "download",
    "stroke",
]


@dataclass(frozen=True)
class Intent:
    """A validated message from the view (fields not used by its type are None)."""

    type: IntentType
    id: str | None = None
    point: tuple[float, float, float] | None = None
    face: int | None = None
    #: ``remove``, ``select``, ``move``: a placement id (``select``: None clears).
    target: int | None = None
    #: ``accept``: which suggestion (an index into :attr:`Design.suggestions`).
    index: int | None = None
    #: ``cycle``: -1 (previous suggestion) or 1 (next).
    step: int | None = None
    #: ``drop``, ``choose``, ``move``: a palette element's name.
    element: str | None = None
    #: ``paste``: the id of the placement copied.
    source: int | None = None
    rotation: float | None = None
    scale: float | None = None
    #: ``pattern``: the changes, values checked (``element`` still a name).
    changes: dict[str, Any] | None = None
    #: ``grow``: rings of faces to add (> 0) or take away (< 0).
    rings: int | None = None
    #: ``texture``: the kind and its one amount (height, depth or thickness, mm).
    kind: str | None = None
    amount: float | None = None
    #: ``texture``: "all", "selection" or "pattern" (the accepted one).
    layer: str | None = None
    #: ``download``: "stl" or "3mf".
    format: str | None = None
    #: ``stroke``: the line drawn on the surface, as ray hits (point, face), in order.
    stroke: tuple[tuple[tuple[float, float, float], int], ...] | None = None


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


def _integer(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError(f"{name} must be an integer, got {_describe(value)}")
    return value


def _finite(name: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProtocolError(f"{name} must be a number, got {_describe(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond float range
        x = math.inf
    if not math.isfinite(x):
        raise ProtocolError(f"{name} must be a finite number, got {_describe(value)}")
    if positive and x <= 0:
        raise ProtocolError(f"{name} must be greater than 0, got {x:g}")
    return x


def _name(kind: str, value: Any) -> str:
    if not isinstance(value, str) or not 0 < len(value) <= _MAX_NAME_LENGTH:
        raise ProtocolError(
            f"{kind} element must be a palette element's name, got {_describe(value)}"
        )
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
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise ProtocolError(f"{kind} point must be finite, got {_describe(point)}")
        coords.append(value)
    return coords[0], coords[1], coords[2]


def _hit(kind: str, content: dict[str, Any], face_count: int) -> dict[str, Any]:
    coords = _point(kind, content["point"])
    face = _integer(f"{kind} face", content["face"])
    if not 0 <= face < face_count:
        raise ProtocolError(
            f"{kind} face {face} is not on this surface (it has {face_count} faces)"
        )
    return {"point": coords, "face": face}


def _placement_id(kind: str, value: Any) -> int:
    target = _integer(f"{kind} target", value)
    if target < 0:
        raise ProtocolError(f"{kind} target must be a placement id, got {target}")
    return target


def _pattern_changes(changes: Any) -> dict[str, Any]:
    if not isinstance(changes, dict) or not changes:
        raise ProtocolError(f"pattern changes must be a non-empty object, got {_describe(changes)}")
    unknown = sorted(str(k) for k in changes if k not in PATTERN_CHANGES)
    if unknown:
        raise ProtocolError(
            f"cannot change {', '.join(unknown[:5])} of a pattern from the view "
            f"(it changes {', '.join(PATTERN_CHANGES)})"
        )
    out: dict[str, Any] = {}
    for key, value in changes.items():
        if key in ("spacing", "spacing_v", "scale"):
            out[key] = _finite(f"pattern {key}", value, positive=True)
        elif key == "rotation":
            out[key] = _finite("pattern rotation", value)
        elif key == "count":
            if value is not None:
                value = _integer("pattern count", value)
                if value < 1:
                    raise ProtocolError(
                        f"pattern count must be at least 1 (or null: fill), got {value}"
                    )
            out[key] = value
        elif key == "fill":
            if value not in ("drop", "clip"):
                raise ProtocolError(
                    f"pattern fill must be 'drop' or 'clip', got {_describe(value)}"
                )
            out[key] = value
        else:
            out[key] = _name("pattern", value)
    return out


def parse_intent(
    content: Any, buffers: Sequence[Any] = (), *, face_count: int, suggestion_count: int = 0
) -> Intent:
    """Check one message from the view and return it as an :class:`Intent`.

    ``suggestion_count`` is how many pattern suggestions the design offers (an ``accept``
    must name one of them). Whether a placement id or a palette name exists is checked
    where the intent is applied (that needs the design).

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
    keys = set(content) - {"type", "id"}
    unexpected = keys - INTENT_FIELDS[kind]
    if unexpected:
        names = ", ".join(sorted(_describe(k) for k in itertools.islice(unexpected, 5)))
        raise ProtocolError(f"unexpected field(s) {names} in a {kind!r} message")
    missing = _REQUIRED[kind] - keys
    if missing:
        raise ProtocolError(f"a {kind!r} message needs {', '.join(sorted(missing))}")
    request_id = content.get("id")
    if request_id is not None and (
        not isinstance(request_id, str) or not 0 < len(request_id) <= MAX_ID_LENGTH
    ):
        raise ProtocolError(f"message id must be a short string, got {_describe(request_id)}")

    fields: dict[str, Any] = {}
    if kind in ("pick", "region", "drop", "paste"):
        fields.update(_hit(kind, content, face_count))
    if kind in ("drop", "choose"):
        fields["element"] = _name(kind, content["element"])
    elif kind == "paste":
        fields["source"] = _placement_id("paste source", content["source"])
    elif kind == "move":
        fields["target"] = _placement_id("move", content["target"])
        if ("point" in keys) != ("face" in keys):
            raise ProtocolError("a 'move' to a new place needs both point and face")
        if "point" in keys:
            fields.update(_hit("move", content, face_count))
        if "rotation" in keys:
            fields["rotation"] = _finite("move rotation", content["rotation"])
        if "scale" in keys:
            fields["scale"] = _finite("move scale", content["scale"], positive=True)
        if "element" in keys:
            fields["element"] = _name("move", content["element"])
        if len(keys) == 1:
            raise ProtocolError("a 'move' needs a new place, rotation, scale or element")
    elif kind in ("remove", "select"):
        target = content["target"]
        fields["target"] = (
            None if target is None and kind == "select" else _placement_id(kind, target)
        )
    elif kind == "accept":
        index = _integer("accept index", content["index"])
        if suggestion_count <= 0:
            raise ProtocolError("there is no suggested pattern to accept")
        if not 0 <= index < suggestion_count:
            raise ProtocolError(
                f"accept index {index} names no suggestion (there are {suggestion_count})"
            )
        fields["index"] = index
    elif kind == "cycle":
        step = _integer("cycle step", content["step"])
        if step not in (-1, 1):
            raise ProtocolError(f"cycle step must be -1 or 1, got {step}")
        fields["step"] = step
    elif kind == "pattern":
        fields["changes"] = _pattern_changes(content["changes"])
    elif kind == "grow":
        rings = _integer("grow rings", content["rings"])
        if rings == 0 or abs(rings) > _MAX_RINGS:
            raise ProtocolError(
                f"grow rings must be between -{_MAX_RINGS} and {_MAX_RINGS}, not 0; got {rings}"
            )
        fields["rings"] = rings
    elif kind == "texture":
        if content["kind"] not in TEXTURE_KINDS:
            raise ProtocolError(
                f"texture kind must be one of {', '.join(TEXTURE_KINDS)}, got {_describe(content['kind'])}"
            )
        fields["kind"] = content["kind"]
        fields["amount"] = _finite("texture amount", content["amount"], positive=True)
        layer = content.get("target", "all")
        if layer not in TEXTURE_TARGETS:
            raise ProtocolError(
                f"texture target must be one of {', '.join(TEXTURE_TARGETS)}, got {_describe(layer)}"
            )
        fields["layer"] = layer
    elif kind == "stroke":
        points, faces = content["points"], content["faces"]
        if not isinstance(points, list) or not isinstance(faces, list):
            raise ProtocolError("a stroke needs lists of points and faces")
        # the view thins a stroke to this many points (js/src/protocol.ts, MAX_STROKE_POINTS)
        most = limits.max_stroke_points
        if not 2 <= len(points) <= most or len(faces) != len(points):
            raise ProtocolError(
                f"a stroke needs 2 to {most} points, each with its face; "
                f"got {len(points)} points and {len(faces)} faces"
            )
        hits = [
            _hit("stroke", {"point": p, "face": f}, face_count)
            for p, f in zip(points, faces, strict=True)
        ]
        fields["stroke"] = tuple((h["point"], h["face"]) for h in hits)
    elif kind == "download":
        if content["format"] not in EXPORT_FORMATS:
            raise ProtocolError(
                f"download format must be one of {', '.join(EXPORT_FORMATS)}, got {_describe(content['format'])}"
            )
        fields["format"] = content["format"]
    return Intent(intent_type, request_id, **fields)
