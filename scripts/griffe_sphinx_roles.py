"""Griffe extension: show the Sphinx roles in the package's docstrings as code.

The docstrings name other objects the Sphinx way (``:class:`~tabby_widget.TabbyError```,
``:meth:`Surface.tangent_frame```), which Markdown would print literally. Each role
becomes an inline code span of the name it shows (the last part after a ``~``).
Loaded by mkdocs.yml (``extensions:``); the docstrings themselves are not changed.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:attr|class|data|exc|func|meth|mod|obj|const):`(~?)([^`]+)`")


def as_code(text: str) -> str:
    """Replace every Sphinx role in ``text`` by a Markdown code span."""

    def code(m: re.Match[str]) -> str:
        name = m.group(2).strip()
        if m.group(1):  # ~a.b.c shows as c
            name = name.rsplit(".", 1)[-1]
        return f"`{name}`"

    return ROLE.sub(code, text)


class SphinxRoles(griffe.Extension):
    """Rewrites each object's docstring once the package is loaded."""

    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = as_code(obj.docstring.value)
