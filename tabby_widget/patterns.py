"""Pattern rules: a few demonstrated placements continued over a region of the surface.

A :class:`Pattern` is an immutable description (kind, element, anchor, steps, progressions,
fill policy) and :meth:`Pattern.generate` is a pure function of ``(surface, mask)`` that
returns the placements (:class:`Spec`) it stands for:

``row`` / ``grid``
    A lattice grown from the anchor by geodesic steps (:func:`tabby_widget.lattice.grow`),
    one convention (geodesic steps do not commute on curved surfaces): the anchor's row
    along ``step_u`` and its column along the direction ``step_v`` makes with it are
    geodesics; every other node is one step from its column neighbour and one from its
    row neighbour (a Chebyshev net: both spacings exact along the surface, the lattice
    shears where the surface is curved); row steps fill in where a column cannot
    continue. Elements are oriented by the transported frame. Where the lattice meets itself (it wrapped round a closed body,
    or columns converged) it stops in a seam: no two elements are closer than
    :data:`SEAM` times the shortest lattice step. Where the surface (or the region) is a
    surface of revolution and the row runs within :data:`LOOP_ANGLE` of a parallel,
    ``loop=True`` rows follow the parallel exactly with ``N = round(C / s)`` elements at
    equal angles, so the pattern closes with no seam; grid columns then follow the
    meridian (a geodesic walk, :func:`tabby_widget.walks.walks`, that stops before its
    first sample outside the region).
``curve``
    Elements along a curve through surface points, spaced by arc length, oriented by the
    tangent; a curve whose ends meet closes with a snapped spacing.

Fill policy (:mod:`tabby_widget.fill`): an element is kept if its centre's face is in
the region mask and (``fill='drop'``) its centre is at least ``radius * scale`` from the
region boundary (measured by :func:`boundary_clearance`: the Euclidean distance to the
boundary curve, a lower bound on the geodesic one, so no kept footprint crosses the
boundary); elements never overlap (nor come closer than ``min_gap``) unless the
demonstrated spacing itself overlaps.

Work is capped: :meth:`Pattern.generate` refuses (:class:`PatternError`, with the message
of :data:`tabby_widget.limits.limits`) a pattern of more than ``max_count`` elements,
before the work where the region's area or the loop's rings already tell.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from ._checks import number
from .elements import Element
from .errors import TabbyError
from .fill import boundary_clearance, cache, digest, no_overlap
from .lattice import grow
from .limits import Limits, limits
from .surface import Surface, SurfacePoint
from .walks import both_ways

__all__ = [
    "LOOP_ANGLE",
    "SEAM",
    "Pattern",
    "PatternError",
    "Spec",
    "boundary_clearance",
    "revolution_axis",
]

#: A row within this many degrees of a parallel of a surface of revolution closes as a loop.
LOOP_ANGLE = 15.0
#: Rows of a loop grid away from the anchor's row keep its count of elements (columns
#: line up) while their spacing is within this fraction of the anchor row's; a row
#: re-snapped to its own count is kept if that is within this fraction of the asked
#: spacing, or no farther from it than the anchor's row is.
LOOP_ROW_TOLERANCE = 0.03
#: A lattice node is not laid where it would come closer than this fraction of the
#: shortest lattice step to a node already laid (the lattice has met itself: a seam).
SEAM = 0.9
#: A pattern whose region (grids), rings (loops) or length (curves) already tell of more
#: than this many times the element limit is refused before the work; a growing lattice
#: stops once it has laid that many nodes.
_PRECHECK = 1.5
#: Most steps one walk takes (a guard against degenerate tiny spacings).
MAX_STEPS = 20_000

KINDS = ("row", "grid", "curve")
FILLS = ("drop", "clip")


class PatternError(TabbyError):
    """A pattern's parameters are invalid (spacing, counts, fill policy, ...)."""


@dataclass(frozen=True)
class Spec:
    """One generated placement (the element is the pattern's).

    Attributes
    ----------
    at : SurfacePoint
    rotation : float
      Degrees CCW seen from outside, relative to :meth:`Surface.tangent_frame`.
    scale : float
    """

    at: SurfacePoint
    rotation: float
    scale: float


def _as_mask(surface: Surface, mask: Any) -> np.ndarray:
    if mask is None:
        return np.ones(len(surface.faces), dtype=bool)
    m = np.asarray(mask)
    if m.dtype != bool or m.shape != (len(surface.faces),):
        raise PatternError(
            f"a region mask must be a boolean array with one entry per face "
            f"({len(surface.faces)}), got {m.dtype} {m.shape}"
        )
    return m


def revolution_axis(surface: Surface, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The axis of revolution of the region, as ``(centre (3,), direction (3,))``, or None.

    Fitted from the face normals of the region: on a surface of revolution every normal
    line meets the axis and ``n . axis`` is constant along parallels (zero on a cylinder).
    A sphere-like region (isotropic normals) takes the world z axis through its centre.
    Faces whose normals are parallel to the axis (flat caps) carry no information and are
    ignored. Cached per (surface, mask).
    """
    store = cache(surface)
    key = ("axis", digest(mask))
    if key in store:
        return store[key]
    store[key] = result = _fit_axis(surface, mask)
    return result


def _fit_axis(surface: Surface, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    idx = np.flatnonzero(mask)
    if len(idx) < 16:
        return None
    n = surface.face_normals[idx]
    w = surface.face_areas[idx]
    p = surface.vertices[surface.faces[idx]].mean(axis=1)
    w = w / w.sum()
    mean = w @ n
    d = n - mean
    cov = (d * w[:, None]).T @ d
    evals, evecs = np.linalg.eigh(cov)
    if evals[2] < 1e-3:
        return None  # flat
    if evals[0] > 0.5 * evals[1]:
        a = np.array([0.0, 0.0, 1.0])  # sphere-like: latitudes around world z
    else:
        a = evecs[:, 0]
        na = n @ a
        # n . a is constant per parallel; over a band it varies only with the profile
        if w @ (na - w @ na) ** 2 > 2e-2:
            return None
    cr = np.cross(n, a)
    crn = np.linalg.norm(cr, axis=1)
    use = crn > 0.1
    if use.sum() < 16:
        return None
    cr, crn, p, w = cr[use], crn[use], p[use], w[use]
    sw = np.sqrt(w)[:, None]
    c, *_ = np.linalg.lstsq(cr * sw, ((cr * p).sum(axis=1))[:, None] * sw, rcond=None)
    c = c[:, 0]
    resid = np.abs(((p - c) * cr).sum(axis=1)) / crn
    if math.sqrt(w @ resid**2 / w.sum()) > 2e-3 * surface.scale:
        return None
    centroid = (w / w.sum()) @ p
    c = c + a * ((centroid - c) @ a)
    if a[2] < 0 or (a[2] == 0 and a @ np.ones(3) < 0):
        a = -a
    return c, a / np.linalg.norm(a)


# ---------------------------------------------------------------------- geometry helpers
def _frames(surface: Surface, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :meth:`Surface.tangent_frame` at rotation 0: ``x, y, n`` each (k, 3)."""
    n = surface.face_normals[faces]
    ref = np.zeros_like(n)
    flat = np.abs(n[:, 2]) > 0.99
    ref[~flat, 2] = 1.0
    ref[flat, 1] = 1.0
    y = ref - (ref * n).sum(axis=1, keepdims=True) * n
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    x = np.cross(y, n)
    return x, y, n


def _turn(t: np.ndarray, n: np.ndarray, angle: float | np.ndarray) -> np.ndarray:
    """Tangents ``t (k, 3)`` turned by ``angle`` (radians, CCW about normals ``n``)."""
    t = t - (t * n).sum(axis=-1, keepdims=True) * n
    t = t / np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-300)
    a = np.asarray(angle)[..., None] if np.ndim(angle) else angle
    return np.cos(a) * t + np.sin(a) * np.cross(n, t)


def _rotate_about(v: np.ndarray, axis: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rodrigues: vectors ``v (3,)`` or (k, 3) rotated by ``theta (k,)`` about unit ``axis``."""
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    v = np.broadcast_to(v, (len(theta), 3))
    ax, ay, az = axis
    cross = np.stack(
        [ay * v[:, 2] - az * v[:, 1], az * v[:, 0] - ax * v[:, 2], ax * v[:, 1] - ay * v[:, 0]],
        axis=1,
    )
    return v * c + cross * s + axis * ((v @ axis)[:, None]) * (1 - c)


def _rotation_of(surface: Surface, faces: np.ndarray, x_dir: np.ndarray) -> np.ndarray:
    """(k,) degrees: the rotation of element x axes ``x_dir (k, 3)`` in the surface frames."""
    x0, y0, _ = _frames(surface, faces)
    return np.degrees(np.arctan2((x_dir * y0).sum(axis=1), (x_dir * x0).sum(axis=1)))


def _angle2(a: tuple[float, float] | np.ndarray) -> float:
    return math.atan2(a[1], a[0])


# ---------------------------------------------------------------------- the pattern
def _pair(value: Any, name: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise PatternError(f"{name} must be two numbers (u, v) in mm, got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)) or math.hypot(a, b) <= 0:
        raise PatternError(f"{name} must be a finite, non-zero step in mm, got {value!r}")
    return a, b


def _whole(value: Any, name: str) -> int:
    """``value`` as a positive whole number, or :class:`PatternError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise PatternError(f"{name} must be a positive whole number, got {value!r}")
    return int(value)


def _refuse(count: int, cap: int, more: bool = False) -> None:
    """Raise the element limit's :class:`PatternError` if ``count`` elements exceed ``cap``
    (``more``: at least that many, the work stopped there)."""
    what = f"this pattern would make {'more than ' if more else ''}{count:,} elements"
    Limits(max_elements=cap).check("max_elements", count, PatternError, what)


def _count(value: Any, name: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise PatternError(f"{name} must be a positive whole number or None, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Pattern:
    """A texture rule: an element repeated from an anchor over a region.

    Attributes
    ----------
    kind : {'row', 'grid', 'curve'}
    element : Element
    at : SurfacePoint
      The anchor (the first demonstration); index (0, 0).
    rotation, scale : float
      The anchor element's rotation (degrees, see :meth:`Surface.tangent_frame`) and scale.
    step_u : (2,) float
      Row step (mm) in the anchor's surface frame ``tangent_frame(at, 0)`` (x, y).
    step_v : (2,) float or None
      Column step for grids, same frame.
    points : tuple of SurfacePoint
      Curve through these points (curves only).
    spacing : float or None
      Arc-length spacing along the curve (curves only).
    rotation_step : float
      Degrees added per step along the primary direction (u, or along the curve).
    scale_step : float
      Scale added per step along the primary direction.
    loop : bool
      Rows follow the parallel of a surface of revolution and close (see module doc).
    fill : {'drop', 'clip'}
      'drop' removes elements crossing the region boundary; 'clip' keeps every element
      whose centre is inside (the build clips them).
    min_gap : float
      Smallest gap (mm) kept between neighbouring footprints.
    count_u, count_v : int or None
      Limit to this many elements from the anchor forwards along u (v); None fills the
      region both ways.
    """

    kind: str
    element: Element
    at: SurfacePoint
    rotation: float = 0.0
    scale: float = 1.0
    step_u: tuple[float, float] = (1.0, 0.0)
    step_v: tuple[float, float] | None = None
    points: tuple[SurfacePoint, ...] = ()
    spacing: float | None = None
    rotation_step: float = 0.0
    scale_step: float = 0.0
    loop: bool = False
    fill: str = "drop"
    min_gap: float = 0.3
    count_u: int | None = None
    count_v: int | None = None
    _extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise PatternError(f"pattern kind must be one of {KINDS}, got {self.kind!r}")
        if not isinstance(self.element, Element):
            raise PatternError(f"a pattern needs a tw.Element, got {type(self.element).__name__}")
        if not isinstance(self.at, SurfacePoint):
            raise PatternError(f"the anchor must be a SurfacePoint, got {self.at!r}")
        if self.fill not in FILLS:
            raise PatternError(f"fill must be 'drop' or 'clip', got {self.fill!r}")
        set_ = object.__setattr__
        set_(self, "rotation", number(self.rotation, "rotation", PatternError, positive=False))
        set_(self, "scale", number(self.scale, "scale", PatternError))
        set_(
            self,
            "rotation_step",
            number(self.rotation_step, "rotation_step", PatternError, positive=False),
        )
        set_(
            self, "scale_step", number(self.scale_step, "scale_step", PatternError, positive=False)
        )
        set_(self, "min_gap", number(self.min_gap, "min_gap", PatternError, allow_zero=True))
        set_(self, "loop", bool(self.loop))
        set_(self, "count_u", _count(self.count_u, "count_u"))
        set_(self, "count_v", _count(self.count_v, "count_v"))
        if self.kind == "curve":
            pts = tuple(self.points)
            if len(pts) < 2 or not all(isinstance(p, SurfacePoint) for p in pts):
                raise PatternError("a curve needs at least two SurfacePoints")
            set_(self, "points", pts)
            if self.spacing is None:
                raise PatternError("a curve needs a spacing (mm along the curve)")
            set_(self, "spacing", number(self.spacing, "spacing", PatternError))
            if self.spacing < 1e-3 * self.element.size * self.scale:
                raise PatternError(f"spacing {self.spacing:g} mm is too small")
        else:
            set_(self, "step_u", _pair(self.step_u, "step_u"))
            if self.kind == "grid":
                if self.step_v is None:
                    raise PatternError("a grid needs step_v (the column step)")
                sv = _pair(self.step_v, "step_v")
                set_(self, "step_v", sv)
                u = np.array(self.step_u)
                cross = u[0] * sv[1] - u[1] * sv[0]
                if abs(cross) < 0.05 * np.linalg.norm(u) * np.linalg.norm(sv):
                    raise PatternError("a grid's two steps must not be parallel")
            else:
                set_(self, "step_v", None)
            limit = 1e-3 * self.element.size * self.scale
            if min(self.spacings) < limit:
                raise PatternError(f"spacing {min(self.spacings):g} mm is too small")

    # ------------------------------------------------------------------ properties
    @property
    def spacings(self) -> tuple[float, ...]:
        """Step lengths in mm: ``(|u|,)``, ``(|u|, |v|)`` or ``(spacing,)`` for curves."""
        if self.kind == "curve":
            return (float(self.spacing),)  # type: ignore[arg-type]
        out = [math.hypot(*self.step_u)]
        if self.step_v is not None:
            out.append(math.hypot(*self.step_v))
        return tuple(out)

    def _lattice_min(self) -> float:
        """Shortest lattice vector (the closest two neighbours can demonstrate to be)."""
        if self.kind != "grid":
            return self.spacings[0]
        u, v = np.array(self.step_u), np.array(self.step_v)
        return float(min(np.linalg.norm(w) for w in (u, v, u + v, u - v)))

    # ------------------------------------------------------------------ update
    def update(self, **changes: Any) -> Pattern:
        """A copy with changes; keys are fields plus the shorthands below.

        ``spacing`` (the primary step length, direction kept), ``spacing_v``, ``count``
        (= ``count_u``), ``element``, ``rotation``, ``scale``, ``fill``, ``min_gap``,
        ``rotation_step``, ``scale_step``, ``loop``, ``step_u``, ``step_v``, ``count_v``.

        Raises
        ------
        PatternError
          Unknown keys or invalid values; the original is unchanged.
        """
        allowed = set(self.__dataclass_fields__) - {"kind", "_extra"}
        allowed |= {"spacing_v", "count"}
        unknown = set(changes) - allowed
        if unknown:
            raise PatternError(
                f"cannot change {sorted(unknown)} of a pattern; "
                f"choose from {sorted(allowed - {'at', 'points'})}"
            )
        kw = dict(changes)
        if "count" in kw:
            kw["count_u"] = kw.pop("count")
        if "spacing" in kw and self.kind != "curve":
            s = number(kw.pop("spacing"), "spacing", PatternError)
            u = np.array(self.step_u)
            kw["step_u"] = tuple((u / np.linalg.norm(u) * s).tolist())
        if "spacing_v" in kw:
            if self.kind != "grid":
                raise PatternError(f"a {self.kind} has no second spacing (spacing_v)")
            s = number(kw.pop("spacing_v"), "spacing_v", PatternError)
            v = np.array(self.step_v)
            kw["step_v"] = tuple((v / np.linalg.norm(v) * s).tolist())
        return replace(self, **kw, _extra={})

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict that :meth:`from_dict` reads back exactly."""
        d = {k: v for k, v in asdict(self).items() if k not in ("element", "at", "points")}
        d.pop("_extra", None)
        d["element"] = self.element.to_dict()
        d["at"] = self.at.to_dict()
        d["points"] = [p.to_dict() for p in self.points]
        d["step_u"] = list(self.step_u)
        d["step_v"] = None if self.step_v is None else list(self.step_v)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Pattern:
        try:
            kw = dict(d)
            kw["element"] = Element.from_dict(d["element"])
            kw["at"] = SurfacePoint.from_dict(d["at"])
            kw["points"] = tuple(SurfacePoint.from_dict(p) for p in d.get("points", ()))
            kw["step_u"] = tuple(d.get("step_u", (1.0, 0.0)))
            kw["step_v"] = None if d.get("step_v") is None else tuple(d["step_v"])
            return cls(**kw)
        except (KeyError, TypeError) as exc:
            raise PatternError(f"not a pattern record: {exc}") from None

    # ------------------------------------------------------------------ label
    def label(self, count: int | None = None) -> str:
        """A short description, e.g. "grid 7 x 5, 4.0 mm", "row of 16 around, 3.9 mm".

        Counts come from the last :meth:`generate` of this object (or ``count``); so do
        the spacing a closed loop or curve snapped to and, for a counted pattern that
        made fewer elements than asked, how many and why ("grid 3 x 3, 4.0 mm: 8 of 9
        (1 crosses the region's edge)").
        """
        info = self._extra
        n = count if count is not None else info.get("count")
        s = self.spacings
        if "spacing" in info:  # a closed pattern's spacing, snapped to close
            s = (info["spacing"], *s[1:])
        prog = ""
        if self.rotation_step:
            prog += f", turning {self.rotation_step:+.0f}°"
        if self.scale_step:
            prog += f", scaling {self.scale_step:+.2f}"
        short = self._shortfall(n)
        if self.kind == "curve":
            head = "curve" if n is None else f"curve of {n}"
            return f"{head}, {s[0]:.1f} mm{prog}{short}"
        if self.kind == "row":
            around = " around" if info.get("closed") else ""
            head = "row" if n is None else f"row of {n}{around}"
            return f"{head}, {s[0]:.1f} mm{prog}{short}"
        dims = info.get("dims")
        sp = f"{s[0]:.1f} mm" if abs(s[0] - s[1]) < 0.05 else f"{s[0]:.1f} x {s[1]:.1f} mm"
        head = "grid" if dims is None else f"grid {dims[0]} x {dims[1]}"
        around = " around" if info.get("closed") else ""
        return f"{head}{around}, {sp}{prog}{short}"

    def _shortfall(self, n: int | None) -> str:
        """ ": 8 of 9 (1 crosses the region's edge)" when counts ask for more elements than
        the last :meth:`generate` made; "" otherwise (a region fill has no asked number)."""
        if n is None or self._extra.get("closed"):
            return ""
        if self.kind == "grid":
            if self.count_u is None or self.count_v is None:
                return ""
            asked = self.count_u * self.count_v
        elif self.count_u is None:
            return ""
        else:
            asked = self.count_u
        if n >= asked:
            return ""
        dropped = dict(self._extra.get("dropped", {}))
        # what was never laid at all: its step ended outside the region (or in a seam)
        dropped["outside the region"] = (
            asked - n - sum(k for reason, k in dropped.items() if reason != "outside the region")
        )
        why = [
            f"{k} {reason.replace('crosses', 'cross') if k > 1 else reason}"
            for reason, k in dropped.items()
            if k > 0
        ]
        return f": {n} of {asked} ({', '.join(why)})"

    # ------------------------------------------------------------------ generation
    def generate(
        self, surface: Surface, mask: np.ndarray | None = None, max_count: int | None = None
    ) -> list[Spec]:
        """The placements of this pattern inside the region ``mask`` ((m,) bool, per face).

        Parameters
        ----------
        surface : Surface
        mask : (m,) bool, optional
          The region, per face; default the whole surface.
        max_count : int, optional
          Most elements the pattern may make; default ``tw.limits.max_elements``.

        Returns
        -------
        list of Spec
          Ordered by distance (in steps) from the anchor; the anchor first if kept.

        Raises
        ------
        PatternError
          When the pattern would make more than ``max_count`` elements (refused before
          the work where the region's area already tells, else as soon as it is seen).
        """
        m = _as_mask(surface, mask)
        cap = limits.max_elements if max_count is None else _whole(max_count, "max_count")
        self._precheck(surface, m, cap)
        self._extra.clear()  # what the label reads is this generation's alone
        raw: tuple[Any, ...] | None = None
        if self.kind == "curve":
            raw = self._curve(surface, m, cap)
        else:
            if self.loop:
                raw = self._loop(surface, m, cap)
            if raw is None:
                raw = self._grown(surface, m, cap)
        specs = self._filter(surface, m, *raw)
        _refuse(len(specs), cap)
        return specs

    def _precheck(self, surface: Surface, mask: np.ndarray, cap: int) -> None:
        """Refuse at once a grid whose lattice cells alone would far exceed ``cap``
        elements in the region's area."""
        if self.kind == "grid" and self.step_v is not None:
            u, v = np.array(self.step_u), np.array(self.step_v)
            cell = abs(float(u[0] * v[1] - u[1] * v[0]))
            area = float(surface.face_areas[mask].sum())
            estimate = area / cell
            if self.count_u is not None and self.count_v is not None:
                estimate = min(estimate, self.count_u * self.count_v)
            if estimate > _PRECHECK * cap:
                _refuse(int(estimate), cap)

    def _base(self, surface: Surface) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Anchor frame at rotation 0, and the anchor element's x axis: x0, y0, n0, ex."""
        x0, y0, n0 = surface.tangent_frame(self.at, 0.0)
        r = math.radians(self.rotation)
        return x0, y0, n0, math.cos(r) * x0 + math.sin(r) * y0

    def _limits(self, count: int | None, n: int) -> tuple[int, int]:
        """Steps backwards and forwards along one axis."""
        if count is None:
            return n, n
        return 0, count - 1

    def _max_steps(self, surface: Surface, spacing: float) -> int:
        return int(min(2.0 * surface.scale / spacing, MAX_STEPS)) + 1

    def _grown(self, surface: Surface, mask: np.ndarray, cap: int) -> tuple[Any, ...]:
        """A lattice grown from the anchor with seams (:func:`~tabby_widget.lattice.grow`)."""
        x0, y0, _n0, _ex = self._base(surface)
        su = np.array(self.step_u)
        s_u = float(np.linalg.norm(su))
        u3 = (su[0] * x0 + su[1] * y0) / s_u
        alpha = math.radians(self.rotation) - _angle2(su)  # element x relative to u
        back, fwd = self._limits(self.count_u, self._max_steps(surface, s_u))
        phi: float | None = None
        s_v, vback, vfwd = s_u, 0, 0
        if self.kind == "grid" and self.step_v is not None:
            sv = np.array(self.step_v)
            s_v = float(np.linalg.norm(sv))
            phi = _angle2(sv) - _angle2(su)
            vback, vfwd = self._limits(self.count_v, self._max_steps(surface, s_v))
        g = grow(
            surface,
            mask,
            self.at.face,
            np.asarray(self.at.bary),
            u3,
            s_u,
            phi,
            s_v,
            SEAM * self._lattice_min(),
            (-back, fwd, -vback, vfwd),
            int(_PRECHECK * cap) + 64,
            lambda n: _refuse(n, cap, more=True),
        )
        x_el = _turn(g.u, surface.face_normals[g.faces], alpha)
        return g.points, g.faces, g.bary, x_el, g.ij

    def _loop(self, surface: Surface, mask: np.ndarray, cap: int) -> tuple[Any, ...] | None:
        """Rows along parallels of a surface of revolution, columns along meridians."""
        axis = revolution_axis(surface, mask)
        if axis is None:
            return None
        c, a = axis
        x0, y0, n0, ex = self._base(surface)
        su = np.array(self.step_u)
        s_u = float(np.linalg.norm(su))
        u3 = (su[0] * x0 + su[1] * y0) / s_u
        p0 = surface.point(self.at)
        h0 = (p0 - c) @ a
        r0 = p0 - c - h0 * a
        R0 = float(np.linalg.norm(r0))
        if 1e-6 * surface.scale > R0:
            return None
        e1 = r0 / R0
        e2 = np.cross(a, e1)  # the parallel's direction at the anchor
        t_par = e2 - (e2 @ n0) * n0
        t_par /= np.linalg.norm(t_par)
        cosang = float(u3 @ t_par)
        if abs(cosang) < math.cos(math.radians(LOOP_ANGLE)):
            return None
        sign = 1.0 if cosang > 0 else -1.0
        n_ring = round(2 * math.pi * R0 / s_u)
        if n_ring < 3:
            return None
        # the anchor's parallel must stay inside the region all the way round
        probe = int(max(n_ring, 64))
        th = 2 * math.pi * np.arange(probe) / probe
        ring = c + h0 * a + R0 * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)
        _, rf, _ = surface.closest(ring)
        if not mask[rf].all():
            return None
        # rows: the anchor's, then meridian (geodesic) samples
        m_dir = np.cross(n0, t_par)  # 90° CCW from the parallel, tangent
        rows_p, rows_x, rows_j = [p0], [ex], [0]
        if self.kind == "grid" and self.step_v is not None:
            sv = np.array(self.step_v)
            v3 = sv[0] * x0 + sv[1] * y0
            vm = float(v3 @ m_dir)
            if abs(vm) < 1e-3 * s_u:
                return None
            alpha_m = math.atan2(float(np.cross(m_dir, ex) @ n0), float(m_dir @ ex))
            skew = float(v3 @ t_par) * sign
            back, fwd = self._limits(self.count_v, self._max_steps(surface, abs(vm)))
            bary0 = np.asarray(self.at.bary)
            d = m_dir * math.copysign(1.0, vm)
            w = both_ways(surface, [self.at.face], bary0[None], d[None], abs(vm), fwd, back, mask)
            for way in (0, 1):
                sel = w.walk == way
                sgn = 1 - 2 * way
                p, t, f = w.points[sel], w.tangents[sel], w.faces[sel]
                x = _turn(t * math.copysign(1.0, vm) * sgn, surface.face_normals[f], alpha_m)
                # stop at the axis (a pole or an apex): beyond it the meridian comes back
                side = np.flatnonzero((p - c) @ e1 <= 0.0)
                if len(side):
                    p, x = p[: side[0]], x[: side[0]]
                rows_p.extend(p)
                rows_x.extend(x)
                rows_j.extend(sgn * np.arange(1, len(p) + 1))
        else:
            skew = 0.0
        rp, rx, rj = np.array(rows_p), np.array(rows_x), np.array(rows_j, dtype=np.int64)
        h = (rp - c) @ a
        R = np.linalg.norm(rp - c - h[:, None] * a, axis=1)
        live = 1e-6 * surface.scale <= R
        rp, rx, rj, R = rp[live], rx[live], rj[live], R[live]
        # rows off the anchor's keep its count (columns line up) while their neighbour
        # chords stay within LOOP_ROW_TOLERANCE of the anchor row's; else the row is
        # re-snapped to its own best count, kept if that is as close to the asked spacing
        # as the anchor's row is (or within the tolerance), and dropped if not (too close
        # to a pole or an apex, where no whole number of elements comes close)
        nj = np.full(len(R), n_ring, dtype=np.int64)

        def chord(n: np.ndarray, r: np.ndarray | float) -> np.ndarray:
            return np.where(n >= 3, 2 * r * np.sin(math.pi / np.maximum(n, 1)), np.inf)

        anchor_chord = float(chord(np.array(n_ring), R0))
        tolerance = max(LOOP_ROW_TOLERANCE, abs(anchor_chord - s_u) / s_u)
        snap = (rj != 0) & (np.abs(chord(nj, R) - anchor_chord) > LOOP_ROW_TOLERANCE * anchor_chord)
        n0 = np.maximum(np.round(2 * math.pi * R / s_u), 3).astype(np.int64)
        options = np.stack([n0 - 1, n0, n0 + 1], axis=1)
        devs = np.abs(chord(options, R[:, None]) - s_u) / s_u
        best = np.argmin(devs, axis=1)
        nj = np.where(snap, options[np.arange(len(R)), best], nj)
        ok = ~snap | (devs[np.arange(len(R)), best] <= tolerance * (1 + 1e-9))
        rp, rx, rj, R, nj = rp[ok], rx[ok], rj[ok], R[ok], nj[ok]
        if len(R) == 0:
            return None
        count = nj if self.count_u is None else np.minimum(self.count_u, nj)
        if count.sum() > _PRECHECK * cap:
            _refuse(int(count.sum()), cap)
        whole = (rj == 0) if self.count_u is None else (self.count_u >= nj)
        closed = bool(whole.any())
        row = np.repeat(np.arange(len(R)), count)
        k = np.arange(len(row)) - np.repeat(np.cumsum(count) - count, count)
        theta = sign * 2 * math.pi * k / nj[row] + sign * rj[row] * skew / R[row]
        pts = c + _rotate_about(rp[row] - c, a, theta)
        pts, faces, bary = surface.closest(pts)
        self._extra["closed"] = closed
        if closed:  # the spacing it closes with: the anchor's parallel in equal arcs
            self._extra["spacing"] = 2 * math.pi * R0 / n_ring
        x_dir = _rotate_about(rx[row], a, theta)
        # progressions count steps along the row, both ways from the anchor
        kk = np.where(k > nj[row] // 2, k - nj[row], k)
        return pts, faces, bary, x_dir, np.stack([kk, rj[row]], axis=1)

    def _curve(self, surface: Surface, mask: np.ndarray, cap: int) -> tuple[Any, ...]:
        """Elements every ``spacing`` (arc length) along a smooth curve through the points."""
        ctrl = np.array([surface.point(p) for p in self.points])
        s = float(self.spacing)  # type: ignore[arg-type]
        closed = bool(len(ctrl) > 2 and np.linalg.norm(ctrl[0] - ctrl[-1]) < 0.5 * s)
        if closed:
            ctrl = ctrl[:-1]
        dense = _catmull_rom(ctrl, closed, s / 8.0)
        dense, _, _ = surface.closest(dense)
        seg = np.diff(dense, axis=0)
        ln = np.sqrt((seg * seg).sum(axis=1))
        cum = np.r_[0.0, np.cumsum(ln)]
        total = float(cum[-1])
        p_at = surface.point(self.at)
        i0 = int(np.argmin(np.linalg.norm(dense - p_at, axis=1)))
        t0 = float(cum[i0])
        if total / s > _PRECHECK * cap:
            _refuse(math.ceil(total / s), cap)
        if closed:
            n = max(round(total / s), 1)
            s = total / n
            self._extra["spacing"] = s
            t = (t0 + s * np.arange(n)) % total
            k = np.arange(n)
            k = np.where(k > n // 2, k - n, k)
        else:
            k = np.arange(math.floor(-t0 / s - 1e-9), math.floor((total - t0) / s + 1e-9) + 1)
            k = k[(t0 + k * s >= -1e-9) & (t0 + k * s <= total + 1e-9)]
            if self.count_u is not None:
                k = k[(k >= 0) & (k < self.count_u)]
            t = np.clip(t0 + k * s, 0.0, total)
        j = np.clip(np.searchsorted(cum, t, side="right") - 1, 0, len(ln) - 1)
        good = ln > 1e-12
        tangent = np.where(good[:, None], seg / np.maximum(ln, 1e-300)[:, None], 0.0)
        frac = np.clip((t - cum[j]) / np.maximum(ln[j], 1e-300), 0.0, 1.0)[:, None]
        pts = dense[j] + frac * seg[j]
        pts, faces, bary = surface.closest(pts)
        nrm = surface.face_normals[faces]
        # the anchor element's angle to the curve's tangent
        _x0, _y0, n0, ex = self._base(surface)
        ta = tangent[min(i0, len(tangent) - 1)]
        alpha = math.atan2(float(np.cross(ta, ex) @ n0), float(ta @ ex))
        x = _turn(tangent[j], nrm, alpha)
        self._extra["closed"] = bool(closed)
        return pts, faces, bary, x, np.stack([k, 0 * k], axis=1)

    def _filter(
        self,
        surface: Surface,
        mask: np.ndarray,
        pts: np.ndarray,
        faces: np.ndarray,
        bary: np.ndarray,
        x_dir: np.ndarray,
        ij: np.ndarray,
    ) -> list[Spec]:
        """Apply the fill policy; record counts for :meth:`label`."""
        faces = np.asarray(faces, dtype=np.int64)
        i = ij[:, 0]
        scales = self.scale + self.scale_step * i
        rots = _rotation_of(surface, faces, x_dir) + self.rotation_step * i
        radius = self.element.radius * scales
        keep = mask[faces] & (scales > 1e-3)
        dropped = {"outside the region": int((~mask[faces]).sum())}
        dropped["too small"] = int((mask[faces] & ~keep).sum())
        # unique lattice indices (a walk can reach one index twice only at the anchor)
        if self.fill == "drop":
            reach = float(radius.max(initial=0.0))
            clear = boundary_clearance(surface, mask, pts[keep], reach, faces[keep])
            dropped["crosses the region's edge"] = int((clear < radius[keep]).sum())
            keep[keep] &= clear >= radius[keep]
        # priority: steps from the anchor
        order = np.lexsort((np.abs(ij[:, 1]), np.abs(ij[:, 0]) + np.abs(ij[:, 1])))
        order = order[keep[order]]
        kept = no_overlap(pts[order], radius[order], self.min_gap, self._overlap_limit())
        dropped["would overlap another"] = int((~kept).sum())
        self._extra["dropped"] = dropped
        sel = order[kept]
        sel = sel[np.lexsort((np.abs(ij[sel, 1]), np.abs(ij[sel, 0]) + np.abs(ij[sel, 1])))]
        self._extra["count"] = len(sel)
        self._extra["centres"] = pts[sel]  # (k, 3), for callers that need positions
        if self.kind == "grid" and len(sel):
            self._extra["dims"] = (len(np.unique(ij[sel, 0])), len(np.unique(ij[sel, 1])))
        return _specs(faces[sel], bary[sel], rots[sel], scales[sel])

    def _overlap_limit(self) -> float | None:
        """None if demonstrated spacing leaves the footprints apart (plus ``min_gap``); else
        the centre distance below which two elements count as duplicates."""
        s = self._lattice_min()
        need = 2 * self.element.radius * self.scale + self.min_gap
        return None if s >= need * (1 - 1e-6) else 0.5 * s


def _specs(faces: np.ndarray, bary: np.ndarray, rots: np.ndarray, scales: np.ndarray) -> list[Spec]:
    """Specs from arrays; the surface points are checked here at once, not one by one.

    ``bary`` comes from :meth:`Surface.barycentric` (clamped, normalised); the check below
    is the one :class:`SurfacePoint` makes, vectorised.
    """
    bary = np.asarray(bary, dtype=np.float64)
    if len(bary) and not (
        np.isfinite(bary).all()
        and bary.min() >= -1e-6
        and np.abs(bary.sum(axis=1) - 1.0).max() <= 1e-6
    ):
        raise PatternError("internal error: generated barycentric coordinates are invalid")
    new, set_ = object.__new__, object.__setattr__
    out = []
    for f, b, r, k in zip(
        np.asarray(faces, dtype=np.int64).tolist(),
        bary.tolist(),
        np.asarray(rots, dtype=np.float64).tolist(),
        np.asarray(scales, dtype=np.float64).tolist(),
        strict=True,
    ):
        sp = new(SurfacePoint)
        set_(sp, "face", f)
        set_(sp, "bary", tuple(b))
        spec = new(Spec)  # Spec's own fields, as its (frozen) __init__ would set them
        fields = spec.__dict__
        fields["at"], fields["rotation"], fields["scale"] = sp, r, k
        out.append(spec)
    return out


def _catmull_rom(ctrl: np.ndarray, closed: bool, step: float) -> np.ndarray:
    """(k, 3) dense samples of the centripetal-free (uniform) Catmull-Rom curve."""
    n = len(ctrl)
    if closed:
        ext = np.concatenate([ctrl[-1:], ctrl, ctrl[:2]])
        segs = n
    else:
        ext = np.concatenate([2 * ctrl[:1] - ctrl[1:2], ctrl, 2 * ctrl[-1:] - ctrl[-2:-1]])
        segs = n - 1
    p0, p1, p2, p3 = ext[:segs], ext[1 : segs + 1], ext[2 : segs + 2], ext[3 : segs + 3]
    m = np.maximum(np.ceil(np.linalg.norm(p2 - p1, axis=1) / step).astype(np.int64), 1)
    seg = np.repeat(np.arange(segs), m)
    t = ((np.arange(len(seg)) - (np.cumsum(m) - m)[seg]) / m[seg])[:, None]
    p0, p1, p2, p3 = p0[seg], p1[seg], p2[seg], p3[seg]
    dense = 0.5 * (
        2 * p1
        + (-p0 + p2) * t
        + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
        + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3
    )
    last = ext[segs + 1][None] if not closed else ext[1][None]
    return np.concatenate([dense, last])
