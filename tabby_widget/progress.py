"""Progress reports of long work (build, export), and where they go.

The long loops call :func:`step` at coarse points (a batch of prisms, before and after
the boolean, the float32 snap, encode, check, write): a few dozen calls per build. A
report is ``(stage, done, total)``: ``stage`` names the step in the designer's words,
``done`` of ``total`` units of it are finished.

Where reports go:

- ``with progress.report(callback):`` sends them to ``callback(stage, done, total)`` in
  this thread (and this context). A callback may raise to stop the work: the
  exception (``KeyboardInterrupt``, a :class:`~tabby_widget.BuildError`) comes out of
  the build or export, which leaves the design unchanged and writes no file. That is
  how a Cancel button works.
- Otherwise, headless, a ``tqdm`` bar on stderr, shown only once a piece of work
  (:func:`task`) has run for more than :data:`DELAY` seconds, so quick builds stay
  silent. :func:`disable` (or the environment variable ``TABBY_PROGRESS=0``) silences
  it; :func:`enable` brings it back.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

#: A receiver of reports: ``callback(stage, done, total)``.
Callback = Callable[[str, int, int], None]

#: Seconds a task runs before the headless bar appears.
DELAY = 1.0

_callback: contextvars.ContextVar[Callback | None] = contextvars.ContextVar(
    "tabby_progress_callback", default=None
)
_bar: contextvars.ContextVar[_Bar | None] = contextvars.ContextVar(
    "tabby_progress_bar", default=None
)


def _from_env(value: str | None) -> bool:
    """Whether ``TABBY_PROGRESS=value`` leaves the bar on (unset: on)."""
    return (value or "1").strip().lower() not in {"0", "false", "no", "off"}


_enabled = _from_env(os.environ.get("TABBY_PROGRESS"))


def enable() -> None:
    """Show the headless progress bar on long work (the default)."""
    global _enabled
    _enabled = True


def disable() -> None:
    """Never show the headless progress bar (reports to :func:`report` callbacks still go)."""
    global _enabled
    _enabled = False


def enabled() -> bool:
    """Whether the headless bar may be shown."""
    return _enabled


@contextlib.contextmanager
def report(callback: Callback | None) -> Iterator[None]:
    """Send the reports of the work done inside to ``callback`` (None: back to the default).

    Examples
    --------
    >>> seen = []
    >>> with report(lambda stage, done, total: seen.append(stage)):
    ...     step("prisms", 1, 2)
    >>> seen
    ['prisms']
    """
    token = _callback.set(callback)
    try:
        yield
    finally:
        _callback.reset(token)


@contextlib.contextmanager
def task(name: str) -> Iterator[None]:
    """One piece of long work (``"build"``, ``"export"``): the span of one headless bar.

    Nested tasks share the outer one's bar. The bar is closed when the task ends, however
    it ends.
    """
    if _bar.get() is not None or _callback.get() is not None:
        yield
        return
    bar = _Bar(name)
    token = _bar.set(bar)
    try:
        yield
    finally:
        _bar.reset(token)
        bar.close()


def step(stage: str, done: int, total: int) -> None:
    """Report that ``done`` of ``total`` units of ``stage`` are finished.

    Cheap when nobody listens. Whatever the callback raises propagates (to stop the work).
    """
    callback = _callback.get()
    if callback is not None:
        callback(stage, int(done), int(total))
        return
    bar = _bar.get()
    if bar is not None and _enabled:
        bar.update(stage, int(done), int(total))


def batches(total: int, count: int = 20) -> int:
    """The number of units between two reports so that ``total`` gives about ``count``."""
    return max(1, -(-int(total) // count))


class _Bar:
    """A tqdm bar that appears only after :data:`DELAY` seconds of its task."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.start = time.monotonic()
        self.bar: Any = None
        self.stage = ""

    def update(self, stage: str, done: int, total: int) -> None:
        if self.bar is None:
            if time.monotonic() - self.start < DELAY:
                return
            from tqdm import tqdm

            self.bar = tqdm(
                desc=f"{self.name}: {stage}",
                total=total,
                initial=done,
                file=sys.stderr,
                leave=False,
                dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {n}/{total}",
            )
            self.stage = stage
        if stage != self.stage:
            self.stage = stage
            self.bar.set_description(f"{self.name}: {stage}", refresh=False)
        self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


__all__ = ["DELAY", "Callback", "batches", "disable", "enable", "enabled", "report", "step", "task"]
