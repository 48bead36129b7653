"""Every file of the hostile corpus is refused with a TabbyError naming its problem."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hostile import Hostile, corpus, mutations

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


def test_damaged_valid_files_load_or_raise_tabby_errors(tmp_path: Path) -> None:
    """Truncated, bit-flipped, spliced copies of valid files of every format: each one
    loads (a closed solid, an element with area) or raises a TabbyError, nothing else."""
    refused = 0
    cases = mutations(seed=2026, per_file=25)
    for i, (suffix, data) in enumerate(cases):
        path = tmp_path / f"damaged{i}{suffix}"
        path.write_bytes(data)
        try:
            if suffix == ".svg":
                assert tw.Element.from_svg(path).area > 0
            else:
                surface = tw.Surface.load(path)
                assert surface.mesh.is_watertight and surface.mesh.is_volume, path.name
        except tw.TabbyError:
            refused += 1
    assert 0 < refused < len(cases)
