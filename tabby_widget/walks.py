"""Geodesic walks: samples at equal arc length along geodesics, inside a region.

:func:`walks` traces, from each start and direction, samples every ``spacing`` along the
geodesic (potpourri3d) until the first sample outside the region or a step limit. Each
walk is traced in chunks, the first as long as its start's clearance from the region
boundary suggests, each next one (twice as long) on from the last sample with the
direction of the traced segment there, so no walk is traced far beyond the region. Loops
use them for their meridian columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .fill import boundary_clearance
from .surface import Surface

__all__ = ["Samples", "both_ways", "polyline_samples", "walks"]

_NO_LIMIT = 2**63 - 1
#: A walk is first traced for its start's clearance from the boundary (at most this many
#: steps), then for twice as many steps while it stays inside.
_GUESS_STEPS = 32


@dataclass(frozen=True)
class Samples:
    """Samples of several walks, ordered by walk then step."""

    points: np.ndarray  # (k, 3)
    tangents: np.ndarray  # (k, 3) unit, along the walk
    faces: np.ndarray  # (k,)
    bary: np.ndarray  # (k, 3)
    walk: np.ndarray  # (k,) index of the walk
    step: np.ndarray  # (k,) 1, 2, ... along it


def polyline_samples(
    polys: list[np.ndarray], spacing: float, counts: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points at arc lengths ``spacing * (1..counts[w])`` along every polyline ``polys[w]``.

    Returns
    -------
    points (k, 3), unit tangents (k, 3), walk (k,), step (k,)
      Ordered by polyline then step; a polyline shorter than its count has fewer samples.
    """
    sizes = np.array([len(p) for p in polys], dtype=np.int64)
    allp = np.concatenate(polys)
    owner = np.repeat(np.arange(len(polys)), sizes)
    seg = allp[1:] - allp[:-1]
    ln = np.sqrt((seg * seg).sum(axis=1))
    keep = (ln > 1e-12) & (owner[1:] == owner[:-1])
    seg, ln, start, owner = seg[keep], ln[keep], allp[:-1][keep], owner[:-1][keep]
    nseg = np.bincount(owner, minlength=len(polys))
    first = np.cumsum(nseg) - nseg
    cum = np.cumsum(ln) - ln  # arc length at each segment's start, over all polylines
    total = np.bincount(owner, weights=ln, minlength=len(polys))
    want = np.where(nseg > 0, counts, 0)
    walk = np.repeat(np.arange(len(polys)), want)
    step = np.arange(len(walk)) - np.repeat(np.cumsum(want) - want, want) + 1
    t = spacing * step
    ok = t <= total[walk] * (1 + 1e-9)
    walk, step, t = walk[ok], step[ok], t[ok]
    if len(t) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3)), walk, step
    base = cum[first[walk]]
    i = np.searchsorted(cum, base + t, side="right") - 1
    i = np.clip(i, first[walk], first[walk] + nseg[walk] - 1)
    frac = ((t - (cum[i] - base)) / ln[i])[:, None]
    return start[i] + frac * seg[i], seg[i] / ln[i][:, None], walk, step


def walks(
    surface: Surface,
    faces: np.ndarray,
    bary: np.ndarray,
    directions: np.ndarray,
    spacing: float,
    limits: np.ndarray,
    mask: np.ndarray,
) -> Samples:
    """Samples every ``spacing`` along the geodesics leaving ``(faces[w], bary[w])`` in
    ``directions[w]``, at most ``limits[w]`` of them, stopping before the first sample whose
    face is outside ``mask``.

    Each geodesic is traced in chunks: first for the steps its start's clearance from the
    region boundary suggests (a couple more), then on from its last sample, with the
    direction of the traced segment there, for twice as many steps each time, while it is
    still inside.
    """
    limits = np.asarray(limits, dtype=np.int64)
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    face = np.asarray(faces, dtype=np.int64).copy()
    bary = np.array(bary, dtype=np.float64)
    starts = surface.points(face, bary)
    clear = boundary_clearance(surface, mask, starts, _GUESS_STEPS * spacing, face)
    chunk = np.minimum(np.floor(clear / spacing) + 2, limits).astype(np.int64)
    done_steps = np.zeros(len(face), dtype=np.int64)
    active = np.flatnonzero(limits > 0)
    parts: list[tuple[np.ndarray, ...]] = []
    while len(active):
        n = chunk[active]
        polys = surface.geodesic_polylines(
            face[active], bary[active], unit[active] * (spacing * (n + 0.5))[:, None]
        )
        pts, tan, local, step = polyline_samples(polys, spacing, n)
        pts, fcs, bar = surface.closest(pts)
        out = ~mask[fcs]
        first_out = np.full(len(active), _NO_LIMIT, dtype=np.int64)
        np.minimum.at(first_out, local[out], step[out])
        got = np.bincount(local, minlength=len(active))
        take = step < first_out[local]
        parts.append(
            (
                pts[take],
                tan[take],
                fcs[take],
                bar[take],
                active[local[take]],
                done_steps[active[local[take]]] + step[take],
            )
        )
        done_steps[active] += got
        more = (first_out == _NO_LIMIT) & (got == n) & (done_steps[active] < limits[active])
        # carry on from each walk's last sample
        last = np.flatnonzero(np.r_[local[1:] != local[:-1], True]) if len(local) else local
        cont = active[more]
        sel = last[more[local[last]]] if len(last) else last
        face[cont], bary[cont], unit[cont] = fcs[sel], bar[sel], tan[sel]
        chunk[cont] = np.minimum(2 * chunk[cont], limits[cont] - done_steps[cont])
        active = cont
    if not parts:
        z = np.zeros((0, 3))
        e = np.zeros(0, dtype=np.int64)
        return Samples(z, z, e, z, e, e)
    cat = [np.concatenate(c) for c in zip(*parts, strict=True)]
    order = np.lexsort((cat[5], cat[4]))
    return Samples(*(c[order] for c in cat))


def both_ways(
    surface: Surface,
    faces: Any,
    bary: np.ndarray,
    directions: np.ndarray,
    spacing: float,
    forwards: int,
    backwards: int,
    mask: np.ndarray,
) -> Samples:
    """:func:`walks` from every start along ``directions`` (walk ``2k``, up to
    ``forwards`` steps) and against them (walk ``2k + 1``, up to ``backwards``)."""
    k = len(directions)
    return walks(
        surface,
        np.repeat(np.asarray(faces, dtype=np.int64), 2),
        np.repeat(bary, 2, axis=0),
        np.stack([directions, -directions], axis=1).reshape(2 * k, 3),
        spacing,
        np.tile([forwards, backwards], k),
        mask,
    )
