"""Elements bent onto surfaces by the exponential map keep their geodesic size."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import tabby_widget as tw
from tabby_widget.geodesic import log_coords


def _smooth_cylinder(radius: float = 10.0, height: float = 40.0) -> tw.Surface:
    return tw.Surface(trimesh.creation.cylinder(radius=radius, height=height, sections=512))


def _smooth_cone(radius: float = 12.0, height: float = 30.0) -> tw.Surface:
    return tw.Surface(trimesh.creation.cone(radius=radius, height=height, sections=512))


def _sphere(radius: float) -> tw.Surface:
    return tw.Surface(trimesh.creation.icosphere(subdivisions=6, radius=radius))


def _boundary_radii_cylinder(points: np.ndarray, anchor: np.ndarray, radius: float) -> np.ndarray:
    t = np.arctan2(points[:, 1], points[:, 0]) - np.arctan2(anchor[1], anchor[0])
    t = (t + np.pi) % (2 * np.pi) - np.pi
    return np.hypot(radius * t, points[:, 2] - anchor[2])


def _boundary_radii_cone(
    points: np.ndarray, anchor: np.ndarray, apex: np.ndarray, radius: float, height: float
) -> np.ndarray:
    """Geodesic distances on a cone, by unrolling it into a plane sector."""
    k = radius / np.hypot(radius, height)  # unrolled angle per turn

    def unroll(p: np.ndarray) -> np.ndarray:
        s = np.linalg.norm(p - apex, axis=-1)
        theta = np.arctan2(p[..., 1], p[..., 0])
        return np.stack([s, theta], axis=-1)

    pa = unroll(anchor)
    pb = unroll(points)
    dtheta = (pb[:, 1] - pa[1] + np.pi) % (2 * np.pi) - np.pi
    return np.sqrt(pa[0] ** 2 + pb[:, 0] ** 2 - 2 * pa[0] * pb[:, 0] * np.cos(k * dtheta))


def _circle_boundary(design: tw.Design, p: tw.Placement) -> np.ndarray:
    patch = design.patch(p)
    return patch.points[np.unique(patch.boundary)]


@pytest.mark.parametrize("angle", [0.0, 40.0, 90.0])
def test_circle_on_cylinder_keeps_its_geodesic_radius(angle: float) -> None:
    s = _smooth_cylinder()
    d = tw.Design(s)
    r = 3.0
    p = d.place(tw.Element.circle(radius=r), at=(10.0, 0.0, 2.0), rotation=angle)
    radii = _boundary_radii_cylinder(_circle_boundary(d, p), p.point, 10.0)
    assert np.abs(radii / r - 1).max() < 0.01


def test_circle_on_cone_keeps_its_geodesic_radius() -> None:
    radius, height = 12.0, 30.0
    s = _smooth_cone(radius, height)
    apex = np.array([0.0, 0.0, height])
    d = tw.Design(s)
    r = 2.5
    z = 12.0
    rz = radius * (1 - z / height)
    p = d.place(tw.Element.circle(radius=r), at=(rz, 0.0, z))
    radii = _boundary_radii_cone(_circle_boundary(d, p), p.point, apex, radius, height)
    assert np.abs(radii / r - 1).max() < 0.01


def test_circle_on_sphere_of_ten_radii_within_three_percent() -> None:
    r = 1.5
    s = _sphere(10 * r)
    d = tw.Design(s)
    p = d.place(tw.Element.circle(radius=r), at=(0.3, 10 * r, 2.0))
    b = _circle_boundary(d, p)
    u = b / np.linalg.norm(b, axis=1, keepdims=True)
    a = p.point / np.linalg.norm(p.point)
    geodesic = 10 * r * np.arccos(np.clip(u @ a, -1, 1))
    assert np.abs(geodesic / r - 1).max() < 0.03


def test_rotation_and_scale_act_in_the_tangent_plane(grip: tw.Surface) -> None:
    d = tw.Design(grip)
    rect = tw.Element.rectangle(width=6.0, height=1.0)
    r_out = float(np.linalg.norm(grip.vertices[:, :2], axis=1).max())
    flat = d.place(rect, at=(r_out, 0.0, 0.0))
    turned = d.place(rect, at=(-r_out, 0.0, 0.0), rotation=90.0, scale=2.0)
    pf, pt = d.patch(flat), d.patch(turned)
    # unturned: the long side runs around the cylinder (horizontal), turned: along the axis
    assert np.ptp(pf.points[:, 2]) == pytest.approx(1.0, abs=0.02)
    assert np.ptp(pt.points[:, 2]) == pytest.approx(12.0, abs=0.05)
    assert pt.area == pytest.approx(4 * pf.area, rel=0.01)


def test_orientation_is_upright_on_walls_and_consistent(grip: tw.Surface) -> None:
    """Element +y is world +z (projected) on a wall, at every angle around the grip."""
    for theta in np.linspace(0, 2 * np.pi, 7):
        sp = grip.snap((20 * np.cos(theta), 20 * np.sin(theta), 5.0))
        x, y, n = grip.tangent_frame(sp)
        assert y[2] > 0.999 and abs(y @ n) < 1e-12
        assert np.cross(x, y) == pytest.approx(n, abs=1e-9)
        assert x @ np.array([-np.sin(theta), np.cos(theta), 0.0]) > 0.999  # x runs around


def test_log_coords_invert_the_exp_map(sphere: tw.Surface) -> None:
    sp = sphere.snap((0.0, 0.0, 25.0))
    x, y, _ = sphere.tangent_frame(sp)
    uv = np.array([[3.0, -2.0]])
    target = sphere.exp_map(sp, x, y, uv)[0][0]
    got, jac = log_coords(sphere, sp, x, y, target)
    assert got == pytest.approx(uv[0], abs=1e-6)
    assert np.linalg.norm(jac, axis=0) == pytest.approx([1, 1], abs=0.05)


def test_flat_shortcut_matches_traced_geodesics(plate: tw.Surface) -> None:
    sp = plate.snap((1.0, 2.0, plate.vertices[:, 2].max()))
    x, y, _ = plate.tangent_frame(sp)
    uv = np.random.default_rng(0).uniform(-4, 4, (50, 2))
    fast = plate.exp_map(sp, x, y, uv)[0]
    traced = np.array(
        [plate.tracer.trace_geodesic_from_face(sp.face, sp.bary, u * x + v * y)[-1] for u, v in uv]
    )
    assert np.abs(fast - traced).max() < 1e-6


def test_element_larger_than_the_surface_is_refused() -> None:
    small = tw.Surface(trimesh.creation.icosphere(subdivisions=3, radius=2.0))
    d = tw.Design(small)
    with pytest.raises(tw.PlacementError, match="does not fit on the surface"):
        d.place(tw.Element.circle(radius=8.0), at=(0, 0, 2.0))
    assert d.placements == [] and d.log == []


@pytest.mark.parametrize(
    "at",
    [(np.nan, 0.0, 0.0), (0.0, np.inf, 0.0), (1.0, 2.0), "here", None, (1, 2, 3, 4)],
)
def test_bad_points_are_refused_and_change_nothing(grip: tw.Surface, at: object) -> None:
    d = tw.Design(grip)
    d.place(tw.Element.circle(), at=(20.0, 0.0, 0.0))
    before = (d.state, d.log)
    with pytest.raises(tw.PlacementError):
        d.place(tw.Element.circle(), at=at)
    with pytest.raises(tw.PlacementError):
        d.paste(at=at)
    assert (d.state, d.log) == before


@pytest.mark.parametrize(
    "sp",
    [
        (10**9, (1.0, 0.0, 0.0)),
        (0, (0.5, 0.5, 0.5)),
        (0, (np.nan, 0.5, 0.5)),
        (0, (-0.5, 1.0, 0.5)),
    ],
)
def test_bad_surface_points_are_refused(grip: tw.Surface, sp: tuple) -> None:
    d = tw.Design(grip)
    with pytest.raises(tw.PlacementError):
        d.place(tw.Element.circle(), at=tw.SurfacePoint(*sp))
    assert d.placements == []


@pytest.mark.parametrize(
    ("rotation", "scale"), [(np.nan, 1.0), (0.0, 0.0), (0.0, -1.0), (0.0, np.inf)]
)
def test_bad_rotation_or_scale(grip: tw.Surface, rotation: float, scale: float) -> None:
    d = tw.Design(grip)
    with pytest.raises(tw.PlacementError):
        d.place(tw.Element.circle(), at=(20.0, 0.0, 0.0), rotation=rotation, scale=scale)
    assert d.placements == []
