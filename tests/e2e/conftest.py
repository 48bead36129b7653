"""A real JupyterLab and a headless Chromium for the end-to-end widget tests.

The server runs on a free loopback port with a random token, in a temporary root holding a
copy of the test notebook, with its own config, data, runtime and IPython directories (so
no user workspace or setting leaks in) while the venv's kernel spec and lab extensions
stay available (they live under ``sys.prefix``). The server log, and the browser console,
are attached to the report of a failing test.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).parent
REPO = HERE.parent.parent
NOTEBOOK = HERE / "widget_e2e.ipynb"
CHROMIUM = Path(os.environ.get("TABBY_CHROMIUM", "/usr/bin/chromium"))
CHROMIUM_ARGS = [
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
SERVER_START_TIMEOUT = 60.0


@dataclass
class Lab:
    url: str
    token: str
    root: Path
    log_path: Path
    process: subprocess.Popen[bytes]
    console: list[str] = field(default_factory=list)

    def notebook_url(self, name: str, workspace: str) -> str:
        return f"{self.url}/lab/workspaces/{workspace}/tree/{name}?reset&token={self.token}"

    def api(self, method: str, path: str, body: Any = None) -> Any:
        """Call the server's REST API; returns the decoded JSON answer."""
        request = urllib.request.Request(
            f"{self.url}{path}",
            method=method,
            data=None if body is None else json.dumps(body).encode(),
            headers={"Authorization": f"token {self.token}", "Content-Type": "application/json"},
        )
        with urllib.request.urlopen(request, timeout=30) as response:
            text = response.read()
        return json.loads(text) if text else None

    def start_kernel(self, notebook: str) -> str:
        """Start the notebook's kernel before the page opens (no kernel picker, less waiting)."""
        session = self.api(
            "POST",
            "/api/sessions",
            {"path": notebook, "name": notebook, "type": "notebook", "kernel": {"name": "python3"}},
        )
        return str(session["kernel"]["id"])

    def log(self, tail: int = 20_000) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-tail:]
        except OSError as exc:
            return f"(no server log: {exc})"


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _write_settings(config_dir: Path) -> None:
    """Quiet JupyterLab: no news or update checks (no network), no pop-ups in the way."""
    (config_dir / "jupyter_server_config.json").write_text(
        json.dumps(
            {
                "LabApp": {
                    "news_url": None,
                    "check_for_updates_class": "jupyterlab.NeverCheckForUpdate",
                    "extension_manager": "readonly",
                },
            }
        )
    )
    settings = config_dir / "lab" / "user-settings" / "@jupyterlab"
    notification = settings / "apputils-extension" / "notification.jupyterlab-settings"
    notification.parent.mkdir(parents=True, exist_ok=True)
    notification.write_text(json.dumps({"fetchNews": "false", "checkForUpdates": False}))


@pytest.fixture(scope="session")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Lab]:
    bundle = REPO / "tabby_widget" / "static" / "widget.js"
    if not bundle.is_file():
        pytest.fail(f"{bundle} is missing: run `make setup` (or `cd js && npm run build`)")
    base = tmp_path_factory.mktemp("lab")
    root = base / "root"
    root.mkdir()
    shutil.copy(NOTEBOOK, root / NOTEBOOK.name)
    dirs = {name: base / name for name in ("config", "data", "runtime", "ipython")}
    for d in dirs.values():
        d.mkdir()
    _write_settings(dirs["config"])

    env = dict(os.environ)
    env.update(
        JUPYTER_CONFIG_DIR=str(dirs["config"]),
        JUPYTER_DATA_DIR=str(dirs["data"]),
        JUPYTER_RUNTIME_DIR=str(dirs["runtime"]),
        IPYTHONDIR=str(dirs["ipython"]),
        JUPYTER_PLATFORM_DIRS="1",
        PYTHONPATH=os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p),
        PYDEVD_DISABLE_FILE_VALIDATION="1",
    )
    env.pop("ANYWIDGET_HMR", None)
    token = secrets.token_hex(16)
    port = _free_port()
    log_path = base / "server.log"
    cmd = [
        sys.executable,
        "-m",
        "jupyterlab",
        "--no-browser",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.root_dir={root}",
        "--ServerApp.terminals_enabled=False",
    ]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # CI and containers run as root
    with log_path.open("wb") as log_file:
        process = subprocess.Popen(
            cmd, stdout=log_file, stderr=subprocess.STDOUT, env=env, cwd=root
        )
    server = Lab(f"http://127.0.0.1:{port}", token, root, log_path, process)
    try:
        _wait_for_status(server)
        yield server
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)


def _wait_for_status(server: Lab) -> None:
    deadline = time.monotonic() + SERVER_START_TIMEOUT
    request = urllib.request.Request(
        f"{server.url}/api/status", headers={"Authorization": f"token {server.token}"}
    )
    last = "no answer yet"
    while time.monotonic() < deadline:
        if server.process.poll() is not None:
            pytest.fail(
                f"jupyter lab exited with code {server.process.returncode}:\n{server.log()}"
            )
        try:
            with urllib.request.urlopen(request, timeout=2) as response:
                if response.status == 200:
                    return
        except (urllib.error.URLError, OSError) as exc:
            last = str(exc)
        time.sleep(0.25)
    pytest.fail(
        f"jupyter lab did not answer /api/status within {SERVER_START_TIMEOUT:.0f} s "
        f"({last}):\n{server.log()}"
    )


@pytest.fixture(scope="session")
def browser(lab: Lab) -> Iterator[Any]:
    if not CHROMIUM.is_file():
        pytest.fail(f"no Chromium at {CHROMIUM} (install Debian's chromium, or set TABBY_CHROMIUM)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            yield browser
        finally:
            browser.close()


@pytest.fixture
def page(browser: Any, lab: Lab) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1280, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(30_000)
    page.on("console", lambda msg: lab.console.append(f"[{msg.type}] {msg.text}"))
    page.on("pageerror", lambda err: lab.console.append(_page_error(err)))
    try:
        yield page
    finally:
        context.close()


#: Where a page error's top stack frame may be without failing a test: the host's own
#: bundles, not the view. Notebook 7.7's lab extension (installed with `notebook`) throws
#: "Cannot read properties of undefined (reading 'schema')" while JupyterLab loads here.
HOST_BUNDLES = ("/static/notebook/", "/lab/extensions/@jupyter-notebook/")


def _page_error(err: Any) -> str:
    """``[pageerror] message`` (or ``[host pageerror]`` for one thrown in HOST_BUNDLES)."""
    frames = [ln.strip() for ln in (err.stack or "").splitlines() if ln.strip().startswith("at ")]
    top = frames[0] if frames else ""
    kind = "host pageerror" if any(b in top for b in HOST_BUNDLES) else "pageerror"
    return f"[{kind}] {err.message} {top}".rstrip()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    if report.when == "call" and report.failed:
        server = getattr(item, "funcargs", {}).get("lab")
        if isinstance(server, Lab):
            report.sections.append(("jupyter server log (tail)", server.log()))
            report.sections.append(("browser console", "\n".join(server.console[-200:])))
    return report
