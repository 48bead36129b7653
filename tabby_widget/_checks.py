"""Validation of plain numbers, shared by every module that takes sizes from a user."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import TabbyError


def shown(value: Any) -> str:
    """How a rejected value is shown in a message (``nan``, ``-1``, ``'abc'``)."""
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return repr(value)


def number(
    value: Any,
    name: str,
    error: type[TabbyError],
    *,
    positive: bool = True,
    allow_zero: bool = False,
) -> float:
    """``value`` as a float, or ``error`` naming ``name`` unless it is finite (and positive).

    Booleans and strings are refused even though Python would convert them.
    """
    v = math.nan
    if not isinstance(value, (bool, np.bool_, str, bytes)):
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
    ok = math.isfinite(v) and (not positive or v > 0 or (allow_zero and v == 0))
    if not ok:
        kind = "a positive finite" if positive else "a finite"
        if positive and allow_zero:
            kind = "a non-negative finite"
        raise error(f"{name} must be {kind} number, got {shown(value)}")
    return v
