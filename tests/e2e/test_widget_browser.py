"""The widget in a real JupyterLab, driven like a person would: open, run, click, undo.

Set ``TABBY_SCREENSHOT=1`` to also save the view to ``docs/screenshot.png`` (for the README).
"""

from __future__ import annotations

import os
import re
import shutil
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Locator, Page, expect
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

from .conftest import NOTEBOOK, REPO, Lab

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

ROOT = '[data-testid="tabby-root"]'
READY_TIMEOUT_MS = 90_000  # kernel start, imports, sample mesh, first frame
STATE_TIMEOUT_MS = 20_000
GRID_CODE = """import numpy as np
angles = np.radians([-72.0, -52.0, -32.0])
points = [(15 * np.cos(a), 15 * np.sin(a), z) for z in (-14.0, 0.0, 14.0) for a in angles]
w.design.place(tw.Element.circle(radius=2.5), at=points[0])
for p in points[1:]:
    w.design.paste(at=p)
print(f"placements={len(w.design.placements)}")"""
# A demonstration of a grid: an element, a copy beside it and one above it, on the outer wall
# facing the camera (what clicking there would place; clicking precisely is flaky).
DEMO_CODE = """import numpy as np
angles = np.radians([-62.0, -46.0])
w.design.place(tw.Element.circle(radius=1.5), at=(15 * np.cos(angles[0]), 15 * np.sin(angles[0]), 0.0))
w.design.paste(at=(15 * np.cos(angles[1]), 15 * np.sin(angles[1]), 0.0))
w.design.paste(at=(15 * np.cos(angles[0]), 15 * np.sin(angles[0]), 4.2))
print(f"placements={len(w.design.placements)}")"""
ACCEPTED_CODE = 'print(f"accepted={len(w.design.placements) > 3}")'
LAST_OP_CODE = "print(f\"last={w.design.log[-1]['op']}\")"


# Samples the canvas through a 2D canvas: how many distinct colours, how much is drawn on.
PIXEL_STATS = """
(canvas) => {
  const c = document.createElement("canvas");
  c.width = canvas.width;
  c.height = canvas.height;
  const ctx = c.getContext("2d");
  ctx.drawImage(canvas, 0, 0);
  const data = ctx.getImageData(0, 0, c.width, c.height).data;
  const colours = new Set();
  let samples = 0;
  let drawn = 0;
  for (let i = 0; i < data.length; i += 4 * 13) {
    samples++;
    if (data[i + 3] > 0) drawn++;
    colours.add(`${data[i] >> 2},${data[i + 1] >> 2},${data[i + 2] >> 2},${data[i + 3] >> 6}`);
  }
  return { width: c.width, height: c.height, colours: colours.size, drawn: drawn / samples };
}
"""


def open_notebook(lab: Lab, page: Page, name: str) -> None:
    """Open a notebook whose kernel is already running, and wait until it is idle."""
    lab.start_kernel(name)
    page.goto(lab.notebook_url(name, uuid.uuid4().hex))
    page.locator(".jp-Notebook").wait_for(timeout=60_000)
    expect(
        page.locator('.jp-Notebook-ExecutionIndicator[data-status="idle"]'),
        "the notebook's kernel never became idle",
    ).to_be_visible(timeout=60_000)
    dismiss_kernel_picker(page)


def dismiss_kernel_picker(page: Page, wait_ms: int = 4_000) -> None:
    """Accept JupyterLab's "Select Kernel" dialog if it pops up anyway.

    The session is created before the page opens, but JupyterLab sometimes still asks
    (seen once in a fresh-venv CI run); its default is the running python3 kernel.
    """
    button = page.locator(".jp-Dialog .jp-mod-accept")
    try:
        button.wait_for(state="visible", timeout=wait_ms)
    except PlaywrightTimeoutError:
        return
    button.click()
    expect(page.locator(".jp-Dialog")).to_have_count(0, timeout=10_000)


def run_all_cells(page: Page) -> None:
    page.get_by_role("menuitem", name="Run", exact=True).click()
    page.locator('.lm-Menu-item[data-command="runmenu:run-all"]').click()


def run_cell(page: Page, index: int, expected: str, code: str | None = None) -> None:
    """Run code cell ``index`` (Ctrl+Enter), after replacing its code with ``code`` if given,
    and wait until its output reads ``expected``."""
    cell = page.locator(".jp-Notebook .jp-Cell").nth(index)
    cell.locator(".jp-InputArea-editor").click()
    if code is not None:
        page.keyboard.press("Control+a")
        page.keyboard.insert_text(code)
    page.keyboard.press("Control+Enter")
    expect(
        cell.locator(".jp-OutputArea-output"),
        f"kernel-side check: cell {index} should print {expected!r}",
    ).to_have_text(expected, timeout=STATE_TIMEOUT_MS)


def point_on_surface(page: Page, root: Locator, canvas: Locator) -> tuple[float, float]:
    """A canvas position over the part, found by hovering like a person: the view shows a
    cursor dot (and sets ``data-hover="1"``) only where its ray hits the surface."""
    box = canvas.bounding_box()
    assert box is not None, "the canvas has no layout box"
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    offsets = [(0, 0)] + [(dx, dy) for dx in (-60, 0, 60) for dy in (-60, 0, 60) if dx or dy]
    for dx, dy in offsets:
        x, y = cx + dx, cy + dy
        page.mouse.move(x, y)
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            if root.get_attribute("data-hover") == "1":
                return x, y
            page.wait_for_timeout(50)
    pytest.fail("no point of the canvas is over the part (the hover ray never hit the surface)")


def test_click_places_and_ctrl_z_undoes(lab: Lab, page: Page, tmp_path: Path) -> None:
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)

    root = page.locator(ROOT)
    expect(root, "the widget never drew its first frame").to_have_attribute(
        "data-ready", "1", timeout=READY_TIMEOUT_MS
    )
    canvas = root.locator('[data-testid="tabby-canvas"]')
    status = root.locator('[data-testid="tabby-status"]')
    expect(status).to_contain_text("0 placements")

    stats: dict[str, Any] = canvas.evaluate(PIXEL_STATS)
    assert stats["width"] > 100 and stats["height"] > 100, stats
    assert stats["colours"] >= 8, f"the canvas is (nearly) one colour: {stats}"
    assert 0.05 < stats["drawn"] < 0.95, f"the part should cover some of the canvas: {stats}"

    # A click on the part: one intent, one placement in the kernel, drawn back in the view.
    x, y = point_on_surface(page, root, canvas)
    page.mouse.click(x, y)
    expect(root, "the click did not come back as a placement").to_have_attribute(
        "data-placements", "1", timeout=STATE_TIMEOUT_MS
    )
    expect(status).to_contain_text("1 placement")
    expect(root.locator('[data-testid="tabby-error"]')).to_have_text("")
    run_cell(page, 2, "placements=1")

    # Ctrl+Z in the widget (focused by a click on its toolbar, not on the part).
    status.click()
    page.keyboard.press("Control+z")
    expect(root, "Ctrl+Z did not undo the placement").to_have_attribute(
        "data-placements", "0", timeout=STATE_TIMEOUT_MS
    )
    run_cell(page, 2, "placements=0")
    # ...and the notebook itself was left alone (Z in command mode undoes cell edits).
    expect(page.locator(".jp-Notebook .jp-Cell")).to_have_count(3)

    # The toolbar does the same as the keys.
    redo = root.locator('[data-testid="tabby-redo"]')
    expect(redo).to_be_enabled()
    redo.click()
    expect(root).to_have_attribute("data-placements", "1", timeout=STATE_TIMEOUT_MS)
    root.locator('[data-testid="tabby-delete"]').click()
    expect(root).to_have_attribute("data-placements", "0", timeout=STATE_TIMEOUT_MS)
    run_cell(page, 2, "placements=0")

    # Python cells edit the same design, and the view follows (3x3 bumps facing the camera).
    run_cell(page, 2, "placements=9", code=GRID_CODE)
    expect(root, "the view did not follow the design's Python API").to_have_attribute(
        "data-placements", "9", timeout=STATE_TIMEOUT_MS
    )
    expect(status).to_contain_text("9 placements")
    page.mouse.move(0, 0)  # no cursor dot in the picture
    page.wait_for_timeout(300)
    shot = tmp_path / "widget.png"
    root.screenshot(path=str(shot))
    if os.environ.get("TABBY_SCREENSHOT") == "1":
        docs = REPO / "docs"
        docs.mkdir(exist_ok=True)
        shutil.copy(shot, docs / "screenshot.png")

    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


def test_suggestions_tab_accepts_and_alt_click_selects_a_region(lab: Lab, page: Page) -> None:
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)
    root = page.locator(ROOT)
    expect(root, "the widget never drew its first frame").to_have_attribute(
        "data-ready", "1", timeout=READY_TIMEOUT_MS
    )
    canvas = root.locator('[data-testid="tabby-canvas"]')
    line = root.locator('[data-testid="tabby-suggestion"]')
    expect(line).to_contain_text("no suggested pattern")
    expect(root.locator('[data-testid="tabby-accept"]')).to_be_disabled()

    # Hovering highlights the candidate region under the cursor (no kernel round trip).
    x, y = point_on_surface(page, root, canvas)
    if root.get_attribute("data-hover") == "1":
        expect(root, "hovering did not pick a candidate region").to_have_attribute(
            "data-hover-label", re.compile(r"^\d+$"), timeout=STATE_TIMEOUT_MS
        )

    # A demonstration from Python; the view shows the suggestion the core makes of it.
    run_cell(page, 2, "placements=3", code=DEMO_CODE)
    expect(root).to_have_attribute("data-placements", "3", timeout=STATE_TIMEOUT_MS)
    expect(root, "no suggestion reached the view").to_have_attribute(
        "data-suggestion", "0", timeout=STATE_TIMEOUT_MS
    )
    expect(line).to_contain_text("Tab accept")
    expect(line).to_contain_text("(1/")
    assert int(root.get_attribute("data-suggestion-faces") or "0") > 0, "no suggestion drawn"
    if os.environ.get("TABBY_SCREENSHOT") == "1":  # the region and the suggestion, for the README
        root.screenshot(path=str(REPO / "docs" / "suggestion.png"))

    root.locator('[data-testid="tabby-status"]').click()  # focus the view, not the part
    if int(root.get_attribute("data-suggestions") or "0") > 1:
        page.keyboard.press("]")
        expect(root, "] did not show the next suggestion").to_have_attribute(
            "data-suggestion", "1", timeout=STATE_TIMEOUT_MS
        )
        page.keyboard.press("[")
        expect(root).to_have_attribute("data-suggestion", "0", timeout=STATE_TIMEOUT_MS)

    # Tab accepts the suggestion shown: checked kernel-side.
    page.keyboard.press("Tab")
    expect(root, "Tab did not accept the pattern").not_to_have_attribute(
        "data-placements", "3", timeout=STATE_TIMEOUT_MS
    )
    expect(root.locator('[data-testid="tabby-error"]')).to_have_text("")
    run_cell(page, 2, "accepted=True", code=ACCEPTED_CODE)

    # Alt+click makes the candidate region there the design's region.
    x, y = point_on_surface(page, root, canvas)
    page.keyboard.down("Alt")
    page.mouse.click(x, y)
    page.keyboard.up("Alt")
    expect(root.locator('[data-testid="tabby-error"]')).to_have_text("")
    run_cell(page, 2, "last=select_region", code=LAST_OP_CODE)
    assert int(root.get_attribute("data-region-faces") or "0") > 0, "no region drawn"

    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


# Counts the canvas's warm pixels: the drag shadow (saturated orange) and the tint of the
# region a drop would fill (light orange). The part itself is grey-blue, its region blue.
WARM_PIXELS = """
(canvas) => {
  const c = document.createElement("canvas");
  c.width = canvas.width;
  c.height = canvas.height;
  const ctx = c.getContext("2d");
  ctx.drawImage(canvas, 0, 0);
  const data = ctx.getImageData(0, 0, c.width, c.height).data;
  let shadow = 0;
  let tint = 0;
  for (let i = 0; i < data.length; i += 4) {
    const [r, g, b, a] = [data[i], data[i + 1], data[i + 2], data[i + 3]];
    if (a < 200 || r < 120 || r - b < 60) continue;
    if (g > 0.72 * r && b > 0.35 * r) tint++;
    else if (g < 0.75 * r && b < 0.3 * r) shadow++;
  }
  return { shadow, tint };
}
"""
WORKFLOW_CHECK = """import numpy as np
d = w.design
p = d.pattern
mask = d.region.mask
inside = all(mask[q.at.face] for q in d.placements)
wider = p.pattern.spacings[0] > 1.05 * OLD
rows = len({round(float(q.point[2]), 1) for q in p.placements})
ops = [r["op"] for r in d.log]
print(f"kind={p.kind} many={len(p.placements) >= 40 and rows >= 5} inside={inside} wider={wider} "
      f"texture={d.texture_settings.kind} one_update={ops.count('update_pattern') == 1}")"""


def _shot(root: Locator, tmp_path: Path, name: str) -> None:
    """A screenshot of the view for the test's artifacts (and docs/ with TABBY_SCREENSHOT=1)."""
    path = tmp_path / f"workflow-{name}.png"
    root.screenshot(path=str(path))
    if os.environ.get("TABBY_SCREENSHOT") == "1":
        docs = REPO / "docs"
        docs.mkdir(exist_ok=True)
        shutil.copy(path, docs / path.name)


def test_the_papers_workflow_in_the_view(lab: Lab, page: Page, tmp_path: Path) -> None:
    """Drag from the palette, copy/paste by keyboard, Tab, adjust, deboss, build, download."""
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)
    root = page.locator(ROOT)
    expect(root, "the widget never drew its first frame").to_have_attribute(
        "data-ready", "1", timeout=READY_TIMEOUT_MS
    )
    canvas = root.locator('[data-testid="tabby-canvas"]')
    error = root.locator('[data-testid="tabby-banner"]')
    x, y = point_on_surface(page, root, canvas)
    before = canvas.evaluate(WARM_PIXELS)
    assert before["shadow"] < 20 and before["tint"] < 20, before

    # 1. Drag the circle from the palette onto the grip's side: mid-drag, the browser-bent
    # shadow and the tint of the region it would fill are drawn; the drop is one place.
    tile = root.locator('[data-testid="tabby-element-circle"]').bounding_box()
    assert tile is not None, "no circle in the palette"
    page.mouse.move(tile["x"] + tile["width"] / 2, tile["y"] + tile["height"] / 2)
    page.mouse.down()
    page.mouse.move(x - 30, y, steps=8)
    page.mouse.move(x, y, steps=4)
    expect(root, "no drag shadow while dragging").to_have_attribute(
        "data-preview-faces", re.compile(r"^[1-9]\d*$"), timeout=STATE_TIMEOUT_MS
    )
    expect(root, "no region tint while dragging").to_have_attribute(
        "data-tint-faces", re.compile(r"^[1-9]\d*$")
    )
    page.wait_for_timeout(200)
    mid = canvas.evaluate(WARM_PIXELS)
    _shot(root, tmp_path, "1-drag")
    assert mid["shadow"] > 30, f"the drag shadow is not drawn mid-drag: {mid}"
    assert mid["tint"] > 5 * max(mid["shadow"], 30), f"the region tint is not drawn: {mid}"
    page.mouse.up()
    expect(root, "the drop did not place the element").to_have_attribute(
        "data-placements", "1", timeout=STATE_TIMEOUT_MS
    )
    expect(error).to_have_text("")
    expect(root).to_have_attribute("data-preview-faces", "0", timeout=STATE_TIMEOUT_MS)

    # 2. Copy, then paste twice by keyboard at other points: a row and a column step.
    page.keyboard.press("Control+c")
    expect(root).to_have_attribute("data-copied", re.compile(r"^\d+$"))
    # (Clear of the selection's handles, which sit 28-35 px out along its axes.)
    for n, (dx, dy) in enumerate([(46, 0), (0, -46)], start=2):
        page.mouse.move(x + dx, y + dy)
        expect(root).to_have_attribute("data-hover", "1", timeout=STATE_TIMEOUT_MS)
        page.keyboard.press("Control+v")
        expect(root, f"paste {n - 1} did not place a copy").to_have_attribute(
            "data-placements", str(n), timeout=STATE_TIMEOUT_MS
        )
    expect(error).to_have_text("")

    # 3. Tab accepts the suggested grid; the status names it.
    expect(root, "no suggestion from the demonstration").to_have_attribute(
        "data-suggestion", "0", timeout=STATE_TIMEOUT_MS
    )
    _shot(root, tmp_path, "2-suggestion")
    page.keyboard.press("Tab")
    status = root.locator('[data-testid="tabby-status"]')
    expect(status, "the accepted pattern is not named").to_contain_text(
        "adjust in the panel", timeout=60_000
    )
    assert _fits(root), "the status or suggestion line is cut at JupyterLab's default width"
    expect(error).to_have_text("")

    # 4. The spacing, changed in the panel (one update_pattern on `change`).
    spacing = root.locator('[data-testid="tabby-spacing"]')
    old = float(spacing.input_value())
    spacing.fill(f"{old * 1.1:.2f}")
    spacing.press("Enter")
    expect(root).to_have_attribute("data-pending", "0", timeout=60_000)
    expect(error).to_have_text("")
    _shot(root, tmp_path, "3-pattern")

    # 5. Deboss, from the panel.
    root.locator('[data-testid="tabby-texture-kind"]').select_option("deboss")
    expect(root).to_have_attribute("data-pending", "0", timeout=60_000)
    run_cell(
        page,
        2,
        "kind=grid many=True inside=True wider=True texture=deboss one_update=True",
        code=WORKFLOW_CHECK.replace("OLD", repr(old)),
    )

    # 6. Build (in the background: the view stays live), see the solid, download it.
    root.locator('[data-testid="tabby-build"]').click()
    expect(root, "the built solid never came back").to_have_attribute(
        "data-solid-faces", re.compile(r"^[1-9]\d*$"), timeout=120_000
    )
    expect(root).to_have_attribute("data-showing", "solid")
    expect(error).to_have_text("")
    page.mouse.move(0, 0)
    page.wait_for_timeout(300)
    _shot(root, tmp_path, "4-solid")
    with page.expect_download(timeout=120_000) as info:
        root.locator('[data-testid="tabby-download-stl"]').click()
    saved = tmp_path / info.value.suggested_filename
    info.value.save_as(saved)
    import trimesh

    import tabby_widget as tw

    solid = trimesh.load(saved, force="mesh")  # read back as a slicer would
    assert isinstance(solid, trimesh.Trimesh), f"{saved} is not one mesh: {solid!r}"
    assert saved.suffix == ".stl" and solid.is_watertight and solid.volume > 0, saved
    assert solid.is_winding_consistent
    assert tw.io.solid_problem(*tw.io.decode(saved.read_bytes(), saved.suffix)) is None

    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


MANIPULATION_CHECK = """d = w.design
ops = [r["op"] for r in d.log]
p = d.placements[0] if d.placements else None
print(f"ops={','.join(ops)} rotation={p.rotation if p else None:.0f} big={p is not None and p.scale > 1.2}")"""


def test_direct_manipulation_is_one_op_per_gesture(lab: Lab, page: Page) -> None:
    """Drag the selection to move it, Alt+wheel to turn it, its handle to scale it."""
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)
    root = page.locator(ROOT)
    expect(root).to_have_attribute("data-ready", "1", timeout=READY_TIMEOUT_MS)
    canvas = root.locator('[data-testid="tabby-canvas"]')
    x, y = point_on_surface(page, root, canvas)
    tile = root.locator('[data-testid="tabby-element-square"]').bounding_box()
    assert tile is not None
    page.mouse.move(tile["x"] + 20, tile["y"] + 20)
    page.mouse.down()
    page.mouse.move(x, y, steps=10)
    page.mouse.up()
    expect(root).to_have_attribute("data-placements", "1", timeout=STATE_TIMEOUT_MS)
    expect(root).to_have_attribute("data-selected", "1", timeout=STATE_TIMEOUT_MS)

    # Drag the selected placement: the shadow follows, one move on release.
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 13):
        page.mouse.move(x + 2 * i, y + i)
    expect(root).to_have_attribute("data-preview-faces", re.compile(r"^[1-9]\d*$"))
    page.mouse.up()
    expect(root).to_have_attribute("data-preview-faces", "0", timeout=STATE_TIMEOUT_MS)
    x, y = x + 24, y + 12

    # Alt+wheel: two notches turn it 30 degrees, one move when the wheel settles.
    page.mouse.move(x, y)
    page.keyboard.down("Alt")
    page.mouse.wheel(0, -100)
    page.mouse.wheel(0, -100)
    page.keyboard.up("Alt")
    page.wait_for_timeout(800)
    expect(root).to_have_attribute("data-pending", "0", timeout=STATE_TIMEOUT_MS)

    # The scale handle, dragged away from the centre: one move with a larger scale.
    handle = root.locator('[data-testid="tabby-handle-scale"]')
    expect(handle).to_be_visible()
    hb = handle.bounding_box()
    assert hb is not None
    hx, hy = hb["x"] + hb["width"] / 2, hb["y"] + hb["height"] / 2
    page.mouse.move(hx, hy)
    page.mouse.down()
    page.mouse.move(hx + (hx - x) * 0.6, hy + (hy - y) * 0.6, steps=8)
    page.mouse.up()
    expect(root).to_have_attribute("data-pending", "0", timeout=STATE_TIMEOUT_MS)
    expect(root.locator('[data-testid="tabby-banner"]')).to_have_text("")
    # One move per gesture: the drag (position only), the wheel (30 degrees), the handle.
    run_cell(page, 2, "ops=place,move,move,move rotation=30 big=True", code=MANIPULATION_CHECK)

    # Delete removes it.
    root.locator('[data-testid="tabby-status"]').click()
    page.keyboard.press("Delete")
    expect(root).to_have_attribute("data-placements", "0", timeout=STATE_TIMEOUT_MS)

    # Two views of one widget stay in sync: a click in the second shows in the first.
    cell = page.locator(".jp-Notebook .jp-Cell").nth(2)
    cell.locator(".jp-InputArea-editor").click()
    page.keyboard.press("Control+a")
    page.keyboard.insert_text("w")
    page.keyboard.press("Control+Enter")
    views = page.locator(ROOT)
    expect(views).to_have_count(2, timeout=STATE_TIMEOUT_MS)
    second = views.nth(1)
    expect(second).to_have_attribute("data-ready", "1", timeout=READY_TIMEOUT_MS)
    second.scroll_into_view_if_needed()
    sx, sy = point_on_surface(page, second, second.locator('[data-testid="tabby-canvas"]'))
    page.mouse.click(sx, sy)
    for view in (views.nth(0), second):
        expect(view).to_have_attribute("data-placements", "1", timeout=STATE_TIMEOUT_MS)

    # In a narrow notebook column the panel goes below the canvas, and nothing is cut.
    page.set_viewport_size({"width": 700, "height": 1000})
    stage = second.locator(".tabby-stage")
    panel = second.locator('[data-testid="tabby-panel"]')
    page.wait_for_timeout(500)
    sb, pb = stage.bounding_box(), panel.bounding_box()
    assert sb is not None and pb is not None
    assert pb["y"] >= sb["y"] + sb["height"] - 1, f"the panel is not below the canvas: {sb} {pb}"
    assert _fits(second), "the view's text overflows its box at this width"
    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


def _fits(root: Locator) -> bool:
    """Whether no line of the view's chrome is cut (its content fits its box)."""
    return bool(
        root.evaluate(
            """(root) => [...root.querySelectorAll(
              ".tabby-status, .tabby-suggestion, .tabby-toolbar, .tabby-panel, .tabby-banner")]
              .every((el) => el.scrollWidth <= el.clientWidth + 1)"""
        )
    )


STROKE_OFFERED = """s = w.design.suggestions
print(f"offered={s[0].kind if s else None}")"""
# The accepted curve: its centres one spacing (the element's size + min_gap) apart. A failing
# check prints the placement count, or every gap / spacing, in place of True.
CURVE_CHECK = """import numpy as np
d = w.design
p = d.patterns[-1]
c = np.array([q.point for q in p.placements])
gaps = np.linalg.norm(np.diff(c, axis=0), axis=1)
step = p.pattern.spacings[0]
default = d.placements[0].size + d.texture_of(d.placements[0]).min_gap
print(f"kind={p.kind} all={len(d.placements) == len(p.placements) >= 3 or len(d.placements)} "
      f"spaced={bool(np.all(np.abs(gaps - step) <= 0.05 * step)) or np.round(gaps / step, 3).tolist()} "
      f"default={abs(step - default) <= 1e-6 * default} last={d.log[-1]['op']}")"""


def across_the_side(page: Page, root: Locator, x: float, y: float) -> list[tuple[float, float]]:
    """Canvas points 15 px apart on a horizontal line through (x, y), all over the part: the
    widest of +-75, +-60 or +-45 px (found by hovering, as :func:`point_on_surface`).

    Horizontal, around the grip: a line up the screen would run over the rim onto the inner
    wall, and one too wide reaches the silhouette, where a pixel is many mm.
    """
    for half in (75, 60, 45):
        line = [(x + dx, y) for dx in range(-half, half + 1, 15)]
        hovered = True
        for px, py in line:
            page.mouse.move(px, py)
            hovered = hovered and root.get_attribute("data-hover") == "1"
        if hovered:
            return line
    pytest.fail(f"the part is not under a horizontal line 90 px wide through ({x}, {y})")


def test_a_line_stroke_gives_a_curve_pattern(lab: Lab, page: Page, tmp_path: Path) -> None:
    """With a placement selected, the Line tool's drag across the side offers a curve (Tab)."""
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)
    root = page.locator(ROOT)
    expect(root).to_have_attribute("data-ready", "1", timeout=READY_TIMEOUT_MS)
    canvas = root.locator('[data-testid="tabby-canvas"]')
    error = root.locator('[data-testid="tabby-banner"]')
    x, y = point_on_surface(page, root, canvas)
    line = across_the_side(page, root, x, y)  # probed before a selection's handles are drawn
    x, y = line[0]  # the stroke starts at the placement it repeats

    # A circle dropped from the palette is placed and selected.
    tile = root.locator('[data-testid="tabby-element-circle"]').bounding_box()
    assert tile is not None, "no circle in the palette"
    page.mouse.move(tile["x"] + tile["width"] / 2, tile["y"] + tile["height"] / 2)
    page.mouse.down()
    page.mouse.move(x, y, steps=10)
    page.mouse.up()
    expect(root).to_have_attribute("data-placements", "1", timeout=STATE_TIMEOUT_MS)
    expect(root).to_have_attribute("data-selected", "1", timeout=STATE_TIMEOUT_MS)

    # The Line tool: a drag from the placement across the side is one stroke, not an orbit.
    line_button = root.locator('[data-testid="tabby-line"]')
    expect(line_button).to_be_enabled()
    line_button.click()
    expect(line_button).to_have_attribute("aria-pressed", "true")
    page.mouse.move(x, y)
    page.mouse.down()
    for px, py in line[1:]:
        page.mouse.move(px, py, steps=3)
    page.mouse.up()
    expect(root, "the stroke offered no suggestion").to_have_attribute(
        "data-suggestion", "0", timeout=STATE_TIMEOUT_MS
    )
    expect(root.locator('[data-testid="tabby-suggestion"]')).to_contain_text("curve")
    expect(error).to_have_text("")
    assert int(root.get_attribute("data-suggestion-faces") or "0") > 0, "no curve shadows drawn"
    expect(line_button, "the Line tool stays on after its stroke").to_have_attribute(
        "aria-pressed", "false"
    )
    page.mouse.move(0, 0)
    page.wait_for_timeout(300)
    _shot(root, tmp_path, "5-line")
    run_cell(page, 2, "offered=curve", code=STROKE_OFFERED)

    # Tab accepts it: a curve pattern in the kernel, its centres one spacing apart.
    root.locator('[data-testid="tabby-status"]').click()  # the keys to the view again
    page.keyboard.press("Tab")
    expect(root, "Tab did not accept the curve").not_to_have_attribute(
        "data-placements", "1", timeout=STATE_TIMEOUT_MS
    )
    expect(error).to_have_text("")
    run_cell(page, 2, "kind=curve all=True spaced=True default=True last=accept", code=CURVE_CHECK)

    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


# Two dots (#2, the copy, selected) and a texture of #2's own, set from Python.
LAYER_CODE = """import numpy as np
a = np.radians([-62.0, -46.0])
w.design.place(tw.Element.circle(radius=1.5), at=(15 * np.cos(a[0]), 15 * np.sin(a[0]), 0.0))
w.design.paste(at=(15 * np.cos(a[1]), 15 * np.sin(a[1]), 0.0))
w.design.texture(kind="deboss", depth=0.4, target="selection")
print(f"selected={w.design.selected.id}")"""
TEXTURES_CHECK = """d = w.design
t = [d.texture_of(i) for i in (1, 2)] + [d.texture_settings]
print(" ".join(f"{x.kind}:{x.params[{'bump': 'height', 'hole': 'depth'}.get(x.kind, 'depth')]}" for x in t))"""


def test_the_panel_shows_and_edits_the_selections_own_texture(lab: Lab, page: Page) -> None:
    """With a layer on the selection, the texture rows are that layer's, "Applies to"
    says so, an edit there goes to that layer; another placement shows its own."""
    open_notebook(lab, page, NOTEBOOK.name)
    run_all_cells(page)
    root = page.locator(ROOT)
    expect(root).to_have_attribute("data-ready", "1", timeout=READY_TIMEOUT_MS)
    kind = root.locator('[data-testid="tabby-texture-kind"]')
    amount = root.locator('[data-testid="tabby-texture-amount"]')
    target = root.locator('[data-testid="tabby-texture-target"]')
    expect(target).to_have_value("all")
    run_cell(page, 2, "selected=2", code=LAYER_CODE)
    expect(root).to_have_attribute("data-selected", "2", timeout=STATE_TIMEOUT_MS)
    expect(kind).to_have_value("deboss")
    expect(amount).to_have_value("0.4")
    expect(target).to_have_value("selection")

    # An edit of the amount goes to #2's layer; the texture of all stays.
    amount.fill("0.7")
    amount.press("Enter")
    expect(root).to_have_attribute("data-pending", "0", timeout=STATE_TIMEOUT_MS)
    run_cell(page, 2, "bump:0.6 deboss:0.7 bump:0.6", code=TEXTURES_CHECK)

    # #1 has no layer: the texture of all. Picked by hand, "selection" gives it its own.
    run_cell(page, 2, "selected=1", code='print(f"selected={w.design.select(1).id}")')
    expect(root).to_have_attribute("data-selected", "1", timeout=STATE_TIMEOUT_MS)
    expect(kind).to_have_value("bump")
    expect(amount).to_have_value("0.6")
    expect(target).to_have_value("all")
    target.select_option("selection")
    kind.select_option("hole")
    expect(root).to_have_attribute("data-pending", "0", timeout=STATE_TIMEOUT_MS)
    expect(target).to_have_value("selection")
    run_cell(page, 2, "hole:0.6 deboss:0.7 bump:0.6", code=TEXTURES_CHECK)
    expect(root.locator('[data-testid="tabby-banner"]')).to_have_text("")

    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)
