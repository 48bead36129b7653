"""The same short smoke (show, click, Tab) in the other hosts: Notebook 7 and marimo.

JupyterLab is driven in depth by ``test_widget_browser.py``; here each host only has to
draw the view, take a click on the part as one placement, and take Tab as an accept.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from .conftest import HERE, NOTEBOOK, REPO, Lab
from .test_widget_browser import (
    DEMO_CODE,
    READY_TIMEOUT_MS,
    ROOT,
    STATE_TIMEOUT_MS,
    dismiss_kernel_picker,
    point_on_surface,
    run_all_cells,
    run_cell,
)

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def smoke(page: Page, demonstrated: int) -> None:
    """Show (a drawn frame), Tab (accept the suggestion of the demonstration), click."""
    root = page.locator(ROOT)
    expect(root, "the widget never drew its first frame").to_have_attribute(
        "data-ready", "1", timeout=READY_TIMEOUT_MS
    )
    expect(root).to_have_attribute("data-placements", str(demonstrated), timeout=STATE_TIMEOUT_MS)
    expect(root, "no suggestion reached the view").to_have_attribute(
        "data-suggestion", "0", timeout=STATE_TIMEOUT_MS
    )
    root.locator('[data-testid="tabby-status"]').click()  # focus the view, not the part
    page.keyboard.press("Tab")
    expect(root, "Tab did not accept the pattern").not_to_have_attribute(
        "data-placements", str(demonstrated), timeout=60_000
    )
    accepted = int(root.get_attribute("data-placements") or "0")
    assert accepted > demonstrated
    x, y = point_on_surface(page, root, root.locator('[data-testid="tabby-canvas"]'))
    page.keyboard.press("Escape")  # nothing selected: a click places (or selects)
    page.mouse.click(x, y)
    expect(root.locator('[data-testid="tabby-banner"]')).to_have_text("")
    expect(root, "the click came back as nothing").to_have_attribute(
        "data-pending", "0", timeout=STATE_TIMEOUT_MS
    )


def test_notebook_7(lab: Lab, page: Page) -> None:
    lab.start_kernel(NOTEBOOK.name)
    page.goto(f"{lab.url}/notebooks/{NOTEBOOK.name}?token={lab.token}&reset={uuid.uuid4().hex}")
    page.locator(".jp-Notebook").wait_for(timeout=60_000)
    dismiss_kernel_picker(page)
    run_all_cells(page)
    expect(page.locator(ROOT)).to_have_attribute("data-ready", "1", timeout=READY_TIMEOUT_MS)
    run_cell(page, 2, "placements=3", code=DEMO_CODE)
    smoke(page, 3)
    errors = [line for line in lab.console if line.startswith("[pageerror]")]
    assert not errors, "\n".join(errors)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def marimo_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    port = _free_port()
    log = tmp_path_factory.mktemp("marimo") / "marimo.log"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    cmd = [sys.executable, "-m", "marimo", "run", str(HERE / "marimo_app.py"), "--headless",
           "--no-token", "--host", "127.0.0.1", "--port", str(port)]  # fmt: skip
    with log.open("wb") as out:
        process = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(url, timeout=2):
                    break
            except OSError:
                if process.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"marimo did not start:\n{Path(log).read_text()[-4000:]}")
                time.sleep(0.3)
        yield url
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()


def test_marimo(browser: object, marimo_url: str) -> None:
    context = browser.new_context(viewport={"width": 1280, "height": 1000})  # type: ignore[attr-defined]
    page = context.new_page()
    console: list[str] = []
    page.on("pageerror", lambda err: console.append(str(err)))
    try:
        page.goto(marimo_url)
        smoke(page, 3)
        assert not console, "\n".join(console)
    finally:
        context.close()
