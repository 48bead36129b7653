"""Semantic region selection: accuracy on the labelled test set, the Region API, edge cases.

The accuracy test runs both methods on every shape of ``region_shapes.CASES`` and prints
the table of area-weighted precision and recall (also written to
``.pytest_cache/d/regions/scores.txt``); the default method must reach 0.95 on each.
The re-triangulation tests run the default method on every shape triangulated four ways
(``region_shapes.RETRIANGULATIONS``): 0.95 against the labels and against each other.
"""

from __future__ import annotations

import json
import math
import pickle
import re
import time
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from region_shapes import (
    CASES,
    HARD_CASES,
    REGION_COUNT,
    RETRIANGULATIONS,
    SHAPES,
    closest_faces,
    labelled,
    make,
)

import tabby_widget as tw
from tabby_widget.errors import PlacementError, TabbyError
from tabby_widget.regions import (
    DEFAULT_METHOD,
    METHODS,
    Region,
    RegionError,
    RegionSelector,
    selector,
    warm,
)
from tabby_widget.surface import SurfacePoint

# ---------------------------------------------------------------------- accuracy


def precision_recall(
    surface: tw.Surface, mask: np.ndarray, truth: np.ndarray
) -> tuple[float, float]:
    """Area-weighted precision and recall of ``mask`` against ``truth``."""
    a = surface.face_areas
    hit = float(a[mask & truth].sum())
    return hit / max(float(a[mask].sum()), 1e-300), hit / float(a[truth].sum())


@cache
def scored(name: str, variant: str) -> dict[str, Any]:
    mesh, truth, seed = make(name, variant)
    surface = tw.Surface(mesh)
    # the labels index the generator's faces: Surface must keep them in order
    assert len(surface.faces) == len(mesh.faces)
    assert np.allclose(surface.mesh.triangles_center, mesh.triangles_center)
    t0 = time.perf_counter()
    sel = selector(surface)
    row: dict[str, object] = {"faces": len(surface.faces), "pre": time.perf_counter() - t0}
    sp = surface.snap(seed)
    for method in METHODS:
        t0 = time.perf_counter()
        region = sel.infer(sp, method=method)
        row[method + "_ms"] = (time.perf_counter() - t0) * 1e3
        row[method] = precision_recall(surface, region.mask, truth)
    row["segment"] = precision_recall(surface, sel.segment(sp.face).mask, truth)
    row["noisy"] = sel.noisy
    return row


def score_table() -> str:
    lines = [
        f"{'shape':<16} {'variant':<6} {'faces':>7} {'pre s':>6}  "
        + "  ".join(f"{m + ' P/R':>13}" for m in METHODS)
        + f"  {'segment P/R':>13}"
    ]
    for name, variant in CASES + HARD_CASES:
        r = scored(name, variant)
        cells = "  ".join(f"{r[m][0]:6.3f}/{r[m][1]:.3f}" for m in METHODS)
        seg = r["segment"]
        hard = "  (hard case)" if (name, variant) in HARD_CASES else ""
        lines.append(
            f"{name:<16} {variant:<6} {r['faces']:>7} {r['pre']:>6.2f}  {cells}  "
            f"{seg[0]:6.3f}/{seg[1]:.3f}{hard}"
        )
    for m in METHODS:
        scores = [min(scored(n, v)[m]) for n, v in CASES]
        lines.append(
            f"{m}: worst {min(scores):.3f}, mean {np.mean(scores):.3f} of min(P, R) over the set"
        )
    lines.append(f"default method: {DEFAULT_METHOD}")
    return "\n".join(lines)


def test_score_table(capsys: pytest.CaptureFixture[str], request: pytest.FixtureRequest) -> None:
    table = score_table()
    with capsys.disabled():
        print("\nregion selection, area-weighted precision/recall\n" + table)
    cache = getattr(request.config, "cache", None)  # absent under -p no:cacheprovider
    if cache is not None:
        (cache.mkdir("regions") / "scores.txt").write_text(table + "\n")


@pytest.mark.parametrize(("name", "variant"), CASES)
def test_default_method_reaches_095(name: str, variant: str) -> None:
    p, r = scored(name, variant)[DEFAULT_METHOD]
    assert p >= 0.95 and r >= 0.95, f"{name}/{variant}: P={p:.3f} R={r:.3f}\n{score_table()}"


@pytest.mark.parametrize(("name", "variant"), CASES)
def test_harmonic_and_segment_are_close(name: str, variant: str) -> None:
    row = scored(name, variant)
    if name != "phone_rim":  # the harmonic field decays along a band 30 times its width
        p, r = row["harmonic"]
        assert p >= 0.9 and r >= 0.9, f"harmonic on {name}/{variant}: P={p:.3f} R={r:.3f}"
    p, r = row["segment"]
    assert p >= 0.95 and r >= 0.85, f"segment on {name}/{variant}: P={p:.3f} R={r:.3f}"


@pytest.mark.parametrize(("name", "variant"), HARD_CASES)
def test_hard_cases_stay_usable(name: str, variant: str) -> None:
    p, r = scored(name, variant)[DEFAULT_METHOD]
    assert p >= 0.85 and r >= 0.95, f"{name}/{variant}: P={p:.3f} R={r:.3f}"


def test_scan_variants_take_the_noisy_path() -> None:
    cases = CASES + HARD_CASES
    assert all(scored(n, v)["noisy"] for n, v in cases if v == "scan")
    assert not any(scored(n, v)["noisy"] for n, v in cases if v != "scan")


# ---------------------------------------------------------------------- re-triangulation

RETRI_CASES = [
    (name, variant, k)
    for name in SHAPES
    for variant in RETRIANGULATIONS
    for k in range(REGION_COUNT[name])
]


@cache
def retriangulated(
    name: str, variant: str
) -> tuple[tw.Surface, list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]]:
    """The surface of a variant and, per labelled region, ``(truth, inferred, segment,
    harmonic)``."""
    mesh, regions = labelled(name, variant)
    surface = tw.Surface(mesh)
    assert len(surface.faces) == len(mesh.faces)  # the labels index the generator's faces
    sel = selector(surface)
    out = []
    for truth, seed in regions:
        sp = surface.snap(seed)
        out.append(
            (
                truth,
                sel.infer(sp).mask,
                sel.segment(sp.face).mask,
                sel.infer(sp, method="harmonic").mask,
            )
        )
    return surface, out


@pytest.mark.slow
@pytest.mark.parametrize(("name", "variant", "k"), RETRI_CASES)
def test_retriangulated_regions_match_the_labels(name: str, variant: str, k: int) -> None:
    surface, regions = retriangulated(name, variant)
    truth, inferred, _, harmonic = regions[k]
    p, r = precision_recall(surface, inferred, truth)
    assert p >= 0.95 and r >= 0.95, f"{name}/{variant} region {k}: P={p:.3f} R={r:.3f}"
    if (name, k) != ("phone_rim", 0):  # the harmonic field decays along a band 30 times its width
        p, r = precision_recall(surface, harmonic, truth)
        assert p >= 0.9 and r >= 0.9, f"harmonic on {name}/{variant} {k}: P={p:.3f} R={r:.3f}"


@cache
def carried(name: str, a: str, b: str) -> np.ndarray:
    """The face of triangulation ``b`` of a shape closest to each face of ``a``."""
    return closest_faces(retriangulated(name, b)[0].mesh, retriangulated(name, a)[0].mesh)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "k"), [(n, k) for n in SHAPES for k in range(REGION_COUNT[n])])
def test_retriangulations_agree(name: str, k: int) -> None:
    """The region of one triangulation, carried to another by closest face, is the other's."""
    worst = []
    for a in RETRIANGULATIONS:
        sa, ra = retriangulated(name, a)
        for b in RETRIANGULATIONS:
            if a == b:
                continue
            carried_b = retriangulated(name, b)[1][k][1][carried(name, a, b)]
            p, r = precision_recall(sa, ra[k][1], carried_b)
            worst.append((min(p, r), a, b, p, r))
    score, a, b, p, r = min(worst)
    assert score >= 0.95, f"{name} region {k}: {a} vs {b}: P={p:.3f} R={r:.3f}"


@pytest.mark.slow
@pytest.mark.parametrize(("name", "variant", "k"), RETRI_CASES)
def test_retriangulated_segment_is_close_to_infer(name: str, variant: str, k: int) -> None:
    """The segment the view highlights under the cursor is (nearly) the region a drop
    there infers, on every triangulation (the bar of the labelled set)."""
    surface, regions = retriangulated(name, variant)
    _, inferred, segment, _ = regions[k]
    p, r = precision_recall(surface, segment, inferred)
    assert p >= 0.95 and r >= 0.85, f"{name}/{variant} region {k}: P={p:.3f} R={r:.3f}"


def test_subdivided_boss_side_is_the_whole_side() -> None:
    """The issue's part: a box with a boss, CAD strips subdivided to a maximum edge. A
    drop on the boss's side selects the side (15 mm x 2 pi 8 mm, 48 facets), all of it."""
    surface, regions = retriangulated("boss_box", "subdivided")
    _, inferred, segment, _ = regions[0]
    side = 48 * 2 * 8.0 * math.sin(math.pi / 48) * 15.0  # a 48-gon's perimeter x 15
    assert float(surface.face_areas[inferred].sum()) == pytest.approx(side, rel=1e-6)
    assert np.array_equal(segment, inferred)


def test_subdivided_cad_part_survives_a_float32_stl(tmp_path: Path) -> None:
    """Planar facets are found up to float32 rounding: the same regions after an STL."""
    mesh, regions = labelled("boss_box", "subdivided")
    path = tmp_path / "boss.stl"
    mesh.export(path)
    surface = tw.Surface.load(path)
    sel = selector(surface)
    for truth, seed in regions:
        carried_truth = truth[closest_faces(mesh, surface.mesh)]
        p, r = precision_recall(surface, sel.infer(seed).mask, carried_truth)
        assert p >= 0.99 and r >= 0.99, f"P={p:.3f} R={r:.3f}"


# ---------------------------------------------------------------------- fixtures


@cache
def cylinder() -> tuple[tw.Surface, np.ndarray]:
    mesh, truth, _ = make("capped_cylinder", "clean")
    return tw.Surface(mesh), truth


@pytest.fixture(scope="module")
def cyl() -> tw.Surface:
    return cylinder()[0]


@pytest.fixture(scope="module")
def cyl_side(cyl: tw.Surface) -> Region:
    return selector(cyl).infer((15.0, 0.0, 5.0))


@pytest.fixture(scope="module")
def plate_surface() -> tw.Surface:
    return tw.Surface(tw.samples.plate(width=30, depth=20, resolution=1.0))


@pytest.fixture(scope="module")
def ball() -> tw.Surface:
    return tw.Surface(tw.samples.sphere(radius=10.0, resolution=1.5))


# ---------------------------------------------------------------------- Region API


def test_region_is_sorted_unique_and_read_only() -> None:
    r = Region([5, 1, 5, 3], 10)
    assert r.faces.tolist() == [1, 3, 5]
    assert r.faces.dtype == np.int64 and r.face_count == 10
    assert r.mask.tolist() == [False, True, False, True, False, True] + [False] * 4
    with pytest.raises(ValueError):
        r.faces[0] = 7
    with pytest.raises(ValueError):
        r.mask[0] = True
    with pytest.raises(AttributeError):
        r.faces = np.zeros(0)  # type: ignore[misc]
    with pytest.raises(AttributeError):
        r.extra = 1  # type: ignore[attr-defined]
    assert Region(r.mask, 10) == r
    assert Region.from_mask(r.mask) == r
    assert Region(np.zeros(0, dtype=np.int64), 10).is_empty


def test_region_equality_hash_pickle() -> None:
    a, b, c = Region([1, 2, 3], 10), Region([3, 2, 1, 1], 10), Region([1, 2, 3], 11)
    assert a == b and hash(a) == hash(b)
    assert a != c and a != Region([1, 2], 10)
    assert len({a, b, c}) == 2
    assert pickle.loads(pickle.dumps(a)) == a
    assert a != "not a region"


@pytest.mark.parametrize(
    ("faces", "count", "match"),
    [
        ([0, 10], 10, "not on this mesh"),
        ([-1], 10, "not on this mesh"),
        ([0.5], 10, "integers"),
        ([[1, 2]], 10, "1-D"),
        ([1], -1, ">= 0"),
        ([1], 2.0, "integer"),
        (np.ones(3, bool), 10, "one entry per face"),
    ],
)
def test_region_rejects_bad_input(faces: object, count: object, match: str) -> None:
    with pytest.raises(RegionError, match=match):
        Region(faces, count)  # type: ignore[arg-type]
    assert issubclass(RegionError, TabbyError)


def test_contains() -> None:
    r = Region([1, 3], 5)
    assert r.contains([0, 1, 3, 4]).tolist() == [False, True, True, False]
    assert bool(r.contains(3))
    with pytest.raises(RegionError, match="not on this mesh"):
        r.contains([5])
    with pytest.raises(RegionError, match="integers"):
        r.contains([1.5])


def test_to_dict_round_trip_is_exact_and_compact(cyl: tw.Surface, cyl_side: Region) -> None:
    d = cyl_side.to_dict()
    back = Region.from_dict(json.loads(json.dumps(d)))
    assert back == cyl_side
    # the side of a revolved cylinder is one run of faces
    assert len(d["runs"]) <= 3 and d["face_count"] == len(cyl.faces)
    assert Region.from_dict(Region(np.zeros(0, dtype=np.int64), 7).to_dict()).is_empty


@given(st.sets(st.integers(0, 299), max_size=120))
@settings(max_examples=60, deadline=None)
def test_to_dict_round_trip_random(faces: set[int]) -> None:
    r = Region(sorted(faces), 300)
    d = json.loads(json.dumps(r.to_dict()))
    assert Region.from_dict(d) == r
    assert sum(n for _, n in d["runs"]) == len(faces)


@pytest.mark.parametrize(
    "bad",
    [
        None,
        [],
        {"face_count": 5},
        {"face_count": 5, "runs": [[0, 6]]},
        {"face_count": 5, "runs": [[-1, 2]]},
        {"face_count": 5, "runs": [[0, 0]]},
        {"face_count": 5, "runs": [[0, 1.5]]},
        {"face_count": "5", "runs": []},
        {"face_count": 5, "runs": [], "extra": 1},
    ],
)
def test_from_dict_rejects_malformed(bad: object) -> None:
    with pytest.raises(RegionError):
        Region.from_dict(bad)


def test_area_and_repr(cyl: tw.Surface, cyl_side: Region) -> None:
    assert cyl_side.area(cyl) == pytest.approx(cyl.face_areas[cyl_side.faces].sum())
    # the side of a 30-gon-ish cylinder r 15, height 50: close to 2 pi r h
    assert cyl_side.area(cyl) == pytest.approx(2 * math.pi * 15 * 50, rel=0.01)
    assert re.fullmatch(r"<Region: [\d,]+ faces, [\d,]+\.\d mm², band>", repr(cyl_side))
    assert repr(Region([1, 2], 10)) == "<Region: 2 of 10 faces>"
    with pytest.raises(RegionError, match="mesh of 10 faces"):
        Region([1], 10).area(cyl)


def test_topology(
    cyl: tw.Surface, cyl_side: Region, plate_surface: tw.Surface, ball: tw.Surface
) -> None:
    assert cyl_side.topology(cyl) == "band"
    top = selector(plate_surface).infer((0.0, 0.0, 1.5))
    assert top.topology(plate_surface) == "disc"
    assert np.allclose(plate_surface.face_normals[top.faces], [0, 0, 1])
    whole = selector(ball).infer((10.0, 0.0, 0.0))
    assert whole.topology(ball) == "closed" and len(whole.faces) == len(ball.faces)
    sel = selector(cyl)
    caps = sel.add(sel.infer((0.0, 0.0, 25.0)), sel.infer((0.0, 0.0, -25.0)))
    assert caps.topology(cyl) == "other"  # two pieces
    assert Region(np.zeros(0, dtype=np.int64), len(cyl.faces)).topology(cyl) == "other"


def test_boundary_loops(cyl: tw.Surface, cyl_side: Region) -> None:
    loops = cyl_side.boundary_loops(cyl)
    assert len(loops) == 2
    z = [np.unique(np.round(cyl.vertices[loop, 2], 6)) for loop in loops]
    assert sorted(float(zz[0]) for zz in z) == [-25.0, 25.0] and all(len(zz) == 1 for zz in z)
    # consecutive loop vertices are boundary half-edges a -> b of region faces
    tri = cyl.faces[cyl_side.faces]
    half = set(zip(tri.ravel().tolist(), tri[:, [1, 2, 0]].ravel().tolist(), strict=True))
    for loop in loops:
        steps = zip(loop.tolist(), np.roll(loop, -1).tolist(), strict=True)
        assert all(step in half and step[::-1] not in half for step in steps)
    assert selector(cyl).whole(0).boundary_loops(cyl) == []


def test_boundary_loops_through_a_pinch(plate_surface: tw.Surface) -> None:
    """Two squares touching at one vertex give two loops through that vertex."""
    s = plate_surface
    c = s.mesh.triangles_center
    top = (s.face_normals[:, 2] > 0.99) & (np.abs(c[:, 2] - 1.5) < 1e-9)
    a = top & (c[:, 0] > -4) & (c[:, 0] < 0) & (c[:, 1] > -4) & (c[:, 1] < 0)
    b = top & (c[:, 0] > 0) & (c[:, 0] < 4) & (c[:, 1] > 0) & (c[:, 1] < 4)
    loops = Region.from_mask(a | b).boundary_loops(s)
    assert len(loops) == 2 and all(len(loop) == 16 for loop in loops)
    assert Region.from_mask(a | b).topology(s) == "other"


# ---------------------------------------------------------------------- selector queries


def test_selector_is_cached_and_labels_partition(cyl: tw.Surface) -> None:
    sel = selector(cyl)
    assert selector(cyl) is sel and isinstance(sel, RegionSelector)
    assert sel.labels.shape == (len(cyl.faces),) and sel.labels.dtype == np.int64
    assert not sel.labels.flags.writeable and sel.labels.min() == 0
    # three segments: side, two caps; the side (largest) is label 0
    assert sel.labels.max() == 2
    side = sel.segment(int(np.flatnonzero(cylinder()[1])[0]))
    assert side == Region.from_mask(sel.labels == 0) == Region.from_mask(cylinder()[1])
    assert repr(sel).startswith("<RegionSelector: ")


def test_warm_builds_the_selector_once_in_the_background(monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[int] = []
    real_init = RegionSelector.__init__

    def counting_init(self: RegionSelector, surface: tw.Surface) -> None:
        built.append(1)
        time.sleep(0.2)  # a foreground call arrives while the background one is building
        real_init(self, surface)

    monkeypatch.setattr(RegionSelector, "__init__", counting_init)
    surface = tw.Surface(make("capped_cylinder", "clean")[0])
    thread = warm(surface)
    assert thread.daemon and thread.is_alive()
    sel = selector(surface)  # waits for the warm-up instead of building a second selector
    thread.join(timeout=60)
    assert not thread.is_alive()
    assert built == [1] and selector(surface) is sel
    assert sel.labels.max() == 2  # side and two caps, as the cached selector above
    # the Surface caches a first placement reads are built too
    assert {"_aabb", "_across", "_valence", "corner_normals"} <= surface.__dict__.keys()
    assert surface._walk_tables.built  # every block of the walk's tables


@pytest.mark.parametrize("threads", [1, 2])
def test_warm_hands_the_labels_over_when_built(threads: int) -> None:
    """``on_labels`` gets the selector's labels once, in the warm-up thread; before that
    ``built_labels`` says None without waiting, after it returns the same array."""
    import threading

    from tabby_widget.regions import built_labels

    surface = tw.Surface(make("capped_cylinder", "clean")[0])
    assert built_labels(surface) is None  # nothing built yet, and asking built nothing
    assert "_region_selector" not in surface.__dict__
    got: list[tuple[str, np.ndarray]] = []
    thread = warm(
        surface,
        on_labels=lambda labels: got.append((threading.current_thread().name, labels)),
        threads=threads,
    )
    thread.join(timeout=60)
    assert not thread.is_alive() and len(got) == 1
    name, labels = got[0]
    assert name == "tabby-regions-warm" and labels is selector(surface).labels
    assert built_labels(surface) is labels and labels.max() == 2  # side and two caps
    assert {"_aabb", "_across", "_valence", "corner_normals"} <= surface.__dict__.keys()
    assert surface._walk_tables.built  # every block of the walk's tables
    with pytest.raises(ValueError, match="threads must be 1 or 2"):
        warm(surface, threads=3)


def test_warm_swallows_an_error_that_the_foreground_call_raises(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def failing_init(self: RegionSelector, surface: tw.Surface) -> None:
        raise RegionError("boom")

    monkeypatch.setattr(RegionSelector, "__init__", failing_init)
    surface = tw.Surface(make("capped_cylinder", "clean")[0])
    warm(surface).join(timeout=60)
    with pytest.raises(RegionError, match="boom"):
        selector(surface)
    assert "_region_selector" not in surface.__dict__


def test_grow_shrink_are_monotonic(cyl: tw.Surface, cyl_side: Region) -> None:
    sel = selector(cyl)
    seed = sel.infer((0.0, 0.0, 25.0))  # the top cap
    g1, g2 = sel.grow(seed), sel.grow(seed, rings=2)
    assert set(seed.faces) < set(g1.faces) < set(g2.faces)
    s1 = sel.shrink(seed)
    assert set(s1.faces) < set(seed.faces)
    assert sel.grow(seed, 0) == seed == sel.shrink(seed, 0)
    whole = sel.whole(0)
    assert sel.grow(whole) == whole == sel.shrink(whole)  # nothing outside, no border
    assert sel.shrink(seed, rings=10_000).is_empty
    for bad in (-1, 1.5, True):
        with pytest.raises(RegionError, match="rings"):
            sel.grow(seed, bad)  # type: ignore[arg-type]


def test_add_remove(cyl: tw.Surface, cyl_side: Region) -> None:
    sel = selector(cyl)
    other = np.setdiff1d(np.arange(len(cyl.faces)), cyl_side.faces)[:10]
    more = sel.add(cyl_side, other)
    assert more.contains(other).all() and set(cyl_side.faces) < set(more.faces)
    assert sel.remove(more, other) == cyl_side
    assert sel.add(cyl_side, cyl_side) == cyl_side
    assert sel.remove(cyl_side, cyl_side).is_empty
    assert sel.add(cyl_side, []) == cyl_side
    with pytest.raises(RegionError, match="not on this surface"):
        sel.add(cyl_side, [len(cyl.faces)])
    with pytest.raises(RegionError, match="integer"):
        sel.remove(cyl_side, [0.5])
    with pytest.raises(RegionError, match="mesh of 3 faces"):
        sel.add(Region([0], 3), [1])
    with pytest.raises(RegionError, match=r"tw\.Region"):
        sel.grow(cyl_side.faces)  # type: ignore[arg-type]


@given(st.sets(st.integers(0, 3_000), max_size=200), st.sets(st.integers(0, 3_000), max_size=50))
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
def test_region_algebra(cyl: tw.Surface, base: set[int], brush: set[int]) -> None:
    sel = selector(cyl)
    r = Region(sorted(base), len(cyl.faces))
    b = sorted(brush)
    assert set(sel.add(r, b).faces) == base | brush
    assert set(sel.remove(r, b).faces) == base - brush
    grown, shrunk = sel.grow(r), sel.shrink(r)
    assert set(r.faces) <= set(grown.faces) and set(shrunk.faces) <= set(r.faces)
    assert set(sel.shrink(grown).faces) >= set(shrunk.faces)


@given(st.integers(0, 10**9), st.sampled_from(METHODS))
@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
def test_infer_anywhere_gives_a_region_with_the_seed(cyl: tw.Surface, k: int, method: str) -> None:
    sel = selector(cyl)
    face = k % len(cyl.faces)
    r = sel.infer(SurfacePoint(face, (0.2, 0.3, 0.5)), method=method)
    assert r.mask[face] and r.face_count == len(cyl.faces)
    # the region is one of the three surfaces of the cylinder
    assert r == sel.segment(face)


def test_infer_accepts_points_and_face_indices(cyl: tw.Surface, cyl_side: Region) -> None:
    sel = selector(cyl)
    sp = cyl.snap((15.0, 0.0, 5.0))
    assert sel.infer(sp) == cyl_side == sel.infer(sp.face) == sel.infer(np.array([15.0, 0, 5]))
    assert sel.infer(sp, method="harmonic") == cyl_side


@pytest.mark.parametrize(
    ("name", "at", "topology", "area"),
    [
        ("plate", (0.0, 0.0, 1.5), "disc", 60.0 * 40.0),
        ("cylinder_grip", (15.0, 0.0, 0.0), "band", 2 * math.pi * 15.0 * 60.0),
        ("cylinder_grip", (12.0, 0.0, 0.0), "band", 2 * math.pi * 12.0 * 60.0),
        ("sphere", (20.0, 0.0, 0.0), "closed", 4 * math.pi * 20.0**2),
        # the flat back of the phone case: a 61 x 131 rounded rectangle, corners r 3.5
        ("phone_case", (0.0, 0.0, 4.5), "disc", 61.0 * 131.0 - (4 - math.pi) * 3.5**2),
    ],
)
def test_sample_regions(
    name: str, at: tuple[float, float, float], topology: str, area: float
) -> None:
    s = tw.Surface(tw.samples.get(name))
    r = selector(s).infer(at)
    assert r.topology(s) == topology
    assert r.area(s) == pytest.approx(area, rel=0.003)


def test_single_face_region(cyl: tw.Surface) -> None:
    sel = selector(cyl)
    one = Region([123], len(cyl.faces))
    assert one.topology(cyl) == "disc"
    (loop,) = one.boundary_loops(cyl)
    assert sorted(loop.tolist()) == sorted(cyl.faces[123].tolist())
    ring = sel.grow(one)
    assert 123 in ring.faces and 8 <= len(ring.faces) <= 16
    assert sel.shrink(one).is_empty


# ---------------------------------------------------------------------- degenerate input


@pytest.mark.parametrize(
    ("seed", "match"),
    [
        ((float("nan"), 0.0, 0.0), "not finite"),
        ((1.0, 2.0), "three numbers"),
        ("here", "three numbers"),
        ((1e4, 0.0, 0.0), "from the\\s+surface"),
        (SurfacePoint(10**7, (1.0, 0.0, 0.0)), "not on this surface"),
        (-1, "not on this surface"),
    ],
)
def test_bad_seeds_are_placement_errors(cyl: tw.Surface, seed: object, match: str) -> None:
    with pytest.raises(PlacementError, match=match):
        selector(cyl).infer(seed)


def test_bad_method_and_faces(cyl: tw.Surface) -> None:
    sel = selector(cyl)
    with pytest.raises(RegionError, match="unknown region method 'flood'"):
        sel.infer(0, method="flood")
    for bad in (len(cyl.faces), -1, 2.0, True):
        with pytest.raises(PlacementError):
            sel.segment(bad)  # type: ignore[arg-type]
        with pytest.raises(PlacementError):
            sel.whole(bad)  # type: ignore[arg-type]
    with pytest.raises(RegionError, match=r"tw\.Surface"):
        RegionSelector(cyl.mesh)  # type: ignore[arg-type]


def test_seed_on_a_sharp_edge(cyl: tw.Surface, cyl_side: Region) -> None:
    """A drop exactly on the rim picks the side or the cap, whole and nothing else."""
    sel = selector(cyl)
    top = sel.infer((0.0, 0.0, 25.0))
    for method in METHODS:
        r = sel.infer((15.0, 0.0, 25.0), method=method)
        assert r in (cyl_side, top)


def test_tetrahedron_faces_are_single_face_regions() -> None:
    """A part so coarse that every face is bounded by creases: a region is one face."""
    s = tw.Surface(trimesh.creation.box(extents=(4, 5, 6)))  # 12 faces, 90 degree creases
    sel = selector(s)
    for method in METHODS:
        r = sel.infer(0, method=method)
        # the two triangles of the box side under face 0
        assert len(r.faces) == 2 and r.topology(s) == "disc"
    assert sel.labels.max() == 5
    assert sel.grow(Region([0], 12)).face_count == 12


def test_disconnected_parts() -> None:
    a = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    b = a.copy()
    b.apply_translation((20.0, 0.0, 0.0))
    both = trimesh.util.concatenate([a, b])
    assert isinstance(both, trimesh.Trimesh)
    s = tw.Surface(both)
    sel = selector(s)
    left = sel.infer((-5.0, 0.0, 0.0))
    assert left == sel.whole(int(left.faces[0])) and left.topology(s) == "closed"
    assert 2 * len(left.faces) == len(s.faces)
    right = sel.infer((25.0, 0.0, 0.0), method="harmonic")
    assert not (left.mask & right.mask).any() and len(right.faces) == len(left.faces)
    assert sel.labels[left.faces[0]] != sel.labels[right.faces[0]]


def test_region_covering_the_whole_mesh(ball: tw.Surface) -> None:
    sel = selector(ball)
    for method in METHODS:
        r = sel.infer((0.0, 0.0, 10.0), method=method)
        assert len(r.faces) == len(ball.faces) and r.topology(ball) == "closed"
        assert r.boundary_loops(ball) == []
    assert sel.labels.max() == 0
