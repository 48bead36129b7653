"""Bodies that touch along an edge or at a vertex (OpenSCAD, Tinkercad) load as solids."""

from __future__ import annotations

import re
from pathlib import Path

import igl
import numpy as np
import pytest
import trimesh
from real_parts import (
    TOUCHING,
    as_stl,
    boxes_sharing_a_face,
    horn_torus,
    joined,
    stacked_cylinders,
    with_dangling_sheet,
    with_double_sided_flap,
    with_fin,
)

import tabby_widget as tw
from tabby_widget.touching import MAX_SEPARATION, SEPARATION, back_to_back, nonmanifold_edges


def _edge_counts(mesh: trimesh.Trimesh) -> np.ndarray:
    return np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)[1]


@pytest.mark.parametrize("name", list(TOUCHING))
def test_input_really_touches(tmp_path: Path, name: str) -> None:
    """The generated files are what CAD tools emit: not 2-manifold once read."""
    raw = trimesh.load_mesh(as_stl(TOUCHING[name]().mesh, tmp_path / "p.stl"))
    counts = _edge_counts(raw)
    if name == "vertex":
        assert counts.max() == 2  # manifold edges, one vertex shared by two fans
        assert len(raw.split(only_watertight=False)) == 2
    else:
        assert counts.max() == 4


@pytest.mark.parametrize("name", list(TOUCHING))
def test_touching_bodies_load_as_a_true_solid(tmp_path: Path, name: str) -> None:
    part = TOUCHING[name]()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / f"{name}.stl"))
    assert s.mesh.is_watertight and s.mesh.is_volume
    assert s.mesh.volume == pytest.approx(part.volume, rel=1e-3)
    assert s.mesh.euler_number == part.euler
    assert len(s.mesh.split(only_watertight=False)) == part.shells
    # an STL of the loaded solid reads back as a closed 2-manifold volume
    out = tmp_path / "out.stl"
    out.write_bytes(trimesh.exchange.stl.export_stl(s.mesh))
    back = trimesh.load_mesh(out)
    assert back.is_watertight and back.is_volume
    assert len(back.vertices) == len(s.mesh.vertices)  # nothing merged again
    assert _edge_counts(back).max() == 2
    assert back.volume == pytest.approx(part.volume, rel=1e-3)


@pytest.mark.parametrize("name", list(TOUCHING))
def test_the_report_names_the_repair_and_the_distance(tmp_path: Path, name: str) -> None:
    part = TOUCHING[name]()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / f"{name}.stl"))
    text = "\n".join(s.report)
    if name != "vertex":
        assert re.search(r"split \d+ edges? shared by more than two triangles", text)
    found = re.search(
        r"separated touching bodies at (\d+) places?: moved (\d+) vertices ([\d.e-]+) apart", text
    )
    assert found, text
    moved = float(found[3])
    assert moved == pytest.approx(min(SEPARATION * s.mesh.scale, MAX_SEPARATION), rel=0.05)
    assert int(found[2]) >= 2 * int(found[1])


def test_edge_contact_moves_only_the_contact(tmp_path: Path) -> None:
    part = TOUCHING["edge"]()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / "edge.stl"))
    v = s.mesh.vertices
    corners = np.vstack([b.vertices for b in part.bodies])
    nearest = np.linalg.norm(v[:, None, :] - corners[None, :, :], axis=2).min(axis=1)
    moved = nearest > 1e-9
    assert moved.sum() == 4  # the two ends of the shared edge, one copy per body
    assert nearest.max() <= 1.01 * SEPARATION * s.mesh.scale
    bodies = s.mesh.split(only_watertight=False)
    assert len(bodies) == 2
    gap = np.linalg.norm(bodies[0].vertices[:, None] - bodies[1].vertices[None], axis=2).min()
    assert gap > 1e-5 * s.mesh.scale


def test_chess_piece_keeps_its_enclosed_cavity(tmp_path: Path) -> None:
    """The collar ring closed by the base below and the neck above encloses a void."""
    part = TOUCHING["chess"]()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / "chess.stl"))
    shells = sorted(s.mesh.split(only_watertight=False), key=lambda m: m.volume)
    assert len(shells) == 2
    assert shells[0].volume == pytest.approx(-np.pi * 5.0**2 * 1.5, rel=0.02)
    assert s.mesh.contains([[0.0, 0.0, 3.0], [0.0, 0.0, 12.0], [6.0, 0.0, 7.0]]).all()
    assert not s.mesh.contains([[0.0, 0.0, 6.75], [0.0, 0.0, 18.0]]).any()


@pytest.mark.parametrize(
    ("make", "faces"), [(with_fin, "1 triangle"), (with_dangling_sheet, "2 triangles")]
)
def test_what_cannot_be_repaired_is_refused_with_a_place(make, faces: str) -> None:
    mesh = make()
    with pytest.raises(tw.MeshError, match=rf"{faces} with no volume on either side") as info:
        tw.Surface(mesh)
    where = re.search(r"at \(([-\d.]+), ([-\d.]+), ([-\d.]+)\)", str(info.value))
    assert where is not None
    point = np.array([float(c) for c in where.groups()])
    # the named place is on the offending triangles (to the message's rounding)
    extra = mesh.faces[-1 if faces == "1 triangle" else -2 :]
    fin = trimesh.Trimesh(mesh.vertices, extra, process=False)
    _, distance, _ = trimesh.proximity.closest_point(fin, point[None])
    assert distance[0] <= 0.01


@pytest.mark.parametrize(
    "make",
    [lambda: boxes_sharing_a_face(True), lambda: boxes_sharing_a_face(False), stacked_cylinders],
    ids=["same-triangles", "other-diagonals", "cylinders"],
)
def test_bodies_touching_face_to_face_become_one(tmp_path: Path, make) -> None:
    part = make()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / "stack.stl"))
    assert s.mesh.is_watertight and s.mesh.is_volume
    assert s.mesh.volume == pytest.approx(part.volume, rel=1e-6)
    assert len(s.mesh.split(only_watertight=False)) == 1 and s.mesh.euler_number == 2
    lo, hi = (
        np.min([b.bounds[0] for b in part.bodies], 0),
        np.max([b.bounds[1] for b in part.bodies], 0),
    )
    assert np.allclose(s.mesh.bounds, [lo, hi], atol=1e-5)
    assert any("face to face" in line or "united" in line for line in s.report), s.report


def test_double_sided_flap_is_refused_not_dropped() -> None:
    with pytest.raises(tw.MeshError, match=r"4 triangles with no volume on either side") as info:
        tw.Surface(with_double_sided_flap())
    where = re.search(r"at \(([-\d.]+), ([-\d.]+), ([-\d.]+)\)", str(info.value))
    assert where is not None and float(where[2]) < 0  # on the flap, off the cube


def test_a_design_on_a_touching_bodies_part_builds_and_exports(tmp_path: Path) -> None:
    part = TOUCHING["chess"]()
    s = tw.Surface.load(as_stl(part.mesh, tmp_path / "chess.stl"))
    design = tw.Design(s)
    design.place(tw.Element.circle(radius=1.0), at=(6.5, 0.0, 3.0))
    design.texture(kind="bump", height=0.5)
    solid = design.build()
    assert solid.is_watertight and solid.is_volume
    assert solid.volume > s.mesh.volume
    back = trimesh.load_mesh(design.export(tmp_path / "out.stl"))
    assert back.is_watertight and back.is_volume
    assert back.volume == pytest.approx(solid.volume, rel=1e-4)


def test_short_contact_edges_limit_the_distance_moved(tmp_path: Path) -> None:
    """Two thin plates (0.001 thick) touching along an edge only as long as that."""
    a = trimesh.creation.box((10.0, 10.0, 0.001))
    b = a.copy()
    b.apply_translation((10.0, 10.0, 0.0))
    part = joined([a, b])
    s = tw.Surface(part)
    found = re.search(r"moved \d+ vertices ([\d.e-]+) apart", "\n".join(s.report))
    assert found and float(found[1]) == pytest.approx(0.25 * 0.001, rel=0.02)
    assert s.mesh.volume == pytest.approx(a.volume + b.volume, rel=1e-3)
    back = trimesh.load_mesh(as_stl(s.mesh, tmp_path / "plates.stl"))
    assert back.is_watertight and back.is_volume and _edge_counts(back).max() == 2


@pytest.mark.parametrize(
    ("faces", "dropped"),
    [
        ([[0, 1, 2], [2, 1, 0], [0, 1, 3]], [True, True, False]),  # wound each way: a wall
        ([[0, 1, 2], [1, 2, 0]], [False, False]),  # the same triangle twice, same winding
        ([[0, 1, 2], [2, 1, 0], [0, 1, 2]], [False, False, False]),  # three copies: not a pair
    ],
)
def test_back_to_back_pairs(faces: list[list[int]], dropped: list[bool]) -> None:
    assert back_to_back(np.array(faces)).tolist() == dropped


def test_nonmanifold_edges_counts_edges_of_three_or_more_triangles() -> None:
    assert nonmanifold_edges(np.array([[0, 1, 2], [1, 0, 3]])) == 0
    assert nonmanifold_edges(np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])) == 1
    assert nonmanifold_edges(np.array(TOUCHING["chess"]().mesh.faces)) == 0  # not merged yet


def test_a_shell_touching_itself_at_a_point_is_split_there(tmp_path: Path) -> None:
    part = horn_torus()
    raw = trimesh.load_mesh(as_stl(part.mesh, tmp_path / "bead.stl"))
    assert raw.is_watertight and len(raw.split(only_watertight=False)) == 1
    assert _pinched(raw) == 1
    s = tw.Surface.load(tmp_path / "bead.stl")
    assert "split 1 vertex where the surface touches itself at a point" in "\n".join(s.report)
    assert s.mesh.volume == pytest.approx(raw.volume, rel=1e-3)
    assert len(s.mesh.split(only_watertight=False)) == 1 and s.mesh.euler_number == 2
    back = trimesh.load_mesh(as_stl(s.mesh, tmp_path / "out.stl"))
    assert back.is_watertight and back.is_volume and _pinched(back) == 0


def _pinched(mesh: trimesh.Trimesh) -> int:
    return int((~igl.is_vertex_manifold(np.asarray(mesh.faces, dtype=np.int64))).sum())
