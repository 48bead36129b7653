"""Sample parameters are range-checked before building: a saved design from a stranger
cannot ask for a mesh of billions of triangles (or a level-set grid of billions of points).
"""

from __future__ import annotations

import math
import re
import time
import tracemalloc

import pytest

import tabby_widget as tw
from tabby_widget import log, samples

#: A parameter set per sample that asks for far too many triangles.
HOSTILE = {
    "plate": {"resolution": 1e-4},
    "cylinder_grip": {"resolution": 1e-4},
    "sphere": {"resolution": 1e-4},  # capped at level 7 (327,680): refused under a lower limit
    "cone": {"radius": 1e6, "height": 1e6},
    "lampshade": {"resolution": 1e-3},
    "phone_case": {"width": 1e7, "height": 1e7},
    "blob": {"resolution": 1e-4},  # like the sphere
    "animal": {"resolution": 1e-3},
    "torus_knot": {"resolution": 1e-4},
    "chess_head": {"height": 1e6},
}
#: The cap for the samples whose count is bounded by construction.
LOWER = {"sphere": 100_000, "blob": 100_000}


def test_every_sample_has_a_hostile_case() -> None:
    assert set(HOSTILE) == set(samples.names())


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_hostile_size_is_refused_fast(name: str) -> None:
    limit = LOWER.get(name, tw.limits.max_faces)
    start = time.perf_counter()
    with tw.limits.override(max_faces=limit), pytest.raises(tw.MeshError) as err:
        samples.get(name, **HOSTILE[name])
    assert time.perf_counter() - start < 0.5
    message = str(err.value)
    assert f"the {name} sample at resolution" in message
    assert re.search(rf"would have about [\d,]+ triangles, over the limit of {limit:,} ", message)
    assert "tabby_widget.limits.max_faces = N" in message


@pytest.mark.parametrize("value", [1e-300, 5e-324])
def test_an_overflowing_estimate_is_refused(value: float) -> None:
    for name in ("plate", "cylinder_grip", "phone_case", "torus_knot", "animal"):
        with pytest.raises(tw.MeshError, match="more triangles than can be counted"):
            samples.get(name, resolution=value)


# the estimate is what is checked, so it must be close to the count actually built: within
# 5% (the level-set animal, whose count is estimated from its area: 25%)
CASES: list[tuple[str, dict[str, float]]] = [(name, {}) for name in samples.names()] + [
    ("plate", {"resolution": 0.7, "width": 30.0}),
    ("cylinder_grip", {"resolution": 0.7}),
    ("cone", {"top_radius": 8.0, "resolution": 2.0}),
    ("lampshade", {"resolution": 3.0}),
    ("phone_case", {"corner": 20.0, "resolution": 3.0}),
    ("animal", {"resolution": 2.0, "scale": 1.5}),
    ("torus_knot", {"tube": 2.0, "resolution": 1.0}),
    ("chess_head", {"height": 30.0, "resolution": 1.0}),
    ("sphere", {"resolution": 4.0}),
    ("blob", {"radius": 10.0, "resolution": 2.0}),
]


@pytest.mark.parametrize(("name", "params"), CASES, ids=[f"{n}-{len(p)}" for n, p in CASES])
def test_the_estimate_is_close_to_the_count(name: str, params: dict[str, float]) -> None:
    faces = len(samples.get(name, **params).faces)
    slack = 0.25 if name == "animal" else 0.05
    with tw.limits.override(max_faces=math.floor((1 - slack) * faces)), pytest.raises(tw.MeshError):
        samples.get(name, **params)
    with tw.limits.override(max_faces=math.ceil((1 + slack) * faces)):
        assert len(samples.get(name, **params).faces) == faces


def _suggested(message: str) -> float:
    found = re.search(r"its resolution ([\d.e+-]+) mm or coarser$", message)
    assert found, message
    return float(found[1])


def test_the_suggested_resolution_fits() -> None:
    with tw.limits.override(max_faces=5_000):
        with pytest.raises(tw.MeshError) as err:
            samples.plate(resolution=0.2)
        coarser = _suggested(str(err.value))
        plate = samples.plate(resolution=coarser)
    assert 4_000 < len(plate.faces) <= 5_000  # fits, and not by a needlessly wide margin


def test_the_animal_grid_is_checked_before_it_is_sampled() -> None:
    start = time.perf_counter()
    with tw.limits.override(max_grid_points=100_000), pytest.raises(tw.MeshError) as err:
        samples.animal()
    assert time.perf_counter() - start < 0.5
    message = str(err.value)
    assert re.search(r"about [\d,]+ level-set grid points, over the limit of 100,000 ", message)
    assert "max_grid_points" in message
    with tw.limits.override(max_grid_points=100_000):
        assert samples.animal(resolution=_suggested(message)).is_volume


def test_a_thin_knot_needs_memory_in_proportion_to_its_mesh() -> None:
    # 7,800 stations: the self-contact test once held a 7,800 x 7,800 x 3 distance array (1.4 GB)
    tracemalloc.start()
    try:
        knot = samples.torus_knot(tube=0.05, resolution=0.03)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert knot.is_volume and knot.euler_number == 0
    assert peak < 100 * 2**20, f"{peak / 2**20:.0f} MiB traced"
    with pytest.raises(tw.MeshError, match="would touch itself"):
        samples.torus_knot(tube=6.0)


def test_a_hostile_saved_design_is_refused_before_the_mesh_is_made() -> None:
    doc = {
        "format": "tabby-design",
        "version": log.VERSION,
        "surface": {"sample": "plate", "params": {"resolution": 1e-6}},
        "log": [],
    }
    start = time.perf_counter()
    with pytest.raises(tw.LogError, match="plate sample at resolution 1e-06 mm would have"):
        log.read_document(doc)
    assert time.perf_counter() - start < 0.5


@pytest.mark.parametrize("value", ["abc", "1", -1.0, math.inf, True])
def test_a_cone_top_radius_that_is_not_a_size_is_refused(value: object) -> None:
    with pytest.raises(tw.MeshError, match="top_radius must be a non-negative finite number"):
        samples.get("cone", top_radius=value)  # type: ignore[arg-type]
