"""Robustness of the build: every solid it returns is closed, every failure a BuildError.

Regression tests for footprints that broke the prisms (a floor cap that did not close
the outline), native crashes in Triangle, and degenerate designs (issue 9 items 2 and 5).
"""

from __future__ import annotations

import io
import subprocess
import sys
import tempfile
from pathlib import Path

import manifold3d as m3d
import numpy as np
import pytest
import shapely
import trimesh
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely import affinity

import tabby_widget as tw
from tabby_widget.build import _pack_layer, offsets, printable
from tabby_widget.export import decode, encode, solid_problem
from tabby_widget.geodesic import plane_mesh
from tabby_widget.triangulate import boundary_edges


def merged_stars(seed: int) -> shapely.Geometry:
    """A few overlapping stars united and gap-closed, as ``build.footprints`` does."""
    rng = np.random.default_rng(seed)
    star = tw.Element.star(
        points=int(rng.integers(3, 9)), outer=1.0, inner=float(rng.uniform(0.15, 0.6))
    ).geometry
    parts = [
        affinity.translate(
            affinity.rotate(star, float(rng.uniform(0, 360)), origin=(0, 0)), *rng.normal(0, 0.8, 2)
        )
        for _ in range(int(rng.integers(2, 5)))
    ]
    united = shapely.unary_union(parts).buffer(0.15, join_style="mitre")
    return shapely.make_valid(united.buffer(-0.15, join_style="mitre"))


def _edge_set(edges: np.ndarray) -> set[tuple[int, int]]:
    return {(int(a), int(b)) for a, b in edges}


def test_the_floor_cap_closes_the_same_outline_as_the_top() -> None:
    # seed 1 is a union whose boundary-only cap lost slivers (manifold3d: "Not manifold")
    for seed in range(12):
        geom = merged_stars(seed)
        if geom.geom_type not in ("Polygon", "MultiPolygon"):
            continue
        _, _, boundary, cap = plane_mesh(geom)
        assert _edge_set(boundary_edges(cap)) == _edge_set(boundary), seed
        assert len(boundary_edges(cap)) == len(boundary)


LAMPSHADE_STARS = """
import tabby_widget as tw
d = tw.Design(tw.Surface(tw.samples.get("lampshade")))
s = tw.Element.star(points=5, outer=2.0, inner=0.9)
r = tw.Element.rectangle(width=3.0, height=1.5)
d.place(s, at=(-9.31375, -27.121104, 12.728663))
d.paste(at=(-4.474826, -28.350323, 12.630561))
d.paste(at=(-9.756831, -28.484937, 7.938747))
d.accept(0)
d.place(r, at=(24.411156, 18.15243, 6.925329))
d.paste(at=(25.553115, 19.017598, 2.135079))
d.paste(at=(22.297152, 22.804049, 2.019255))
d.pattern.update(spacing_v=12.0, spacing=12.0)
try:
    m = d.build()
except tw.BuildError as exc:
    print("BuildError", exc)
else:
    print("built", m.is_watertight, m.is_winding_consistent, m.volume > 0)
"""


@pytest.mark.slow  # a fresh interpreter imports the package (2-9 s)
def test_issue_9_lampshade_design_does_not_kill_the_interpreter() -> None:
    # Triangle segfaulted on a merged footprint of this design (issue 9, item 2)
    res = subprocess.run(
        [sys.executable, "-c", LAMPSHADE_STARS],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    last = res.stdout.strip().splitlines()[-1]
    assert last == "built True True True" or last.startswith("BuildError")


# ------------------------------------------------------------ float32-exact solids
def cube_with_split_edge(eps: float) -> tuple[np.ndarray, np.ndarray]:
    """A 10 mm cube whose first edge is split ``eps`` from one end (a sub-float32 edge)."""
    box = trimesh.creation.box((10.0, 10.0, 10.0))
    v, f = box.vertices.copy(), box.faces.copy()
    a, b = int(f[0, 0]), int(f[0, 1])
    twin = next(
        i for i in range(1, len(f)) if any((f[i, k], f[i, (k + 1) % 3]) == (b, a) for k in range(3))
    )
    v = np.vstack([v, v[a] + eps * (v[b] - v[a]) / np.linalg.norm(v[b] - v[a])])
    m = len(v) - 1
    out = []
    for i, t in enumerate(f):
        if i in (0, twin):
            k = next(k for k in range(3) if {t[k], t[(k + 1) % 3]} == {a, b})
            x, y, z = t[k], t[(k + 1) % 3], t[(k + 2) % 3]
            out += [[x, m, z], [m, y, z]]
        else:
            out.append(list(t))
    return v, np.array(out)


def _manifold(v: np.ndarray, f: np.ndarray) -> m3d.Manifold:
    return m3d.Manifold(m3d.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))


def test_printable_collapses_edges_float32_cannot_hold() -> None:
    v, f = cube_with_split_edge(1e-9)
    assert solid_problem(v, f) is None  # closed in double precision ...
    snapped = v.astype(np.float32).astype(np.float64)
    assert "same coordinates" in str(solid_problem(snapped, f))  # ... but not as an STL
    solid = printable(_manifold(v, f))
    assert solid_problem(solid.vertices, solid.faces) is None
    assert np.array_equal(solid.vertices, solid.vertices.astype(np.float32))
    assert len(solid.vertices) == 8
    assert solid.volume == pytest.approx(1000.0, rel=1e-9)


def test_printable_refuses_bodies_closer_than_float32() -> None:
    a = trimesh.creation.box((10.0, 10.0, 10.0))
    b = a.copy()
    b.apply_translation((10.0 + 1e-9,) * 3)  # corner to corner, 1e-9 apart
    v = np.vstack([a.vertices, b.vertices])
    f = np.vstack([a.faces, b.faces + len(a.vertices)])
    with pytest.raises(tw.BuildError, match="finer than a file can store"):
        printable(_manifold(v, f))


# ---------------------------------------------------- every build exports (property)
_STL_SURFACES: dict[str, tw.Surface] = {}


def stl_surface(name: str) -> tw.Surface:
    """A sample written to a float32 STL and loaded back, as a user's part would be."""
    if name not in _STL_SURFACES:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.stl"
            tw.samples.get(name).export(path)
            _STL_SURFACES[name] = tw.Surface.load(path)
    return _STL_SURFACES[name]


def cusp_path(size: float, lobes: int) -> tw.Element:
    """An SVG-like outline with cusps: |cos| lobes meeting at sharp inner points."""
    t = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    r = size * (0.55 + 0.45 * np.abs(np.cos(lobes * t / 2)))
    return tw.Element.from_points(np.c_[r * np.cos(t), r * np.sin(t)])


@st.composite
def designs(draw: st.DrawFn) -> dict:
    shape = draw(st.sampled_from(["star", "thin", "cusps"]))
    size = draw(st.floats(0.5, 3.0))
    if shape == "star":
        element = tw.Element.star(
            points=draw(st.integers(3, 9)), outer=size, inner=size * draw(st.floats(0.12, 0.6))
        )
    elif shape == "thin":
        element = tw.Element.rectangle(width=size, height=size * draw(st.floats(0.04, 0.3)))
    else:
        element = cusp_path(size, draw(st.integers(2, 5)))
    name = draw(st.sampled_from(["plate", "cylinder_grip", "sphere"]))
    kinds = ["bump", "deboss"] + ([] if name == "sphere" else ["hole"])
    return {
        "surface": name,
        "element": element,
        "kind": draw(st.sampled_from(kinds)),
        "anchor": draw(st.integers(0, 10**6)),
        "offsets": draw(st.lists(st.tuples(*[st.floats(-4, 4)] * 3), min_size=1, max_size=8)),
        "rotation": draw(st.floats(0, 360)),
        "scale": draw(st.floats(0.5, 2.0)),
    }


def read_back(data: bytes, suffix: str) -> trimesh.Trimesh:
    """trimesh's own reading of file bytes, vertices merged as a slicer would."""
    loaded = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh", process=False)
    assert isinstance(loaded, trimesh.Trimesh)
    mesh = trimesh.Trimesh(loaded.vertices, loaded.faces, process=False)
    mesh.merge_vertices()
    return mesh


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(designs())
def test_every_build_exports_to_every_format(case: dict) -> None:
    surface = stl_surface(case["surface"])
    design = tw.Design(surface)
    centre = surface.vertices[case["anchor"] % len(surface.vertices)]
    try:
        design.place(case["element"], at=centre, rotation=case["rotation"], scale=case["scale"])
        for off in case["offsets"]:
            design.paste(at=centre + np.array(off))
        params = {"depth": 0.5} if case["kind"] == "deboss" else {}
        design.texture(kind=case["kind"], **params)
    except tw.TabbyError:
        assume(False)
    try:
        solid = design.build()
    except tw.BuildError:
        return
    for suffix in (".stl", ".3mf", ".obj"):
        data = encode(solid, suffix)
        assert solid_problem(*decode(data, suffix)) is None, suffix
        back = read_back(data, suffix)
        assert back.is_watertight and back.is_winding_consistent, suffix
        assert back.volume == pytest.approx(solid.volume, rel=1e-4), suffix


# ---------------------------------------- degenerate designs: a volume or a BuildError
def _tiny_circle_on_sphere(sphere: tw.Surface) -> tw.Design:
    d = tw.Design(sphere)
    d.place(tw.Element.circle(radius=1.0), at=(0.0, 0.0, 30.0), scale=1e-9)
    return d


def _tiny_star_turned_far(grip: tw.Surface) -> tw.Design:
    d = tw.Design(grip)
    d.place(tw.Element.star(), at=(15.0, 0.0, 0.0), scale=1e-9, rotation=1e300)
    return d


def _two_star_holes_through_the_ball(sphere: tw.Surface) -> tw.Design:
    d = tw.Design(sphere)
    top = sphere.vertices[np.argmax(sphere.vertices[:, 2])]
    d.place(tw.Element.star(points=5, outer=2.0, inner=0.8), at=top)
    d.paste(at=top + np.array([1.5, 0.0, 0.0]))  # overlapping: one merged cutter
    d.texture(kind="hole", depth=100.0)
    return d


def _part_a_micron_across(_: tw.Surface) -> tw.Design:
    return tw.Design(tw.Surface(trimesh.creation.icosphere(2, radius=5e-7)))


@pytest.mark.parametrize(
    ("fixture", "make"),
    [
        ("sphere", _tiny_circle_on_sphere),
        ("grip", _tiny_star_turned_far),
        ("sphere", _two_star_holes_through_the_ball),
        ("sphere", _part_a_micron_across),
    ],
)
def test_degenerate_designs_build_a_volume_or_are_refused(
    request: pytest.FixtureRequest, fixture: str, make
) -> None:
    try:  # an element too small to make may be refused up front, before any mapping
        design = make(request.getfixturevalue(fixture))
        solid = design.build()
    except (tw.BuildError, tw.PlacementError) as exc:
        assert str(exc)
        return
    assert solid_problem(solid.vertices, solid.faces) is None
    assert solid.is_watertight and solid.is_winding_consistent and solid.is_volume
    assert solid.volume > 0


def test_an_open_element_solid_is_a_build_error_not_a_manifold_error() -> None:
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    with pytest.raises(tw.BuildError, match="is not closed"):
        _pack_layer([(box.vertices, box.faces[1:])])  # one triangle missing


def test_a_hole_that_meets_no_wall_is_a_build_error(plate: tw.Surface) -> None:
    # a wall of infinite thickness (no wall along the cut) once made an OverflowError
    design = tw.Design(plate)
    p = design.place(tw.Element.circle(radius=1.5), at=(0.0, 0.0, 1.5))
    texture = tw.build.Texture.make("hole", depth=4.0)
    upward = np.array([0.0, 0.0, -1.0])  # rays along -axis leave the part at once
    with pytest.raises(tw.BuildError, match="would not come out of the part"):
        offsets(plate, texture, design.patch(p), "element #1", upward)


def test_a_library_failure_inside_the_build_is_a_build_error(
    grip: tw.Surface, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tabby_widget.build as build

    def broken(*args: object) -> None:
        raise KeyError("triangles")  # what Triangle's wrapper raised once

    design = tw.Design(grip)
    design.place(tw.Element.star(), at=(15.0, 0.0, 0.0))
    monkeypatch.setattr(build, "combine", broken)
    with pytest.raises(tw.BuildError, match="inside a geometry library") as info:
        design.build()
    assert isinstance(info.value.__cause__, KeyError)


def test_a_merged_footprint_error_names_a_few_members_and_how_many_more() -> None:
    """Dots that all merge into one footprint that cannot be bent (a ring round the grip)
    were all listed by number (1,410 of them for a fine grid), and the message ended in
    '.. Move them apart.'"""
    s = tw.Surface(tw.samples.cylinder_grip())
    d = tw.Design(s)
    a = d.place(tw.Element.circle(radius=0.9), at=(15, 0, 5))
    x, y, _ = s.tangent_frame(a.at)
    d.paste(at=s.exp_map(a.at, x, y, np.array([[2.0, 0.0]]))[0][0])
    d.accept()
    n = len(d.placements)
    assert n > 40 and d.pattern.label().startswith(f"row of {n} around")
    with pytest.raises(tw.BuildError) as info:
        d.build()
    message = str(info.value)
    assert message.startswith(f"elements #1, #2, #3, #4, #5, #6, #7, #8 and {n - 8:,} more ")
    assert len(message) < 500 and ".." not in message and message.endswith(" Move them apart.")
