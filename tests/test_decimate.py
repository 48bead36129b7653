"""Simplifying a part over the face limit on request (``Surface.load(path, decimate=N)``).

The grip sample (25,018 triangles, genus 1) written as an STL stands in for a huge scan:
the face limit is lowered instead, so the checks are the same and the files small.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget import cli, log, provenance
from tabby_widget import decimate as simplify

GRIP_FACES = 25_018


@pytest.fixture(scope="module")
def grip_stl(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("decimate") / "grip.stl"
    tw.samples.cylinder_grip().export(path)
    return path


def _faces_in_report(surface: tw.Surface) -> tuple[int, int, float]:
    line = next(r for r in surface.report if r.startswith("simplified"))
    found = re.search(r"from ([\d,]+) to ([\d,]+) triangles .* at most ([\d.e+-]+) mm", line)
    assert found, line
    return int(found[1].replace(",", "")), int(found[2].replace(",", "")), float(found[3])


def test_a_file_over_the_face_limit_is_refused_naming_decimate(grip_stl: Path) -> None:
    with tw.limits.override(max_faces=6_000), pytest.raises(tw.MeshError) as err:
        tw.Surface.load(grip_stl)
    message = str(err.value)
    assert "25,018 triangles, over the limit of 6,000" in message
    assert "decimate=N" in message and "--decimate N" in message


def test_the_count_a_file_declares_is_checked_before_parsing(tmp_path: Path) -> None:
    # a binary STL of 2,000 all-zero triangles: consistent size, nothing a parser could use
    path = tmp_path / "zeros.stl"
    path.write_bytes(b"\0" * 80 + struct.pack("<I", 2_000) + b"\0" * 50 * 2_000)
    with tw.limits.override(max_faces=1_000), pytest.raises(tw.MeshError, match="decimate=N"):
        tw.Surface.load(path)
    # asked to simplify, the file is still refused by the hard ceiling before it is parsed
    with (
        tw.limits.override(max_faces=1_000, max_faces_to_decimate=1_500),
        pytest.raises(
            tw.MeshError,
            match=r"2,000 triangles, too many to simplify, over the "
            r"limit of 1,500 .*max_faces_to_decimate",
        ),
    ):
        tw.Surface.load(path, decimate=500)
    with (
        tw.limits.override(max_faces=1_000, max_faces_to_decimate=1_500),
        pytest.raises(tw.MeshError, match="too many to simplify on loading too"),
    ):
        tw.Surface.load(path)


def test_decimation_keeps_a_closed_solid_of_the_same_genus(grip_stl: Path) -> None:
    original = tw.Surface.load(grip_stl)
    with tw.limits.override(max_faces=6_000):
        small = tw.Surface.load(grip_stl, decimate=5_000)
    m = small.mesh
    assert len(m.faces) <= 5_000
    assert m.is_watertight and m.is_winding_consistent and m.is_volume
    assert m.euler_number == original.mesh.euler_number == 0  # genus 1: a tube
    assert m.body_count == 1
    assert m.volume == pytest.approx(original.mesh.volume, rel=2e-3)
    before, after, deviation = _faces_in_report(small)
    assert (before, after) == (GRIP_FACES, len(m.faces))
    # the reported deviation bounds the distance of the original's vertices to the result
    # (measured here with trimesh's own closest-point query on a sample of them)
    rng = np.random.default_rng(0)
    probe = original.vertices[rng.choice(len(original.vertices), 2_000, replace=False)]
    _, dist, _ = trimesh.proximity.closest_point(m, probe)
    assert dist.max() <= deviation + 1e-9
    assert 0 < deviation < 0.1  # a 1 mm mesh simplified 5x moves by a fraction of its edges


def test_two_bodies_stay_two(tmp_path: Path) -> None:
    a = tw.samples.sphere(radius=5.0)
    b = a.copy()
    b.apply_translation((20.0, 0.0, 0.0))
    path = tmp_path / "two.stl"
    trimesh.util.concatenate([a, b]).export(path)
    surface = tw.Surface.load(path, decimate=1_000)
    assert len(surface.faces) <= 1_000
    assert surface.mesh.body_count == 2 and surface.mesh.euler_number == 4
    assert surface.mesh.is_volume
    assert sum(r.endswith("united (manifold3d)") for r in surface.report) == 1  # said once


def test_a_part_already_small_enough_is_not_touched(grip_stl: Path) -> None:
    plain = tw.Surface.load(grip_stl)
    asked = tw.Surface.load(grip_stl, decimate=100_000)
    assert np.array_equal(plain.vertices, asked.vertices)
    assert np.array_equal(plain.faces, asked.faces)
    assert not any(r.startswith("simplified") for r in asked.report)


def test_an_unreachable_target_is_refused(grip_stl: Path) -> None:
    with pytest.raises(tw.MeshError, match=r"could only be simplified to \d+ triangles, not the 8"):
        tw.Surface.load(grip_stl, decimate=8)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (3, "at least 4 triangles, got 3"),
        (-10, "at least 4 triangles, got -10"),
        (2.5, "a whole number of triangles, got 2.5"),
        ("1000", "a whole number of triangles, got '1000'"),
        (True, "a whole number of triangles, got True"),
        (float("nan"), "a whole number of triangles, got nan"),
        (10**30, "asks for more triangles than a surface may have .*max_faces"),
    ],
)
def test_bad_targets_are_refused(grip_stl: Path, value: object, message: str) -> None:
    with pytest.raises(tw.MeshError, match=message):
        tw.Surface.load(grip_stl, decimate=value)  # type: ignore[arg-type]


def test_a_result_that_breaks_the_solid_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    grip = tw.Surface(tw.samples.cylinder_grip(resolution=3.0)).mesh
    ball = tw.samples.sphere(radius=10.0, resolution=5.0)

    def open_result(v, f, n, block):  # a library answer with a hole
        return v, f[1:], None, None

    def other_genus(v, f, n, block):
        return np.asarray(ball.vertices), np.asarray(ball.faces), None, None

    monkeypatch.setattr(simplify.igl, "qslim", open_result)
    with pytest.raises(tw.MeshError, match="broke the solid: it is no longer closed"):
        simplify.decimate(grip, len(grip.faces) - 1, "grip.stl")
    monkeypatch.setattr(simplify.igl, "qslim", other_genus)
    with pytest.raises(tw.MeshError, match="Euler number changed from 0 to 2"):
        simplify.decimate(grip, len(grip.faces) - 1, "grip.stl")


def test_save_and_replay_reproduce_the_simplified_surface(grip_stl: Path, tmp_path: Path) -> None:
    with tw.limits.override(max_faces=6_000):
        design = tw.Design(tw.Surface.load(grip_stl, decimate=4_000))
        design.place(tw.Element.circle(radius=2.0), at=(15.0, 0.0, 0.0))
        saved = tmp_path / "grip.tabby.json"
        design.save(saved)
        record = log.parse(saved.read_text())["surface"]
        assert record["decimate"] == 4_000 and "mesh" not in record  # named, not embedded
        replayed = tw.Design.load(saved)
        namespace: dict[str, object] = {}
        exec(design.to_code(), namespace)
    for other in (replayed, namespace["design"]):
        assert isinstance(other, tw.Design)
        assert np.array_equal(other.surface.vertices, design.surface.vertices)
        assert np.array_equal(other.surface.faces, design.surface.faces)
        assert other.placements[0].point == pytest.approx(design.placements[0].point, abs=0)


def test_a_hostile_decimate_in_a_saved_design_is_refused(grip_stl: Path) -> None:
    sha = provenance.file_sha256(grip_stl)
    for bad in ("4000; import os", [4000], 10**30):
        doc = {"format": "tabby-design", "version": log.VERSION, "log": []}
        doc["surface"] = {"path": str(grip_stl), "sha256": sha, "decimate": bad}
        with pytest.raises(tw.LogError, match="decimate"):
            log.read_document(doc)


def test_open_and_the_cli_simplify_on_request(grip_stl: Path, tmp_path: Path, capsys) -> None:
    with tw.limits.override(max_faces=6_000):
        app = tw.open(grip_stl, decimate=3_000, autosave=False)
        assert len(app.design.surface.faces) <= 3_000
        with pytest.raises(tw.TabbyError, match="decimate= simplifies a mesh file"):
            tw.open("plate", decimate=3_000, autosave=False)
        out = tmp_path / "small.stl"
        assert cli.main(["-q", "check", str(grip_stl), "--decimate", "3000", "-o", str(out)]) == 0
        printed = capsys.readouterr().out
        assert "simplified from 25,018 to" in printed
        written = trimesh.load_mesh(out)
        assert len(written.faces) <= 3_000 and written.is_watertight
        assert cli.main(["-q", "check", str(grip_stl)]) == 2
        assert "--decimate N" in capsys.readouterr().err


def test_an_inside_out_part_is_turned_and_simplified(tmp_path: Path) -> None:
    grip = tw.samples.cylinder_grip(resolution=2.0)
    inverted = trimesh.Trimesh(grip.vertices, grip.faces[:, ::-1], process=False)
    path = tmp_path / "inside-out.stl"
    inverted.export(path)
    with tw.limits.override(max_faces=2_000):  # over the limit: the cheap clean-up turns it
        surface = tw.Surface.load(path, decimate=2_000)
    assert len(surface.faces) <= 2_000 and surface.mesh.is_volume
    assert surface.mesh.volume == pytest.approx(grip.volume, rel=5e-3)
    assert any("right way out" in r for r in surface.report)


def test_an_open_part_over_the_limit_is_refused_before_simplifying(tmp_path: Path) -> None:
    grip = tw.samples.cylinder_grip(resolution=2.0)
    path = tmp_path / "open.stl"
    trimesh.Trimesh(grip.vertices, grip.faces[1:], process=False).export(path)
    with (
        tw.limits.override(max_faces=len(grip.faces) - 10),
        pytest.raises(tw.MeshError, match="simplified as it loads only if it is a closed solid"),
    ):
        tw.Surface.load(path, decimate=2_000)
    # under the face limit it is repaired first (the hole closed), then simplified
    surface = tw.Surface.load(path, decimate=2_000)
    assert any("closed small holes" in r for r in surface.report)
    assert len(surface.faces) <= 2_000 and surface.mesh.is_volume
