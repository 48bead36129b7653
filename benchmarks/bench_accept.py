"""Benchmark: what the view waits for after a demonstration, on ~900 elements.

The quickstart grip with a 2.5 mm grid of 0.8 mm dots (874 elements; the 100k-face grip
too): ``suggestion_shadow(0)`` (the suggestion drawn before it is accepted), ``accept()``
and ``update_pattern(spacing=2.6)`` (a spacing slider), each on a fresh design, best and
median of ``--reps`` runs, wall and CPU seconds (the machine may be shared: CPU time is the
steadier number).

Before the steps, the part is warmed up as the view does when it shows it
(``regions.warm``: done long before a designer has demonstrated three times);
``--cold`` skips that, as a headless script does (its first pattern step then builds what
it reads: walk tables, corner normals).

``--ab TREE`` measures another checkout (e.g. main's) the same way in a subprocess with
``PYTHONPATH=TREE``, alternating with this one, and prints both with their ratio.

    python benchmarks/bench_accept.py [--smoke] [--reps N] [--ab /path/to/other/tree] [--cold]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

import tabby_widget as tw
from tabby_widget import regions

STEPS = ("shadow", "accept", "update")
#: ``--cold``: skip the view's warm-up (a script's first pattern then builds what it reads)
COLD = False
CASES = {"grip 25k": 1.0, "grip 100k": 0.5}
SMOKE = {"grip 6k": 2.0}


def demonstrated(surface: tw.Surface) -> tw.Design:
    """A fresh design with the 2.5 mm grid demonstrated (place, paste right, paste below)."""
    design = tw.Design(surface)
    first = design.place(tw.Element.circle(radius=0.8), at=(15.0, 0.0, 0.0))
    x, y, _ = surface.tangent_frame(first.at)
    right, below = surface.exp_map(first.at, x, y, np.array([[2.5, 0.0], [0.0, -2.5]]))[0]
    design.paste(at=right)
    design.paste(at=below)
    assert design.suggestions, "no suggestion"
    return design


def timed(runs: dict[str, Any], step: str, fn: Callable[[], Any]) -> Any:
    """``fn()``, its (wall, CPU) seconds appended to ``runs[step]``."""
    wall, cpu = time.perf_counter(), time.process_time()
    value = fn()
    runs[step].append((time.perf_counter() - wall, time.process_time() - cpu))
    return value


def measure(cases: dict[str, float], reps: int) -> dict[str, Any]:
    """``{case: {step: [(wall, cpu), ...], "n": elements}}`` of this process's tabby_widget."""
    out: dict[str, Any] = {}
    for name, resolution in cases.items():
        surface = tw.Surface(tw.samples.cylinder_grip(resolution=resolution))
        if not COLD:
            # what the view starts when it shows the part, done long before a designer
            # has demonstrated three times (0.6 s at 100k faces): the region precompute,
            # the closest-point tree, the corner normals, the walk's tables
            regions.warm(surface).join()
        runs: dict[str, Any] = {step: [] for step in STEPS}
        for _ in range(reps):
            shown = demonstrated(surface)
            timed(runs, "shadow", partial(shown.suggestion_shadow, 0))
            design = demonstrated(surface)
            runs["n"] = len(timed(runs, "accept", design.accept))
            timed(runs, "update", partial(design.update_pattern, spacing=2.6))
        out[name] = runs
    return out


def other_tree(tree: str, cases: dict[str, float], reps: int) -> dict[str, Any]:
    """:func:`measure` run with ``PYTHONPATH=tree`` (another checkout's tabby_widget)."""
    env = {**os.environ, "PYTHONPATH": tree}
    args = [sys.executable, __file__, "--json", "--reps", str(reps), *(["--cold"] if COLD else [])]
    if cases is SMOKE:
        args.append("--smoke")
    res = subprocess.run(args, env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="one coarse case, one run")
    ap.add_argument("--reps", type=int, default=3, help="runs of each step (default 3)")
    ap.add_argument("--ab", metavar="TREE", help="also measure the checkout at TREE")
    ap.add_argument(
        "--cold", action="store_true", help="without the view's warm-up (a headless script)"
    )
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    global COLD
    COLD = args.cold
    tw.progress.disable()
    cases = SMOKE if args.smoke else CASES
    reps = 1 if args.smoke else args.reps
    if args.json:
        print(json.dumps(measure(cases, reps)))
        return
    here: dict[str, Any] = {c: {s: [] for s in STEPS} for c in cases}
    there: dict[str, Any] = {c: {s: [] for s in STEPS} for c in cases}
    for _ in range(reps if args.ab else 1):  # alternate, so both see the same machine
        for into, got in (
            (here, measure(cases, 1 if args.ab else reps)),
            *([(there, other_tree(args.ab, cases, 1))] if args.ab else []),
        ):
            for c in cases:
                for s in STEPS:
                    into[c][s] += got[c][s]
                into[c]["n"] = got[c]["n"]
    tree = Path(tw.__file__).resolve().parents[1]
    print(f"seconds ({reps} runs each; median / best; wall and CPU) of {tree}")
    cols = "  wall med  wall min   cpu med   cpu min"
    header = f"{'case':<11} {'elems':>5} {'step':<7}{cols}"
    if args.ab:
        header += f" | {'vs ' + args.ab}: cpu med  ratio"
    print(header)
    print("-" * len(header))
    for c in cases:
        for s in STEPS:
            wall = [w for w, _ in here[c][s]]
            cpu = [p for _, p in here[c][s]]
            row = (
                f"{c:<11} {here[c]['n']:>5} {s:<7}{statistics.median(wall):>10.3f}"
                f"{min(wall):>10.3f}{statistics.median(cpu):>10.3f}{min(cpu):>10.3f}"
            )
            if args.ab:
                base = statistics.median(p for _, p in there[c][s])
                row += f" | {base:>{len(args.ab) + 12}.3f} {base / statistics.median(cpu):>6.2f}"
            print(row)


if __name__ == "__main__":
    main()
