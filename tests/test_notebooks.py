"""Every notebook under notebooks/ runs top to bottom without an error.

Each runs in a temporary copy of notebooks/ (so files it writes land there, not in the
repository) with the repository on the kernel's path.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

REPO = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
TIMEOUT = 120  # per cell, seconds

#: Text that must appear in the outputs of a notebook, by name.
EXPECTED: dict[str, list[str]] = {
    "01_quickstart.ipynb": [
        "suggested: grid",
        "placements in a grid",
        "watertight: True",
        "wrote out/quickstart.3mf",
    ],
    "02_bike_grip.ipynb": [
        "accepted: row of 24 around",
        "the loop has no seam",
        "rotation step: 15.0° per element",
        "48 bumps, watertight: True",
    ],
    "03_lampshade.ipynb": [
        "23 holes, watertight: True",
        "Euler number 0 -> -46 (2 per hole: -46)",
        "closed cavities: 128 (one under every spot)",
    ],
    "04_phone_case.ipynb": [
        "accepted: row of 77",
        "77 grip bumps and 1 debossed logo",
        "watertight: True, Euler number 2 -> 2",
        "wrote out/phone_case.3mf",
    ],
    "05_study_tasks.ipynb": [
        "total",  # the table of step times
        *(
            f"3x3 on {part}: 9 elements, 12 neighbour pairs"
            for part in ("plate", "cylinder_grip", "sphere", "cone", "chess_head", "animal")
        ),
    ],
    "06_sketch_and_text.ipynb": [
        "5-fold symmetry:",
        "debossed star: watertight: True",
        "5 glyphs",
        "braille: 14 dots",
        "embossed label and dots: watertight: True",
    ],
    "07_replay_and_sweep.ipynb": [
        "replay from file: byte-identical: True",
        "replay from code: byte-identical: True",
        "<SweepTable 6 variants>",
        "bump volumes grow with height at both spacings",
        "<SweepTable 3 variants>",
    ],
}

#: Least number of still pictures (PNG outputs, kept by a static viewer) per notebook.
PICTURES: dict[str, int] = {
    "02_bike_grip.ipynb": 1,
    "03_lampshade.ipynb": 3,
    "04_phone_case.ipynb": 2,
    "05_study_tasks.ipynb": 6,
    "06_sketch_and_text.ipynb": 2,
    "07_replay_and_sweep.ipynb": 1,
}


def run(path: Path, workdir: Path) -> nbformat.NotebookNode:
    shutil.copytree(path.parent, workdir, dirs_exist_ok=True, ignore=shutil.ignore_patterns("out"))
    nb = nbformat.read(workdir / path.name, as_version=4)
    client = NotebookClient(
        nb,
        timeout=TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
    )
    client.execute()
    return nb


def text_outputs(nb: nbformat.NotebookNode) -> tuple[str, str]:
    stdout: list[str] = []
    stderr: list[str] = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.output_type == "stream":
                (stderr if out.name == "stderr" else stdout).append(out.text)
            elif "data" in out and "text/plain" in out.data:
                stdout.append(out.data["text/plain"])
    return "".join(stdout), "".join(stderr)


def test_notebooks_exist() -> None:
    assert NOTEBOOKS, "no notebooks under notebooks/"
    assert {p.name for p in NOTEBOOKS} >= set(EXPECTED)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    committed = nbformat.read(path, as_version=4)
    for cell in committed.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, (
                f"{path.name}: commit notebooks with their outputs cleared"
            )
    pythonpath = os.environ.get("PYTHONPATH", "")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(REPO), pythonpath) if p))

    nb = run(path, tmp_path / "notebooks")  # raises CellExecutionError on the first error
    stdout, stderr = text_outputs(nb)
    assert not stderr.strip(), f"{path.name} wrote to stderr:\n{stderr}"
    for expected in EXPECTED.get(path.name, []):
        assert expected in stdout, f"{path.name}: {expected!r} not in the outputs:\n{stdout}"
    pictures = sum(
        "image/png" in out.get("data", {}) for cell in nb.cells for out in cell.get("outputs", [])
    )
    assert pictures >= PICTURES.get(path.name, 0), f"{path.name}: {pictures} pictures"
    if path.name == "01_quickstart.ipynb":
        exported = tmp_path / "notebooks" / "out" / "quickstart.3mf"
        assert exported.is_file() and exported.stat().st_size > 1000
        widget_views = [
            out
            for cell in nb.cells
            for out in cell.get("outputs", [])
            if "application/vnd.jupyter.widget-view+json" in out.get("data", {})
        ]
        assert len(widget_views) == 1, "the quickstart shows the 3D view once"
