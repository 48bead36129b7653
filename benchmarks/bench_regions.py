"""Region selection benchmark: precompute and query times, peak memory, at 100k and 1M faces.

Each row runs in a fresh child process (so its peak RSS is its own) on a sample mesh:

- ``grip``: ``samples.cylinder_grip``, regions bounded by crease edges;
- ``phone``: ``samples.phone_case``, regions bounded by fillets (border refinement runs);
- ``scan``: the grip with 0.02 mm normal noise (curvature from ``igl.principal_curvature``);
- ``boss``: the box with a boss of ``tests/region_shapes.py`` as CAD strips, subdivided
  (``trimesh.remesh.subdivide_to_size``) to the size: fans of slivers in flat facets;
- ``rimsub``: the phone rim of the same set, strips subdivided the same way (fillets).

``--accuracy`` prints the precision / recall table of the re-triangulated labelled set
instead (with ``TABBY_BENCH_IMPL=PATH`` for another tree's code).

``--ab TREE`` instead loads TREE's ``regions.py`` next to this one's in one process and
alternates them on the same meshes (precompute, grow and harmonic query, fastest of
``--repeat`` runs, at the first of ``--sizes``, in CPU seconds): ratios that the load of
a shared machine barely moves.

``--repeat N`` runs each row N times (alternating with the baseline) and keeps the fastest
of each timing. ``--baseline PATH`` runs every row twice, with the ``tabby_widget`` found under ``PATH``
(e.g. ``/work/main``) and with this tree's, and adds ``pre x`` and ``grow x`` (this tree's
time over the baseline's, in the same run). The meshes come from this tree either way.

Columns, all measured in the same child:

``floor s``
    the bare baseline: trimesh ``face_adjacency`` + ``face_adjacency_angles`` on a fresh
    copy and a CSR graph of the non-crease edges;
``pre s``
    ``RegionSelector(surface)`` on a fresh Surface (adjacency, filtered normals, crease
    edges, curvature, segmentation); ``pre/floor`` is the ratio;
``grow ms``
    median of ``infer(seed)`` (default method) over 20 random drops (SurfacePoints, so no
    closest-point query), with ``flood ms`` the median of a bare breadth-first flood over
    the non-crease graph from the same faces (the floor) and their ratio;
``harm 1st s``, ``harm ms``
    the harmonic method: total time of the first pass over the 20 drops (Laplacian,
    one factorisation per curvature level and block met), then the median per drop once
    factored;
``RSS GB``
    the child's peak resident memory (``resource.getrusage``), mesh generation included.

Targets: precompute < 2 s and a query < 30 ms at 100k faces; precompute < 20 s and
< 4 GB at 1M faces.

    python benchmarks/bench_regions.py [--smoke] [--sizes 100k,1M] [--no-harmonic]
        [--kinds grip,phone,scan,boss,rimsub] [--baseline /work/main]

``--smoke`` (what CI runs, never as a pass/fail timing) takes a few seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import trimesh
from scipy.sparse import csgraph

ROOT = Path(__file__).resolve().parents[1]
#: set by the parent for a baseline run: the tree whose tabby_widget is measured
IMPL = os.environ.get("TABBY_BENCH_IMPL", str(ROOT))
sys.path.insert(0, IMPL)
sys.path.insert(1, str(ROOT / "tests"))  # the labelled shapes (always this tree's)

import tabby_widget as tw  # noqa: E402
from tabby_widget.regions import SHARP_ANGLE, RegionSelector  # noqa: E402
from tabby_widget.surface import SurfacePoint  # noqa: E402

SIZES = {"20k": 20_000, "100k": 100_000, "1M": 1_000_000}


def subdivided(name: str, faces: int) -> trimesh.Trimesh:
    """A shape of the labelled set as CAD strips, subdivided to about ``faces`` faces."""
    from region_shapes import SUBDIVIDE_FRACTION, labelled

    strips, _ = labelled(name, "strips")
    edge = SUBDIVIDE_FRACTION * float(np.linalg.norm(strips.extents))
    v, f = trimesh.remesh.subdivide_to_size(strips.vertices, strips.faces, edge)
    # the face count grows like 1 / edge^2 once every facet is split
    edge *= math.sqrt(len(f) / faces)
    v, f = trimesh.remesh.subdivide_to_size(strips.vertices, strips.faces, edge, max_iter=30)
    return trimesh.Trimesh(v, f)


def make_mesh(kind: str, faces: int) -> trimesh.Trimesh:
    """A sample with about ``faces`` faces."""
    if kind in ("boss", "rimsub"):
        return subdivided("boss_box" if kind == "boss" else "phone_rim", faces)
    if kind == "phone":
        return tw.samples.phone_case(resolution=1.5 * math.sqrt(21_888 / faces))
    mesh = tw.samples.cylinder_grip(resolution=0.5 * math.sqrt(98_992 / faces))
    if kind == "scan":
        rng = np.random.default_rng(0)
        v = np.asarray(mesh.vertices) + rng.normal(0.0, 0.02, (len(mesh.vertices), 1)) * np.asarray(
            mesh.vertex_normals
        )
        mesh = trimesh.Trimesh(v, mesh.faces, process=False)
    return mesh


def floor_precompute(mesh: trimesh.Trimesh) -> tuple[float, sp.csr_matrix]:
    """Seconds for trimesh adjacency + angles + the non-crease CSR graph (the baseline)."""
    t0 = time.perf_counter()
    fresh = trimesh.Trimesh(np.array(mesh.vertices), np.array(mesh.faces), process=False)
    adj = fresh.face_adjacency
    smooth = adj[fresh.face_adjacency_angles < math.radians(SHARP_ANGLE)]
    m = len(fresh.faces)
    g = sp.coo_matrix(
        (
            np.ones(2 * len(smooth)),
            (np.r_[smooth[:, 0], smooth[:, 1]], np.r_[smooth[:, 1], smooth[:, 0]]),
        ),
        shape=(m, m),
    ).tocsr()
    return time.perf_counter() - t0, g


def child(kind: str, size: str, n_queries: int, harmonic: bool) -> dict[str, float]:
    mesh = make_mesh(kind, SIZES[size])
    surface = tw.Surface(mesh)
    t_floor, graph = floor_precompute(surface.mesh)
    t0 = time.perf_counter()
    sel = RegionSelector(surface)
    t_pre = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    faces = rng.integers(0, len(surface.faces), n_queries)
    seeds = [SurfacePoint(int(f), (1 / 3, 1 / 3, 1 / 3)) for f in faces]
    t_grow, t_flood = [], []
    for f, sp_ in zip(faces, seeds, strict=True):
        t0 = time.perf_counter()
        sel.infer(sp_)
        t_grow.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        csgraph.breadth_first_order(graph, int(f), directed=True, return_predecessors=False)
        t_flood.append(time.perf_counter() - t0)
    out = {
        "faces": len(surface.faces),
        "floor": t_floor,
        "pre": t_pre,
        "grow": float(np.median(t_grow)),
        "grow_max": float(np.max(t_grow)),
        "flood": float(np.median(t_flood)),
        "segments": int(sel.labels.max()) + 1,
        "noisy": sel.noisy,
        "harm_first": float("nan"),
        "harm": float("nan"),
    }
    if harmonic:
        t0 = time.perf_counter()
        for sp_ in seeds:
            sel.infer(sp_, method="harmonic")
        out["harm_first"] = time.perf_counter() - t0
        t_h = []
        for sp_ in seeds:
            t0 = time.perf_counter()
            sel.infer(sp_, method="harmonic")
            t_h.append(time.perf_counter() - t0)
        out["harm"] = float(np.median(t_h))
    out["rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
    return out


def run_child(kind: str, size: str, args: argparse.Namespace, impl: str) -> dict | str:
    """One row in a fresh process, measuring the tabby_widget under ``impl``."""
    cmd = [sys.executable, __file__, "--child", kind, size, "--queries", str(args.queries)]
    if args.no_harmonic:
        cmd.append("--no-harmonic")
    env = dict(os.environ, TABBY_BENCH_IMPL=impl)
    res = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
    if res.returncode != 0:
        return str(res.stderr.strip().splitlines()[-1:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def best(a: dict | str | None, b: dict | str) -> dict | str:
    """Per timing, the smaller of two runs of a row (a failure loses to a result)."""
    if not isinstance(a, dict):
        return b
    if not isinstance(b, dict):
        return a
    return {k: min(a[k], b[k]) if k in TIMES else a[k] for k in a}


#: The timing fields of a row (``best`` keeps their minimum over repeats).
TIMES = ("floor", "pre", "grow", "grow_max", "flood", "harm_first", "harm", "rss")


def row(size: str, kind: str, r: dict, label: str) -> str:
    return (
        f"{size:>5} {kind + ('*' if r['noisy'] else ''):>7} {label:>6} {r['faces']:>9,} "
        f"{r['floor']:>8.2f} {r['pre']:>7.2f} {r['pre'] / r['floor']:>9.1f} "
        f"{r['grow'] * 1e3:>8.1f} {r['flood'] * 1e3:>8.1f} {r['grow'] / r['flood']:>10.1f} "
        f"{r['harm_first']:>10.2f} {r['harm'] * 1e3:>8.1f} {r['rss']:>7.2f} {r['segments']:>5}"
    )


def ab(tree: str, kinds: list[str], size: str, repeat: int, harmonic: bool = True) -> None:
    """Time another tree's ``regions.py`` and this one's on the same meshes in one process.

    The baseline module is loaded from ``tree`` under another name (it imports this
    tree's Surface, which has the same API); precompute, the median ``infer`` (grow) over
    20 drops and the median harmonic query (after factorisation) alternate between the
    two ``repeat`` times and the fastest of each is kept. Times are CPU seconds of this
    process (``time.process_time``): on a shared machine, other processes' load then
    barely moves them.
    """
    import importlib.util

    from tabby_widget import regions as this

    spec = importlib.util.spec_from_file_location(
        "tabby_widget._baseline_regions", str(Path(tree) / "tabby_widget" / "regions.py")
    )
    assert spec is not None and spec.loader is not None
    base = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = base
    spec.loader.exec_module(base)
    print(f"baseline: {spec.origin}")
    print(
        f"{'mesh':>7} {'faces':>9} {'pre base':>9} {'pre this':>9} {'x':>5} {'grow base':>10} "
        f"{'grow this':>10} {'x':>5} {'harm base':>10} {'harm this':>10} {'x':>5}"
    )
    for kind in kinds:
        mesh = make_mesh(kind, SIZES[size])
        times: dict[str, list[list[float]]] = {"base": [[], [], []], "this": [[], [], []]}
        for rnd in range(repeat):
            # the order alternates, and the last selector is freed before the next
            # build, so that neither side is always built beside the other's arrays
            order = [("base", base), ("this", this)]
            for name, mod in order if rnd % 2 == 0 else order[::-1]:
                sel = surface = None
                surface = tw.Surface(mesh.copy())
                for attr in ("face_adjacency", "face_normals", "dihedral_angles", "face_areas"):
                    getattr(surface, attr)  # the Surface's own caches are not the selector's
                t0 = time.process_time()
                sel = mod.RegionSelector(surface)
                times[name][0].append(time.process_time() - t0)
                faces = np.random.default_rng(1).integers(0, len(surface.faces), 20)
                seeds = [SurfacePoint(int(f), (1 / 3, 1 / 3, 1 / 3)) for f in faces]
                grow, harm = [], []
                for sp_ in seeds:
                    t0 = time.process_time()
                    sel.infer(sp_)
                    grow.append(time.process_time() - t0)
                for sp_ in seeds if harmonic else []:
                    sel.infer(sp_, method="harmonic")  # factorise every level met
                for sp_ in seeds[:10] if harmonic else []:
                    t0 = time.process_time()
                    sel.infer(sp_, method="harmonic")
                    harm.append(time.process_time() - t0)
                times[name][1].append(float(np.median(grow)))
                times[name][2].append(float(np.median(harm)) if harm else float("nan"))
        b = [min(x) for x in times["base"]]
        t = [min(x) for x in times["this"]]
        print(
            f"{kind:>7} {len(mesh.faces):>9,} {b[0]:>9.2f} {t[0]:>9.2f} {t[0] / b[0]:>5.2f} "
            f"{b[1] * 1e3:>10.1f} {t[1] * 1e3:>10.1f} {t[1] / b[1]:>5.2f} "
            f"{b[2] * 1e3:>10.1f} {t[2] * 1e3:>10.1f} {t[2] / b[2]:>5.2f}",
            flush=True,
        )


def accuracy() -> None:
    """Print grow / harmonic / segment precision and recall on every shape of the labelled
    set triangulated four ways, and the worst agreement with the other triangulations."""
    from region_shapes import RETRIANGULATIONS, SHAPES, labelled, transfer

    from tabby_widget.regions import selector

    def pr(a: np.ndarray, mask: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
        hit = float(a[mask & truth].sum())
        return hit / max(float(a[mask].sum()), 1e-300), hit / max(float(a[truth].sum()), 1e-300)

    methods = ("grow", "harmonic", "segment")
    print(f"code: {tw.__file__}")
    print(
        f"{'shape':<17}{'variant':<11}{'faces':>7}  "
        + "  ".join(f"{m + ' P/R x':>19}" for m in methods)
    )
    worst = dict.fromkeys(methods, 1.0)
    for name in SHAPES:
        res = {}
        for v in RETRIANGULATIONS:
            mesh, regions = labelled(name, v)
            s = tw.Surface(mesh)
            sel = selector(s)
            masks = []
            for _, seed in regions:
                sp_ = s.snap(seed)
                masks.append(
                    {
                        "grow": sel.infer(sp_).mask,
                        "harmonic": sel.infer(sp_, method="harmonic").mask,
                        "segment": sel.segment(sp_.face).mask,
                    }
                )
            res[v] = (mesh, s, regions, masks)
        for k in range(len(res["clean"][2])):
            for v in RETRIANGULATIONS:
                mesh, s, regions, masks = res[v]
                cells = []
                for m in methods:
                    p, r = pr(s.face_areas, masks[k][m], regions[k][0])
                    cross = min(
                        min(
                            pr(
                                s.face_areas,
                                masks[k][m],
                                transfer(res[w][3][k][m], res[w][0], mesh),
                            )
                        )
                        for w in RETRIANGULATIONS
                        if w != v
                    )
                    worst[m] = min(worst[m], p, r, cross)
                    cells.append(f"{p:5.3f}/{r:5.3f} {cross:5.3f}")
                label = name if k == 0 else f"{name}#{k}"
                print(f"{label:<17}{v:<11}{len(s.faces):>7}  " + "  ".join(cells), flush=True)
    print("x: worst min(P, R) against the same method on the other triangulations")
    print("worst min(P, R, x): " + ", ".join(f"{m} {w:.3f}" for m, w in worst.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="seconds-long run for CI (20k faces)")
    ap.add_argument("--sizes", default="100k,1M", help="comma list of 100k, 1M (default both)")
    ap.add_argument("--kinds", default="grip,phone,scan,boss,rimsub", help="comma list of meshes")
    ap.add_argument("--no-harmonic", action="store_true", help="skip the harmonic method")
    ap.add_argument("--baseline", help="a tree whose tabby_widget to time as well (e.g. main)")
    ap.add_argument("--child", nargs=2, metavar=("KIND", "SIZE"), help=argparse.SUPPRESS)
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=1, help="runs per row; the fastest is kept")
    ap.add_argument("--accuracy", action="store_true", help="P/R table of the re-triangulations")
    ap.add_argument("--ab", metavar="TREE", help="time TREE's regions.py against this one's")
    args = ap.parse_args()
    if args.accuracy:
        accuracy()
        return
    if args.ab:
        size = "20k" if args.smoke else args.sizes.split(",")[0].strip()
        kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
        ab(args.ab, kinds, size, args.repeat, not args.no_harmonic)
        return
    if args.child:
        res = child(args.child[0], args.child[1], args.queries, not args.no_harmonic)
        print(json.dumps(res))
        return
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    if args.smoke:
        runs = [(k, "20k") for k in ("grip", "phone", "boss")]
        args.queries = 5
    else:
        sizes = [s.strip() for s in args.sizes.split(",") if s.strip()]
        runs = [(k, s) for s in sizes for k in kinds]
    header = (
        f"{'size':>5} {'mesh':>7} {'code':>6} {'faces':>9} {'floor s':>8} {'pre s':>7} "
        f"{'pre/floor':>9} {'grow ms':>8} {'flood ms':>8} {'grow/flood':>10} {'harm 1st s':>10} "
        f"{'harm ms':>8} {'RSS GB':>7} {'segs':>5}" + ("  pre x  grow x" if args.baseline else "")
    )
    print(header)
    for kind, size in runs:
        base: dict | str | None = None
        r: dict | str = "not run"
        for _ in range(args.repeat):  # alternate, keep the fastest of each (shared machines)
            if args.baseline:
                base = best(base, run_child(kind, size, args, args.baseline))
            r = best(r, run_child(kind, size, args, str(ROOT)))
        if isinstance(base, dict):
            print(row(size, kind, base, "base"), flush=True)
        elif base is not None:
            print(f"{size:>5} {kind:>7} {'base':>6} failed: {base}")
        if not isinstance(r, dict):
            print(f"{size:>5} {kind:>7} {'this':>6} failed: {r}")
            continue
        ratios = ""
        if isinstance(base, dict):
            ratios = f"  {r['pre'] / base['pre']:>5.2f}  {r['grow'] / base['grow']:>6.2f}"
        print(row(size, kind, r, "this") + ratios, flush=True)
    print("* noisy: curvature from igl.principal_curvature quadric fits")
    print("targets: 100k pre < 2 s, grow < 30 ms; 1M pre < 20 s, RSS < 4 GB")


if __name__ == "__main__":
    main()
