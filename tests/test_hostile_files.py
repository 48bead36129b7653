"""Every file of the hostile corpus is refused with a TabbyError naming its problem."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hostile import Hostile, corpus

import tabby_widget as tw

CASES = corpus()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_input_is_refused_with_its_problem(tmp_path: Path, case: Hostile) -> None:
    path = case.build(tmp_path)
    if case.error is None:
        element = case.load(path)
        assert element.area > 0
        return
    with pytest.raises(tw.TabbyError) as info:
        case.load(path)
    assert type(info.value) is case.error, f"{type(info.value).__name__}: {info.value}"
    assert re.search(case.match, str(info.value)), str(info.value)


def test_limits_are_restored_after_a_refusal(tmp_path: Path) -> None:
    before = dict(vars(tw.limits))
    case = next(c for c in CASES if c.limits)
    with pytest.raises(tw.TabbyError):
        case.load(case.build(tmp_path))
    assert dict(vars(tw.limits)) == before
