"""First placement on a large part: per stage wall time and peak memory, 100k and 1M faces.

Each row runs in a fresh child process (so its peak RSS, ``resource.getrusage``, is its
own) on ``samples.cylinder_grip`` at the resolution that gives about the row's face count,
and drops a 2 mm circle on a generic point of the outer wall (inside a face, not on a
vertex: rays from a vertex are handed to potpourri3d, which a real drop rarely meets).

Three paths, all from ``tw.Surface(mesh)`` of a generated mesh:

``headless``
    ``Surface(mesh)``, ``Design(surface)``, ``design.place(...)``: the cold first
    placement pays for every precompute it needs (region features, closest-point tree,
    corner normals, the geodesic walk's tables).
``view``
    what a designer sees: ``Surface(mesh)``, then ``TabbyWidget(Design(surface))`` (the
    view appears: ``shown``; the widget starts ``regions.warm`` and sends the hover labels
    when they are built), the warm-up's end (``warm``: every piece, those built after a
    first drop included: labels, closest-point tree, all of the walk's tables), and the
    drop once it is done (``place``: what the designer waits after the warm-up, which
    must be near nothing).
``eager``
    the same, but the drop comes as soon as the view appears (``place``: the longest a
    first drop waits; ``total``: from the mesh to that first placement, end to end: what
    issue 9's "under 5 s" is measured on).

On the view paths the drop is what the view sends: the picked point with its face (the
view raycasts its own copy of the mesh), made a surface point as the widget does, so no
closest-point query is needed; headless ``place`` snaps a 3D point.

Columns (wall seconds unless named): ``surface`` (``tw.Surface``: repair and checks),
``place`` (the first ``place``), ``warm`` (the background warm-up, view path), ``total``
(surface to the first placement returning), ``cpu`` (process CPU seconds of the same
span), ``RSS GB`` (peak resident memory of the child, mesh generation included),
``shown`` (view path: the widget's construction, i.e. how long until the view can appear).

``--warm-threads 1|2`` sets ``regions.WARM_THREADS`` in the children (trees that have it):
the warm-up in one thread, or the region precompute and the Surface's caches in two.

``--kernel-env`` runs the children with the environment of the notebook kernel that
``make setup`` installs: numpy's huge-page advice off (``NUMPY_MADVISE_HUGEPAGE=0``; see
the Makefile). Without it they inherit this process's environment.

``--ab TREE`` runs every row twice, alternating this tree's ``tabby_widget`` with TREE's
(e.g. ``/work/main``), ``--repeat`` times each, and keeps the fastest of each timing and
the smallest peak; a ratio line (this tree / TREE) follows each size. The machine is
shared: the fastest of a few runs, alternated in one go, is what the ratios compare.

    python benchmarks/bench_large.py [--smoke] [--sizes 100k,1M] [--paths headless,view,eager]
        [--ab /work/main] [--repeat 2] [--warm-threads 2] [--kernel-env]

``--smoke`` (what CI runs, never as a pass/fail timing) takes a few seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIZES = {"20k": 20_000, "100k": 100_000, "1M": 1_000_000}
#: faces of the grip at resolution 0.5 mm; the count goes as 1 / resolution**2
_FACES_AT_HALF_MM = 98_992
PATHS = ("headless", "view", "eager")
OPTIONAL_PATHS: tuple[str, ...] = ()


def resolution(faces: int) -> float:
    """The grip's resolution (mm) that gives about ``faces`` triangles."""
    return 0.5 * math.sqrt(_FACES_AT_HALF_MM / faces)


def child(size: str, path: str, threads: int = 0) -> dict[str, float]:
    """One measurement, in this (fresh) process; ``tabby_widget`` from ``sys.path``.

    ``threads`` (1, 2; 0: the tree's default) is the warm-up's ``regions.WARM_THREADS``.
    """
    import resource
    import time

    import numpy as np

    import tabby_widget as tw
    from tabby_widget import regions

    if threads and hasattr(regions, "WARM_THREADS"):
        regions.WARM_THREADS = threads
    mesh = tw.samples.cylinder_grip(resolution=resolution(SIZES[size]))
    wall, cpu = time.perf_counter, time.process_time
    w0, c0 = wall(), cpu()
    surface = tw.Surface(mesh)
    w1 = wall()
    out: dict[str, float] = {"faces": float(len(surface.faces)), "surface": w1 - w0}
    face = int(np.argmax(surface.face_normals[:, 0]))  # on the outer wall, facing +x
    at = tuple(np.array([0.2, 0.3, 0.5]) @ surface.vertices[surface.faces[face]])
    design = tw.Design(surface)
    if path in ("view", "eager"):
        from tabby_widget.widget import TabbyWidget

        widget = TabbyWidget(design)
        out["shown"] = wall() - w1
        warm = getattr(widget, "_warm", None)
        if path == "view":
            # trees before the widget kept its warm-up thread: wait for the same pieces
            (warm if warm is not None else regions.warm(surface)).join()
            out["warm"] = wall() - w1
    if path in ("view", "eager"):
        # what a drop from the view hands over: the picked point and its face (the view
        # raycasts its own copy of the mesh), so no closest-point query is needed
        picked = widget._surface_point(np.asarray(at), face)
    w2 = wall()
    design.place(tw.Element.circle(radius=2.0), at=picked if path != "headless" else at)
    w3 = wall()
    out["place"] = w3 - w2
    out["total"] = w3 - w0
    out["cpu"] = cpu() - c0
    out["rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # GB (Linux: KiB)
    out["region"] = float(len(design.region.faces)) if design.region is not None else 0.0
    return out


def run(
    size: str, path: str, tree: Path, threads: int = 0, kernel: bool = False
) -> dict[str, float]:
    """``child(size, path, threads)`` in a fresh process importing ``tabby_widget`` from
    ``tree``; ``kernel``: with the environment of the notebook kernel ``make setup``
    installs (numpy's huge-page advice off, ``NUMPY_MADVISE_HUGEPAGE=0``)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    if kernel:
        env["NUMPY_MADVISE_HUGEPAGE"] = "0"
    proc = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--child", size, path, str(threads)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"the {size} {path} run under {tree} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def best(runs: list[dict[str, float]]) -> dict[str, float]:
    """The fastest of each timing (and the smallest peak) over repeated runs."""
    return {k: min(r[k] for r in runs) for k in runs[0]}


HEADER = (
    f"{'size':>5} {'faces':>9} {'path':>8} {'tree':>6} {'surface':>8} {'warm':>7} "
    f"{'place':>8} {'total':>7} {'cpu':>7} {'RSS GB':>7} {'shown':>7}"
)


def row(size: str, path: str, tree: str, r: dict[str, float]) -> str:
    warm = f"{r['warm']:7.2f}" if "warm" in r else f"{'-':>7}"
    place = f"{r['place'] * 1e3:6.0f}ms"
    shown = f"{r['shown']:7.2f}" if "shown" in r else f"{'-':>7}"
    return (
        f"{size:>5} {int(r['faces']):>9,} {path:>8} {tree:>6} {r['surface']:8.2f} {warm} "
        f"{place:>8} {r['total']:7.2f} {r['cpu']:7.2f} {r['rss']:7.2f} {shown}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="one small row (CI)")
    ap.add_argument("--sizes", default="100k,1M", help="comma-separated: 20k, 100k, 1M")
    ap.add_argument("--paths", default=",".join(PATHS), help="headless, view, eager")
    ap.add_argument("--ab", type=Path, default=None, help="baseline tree, e.g. /work/main")
    ap.add_argument("--repeat", type=int, default=1, help="runs per row (fastest kept)")
    ap.add_argument(
        "--warm-threads", type=int, default=0, choices=(0, 1, 2), help="1 or 2 (0: default)"
    )
    ap.add_argument(
        "--kernel-env",
        action="store_true",
        help="run the children as the notebook kernel runs (NUMPY_MADVISE_HUGEPAGE=0)",
    )
    ap.add_argument("--child", nargs=3, metavar=("SIZE", "PATH", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        size, path, threads = args.child
        print(json.dumps(child(size, path, int(threads))))
        return
    sizes = ["20k"] if args.smoke else args.sizes.split(",")
    paths = args.paths.split(",")
    for name in sizes + paths:
        if name not in SIZES and name not in PATHS + OPTIONAL_PATHS:
            raise SystemExit(
                f"unknown size or path {name!r}: sizes {list(SIZES)}, "
                f"paths {PATHS + OPTIONAL_PATHS}"
            )
    trees = [("this", ROOT)] + ([("base", args.ab.resolve())] if args.ab else [])
    print(HEADER)
    for size in sizes:
        for path in paths:
            results: dict[str, list[dict[str, float]]] = {name: [] for name, _ in trees}
            for _ in range(max(1, args.repeat)):
                for name, tree in trees:
                    results[name].append(run(size, path, tree, args.warm_threads, args.kernel_env))
            kept = {name: best(rs) for name, rs in results.items()}
            for name, _ in trees:
                print(row(size, path, name, kept[name]), flush=True)
            if args.ab:
                a, b = kept["this"], kept["base"]
                ratios = "  ".join(
                    f"{k} {a[k] / b[k]:.2f}x"
                    for k in ("surface", "warm", "place", "total", "cpu", "rss", "shown")
                    if k in a and b.get(k)
                )
                print(f"{size:>5} {'':>9} {path:>8} {'ratio':>6}  {ratios}", flush=True)


if __name__ == "__main__":
    main()
