"""Auto-completion: infer the pattern a designer has in mind from a few demonstrations.

:func:`demonstration` picks the trailing run of repeated placements; :func:`infer` reads
their geometry in the first one's chart (:func:`~tabby_widget.geodesic.log_coords`) and
returns ranked :class:`Suggestion` s:

* two placements: a row (best) and the perpendicular twin grid with the same spacing;
* three or more: a refined row if collinear and equally spaced, a grid if one is off the
  line (two independent steps, lattice-reduced), a curve if the line bends gently;
* three or more: rotation and scale progressions fitted to the demonstrations (per step
  along the primary direction) and carried by the pattern;
* rows near a parallel of a surface of revolution close as loops (``loop=True``).

Nonsense (placements on top of each other, across regions, no repetition) yields no
suggestion, never an exception.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import TabbyError
from .geodesic import log_coords
from .patterns import LOOP_ANGLE, Pattern, Spec, revolution_axis
from .surface import Surface

if TYPE_CHECKING:
    from .design import Placement

__all__ = ["Suggestion", "demonstration", "infer"]

#: Two placements closer than this fraction of the element size are "on top of each other".
SAME_SPOT = 0.25
#: Collinearity and equal-spacing tolerances for refining a row (degrees, fraction).
ROW_ANGLE, ROW_RATIO = 8.0, 0.10
#: Largest turn per step (degrees) still read as a gently bending curve.
CURVE_ANGLE = 40.0


@dataclass(frozen=True)
class Suggestion:
    """One ranked completion.

    Attributes
    ----------
    kind : str
      'row', 'grid' or 'curve'.
    label : str
      Short, human ("grid 7 x 5, 4.0 mm").
    score : float
      Higher is better.
    pattern : Pattern
    specs : tuple of Spec
      The completed texture, INCLUDING elements at (or within a tiny snapping distance
      of) the demonstrations, so accepting replaces the demonstrations by ``specs``.
      Empty when :func:`infer` ran with ``fill=False``.
    key : str
      Stable identifier (kind + rounded parameters) for rejection.
    """

    kind: str
    label: str
    score: float
    pattern: Pattern
    specs: tuple[Spec, ...]
    key: str


def _similar(a: Placement, b: Placement) -> bool:
    if a.element == b.element:
        return True
    if a.element.name != b.element.name:
        return False
    sa, sb = a.element.size * a.scale, b.element.size * b.scale
    return abs(sa - sb) <= 0.2 * max(sa, sb)


def demonstration(placements: Sequence[Placement]) -> list[Placement]:
    """The trailing run of placements that repeat the last one's element.

    Same element (by value) or same name with a placed size within 20%.
    """
    ps = list(placements)
    if not ps:
        return []
    run = [ps[-1]]
    for p in reversed(ps[:-1]):
        if not _similar(p, ps[-1]):
            break
        run.append(p)
    return run[::-1]


def _key(p: Pattern) -> str:
    def r(x: float, q: float) -> float:
        return round(x / q) * q + 0.0

    parts = [p.kind, "loop" if p.loop else "open"]
    if p.kind == "curve":
        parts.append(f"s{r(p.spacing or 0.0, 0.1):.1f}")
    else:
        for step in (p.step_u, p.step_v):
            if step is not None:
                ln = math.hypot(*step)
                ang = math.degrees(math.atan2(step[1], step[0])) % 180.0
                parts.append(f"{r(ln, 0.1):.1f}@{r(ang, 5.0) % 180:.0f}")
    parts.append(f"r{r(p.rotation_step, 1.0):.0f}")
    parts.append(f"k{r(p.scale_step, 0.01):.2f}")
    return ":".join(parts)


def _turn(a: np.ndarray, b: np.ndarray) -> float:
    """Signed angle (degrees) from 2D vector a to b."""
    return math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b))


def _wrap(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0


def _progression(values: np.ndarray, index: np.ndarray, tol: float) -> float:
    """Least-squares step of ``values`` per ``index``; 0 unless it fits within ``tol``."""
    if len(np.unique(index)) < 3 and len(values) < 3:
        return 0.0
    if np.ptp(index) == 0:
        return 0.0
    A = np.stack([np.ones_like(index, dtype=float), index.astype(float)], axis=1)
    coef, *_ = np.linalg.lstsq(A, values, rcond=None)
    if np.abs(A @ coef - values).max() > tol or abs(coef[1]) < tol / 4:
        return 0.0
    return float(coef[1])


def _loop_ok(surface: Surface, mask: np.ndarray, demo: Placement, step: np.ndarray) -> bool:
    """Whether a row with ``step`` (2D, the anchor frame) runs near a parallel."""
    axis = revolution_axis(surface, mask)
    if axis is None:
        return False
    c, a = axis
    x0, y0, n0 = surface.tangent_frame(demo.at, 0.0)
    p = surface.point(demo.at)
    r = p - c - ((p - c) @ a) * a
    if np.linalg.norm(r) < 1e-6 * surface.scale:
        return False
    t = np.cross(a, r)
    t -= (t @ n0) * n0
    u = step[0] * x0 + step[1] * y0
    cos = abs(u @ t) / (np.linalg.norm(u) * np.linalg.norm(t))
    return cos >= math.cos(math.radians(LOOP_ANGLE))


def infer(
    surface: Surface,
    demos: Sequence[Placement],
    mask: np.ndarray | None = None,
    rejected: frozenset[str] = frozenset(),
    *,
    fill: bool = True,
    refused: list[str] | None = None,
) -> list[Suggestion]:
    """Ranked suggestions completing the demonstrations ``demos`` inside the region.

    Parameters
    ----------
    surface : Surface
    demos : sequence of Placement
      Usually ``demonstration(design.placements)``; two or more.
    mask : (m,) bool, optional
      The region (per face); default the whole surface.
    rejected : frozenset of str
      :attr:`Suggestion.key` s not to offer again.
    fill : bool
      Generate the specs (and counts in labels); False for inference alone.
    refused : list of str, optional
      Filled with the reasons candidates were dropped while generating them (e.g. a
      pattern over ``tw.limits.max_elements``), so a caller can say why nothing is offered.

    Returns
    -------
    list of Suggestion
      Best first; empty for nonsense input. Never raises for bad demonstrations.
    """
    try:
        m = (
            np.ones(len(surface.faces), dtype=bool)
            if mask is None
            else np.asarray(mask, dtype=bool)
        )
        patterns = _candidates(surface, list(demos), m)
    except (TabbyError, np.linalg.LinAlgError, ValueError, IndexError):
        return []
    out = []
    seen = set()
    for score, pat in patterns:
        key = _key(pat)
        if key in rejected or key in seen:
            continue
        seen.add(key)
        try:
            specs = tuple(pat.generate(surface, m)) if fill else ()
        except TabbyError as exc:
            if refused is not None:
                refused.append(f"{pat.label()}: {exc}")
            continue
        except (ValueError, IndexError):
            continue
        if fill:
            specs = _with_demos(surface, specs, demos, pat)
            if len(specs) <= len(demos) and pat.kind != "curve":
                continue  # nothing added: not a useful suggestion
        out.append(Suggestion(pat.kind, pat.label(), score, pat, specs, key))
    out.sort(key=lambda s: -s.score)
    return out


def _with_demos(
    surface: Surface, specs: tuple[Spec, ...], demos: Sequence[Placement], pat: Pattern
) -> tuple[Spec, ...]:
    """Make sure every demonstration has a spec at (or next to) it."""
    if not specs:
        return tuple(Spec(d.at, d.rotation, d.scale) for d in demos)
    pts = pat._extra.get("centres")  # from the generate() that made ``specs``
    if pts is None or len(pts) != len(specs):
        faces = np.array([s.at.face for s in specs])
        pts = surface.points(faces, np.array([s.at.bary for s in specs]))
    tol = 0.25 * min(pat.spacings)
    extra = [
        Spec(d.at, d.rotation, d.scale)
        for d in demos
        if np.linalg.norm(pts - surface.point(d.at), axis=1).min() > tol
    ]
    return specs + tuple(extra)


def _candidates(
    surface: Surface, demos: list[Placement], mask: np.ndarray
) -> list[tuple[float, Pattern]]:
    if len(demos) < 2:
        return []
    if not all(0 <= d.at.face < len(mask) and mask[d.at.face] for d in demos):
        return []  # a demonstration across regions, or outside the region
    d0 = demos[0]
    el, size = d0.element, d0.element.size * d0.scale
    x0, y0, _ = surface.tangent_frame(d0.at, 0.0)
    uv = [np.zeros(2)]
    for d in demos[1:]:
        q, _ = log_coords(surface, d0.at, x0, y0, surface.point(d.at))
        uv.append(np.asarray(q, dtype=float))
    uv_a = np.array(uv)
    steps = np.diff(uv_a, axis=0)
    lens = np.linalg.norm(steps, axis=1)
    if lens.min() < SAME_SPOT * size or not np.all(np.isfinite(uv_a)):
        return []
    base: dict[str, Any] = {"element": el, "at": d0.at, "rotation": d0.rotation, "scale": d0.scale}
    rots = np.array([d.rotation for d in demos])
    rots = rots[0] + np.array([_wrap(r - rots[0]) for r in rots])
    scales = np.array([d.scale for d in demos])
    out: list[tuple[float, Pattern]] = []

    def row(step: np.ndarray, score: float, index: np.ndarray | None) -> None:
        rs = ss = 0.0
        if index is not None and len(demos) >= 3:
            rs = _progression(rots, index, 2.0)
            ss = _progression(scales, index, 0.02)
        loop = _loop_ok(surface, mask, d0, step)
        tw_ = (float(step[0]), float(step[1]))
        out.append(
            (score, Pattern("row", step_u=tw_, loop=loop, rotation_step=rs, scale_step=ss, **base))
        )

    def grid(u: np.ndarray, v: np.ndarray, score: float, index: np.ndarray | None) -> None:
        rs = ss = 0.0
        if index is not None and len(demos) >= 3:
            rs = _progression(rots, index, 2.0)
            ss = _progression(scales, index, 0.02)
        loop = _loop_ok(surface, mask, d0, u)
        out.append(
            (
                score,
                Pattern(
                    "grid",
                    step_u=(float(u[0]), float(u[1])),
                    step_v=(float(v[0]), float(v[1])),
                    loop=loop,
                    rotation_step=rs,
                    scale_step=ss,
                    **base,
                ),
            )
        )

    def perp(u: np.ndarray) -> np.ndarray:
        # the twin's second step points "down" in the chart (rows stack downwards)
        v = np.array([u[1], -u[0]])
        return v if v[1] <= 0 else -v

    e1 = steps[0]
    if len(demos) == 2:
        row(e1, 1.0, None)
        grid(e1, perp(e1), 0.6, None)
        return out

    turns = np.array([_turn(steps[i], steps[i + 1]) for i in range(len(steps) - 1)])
    ratios = lens[1:] / lens[:-1]
    if np.all(np.abs(turns) < ROW_ANGLE) and np.all(np.abs(ratios - 1) < ROW_RATIO):
        mean = (uv_a[-1] - uv_a[0]) / (len(demos) - 1)
        row(mean, 1.0, np.arange(len(demos)))
        grid(mean, perp(mean), 0.5, None)
        return out
    gentle = (
        np.all(np.abs(turns) < CURVE_ANGLE)
        and np.all(np.abs(ratios - 1) < 0.25)
        and (len(turns) == 1 or np.all(np.sign(turns) == np.sign(turns[0])))
    )
    if gentle:
        pts = _arc_points(surface, d0, x0, y0, uv_a, mask)
        spacing = float(lens.mean())
        if pts is not None:
            idx = np.arange(len(demos))
            rs = _progression(rots, idx, 2.0)
            ss = _progression(scales, idx, 0.02)
            out.append(
                (
                    0.9,
                    Pattern(
                        "curve",
                        points=pts,
                        spacing=spacing,
                        rotation_step=rs,
                        scale_step=ss,
                        **base,
                    ),
                )
            )
    # grid: the first step and the reduced step to the first demonstration off the line
    u = e1
    off = [i for i in range(2, len(uv_a)) if abs(_turn(u, uv_a[i])) > ROW_ANGLE]
    if off:
        w = uv_a[off[0]]
        k = round(float(w @ u) / float(u @ u))
        v = w - k * u
        cand = [v - u, v, v + u]
        v = min(cand, key=lambda c: float(np.linalg.norm(c)))
        ang = abs(_turn(u, v))
        lu, lv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
        if min(ang, 180 - ang) > 20 and lv >= SAME_SPOT * size and 0.2 < lv / lu < 5.0:
            # lattice indices of the demos along u (for progressions)
            basis = np.stack([u, v], axis=1)
            coef = np.linalg.solve(basis, uv_a.T).T
            grid(u, v, 1.0 if not gentle else 0.6, np.rint(coef[:, 0]))
            row(u, 0.3, None)
    return out


def _arc_points(
    surface: Surface,
    d0: Placement,
    x0: np.ndarray,
    y0: np.ndarray,
    uv: np.ndarray,
    mask: np.ndarray,
) -> tuple | None:
    """Surface points along the circle through the demos (in the chart), extended both ways
    until it leaves the region or closes; None if degenerate."""
    a, b, c = uv[0], uv[len(uv) // 2], uv[-1]
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    if abs(d) < 1e-12:
        return None
    ux = (a @ a * (b[1] - c[1]) + b @ b * (c[1] - a[1]) + c @ c * (a[1] - b[1])) / d
    uy = (a @ a * (c[0] - b[0]) + b @ b * (a[0] - c[0]) + c @ c * (b[0] - a[0])) / d
    centre = np.array([ux, uy])
    r = float(np.linalg.norm(a - centre))
    ang = np.unwrap([math.atan2(*(p - centre)[::-1]) for p in uv])
    direction = 1.0 if ang[-1] > ang[0] else -1.0
    step = float(np.linalg.norm(np.diff(uv, axis=0), axis=1).mean()) / 4.0 / r
    span = min(2 * math.pi, 2.0 * surface.scale / r)
    t = ang[0] + direction * np.arange(-span / 2, span / 2 + step, step)
    t = t[(np.abs(t - ang[0]) <= math.pi) & (np.abs(t - ang[0]) <= span)]
    if len(t) < 2:
        return None
    plane = centre + r * np.stack([np.cos(t), np.sin(t)], axis=1)
    _, faces, bary = surface.exp_map(d0.at, x0, y0, plane)
    inside = mask[faces]
    # the contiguous run inside the region around the first demonstration
    i0 = int(np.argmin(np.abs(t - ang[0])))
    lo = i0
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    hi = i0
    while hi < len(t) - 1 and inside[hi + 1]:
        hi += 1
    if hi - lo < 2:
        return None
    from .surface import SurfacePoint

    return tuple(
        SurfacePoint(int(faces[k]), tuple(float(x) for x in bary[k]))  # type: ignore[arg-type]
        for k in range(lo, hi + 1)
    )
