"""The package as a lab adopts it: licence, version, types, dependencies, CLI, API docs.

Everything here reads the project's own files (pyproject.toml, the package's sources) and
the installed metadata, so a change that breaks packaging fails the ordinary test run.
"""

from __future__ import annotations

import ast
import functools
import importlib.metadata as md
import platform
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

import tabby_widget as tw

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "tabby_widget"
DIST = "tabby-widget"
STALE = "the installed metadata is older than pyproject.toml: run `make setup` (or pip install -e '.[dev]')"

#: Declared runtime dependencies the package never imports itself: a library we call
#: imports them, and we declare them so that code path is always there.
INDIRECT = {
    "rtree": "trimesh's spatial index: closest-point and containment queries",
    "embreex": "trimesh's fast, robust ray engine, used by Surface's raycasts",
    "networkx": "trimesh.repair (fix_normals, fill_holes) and trimesh's 3MF loader",
    "lxml": "trimesh's 3MF loader",
    "ipywidgets": "anywidget.AnyWidget's base; the view needs ipywidgets 8's comm protocol",
    "xxhash": "trimesh's cache hashes (blake2b without it: 0.29 vs 0.06 s at 1M faces)",
}


@pytest.fixture(scope="module")
def pyproject() -> dict[str, Any]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def dist_name(requirement: str) -> str:
    """The normalised distribution name of a requirement string (PEP 503)."""
    m = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", requirement)
    assert m, f"unreadable requirement {requirement!r}"
    return re.sub(r"[-_.]+", "-", m.group(1)).lower()


def imported_modules() -> dict[str, set[str]]:
    """Top-level names of every absolute import in the package -> the files importing them."""
    found: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                found.setdefault(name.split(".")[0], set()).add(path.name)
    return found


@functools.cache
def providers() -> dict[str, list[str]]:
    """Installed top-level module -> the distributions providing it (a slow scan: once)."""
    return dict(md.packages_distributions())


def distributions_of(module: str) -> set[str]:
    """Normalised distributions that provide top-level ``module`` (its own name if unknown)."""
    dists = providers().get(module) or [module]
    return {dist_name(d) for d in dists}


# -- licence ------------------------------------------------------------------------------


def test_licence_file_is_bsd3_and_named_in_metadata(pyproject: dict[str, Any]) -> None:
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert "Copyright (c) 2026, the tabby_widget authors" in text
    assert "Neither the name of the copyright holder" in text  # clause 3 is there
    project = pyproject["project"]
    assert project["license"] == "BSD-3-Clause"  # an SPDX expression (PEP 639)
    assert project["license-files"] == ["LICENSE"]
    # the hatchling that writes PEP 639's final fields (License-Expression, License-File)
    assert any(
        re.fullmatch(r"hatchling>=1\.(2[7-9]|[3-9]\d).*", r)
        for r in pyproject["build-system"]["requires"]
    )
    meta = md.metadata(DIST)
    assert meta["License-Expression"] == "BSD-3-Clause", STALE
    assert "LICENSE" in (meta.get_all("License-File") or []), STALE
    assert not [c for c in meta.get_all("Classifier") or [] if c.startswith("License ::")], (
        "PEP 639: no licence classifiers next to a License-Expression"
    )


# -- version ------------------------------------------------------------------------------


def test_version_has_one_source(pyproject: dict[str, Any]) -> None:
    assert tw.__version__ == md.version(DIST) == pyproject["project"]["version"], STALE
    init = ast.parse((PACKAGE / "__init__.py").read_text())
    literals = [
        node
        for node in ast.walk(init)
        if isinstance(node, ast.Assign)
        and any(isinstance(t, ast.Name) and t.id == "__version__" for t in node.targets)
        and isinstance(node.value, ast.Constant)
        and node.value.value == pyproject["project"]["version"]
    ]
    assert not literals, "__init__.py must read the version from the metadata, not repeat it"


def test_version_of_an_uninstalled_checkout() -> None:
    """Without installed metadata (a bare checkout on sys.path) the import still works."""
    code = (
        "import importlib.metadata as md\n"
        "def missing(name):\n"
        "    raise md.PackageNotFoundError(name)\n"
        "md.version = missing\n"
        "import tabby_widget\n"
        "print(tabby_widget.__version__)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "0+unknown"


# -- types --------------------------------------------------------------------------------


def test_py_typed_is_shipped(pyproject: dict[str, Any]) -> None:
    assert (PACKAGE / "py.typed").is_file()
    wheel = pyproject["tool"]["hatch"]["build"]["targets"]["wheel"]
    assert wheel["packages"] == ["tabby_widget"]  # the whole package folder goes in the wheel
    assert not any("typed" in pattern for pattern in wheel.get("exclude", []))
    # hatchling leaves out what git ignores: py.typed must be a tracked, unignored file
    ignored = subprocess.run(
        ["git", "check-ignore", "-q", "tabby_widget/py.typed"], cwd=ROOT, check=False
    )
    assert ignored.returncode == 1, "tabby_widget/py.typed is git-ignored: it would not ship"
    assert "Typing :: Typed" in pyproject["project"]["classifiers"]


def test_mypy_checks_the_package_strictly_enough(pyproject: dict[str, Any]) -> None:
    mypy = pyproject["tool"]["mypy"]
    assert mypy["python_version"] == pyproject["project"]["requires-python"].lstrip(">=")
    assert mypy["check_untyped_defs"] is True and mypy["warn_unused_ignores"] is True
    assert "ignore_missing_imports" not in mypy, "list untyped modules one by one instead"
    (override,) = [o for o in mypy["overrides"] if o.get("ignore_missing_imports")]
    assert "tabby_widget" not in " ".join(override["module"])
    makefile = (ROOT / "Makefile").read_text()
    lint = makefile.split("\nlint:", 1)[1].split("\n\n", 1)[0]
    assert "mypy" in lint and "ruff check" in lint  # make test runs lint before pytest


# -- dependencies -------------------------------------------------------------------------


def test_every_import_is_a_declared_dependency(pyproject: dict[str, Any]) -> None:
    project = pyproject["project"]
    declared = {dist_name(r) for r in project["dependencies"]}
    for extra in project["optional-dependencies"].values():
        declared |= {dist_name(r) for r in extra}
    undeclared = {
        module: sorted(files)
        for module, files in imported_modules().items()
        if module not in sys.stdlib_module_names
        and module != "tabby_widget"
        and not distributions_of(module) & declared
    }
    assert not undeclared, f"imported but not declared in pyproject.toml: {undeclared}"


def test_every_runtime_dependency_is_used(pyproject: dict[str, Any]) -> None:
    runtime = {dist_name(r) for r in pyproject["project"]["dependencies"]}
    imported: set[str] = set()
    for module in imported_modules():
        if module not in sys.stdlib_module_names:
            imported |= distributions_of(module)
    unused = runtime - imported - set(INDIRECT)
    assert not unused, f"declared but never imported (make it an extra, or drop it): {unused}"
    # the allow-list only names real runtime dependencies, each installed here
    assert set(INDIRECT) <= runtime
    for dist in INDIRECT:
        if dist == "embreex" and platform.machine() != "x86_64":
            continue  # declared for x86_64 only
        md.distribution(dist)


def test_heavy_parts_are_extras(pyproject: dict[str, Any]) -> None:
    project = pyproject["project"]
    runtime = {dist_name(r) for r in project["dependencies"]}
    extras = {k: {dist_name(r) for r in v} for k, v in project["optional-dependencies"].items()}
    for heavy in ("ipycanvas", "pythreejs", "dask", "distributed", "playwright", "jupyterlab"):
        assert heavy not in runtime, f"{heavy} is a runtime dependency"
    assert "ipycanvas" in extras["sketch"]
    assert "pythreejs" in extras["pythreejs"]
    assert "dask" in extras["dask"]
    assert "playwright" in extras["test"]
    dev = " ".join(project["optional-dependencies"]["dev"])
    for extra in ("sketch", "pythreejs", "dask", "test", "docs", "lab"):
        assert re.search(rf"tabby-widget\[[^\]]*\b{extra}\b", dev), f"dev lacks [{extra}]"
    assert {"mypy", "ruff"} <= extras["dev"]


def required_closure(dists: set[str]) -> set[str]:
    """``dists`` and everything they require (any marker but an extra), as installed."""
    seen: set[str] = set()
    todo = list(dists)
    while todo:
        dist = todo.pop()
        if dist in seen:
            continue
        seen.add(dist)
        try:
            requires = md.requires(dist) or []
        except md.PackageNotFoundError:
            continue  # e.g. embreex off x86_64
        todo += [dist_name(r) for r in requires if "extra ==" not in r]
    return seen


def test_import_works_without_any_extra(pyproject: dict[str, Any]) -> None:
    """``import tabby_widget`` (and the widget class) needs nothing that only an extra brings."""
    project = pyproject["project"]
    optional = {
        dist_name(r)
        for reqs in project["optional-dependencies"].values()
        for r in reqs
        if dist_name(r) != DIST
    }
    only_extras = optional - required_closure({dist_name(r) for r in project["dependencies"]})
    blocked = sorted(
        module
        for module, dists in providers().items()
        if {dist_name(d) for d in dists} <= only_extras
        and module.isidentifier()
        and module not in sys.stdlib_module_names
    )
    assert {"ipycanvas", "playwright", "mkdocs"} <= set(blocked)
    code = (
        "import sys\n"
        f"for name in {blocked!r}:\n"
        "    sys.modules[name] = None  # importing it now raises ImportError\n"
        "import tabby_widget as tw\n"
        "tw.TabbyWidget\n"
        "print(len(tw.samples.names()))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == len(tw.samples.names())


# -- command line -------------------------------------------------------------------------


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    script = Path(sys.executable).parent / "tabby-widget"
    assert script.is_file(), f"the tabby-widget entry point is not installed: {STALE}"
    return subprocess.run(
        [str(script), *args], capture_output=True, text=True, timeout=60, check=False
    )


def test_cli_help_describes_the_program() -> None:
    out = cli("--help")
    assert out.returncode == 0, out.stderr
    paragraphs = out.stdout.split("\n\n")
    assert paragraphs[0].startswith("usage: tabby-widget")
    description = paragraphs[1].strip()
    assert not description.startswith(("positional arguments", "options", "{")), (
        "tabby-widget --help prints no description"
    )
    assert len(description.split()) >= 3


def test_cli_version() -> None:
    out = cli("--version")
    assert out.returncode == 0, out.stderr
    assert tw.__version__ in out.stdout.split()


# -- API reference ------------------------------------------------------------------------


def test_api_reference_builds_strictly(tmp_path: Path) -> None:
    """mkdocs + mkdocstrings render every docstring; any warning fails (strict)."""
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    seconds = time.perf_counter() - start
    assert out.returncode == 0, out.stderr[-4000:]
    assert "WARNING" not in out.stderr, out.stderr[-4000:]
    api = (tmp_path / "api.html").read_text()
    for name in (
        "Design",
        "Design.place",
        "Design.build",
        "Surface",
        "Element",
        "Pattern",
        "Region",
        "Suggestion",
        "TabbyWidget",
        "Limits",
        "errors.TabbyError",
        "errors.MeshError",
        "io.write_solid",
        "io.read_mesh",
        "samples.get",
    ):
        assert f'id="tabby_widget.{name}"' in api, f"the API reference lacks tabby_widget.{name}"
    assert ":class:`" not in api and ":meth:`" not in api  # Sphinx roles rendered as code
    assert "usage: tabby-widget build" in (tmp_path / "cli.html").read_text()
    index = (tmp_path / "index.html").read_text()
    assert "readme-quickstart" not in index and "surface.exp_map" in index  # README's block
    assert seconds < 30, f"the docs build took {seconds:.1f} s"


def test_the_notebook_kernel_runs_without_numpys_huge_page_advice() -> None:
    """``make setup`` installs the venv's kernel with ``NUMPY_MADVISE_HUGEPAGE=0`` (see
    the Makefile: huge-page faults cost a second of a 1M-face part's precompute)."""
    import json

    spec = Path(sys.prefix) / "share" / "jupyter" / "kernels" / "python3" / "kernel.json"
    makefile = ROOT / "Makefile"
    assert "--env NUMPY_MADVISE_HUGEPAGE 0" in makefile.read_text()
    if not spec.is_file():
        pytest.skip("no kernel installed in this environment (not set up by make)")
    assert json.loads(spec.read_text()).get("env", {}).get("NUMPY_MADVISE_HUGEPAGE") == "0"
