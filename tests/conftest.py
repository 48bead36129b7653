"""Shared fixtures: sample surfaces (built once per session) and 3x3 placement helpers."""

from __future__ import annotations

from collections.abc import Callable

import manifold3d as m3d
import numpy as np
import pytest
import trimesh

import tabby_widget as tw


def _surface(mesh: trimesh.Trimesh) -> tw.Surface:
    return tw.Surface(mesh)


@pytest.fixture(scope="session")
def plate() -> tw.Surface:
    return tw.Surface(tw.samples.plate())


@pytest.fixture(scope="session")
def grip() -> tw.Surface:
    return tw.Surface(tw.samples.cylinder_grip())


@pytest.fixture(scope="session")
def sphere() -> tw.Surface:
    return tw.Surface(tw.samples.sphere())


@pytest.fixture(scope="session")
def cone() -> tw.Surface:
    return tw.Surface(tw.samples.cone())


@pytest.fixture(scope="session")
def lampshade() -> tw.Surface:
    return tw.Surface(tw.samples.lampshade())


@pytest.fixture(scope="session")
def ball_shell() -> tw.Surface:
    """A hollow ball: radius 20 outside, a closed 2 mm wall (for holes into a cavity)."""
    outer = m3d.Manifold.sphere(20.0, 160)
    inner = m3d.Manifold.sphere(18.0, 160)
    mesh = (outer - inner).to_mesh()
    return tw.Surface(trimesh.Trimesh(mesh.vert_properties[:, :3], mesh.tri_verts, process=False))


def grid_points(surface: tw.Surface, where: str, spacing: float) -> list[np.ndarray]:
    """3x3 points (snapped to the surface) on a named part of a sample, spaced ~``spacing``."""
    v = surface.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    offs = [-spacing, 0.0, spacing]
    pts: list[np.ndarray] = []
    if where == "top":  # plate: the top face
        c = (lo + hi) / 2
        pts = [np.array([c[0] + a, c[1] + b, hi[2]]) for b in offs for a in offs]
    elif where == "side":  # cylinder / cone side around +x, axis z
        zc = (lo[2] + hi[2]) / 2
        for b in offs:
            z = zc + b
            r = _radius_at(surface, z)
            for a in offs:
                t = a / r
                pts.append(np.array([r * np.cos(t), r * np.sin(t), z]))
    elif where == "ball":  # sphere centred at the bbox centre
        c = (lo + hi) / 2
        r = (hi[0] - lo[0]) / 2
        for b in offs:
            for a in offs:
                lat, lon = b / r, a / r
                pts.append(
                    c
                    + r
                    * np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
                )
    else:
        raise ValueError(where)
    return [surface.point(surface.snap(p)) for p in pts]


def _radius_at(surface: tw.Surface, z: float) -> float:
    """Outer radius of a solid of revolution (axis z) at height z."""
    v = surface.vertices
    band = np.abs(v[:, 2] - z) < 0.05 * np.ptp(v[:, 2]) + 1e-9
    return float(np.linalg.norm(v[band, :2], axis=1).max())


def place_grid(
    design: tw.Design, element: tw.Element, where: str, spacing: float
) -> list[tw.Placement]:
    """Place a 3x3 grid: one ``place`` and eight ``paste``s."""
    pts = grid_points(design.surface, where, spacing)
    out = [design.place(element, at=pts[0])]
    out += [design.paste(at=p) for p in pts[1:]]
    return out


@pytest.fixture
def make_design() -> Callable[[tw.Surface], tw.Design]:
    return tw.Design
