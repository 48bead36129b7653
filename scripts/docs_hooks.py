"""MkDocs hooks for the API reference (mkdocs.yml ``hooks:``).

1. A marker ``<!-- tabby-widget-help: ARGS -->`` in a page becomes a code block holding
   what ``tabby-widget ARGS`` prints. The help is taken from ``tabby_widget.cli.main``, so
   docs/cli.md never drifts from the program; a marker whose command fails (a renamed
   subcommand) fails the build.
2. ``<!-- readme-quickstart -->`` becomes the README's first Python block, the quickstart
   that tests/test_readme.py runs, so the overview page shows tested code.
3. The package's numpydoc docstrings indent a parameter's description by two spaces
   (``x : float`` then ``  Its meaning.``). numpydoc accepts any indent and griffe parses
   it correctly (it strips whatever indent the continuation has) but warns on each line,
   and the build is strict. Only that one warning, for exactly two spaces, is dropped;
   every other docstring warning (a documented parameter missing from the signature, a
   broken cross-reference) still fails the build.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import re
import shlex
from pathlib import Path
from typing import Any

MARKER = re.compile(r"<!-- tabby-widget-help: (.+?) -->")
QUICKSTART = "<!-- readme-quickstart -->"
README = Path(__file__).resolve().parents[1] / "README.md"
TWO_SPACE_INDENT = re.compile(
    r"Confusing indentation for continuation line \d+ in docstring, should be 4 spaces, not 2$"
)


def _not_two_space_indent(record: logging.LogRecord) -> bool:
    return not TWO_SPACE_INDENT.search(record.getMessage())


# mkdocstrings routes griffe's messages through this logger (griffe.patch_loggers)
logging.getLogger("mkdocs.plugins.griffe").addFilter(_not_two_space_indent)


def cli_output(args: list[str]) -> str:
    """What ``tabby-widget *args`` prints on stdout (help exits with status 0)."""
    from tabby_widget import cli

    out = io.StringIO()
    status: int | str | None
    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"  # argparse wraps to the terminal width: fix it for the page
    try:
        with contextlib.redirect_stdout(out):
            try:
                status = cli.main(args)
            except SystemExit as exc:  # argparse exits after printing help
                status = exc.code
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    if status not in (0, None):
        raise RuntimeError(f"docs: `tabby-widget {shlex.join(args)}` exited with {status}")
    return out.getvalue().rstrip()


def readme_quickstart() -> str:
    """The README's first fenced Python block, fences included."""
    m = re.search(r"```python\n.*?```", README.read_text(), flags=re.S)
    if m is None:
        raise RuntimeError("docs: README.md has no python block to show as the quickstart")
    return m.group(0)


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    """Replace the markers on a page: CLI help texts and the README's quickstart."""
    if QUICKSTART in markdown:
        markdown = markdown.replace(QUICKSTART, readme_quickstart())
    return MARKER.sub(
        lambda m: "```text\n" + cli_output(shlex.split(m.group(1))) + "\n```", markdown
    )
