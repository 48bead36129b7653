"""The one-call app and the pythreejs interop in a real JupyterLab, driven like a person would.

Sketch a star on the pad, drag it onto the part, demonstrate a grid, accept it, put the
replay into a cell, run it and compare the exports. Set ``TABBY_SCREENSHOT=1`` to also save
the app to ``docs/app.png`` (for the README).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import Locator, Page, expect

from .conftest import REPO, Lab
from .test_widget_browser import (
    READY_TIMEOUT_MS,
    ROOT,
    STATE_TIMEOUT_MS,
    open_notebook,
    point_on_surface,
)

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

APP_CODE = """import tabby_widget as tw

app = tw.open("cylinder_grip", autosave=False, height=420)
app"""
SKETCH_CHECK = """from shapely import affinity
e = app.pad.element
g = e.geometry if e is not None else None
def off(deg):  # the share of the area that moves when the shape turns by deg about its centre
    return g.symmetric_difference(affinity.rotate(g, deg, origin=g.centroid)).area / g.area
print(f"valid={g is not None and g.is_valid and g.area > 0} strokes={len(app.pad.strokes)} "
      f"symmetry={app.pad.symmetry} star={off(72) < 1e-9 and off(144) < 1e-9 and off(36) > 0.2} "
      f"palette={'sketch' in app.view.elements and app.view.elements['sketch'] == e}")"""
TO_CELL = """code = app.to_cell()
print(f"placements={len(app.design.placements)} sketched={app.design.placements[0].element == app.pad.element}")"""
SAME_MESH = """import tempfile
from pathlib import Path
out = Path(tempfile.mkdtemp())
mine = app.design.export(out / "app.3mf").read_bytes()
theirs = design.export(out / "replay.3mf").read_bytes()
print(f"same={mine == theirs} size={len(mine) > 0} count={len(design.placements) == len(app.design.placements)}")"""
PYTHREEJS_CODE = """import pythreejs as three
import tabby_widget as tw

d = tw.Design(tw.Surface(tw.samples.get("plate"), name="plate"))
for x in (-12.0, 0.0, 12.0):
    d.place(tw.Element.circle(radius=4.0), at=(x, 0.0, 1.5))
camera = three.PerspectiveCamera(position=[0.0, -45.0, 55.0], up=[0, 0, 1], aspect=4 / 3)
scene = three.Scene(children=[d.to_pythreejs(), three.AmbientLight(intensity=0.4),
                              three.DirectionalLight(position=[20, -30, 60], intensity=0.8), camera],
                    background="#ffffff")
renderer = three.Renderer(camera=camera, scene=scene, width=400, height=300,
                          controls=[three.OrbitControls(controlling=camera)])
renderer"""


def write_notebook(lab: Lab, name: str, cells: list[str]) -> None:
    """A notebook of code cells (sources as given, no outputs) in the server's root."""
    notebook = {
        "cells": [
            {
                "cell_type": "code",
                "execution_count": None,
                "id": f"app-{i:02d}",
                "metadata": {},
                "outputs": [],
                "source": source,
            }
            for i, source in enumerate(cells)
        ],
        "metadata": {
            "kernelspec": {
                "display_name": "Python 3 (ipykernel)",
                "language": "python",
                "name": "python3",
            },
            "language_info": {"name": "python"},
        },
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    (lab.root / name).write_text(json.dumps(notebook))


def cell(page: Page, index: int) -> Locator:
    return page.locator(".jp-Notebook .jp-Cell").nth(index)


def run(page: Page, index: int, expected: str | None = None, timeout: float = 60_000) -> None:
    """Run code cell ``index`` as it is (Ctrl+Enter); wait for its output to read ``expected``."""
    target = cell(page, index)
    target.locator(".jp-InputArea-editor").click()
    page.keyboard.press("Control+Enter")
    if expected is not None:
        expect(
            target.locator(".jp-OutputArea-output"),
            f"kernel-side check: cell {index} should print {expected!r}",
        ).to_have_text(expected, timeout=timeout)


def not_blank(path: Path) -> dict[str, float]:
    """Pixel statistics of a screenshot: variance, and the share unlike its corner colour."""
    rgb = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    corner = rgb[2, 2]
    differs = np.abs(rgb - corner).sum(axis=2) > 24
    return {"variance": float(rgb.var()), "drawn": float(differs.mean())}


def test_app_workflow(lab: Lab, page: Page, tmp_path: Path) -> None:
    """Sketch a star, drag it onto the grip, demonstrate, Tab, replay in a cell: same mesh."""
    name = "app_e2e.ipynb"
    write_notebook(lab, name, [APP_CODE, "", TO_CELL, SAME_MESH])
    open_notebook(lab, page, name)
    run(page, 0)
    root = page.locator(ROOT)
    expect(root, "the app's view never drew its first frame").to_have_attribute(
        "data-ready", "1", timeout=READY_TIMEOUT_MS
    )
    app = page.locator(".jp-OutputArea-output").filter(has=root)
    error = root.locator('[data-testid="tabby-banner"]')

    # 1. The Sketch tab; 5-fold symmetry through the pad's own control.
    app.locator(".lm-TabBar-tab", has_text="Sketch").click()
    symmetry = app.locator(".widget-inline-hbox", has_text="symmetry").locator("input")
    symmetry.fill("5")
    symmetry.press("Enter")

    # 2. One stroke on the ipycanvas canvas: a closed petal from the centre upwards, which
    # the pad turns into a 5-pointed star (20 px per mm: about 3.4 mm across, like the presets).
    pad = app.locator(".widget-tab canvas").first
    pad.scroll_into_view_if_needed()
    box = pad.bounding_box()
    assert box is not None, "the sketch pad's canvas has no layout box"
    sx, sy = box["width"] / 400, box["height"] / 400  # CSS px per canvas px
    cx, cy = box["x"] + 200 * sx, box["y"] + 200 * sy
    t = np.linspace(0.0, 2 * np.pi, 25)
    loop = [(cx + 11 * np.sin(a) * sx, cy + (4 - 20 * (1 - np.cos(a))) * sy) for a in t]
    page.mouse.move(*loop[0])
    page.mouse.down()
    for x, y in loop[1:]:
        page.mouse.move(x, y, steps=2)
    page.mouse.up()
    cell(page, 1).locator(".jp-InputArea-editor").click()
    page.keyboard.insert_text(SKETCH_CHECK)
    run(page, 1, "valid=True strokes=1 symmetry=5 star=True palette=True")
    pad.screenshot(path=str(tmp_path / "app-pad.png"))

    # 3. Drag the sketch from the palette onto the grip's side; paste twice; Tab.
    root.scroll_into_view_if_needed()
    canvas = root.locator('[data-testid="tabby-canvas"]')
    x, y = point_on_surface(page, root, canvas)
    tile = root.locator('[data-testid="tabby-element-sketch"]').bounding_box()
    assert tile is not None, "no sketch in the view's palette"
    page.mouse.move(tile["x"] + tile["width"] / 2, tile["y"] + tile["height"] / 2)
    page.mouse.down()
    page.mouse.move(x - 30, y, steps=8)
    page.mouse.move(x, y, steps=4)
    page.mouse.up()
    expect(root, "the drop did not place the sketch").to_have_attribute(
        "data-placements", "1", timeout=STATE_TIMEOUT_MS
    )
    page.keyboard.press("Control+c")
    expect(root).to_have_attribute("data-copied", re.compile(r"^\d+$"))
    for n, (dx, dy) in enumerate([(46, 0), (0, -46)], start=2):
        page.mouse.move(x + dx, y + dy)
        expect(root).to_have_attribute("data-hover", "1", timeout=STATE_TIMEOUT_MS)
        page.keyboard.press("Control+v")
        expect(root, f"paste {n - 1} did not place a copy").to_have_attribute(
            "data-placements", str(n), timeout=STATE_TIMEOUT_MS
        )
    expect(root, "no suggestion from the demonstration").to_have_attribute(
        "data-suggestion", "0", timeout=STATE_TIMEOUT_MS
    )
    page.keyboard.press("Tab")
    expect(root.locator('[data-testid="tabby-status"]')).to_contain_text(
        "adjust in the panel", timeout=60_000
    )
    expect(root).to_have_attribute("data-pending", "0", timeout=60_000)
    expect(error).to_have_text("")
    # The whole app in the picture: a window tall enough for the view, the tools and the pad.
    page.set_viewport_size({"width": 1280, "height": 2000})
    app.scroll_into_view_if_needed()
    page.mouse.move(0, 0)
    page.wait_for_timeout(500)
    shot = tmp_path / "app.png"
    app.screenshot(path=str(shot))
    if os.environ.get("TABBY_SCREENSHOT") == "1":
        (REPO / "docs").mkdir(exist_ok=True)
        shutil.copy(shot, REPO / "docs" / "app.png")

    # 4. The replay into the next cell (set_next_input), run, and the same export bytes.
    placed = int(root.get_attribute("data-placements") or "0")
    assert placed > 3, f"the accepted pattern holds only {placed} placements"
    run(page, 2, f"placements={placed} sketched=True")
    expect(page.locator(".jp-Notebook .jp-Cell"), "to_cell added no cell").to_have_count(5)
    replay = cell(page, 3)
    expect(replay.locator(".jp-InputArea-editor")).to_contain_text("design.place(")
    run(page, 3)
    run(page, 4, "same=True size=True count=True", timeout=180_000)
    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


def test_pythreejs_mesh_renders(lab: Lab, page: Page, tmp_path: Path) -> None:
    """``design.to_pythreejs()`` in a pythreejs Renderer draws the part in the browser."""
    name = "pythreejs_e2e.ipynb"
    write_notebook(lab, name, [PYTHREEJS_CODE])
    open_notebook(lab, page, name)
    run(page, 0)
    output = cell(page, 0).locator(".jp-OutputArea-output")
    canvas = output.locator("canvas").first
    expect(canvas, "the pythreejs Renderer drew no canvas").to_be_visible(timeout=READY_TIMEOUT_MS)
    expect(output, "the cell failed").not_to_contain_text("Error")
    page.wait_for_timeout(1500)  # the first frames
    shot = tmp_path / "pythreejs.png"
    canvas.screenshot(path=str(shot))
    stats = not_blank(shot)
    assert stats["variance"] > 0, f"the pythreejs canvas is one colour: {stats}"
    assert 0.05 < stats["drawn"] < 0.95, f"the plate should cover part of the canvas: {stats}"
    errors: list[Any] = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)
