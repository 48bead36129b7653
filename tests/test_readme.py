"""The README's quickstart runs as written and does what it says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import trimesh

ROOT = Path(__file__).resolve().parents[1]


def test_readme_quickstart_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no python quickstart"
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), ns)
    design = ns["design"]
    assert design.pattern is not None and design.pattern.kind == "grid"
    assert len(design.placements) > 9  # the accepted grid fills the grip's side
    assert all(design.region.mask[p.at.face] for p in design.placements)
    back = trimesh.load(tmp_path / "grip.3mf", force="mesh")
    back.merge_vertices()
    assert back.is_watertight
    assert back.volume > ns["surface"].mesh.volume  # bumps added material
    assert (tmp_path / "grip.tabby.json").is_file()
